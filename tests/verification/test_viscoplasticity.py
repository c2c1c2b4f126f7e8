"""Perzyna viscoplasticity with the Mohr-Coulomb yield function (paper eqs 2-6, 15-21).

References: the Mohr-Coulomb surface in principal stresses (paper eq 7 with sigma_c of eq 8),
the closed-form Perzyna rate gamma Phi(F) dF/dsigma (eq 2) of the principal-stress form of
eq 5, and the exact exponential relaxation that form gives for N = 1 (derived below). The
closed forms here use numpy eigen-decompositions, independent of the kernels' invariant
(Lode-angle) formulas.
"""

import math

import numpy as np
import pytest

from fragdem.kernels.elements import viscoplastic_element_forces
from fragdem.kernels.enumerations import N_VH, N_WORK, VH_DISSIPATION, VH_TENSILE_FACTOR, VP_F0
from fragdem.kernels.viscoplastic import (APEX_ROUNDING, ROUNDING_LODE_ANGLE, flow_rate, mohr_coulomb,
                                          tension_cutoff)
from fragdem.model import shape_gradients
from fragdem.model_material import viscoplastic_vector
from fragdem.solver import Solver
from tests.conftest import SMALL_DECK, load_model

E, NU = 3500e6, 0.35
LAM = E * NU / ((1 + NU) * (1 - 2 * NU))
MU = E / (2 * (1 + NU))
COHESION, PHI = 1.5e6, math.radians(30.0)
SIN, COS = math.sin(PHI), math.cos(PHI)
F0 = COHESION * COS
APEX = APEX_ROUNDING * F0


def tensor(stress4):
    sxx, syy, szz, sxy = stress4
    return np.array([[sxx, sxy, 0.0], [sxy, syy, 0.0], [0.0, 0.0, szz]])


def principal_mc(stress4):
    """Eq 5 in principal stresses (tension positive, s1 >= s2 >= s3):
    F = (s1 - s3)/2 + (s1 + s3)/2 sin(phi) - c cos(phi), and its gradient
    (1 + sin phi)/2 e1 e1 - (1 - sin phi)/2 e3 e3 as (xx, yy, zz, xy)."""
    values, vectors = np.linalg.eigh(tensor(stress4))
    s3, s1 = values[0], values[2]
    e3, e1 = vectors[:, 0], vectors[:, 2]
    f = 0.5 * (s1 - s3) + 0.5 * (s1 + s3) * SIN - COHESION * COS
    g = 0.5 * (1 + SIN) * np.outer(e1, e1) - 0.5 * (1 - SIN) * np.outer(e3, e3)
    return f, np.array([g[0, 0], g[1, 1], g[2, 2], g[0, 1]])


def lode_angle(stress4):
    s = tensor(stress4)
    dev = s - np.trace(s) / 3 * np.eye(3)
    j2 = 0.5 * np.sum(dev * dev)
    return math.asin(np.clip(-1.5 * math.sqrt(3) * np.linalg.det(dev) / j2 ** 1.5, -1, 1)) / 3


def random_surface_states(rng, count):
    """Stresses on sigma_1 = sigma_c + sigma_3 tan^2(pi/4 + phi/2) (compression positive,
    eq 7 with sigma_c of eq 8) with sigma_2 anywhere between, principal axes at random in-plane
    angles and the out-of-plane one on any of the three."""
    sigma_c = 2 * COHESION * (math.sqrt(math.tan(PHI) ** 2 + 1) + math.tan(PHI))
    kp = math.tan(math.pi / 4 + PHI / 2) ** 2
    states = []
    for _ in range(count):
        s3 = rng.uniform(-0.2 * sigma_c / kp, 10 * sigma_c)   # includes a little tension
        s1 = sigma_c + kp * s3
        s2 = rng.uniform(s3, s1)
        principal = -np.array([s1, s2, s3])
        rng.shuffle(principal)
        a = rng.uniform(0, math.pi)
        rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
        plane = rot @ np.diag(principal[:2]) @ rot.T
        states.append((plane[0, 0], plane[1, 1], principal[2], plane[0, 1]))
    return np.array(states), sigma_c


def test_yield_function_is_zero_on_the_mohr_coulomb_surface_and_negative_inside():
    """F = 0 to 1e-10 (relative to sigma_1) for 2000 random states on the surface, any
    intermediate stress, including states on the edges (sigma_2 = sigma_1 or sigma_3); F < 0
    when the states are pulled towards the hydrostatic axis."""
    rng = np.random.default_rng(7)
    states, sigma_c = random_surface_states(rng, 2000)
    for state in states:
        assert abs(mohr_coulomb(*state, SIN, COS, COHESION, APEX)[0]) <= 1e-10 * max(np.abs(state).max(), sigma_c)
    for state in states[:200]:
        mean = (state[0] + state[1] + state[2]) / 3
        inside = np.array(state) * 0.9 + 0.1 * np.array([mean, mean, mean, 0.0])
        assert mohr_coulomb(*inside, SIN, COS, COHESION, APEX)[0] < 0
    # on the edges: sigma_2 equal to sigma_1 (triaxial extension) or sigma_3 (compression)
    for s3 in (0.0, 2e6, 20e6):
        s1 = sigma_c + math.tan(math.pi / 4 + PHI / 2) ** 2 * s3
        for s2 in (s1, s3):
            assert abs(mohr_coulomb(-s1, -s2, -s3, 0.0, SIN, COS, COHESION, APEX)[0]) <= 1e-10 * s1


def test_flow_direction_is_the_gradient_away_from_edges_and_apex():
    """N = dF/dsigma: against the principal-stress gradient to 1e-9 and against central
    differences of F, for random states with |theta| < the rounding angle and q above the apex
    rounding (N_xy is half the derivative by the shear component)."""
    rng = np.random.default_rng(3)
    checked = 0
    while checked < 300:
        state = rng.normal(0.0, 4e6, 4)
        if abs(lode_angle(state)) > ROUNDING_LODE_ANGLE - 0.01:
            continue
        value, *direction = mohr_coulomb(*state, SIN, COS, COHESION, APEX)
        f, gradient = principal_mc(state)
        q = value + COHESION * COS - np.sum(state[:3]) / 3 * SIN
        if q < 1.01 * APEX:
            continue
        assert value == pytest.approx(f, rel=1e-12, abs=1e-6)
        np.testing.assert_allclose(direction, gradient, rtol=1e-9, atol=1e-9)
        step = 1.0
        numeric = []
        for j in range(4):
            bump = np.zeros(4)
            bump[j] = step
            numeric.append((mohr_coulomb(*(state + bump), SIN, COS, COHESION, APEX)[0]
                            - mohr_coulomb(*(state - bump), SIN, COS, COHESION, APEX)[0]) / (2 * step))
        numeric[3] *= 0.5
        np.testing.assert_allclose(direction, numeric, rtol=1e-6, atol=1e-6)
        checked += 1


def test_flow_direction_is_finite_and_continuous_across_the_edges_and_at_the_apex():
    """Across theta = +-30 deg (sigma_2 passing sigma_1 or sigma_3) N changes by O(step) and
    stays finite; at the apex it tends to the volumetric sin(phi)/3 I; the cut-off direction is
    continuous where the in-plane and out-of-plane principal stresses cross."""
    for s1, s3 in ((-1e6, -10e6), (0.5e6, -6e6)):
        for edge in (s1, s3):
            jumps = []
            for offset in (1e-5, 1e-7, 1e-9):
                sides = [np.array(mohr_coulomb(s1, s3, edge + sign * offset * (s1 - s3), 0.0, SIN, COS, COHESION,
                                               APEX)[1:]) for sign in (-1.0, 1.0)]
                assert np.all(np.isfinite(sides))
                jumps.append(np.max(np.abs(sides[0] - sides[1])))
            # the change across the edge shrinks with the step (no jump): Lipschitz, slope ~ 1
            assert jumps[1] < 0.02 * jumps[0] + 1e-12 and jumps[2] < 0.02 * jumps[1] + 1e-12, jumps
    # across the rounding angle the two formulas (principal-stress gradient, Abbo-Sloan) join
    for s1, s3 in ((-1e6, -10e6), (0.5e6, -6e6)):
        for sign in (-1.0, 1.0):
            directions = []
            for angle in (ROUNDING_LODE_ANGLE - 1e-9, ROUNDING_LODE_ANGLE + 1e-9):
                t = math.tan(sign * angle) * math.sqrt(3) * (s1 - s3)
                s2 = 0.5 * (t + s1 + s3)
                directions.append(np.array(mohr_coulomb(s1, s3, s2, 0.0, SIN, COS, COHESION, APEX)[1:]))
            assert np.max(np.abs(directions[0] - directions[1])) < 1e-7
    p = -0.3e6
    for shear in (1e-3, 1e-1, 10.0):
        near = np.array(mohr_coulomb(p + shear, p - shear, p, 0.0, SIN, COS, COHESION, APEX)[1:])
        np.testing.assert_allclose(near, [SIN / 3, SIN / 3, SIN / 3, 0.0], atol=2 * shear / APEX)
    below, above = (np.array(tension_cutoff(1e6, -1e6, 1e6 + d, 0.0, 0.5e6, 0.05 * F0)[1:]) for d in (-1.0, 1.0))
    assert np.max(np.abs(below - above)) < 1e-4


def make_triangle():
    nodes = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    triangles = np.array([[0, 1, 2]])
    area, grad_n = shape_gradients(nodes, triangles)
    return nodes, triangles, area, grad_n


class Element:
    """One CST with its viscoplastic state, driven by a prescribed symmetric strain (R = I, so the
    rotated frame is the global one)."""

    def __init__(self, params, softening=None, lam=LAM, mu=MU):
        self.lam, self.mu = lam, mu
        self.nodes, self.triangles, self.area, self.grad_n = make_triangle()
        self.params = params
        self.softening = softening or (np.zeros(1), np.array([COHESION]), np.array([PHI]), np.ones(1))
        self.strain, self.vp, self.rate = np.zeros((1, 3)), np.zeros((1, 4)), np.zeros((1, 4))
        self.history, self.work = np.zeros((1, N_VH)), np.zeros((1, N_WORK))
        self.history[0, VH_TENSILE_FACTOR] = 1.0
        self.stress, self.force = np.zeros((1, 4)), np.zeros((1, 3, 2))
        self.damping, self.damping_stress = np.zeros(1), np.zeros((1, 5))

    def step(self, exx, eyy, exy, dt):
        h = np.array([[exx, exy], [exy, eyy]])
        x = self.nodes + self.nodes @ h.T
        viscoplastic_element_forces(x, np.zeros_like(x), self.triangles, self.grad_n, self.area, self.lam, self.mu, 0.0, dt,
                                    self.params, *self.softening, self.strain, self.vp, self.rate, self.history,
                                    self.work, self.stress, self.force, self.damping, self.damping_stress)
        return self.stress[0].copy()


def params_for(flow="power", exponent=1.0, omega=0.0, fluidity=1e-3):
    return viscoplastic_vector(fluidity=fluidity, flow_function=flow, exponent=exponent, omega=omega,
                               cohesion=COHESION, friction_angle=PHI)


# a confined shear state above yield: in-plane principal stresses -p -+ tau at 45 deg, sigma_zz
# intermediate, |theta| well inside the rounding angle
PRESTRAIN = (-2e-4, -2e-4, 1.1e-3)


@pytest.mark.parametrize(("flow", "exponent"), [("power", 1.0), ("power", 2.0), ("exponential", 1.0)])
def test_single_element_rate_equals_the_closed_form(flow, exponent):
    """Eq 2: over the first step after an elastic jump above yield, d(eps_vp)/dt equals
    gamma Phi(F) dF/dsigma (eq 4: power (F/F0)^N, exponential exp(M F/F0) - 1) of the
    principal-stress form, to 1e-9."""
    element = Element(params_for(flow, exponent))
    sigma0 = element.step(*PRESTRAIN, 1e-4)
    f, gradient = principal_mc(sigma0)
    assert 0.2 * F0 < f < 2 * F0 and abs(lode_angle(sigma0)) < 0.5 * ROUNDING_LODE_ANGLE
    phi_f = (f / F0) ** exponent if flow == "power" else math.exp(exponent * f / F0) - 1
    expected = 1e-3 * phi_f * gradient
    dt = 1e-4
    element.step(*PRESTRAIN, dt)
    np.testing.assert_allclose(element.vp[0] / dt, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def relaxation_reference(sigma0, fluidity, t):
    """Held strain, N = 1: sigma' = -D eps_vp' = -gamma (F/F0) D n with n constant in a sextant,
    so F' = n : sigma' = -gamma (F/F0) n:D:n and F(t) = F(0) exp(-gamma g t / F0), g = n:D:n."""
    f, n = principal_mc(sigma0)
    dn = LAM * (n[0] + n[1] + n[2]) * np.array([1, 1, 1, 0]) + 2 * MU * n
    g = float(dn[:3] @ n[:3] + 2 * dn[3] * n[3])
    return f * math.exp(-fluidity * g * t / F0), F0 / (fluidity * g)


def relax(omega, steps, end_time, fluidity):
    element = Element(params_for(omega=omega, fluidity=fluidity))
    element.step(*PRESTRAIN, end_time / steps)   # the elastic jump at t = 0
    for _ in range(steps):
        sigma = element.step(*PRESTRAIN, end_time / steps)
    return principal_mc(sigma)[0], element


def test_held_strain_relaxation_converges_at_the_order_of_each_omega():
    """Eq 15 with eqs 17-19: under a held strain F decays as F(0) exp(-t/tau) (reference
    above). Omega = 0, 1/2 and 1 converge to it as dt shrinks, with fitted orders 1, 2 and 1
    (within 0.15), and the finest step of each is within 0.5% of F(0)."""
    fluidity = 1.0
    sigma0 = Element(params_for()).step(*PRESTRAIN, 1e-3)
    _, tau = relaxation_reference(sigma0, fluidity, 0.0)
    end_time = 2.0 * tau
    exact, _ = relaxation_reference(sigma0, fluidity, end_time)
    f_start = principal_mc(sigma0)[0]
    counts = np.array([8, 16, 32, 64, 128])
    for omega, order in ((0.0, 1.0), (0.5, 2.0), (1.0, 1.0)):
        errors = np.array([abs(relax(omega, n, end_time, fluidity)[0] - exact) for n in counts])
        slope = -np.polyfit(np.log(counts), np.log(errors), 1)[0]
        assert slope == pytest.approx(order, abs=0.15), (omega, errors)
        assert errors[-1] < 5e-3 * f_start


def plastic_modulus(sigma):
    """n and g = n:D:n of the principal-stress gradient n at sigma; (D n) as (xx, yy, zz, xy)."""
    _, n = principal_mc(sigma)
    dn = LAM * (n[0] + n[1] + n[2]) * np.array([1, 1, 1, 0]) + 2 * MU * n
    return n, dn, float(dn[:3] @ n[:3] + 2 * dn[3] * n[3])


def test_rate_dependent_overstress_and_relaxation_under_shear_loading():
    """Confined shear at a constant strain rate eps_xy' from below yield: the overstress tends
    to the steady value F_ss = F0 (n:D:eps') / (gamma n:D:n), proportional to the rate (N = 1;
    from F' = n:D:(eps' - eps_vp') = 0 with n constant in a sextant), within 1%; after the
    loading stops F relaxes as F_ss exp(-t/tau), tau = F0 / (gamma n:D:n), within 1%."""
    fluidity = 1.0
    _, _, g = plastic_modulus(Element(params_for()).step(*PRESTRAIN, 1e-3))
    tau = F0 / (fluidity * g)
    dt = tau / 400
    overstress = []
    for rate in (0.1, 0.4):
        element = Element(params_for(fluidity=fluidity))
        exx, eyy, shear = PRESTRAIN[0], PRESTRAIN[1], 5e-4
        for _ in range(int(30 * tau / dt)):
            shear += rate * dt
            sigma = element.step(exx, eyy, shear, dt)
        f = principal_mc(sigma)[0]
        _, dn, g_end = plastic_modulus(sigma)
        assert g_end == pytest.approx(g, rel=1e-9)          # n did not change: one sextant
        steady = F0 * (2 * dn[3] * rate) / (fluidity * g)
        assert 0.1 * F0 < f == pytest.approx(steady, rel=0.01)
        overstress.append(f)
        hold = 400
        for _ in range(hold):
            sigma = element.step(exx, eyy, shear, dt)
        assert principal_mc(sigma)[0] == pytest.approx(f * math.exp(-hold * dt / tau), rel=0.01)
    assert overstress[1] == pytest.approx(4 * overstress[0], rel=0.01)


def uniaxial_strain_run(rate, fluidity, lam, mu, dt, start, load_steps, hold_steps):
    """Compress one element in uniaxial strain (eps_yy = start - rate t, eps_xx = eps_xy = 0,
    plane strain so eps_zz = 0 too) for load_steps, then hold the strain; returns F at every
    step."""
    element = Element(params_for(fluidity=fluidity), lam=lam, mu=mu)
    history = []
    eyy = start
    for n in range(load_steps + hold_steps):
        if n < load_steps:
            eyy -= rate * dt
        history.append(principal_mc(element.step(0.0, eyy, 0.0, dt))[0])
    return np.array(history)


@pytest.mark.slow
def test_uniaxial_strain_rate_loading_overshoots_with_the_rate_and_relaxes_at_gamma():
    """Uniaxial strain at a constant rate (nu = 0.2, so that confined compression reaches the
    surface: sigma_1 - 3 sigma_3 = 2 (mu - lambda) |eps| grows): the stress path runs along the
    triaxial meridian (sigma_xx = sigma_zz), an edge of the Mohr-Coulomb surface where the flow
    direction is the rounded one, so no closed form of N is used. F is linear along the path,
    and with N = 1 (eq 4) F' = F'_el - F / tau: the overstress tends to F_ss = tau F'_el,
    proportional to the rate, and when the strain is held F decays as exp(-t / tau), tau
    proportional to 1 / gamma. Measured: F'_el in the elastic part, F_ss at the end of the
    loading, tau fitted to the hold. Checked within 1%: F_ss = tau F'_el; F_ss four times
    larger at four times the rate; tau halved by twice the fluidity; the decay exponential
    (the rate of its first and second halves agree)."""
    nu = 0.2
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    yield_strain = 2 * COHESION * COS / (1 - SIN) / (2 * (mu - lam))   # sigma_c of eq 8 over 2 (mu - lambda)
    results = {}
    for rate, fluidity in ((1.0, 1.0), (4.0, 1.0), (1.0, 2.0)):
        tau_guess = F0 / (fluidity * mu)            # ~0.9 tau, only to size the steps
        dt = tau_guess / 200
        # from just below yield (an elastic jump), then 20 relaxation times of loading
        start = -0.97 * yield_strain
        load_steps = int(0.03 * yield_strain / (rate * dt)) + int(20 * tau_guess / dt)
        f = uniaxial_strain_run(rate, fluidity, lam, mu, dt, start, load_steps, int(4 * tau_guess / dt) + 1)
        elastic_rate = (f[2] - f[1]) / dt
        assert f[2] < 0.0 < f[load_steps - 1]
        steady = f[load_steps - 1]
        assert abs(f[load_steps - 1] / f[load_steps - 11] - 1) < 1e-6       # steady by then
        hold = f[load_steps:]
        half = (hold.size - 1) // 2
        decay_first = math.log(hold[0] / hold[half]) / (half * dt)
        decay_second = math.log(hold[half] / hold[2 * half]) / (half * dt)
        assert decay_second == pytest.approx(decay_first, rel=0.01)
        tau = 1.0 / decay_first
        assert steady == pytest.approx(tau * elastic_rate, rel=0.01)
        print(f"rate {rate}/s, gamma {fluidity}/s: F_ss {steady:.6g} Pa, tau F'_el {tau * elastic_rate:.6g} Pa, "
              f"tau {tau:.6g} s, decay rates of the halves {decay_first:.6g} / {decay_second:.6g} 1/s")
        results[(rate, fluidity)] = steady, tau
    assert results[(4.0, 1.0)][0] == pytest.approx(4 * results[(1.0, 1.0)][0], rel=0.01)
    assert results[(1.0, 2.0)][1] == pytest.approx(0.5 * results[(1.0, 1.0)][1], rel=0.01)


def test_dissipation_is_positive_and_balances_the_stress_work():
    """Held strain: the stress does no work, so the strain energy lost equals the viscoplastic
    dissipation (to round-off), and the dissipation is positive at every step."""
    element = Element(params_for(omega=0.5, fluidity=1.0))
    dt = 5e-5      # ~tau / 20
    sigma = element.step(*PRESTRAIN, dt)

    def strain_energy(s):
        eps = np.array([(s[0] - NU * (s[1] + s[2])) / E, (s[1] - NU * (s[0] + s[2])) / E,
                        (s[2] - NU * (s[0] + s[1])) / E, s[3] / (2 * MU)])
        return 0.5 * element.area[0] * (s[:3] @ eps[:3] + 2 * s[3] * eps[3])

    start = strain_energy(sigma)
    previous = 0.0
    for _ in range(100):
        sigma = element.step(*PRESTRAIN, dt)
        dissipated = element.history[0, VH_DISSIPATION] * element.area[0]
        assert dissipated > previous
        previous = dissipated
    assert start - strain_energy(sigma) == pytest.approx(previous, rel=1e-9)


def test_brittle_viscoplastic_flows_only_in_biaxial_compression():
    """Paper 3.1 point 2: with compressive_only the rate vanishes unless both in-plane principal
    stresses are compressive, whatever F."""
    params = viscoplastic_vector(fluidity=1.0, flow_function="power", exponent=1.0, omega=0.0, cohesion=COHESION,
                                 friction_angle=PHI, compressive_only=True)
    crushing = (-10e6, -1e6, -3e6, 0.0)
    pulled = (-10e6, 0.1e6, -3e6, 0.0)
    for state, flows in ((crushing, True), (pulled, False)):
        assert mohr_coulomb(*state, SIN, COS, COHESION, APEX)[0] > 0
        rate = flow_rate(*state, params, SIN, COS, COHESION, np.inf)
        assert (np.abs(rate).max() > 0) == flows
    assert params[VP_F0] == pytest.approx(F0)


VISCOPLASTIC_INDENTATION = SMALL_DECK.replace('poissons_ratio = 0.35', '''poissons_ratio = 0.35
cohesion = "0.2 MPa"
friction_angle = "30 deg"
[material.viscoplastic]
fluidity = "1 1/s"
flow_function = "power"
exponent = 1''').replace('scheme = "elastic"', 'scheme = "viscoplastic"')


@pytest.mark.parametrize("omega", [0.0, 0.5, 1.0])
def test_indentation_dissipates_viscoplastically_and_closes_the_energy_balance(tmp_path, omega):
    """Energy conservation with flow: the indenter's work equals kinetic + strain + contact
    energy + frictional, damping and viscoplastic dissipation within 2% at every sample (the
    split of eq 15's increment is exact, fragdem.kernels.viscoplastic.perzyna_update), with
    viscoplastic dissipation growing and, by the end, a sizeable share of the work."""
    _, model = load_model(VISCOPLASTIC_INDENTATION, tmp_path, ["mesh.size=0.25", "solver.end_time=0.02",
                                                                f"material.viscoplastic.omega={omega}"])
    solver = Solver(model)
    dissipated, worst = [], 0.0
    for step in np.linspace(0, model.n_steps - 1, 40).astype(int):
        snap = solver.snapshot_at(int(step))
        worst = max(worst, snap.relative_energy_error)
        dissipated.append(snap.viscoplastic_energy)
    print(f"omega {omega}: W = {snap.external_work:.1f} J/m, D_vp = {snap.viscoplastic_energy:.1f} J/m, "
          f"worst relative error {worst:.2e}")
    assert np.all(np.diff(dissipated) >= 0)
    assert snap.viscoplastic_energy > 0.05 * snap.external_work
    assert worst < 0.02
    assert np.nanmax(snap.yield_function) > 0 and snap.yielding.any()
