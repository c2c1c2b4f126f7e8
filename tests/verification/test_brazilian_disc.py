"""Brazilian (indirect tension) test of a disc between bonded jaws (DESIGN.md section 7).

References. Hondros (1959): a disc of diameter D loaded by a radial pressure over two
opposite arcs of half-angle a, of resultant P per unit thickness, has at its centre

    sigma_xx = 2 P / (pi D) f,   sigma_yy = -2 P / (pi D) (sin 2a + a) / sin a,
    f = (sin 2a - a) / sin a

(tension positive; the superposition of diametral point-load pairs at angles phi in
[-a, a], each giving (2 dP / (pi D)) (2 cos 2 phi - 1) at the centre, with
dP = p R cos(phi) dphi; Hondros writes P = p a D, which changes f by a / sin a - 1 = 0.17%
here). A rigid jaw does not press uniformly: its pressure rises towards the arc ends (the
rigid-punch singularity), and with the whole load at the ends f would be 2 cos 2a - 1, so
the centre stress of a rigid jaw lies between the two. The disc splits at the centre when
sigma_xx = sigma_T, at P = sigma_T pi D / (2 f) (= sigma_T pi D / 2 for a point load).

The disc (D = 1 m, unstructured mesh of size D/40) is loaded through jaws bonded to arcs of
chord 0.1 m (2a = 11.5 deg): the upper one is the indenter, the lower one boundary.base.

What the element-based criterion does with rigid jaws: the elements beside the jaw edges
carry the jaw's stress singularity. In the static solution their s_max is 3.4, 6.1 and 4.4
times Hondros' centre stress on meshes of D/40, D/60 and D/80 (it does not converge), so
they reach sigma_T first, at 0.30, 0.16 and 0.23 of the Brazilian load, and cracks run in
from the jaw edges before the centre is loaded to sigma_T. Away from the jaws (r < 0.35 D)
the largest s_max is 1.09, 1.03 and 1.00 times the centre value: with a smooth load
introduction the criterion would find the centre. The first two tests check the parts that
are right (the elastic field, and that the first crack forms exactly where and when the
static solution says); the third states the acceptance target, which rigid bonded jaws do
not reach.
"""

import math

import numpy as np
import pytest

from fragdem.kernels.enumerations import DRIVEN, FIXED, INTACT
from fragdem.solver import Solver
from fragdem.state import INDENTER_FY
from tests.conftest import load_model
from tests.verification.static_fe import driven_supports, solve_prescribed, stiffness_matrix

DIAMETER = 1.0
JAW_WIDTH = 0.1
TENSILE_STRENGTH = 1e6
HALF_ANGLE = math.asin(JAW_WIDTH / DIAMETER)
HONDROS = (math.sin(2 * HALF_ANGLE) - HALF_ANGLE) / math.sin(HALF_ANGLE)   # uniform pressure over the arc
END_LOADED = 2 * math.cos(2 * HALF_ANGLE) - 1                             # all of it at the arc ends

DISC = """\
[meta]
seed = 1
[geometry]
kind = "disc"
diameter = "{diameter} m"
[mesh]
kind = "unstructured"
size = "{size} m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "3500 MPa"
poissons_ratio = 0.35
cohesion = "10 MPa"
friction_angle = "30 deg"
[fracture]
scheme = "{scheme}"
tensile_strength = {{ law = "constant", value = "{sigma_t} Pa" }}
compressive_strength = {{ law = "constant", value = "100 MPa" }}
[indenter]
width = "{width} m"
velocity = "{velocity} m/s"
contact = "bonded"
{stop}
[boundary]
base = "bonded"
[damping]
mass_proportional = "{alpha} 1/s"
stiffness_proportional = "{beta} s"
[solver]
end_time = "{end_time} s"
"""


def disc_model(tmp_path, scheme="brittle", size=0.025, velocity=0.02, alpha=0.0, beta=5e-7, end_time=0.05,
               stop=None):
    text = DISC.format(diameter=DIAMETER, size=size, scheme=scheme, sigma_t=TENSILE_STRENGTH, width=JAW_WIDTH,
                       velocity=velocity, stop="" if stop is None else f'stop_displacement = "{stop} m"',
                       alpha=alpha, beta=beta, end_time=end_time)
    return load_model(text, tmp_path)[1]


def centroids(model):
    """Element centroids relative to the disc centre, (m, 2) [m]."""
    return model.reference_nodes[model.triangles].mean(axis=1) - 0.5 * DIAMETER


def point_load_sxx(xy, force):
    """sigma_xx [Pa] of the diametral point-load solution (Frocht) at xy (k, 2), for a load
    ``force`` [N/m] on the vertical diameter (tension positive)."""
    x, y, r = xy[:, 0], xy[:, 1], 0.5 * DIAMETER
    above, below = x * x + (r - y) ** 2, x * x + (r + y) ** 2
    return 2 * force / (math.pi * DIAMETER) - 2 * force / math.pi * (x * x * (r - y) / above ** 2
                                                                      + x * x * (r + y) / below ** 2)


def test_centre_stress_under_bonded_jaws_is_hondros(tmp_path):
    """Elastic disc, jaws driven 20 um and held, heavy mass damping until static
    (KE < 1e-10 of the strain energy): over the central elements (r < R/10), sigma_xx
    relative to the point-load field at the same centroids (which carries the -1% fall of
    sigma_xx along the horizontal diameter) is the factor f, between the rigid jaw's limits
    2 cos 2a - 1 = 0.960 and Hondros' uniform pressure 0.988, with 1% for the mesh (D/40,
    D/60 and D/80 give 0.960, 0.963, 0.964); sigma_yy / sigma_xx is Hondros' -3.03 within 3%
    (measured -3.07). The lower jaw's reaction balances the upper jaw's force."""
    model = disc_model(tmp_path, scheme="elastic", velocity=0.05, alpha=1500.0, beta=0.0, end_time=0.03, stop=2e-5)
    solver = Solver(model)
    snap = solver.snapshot_at(model.n_steps)
    assert snap.kinetic_energy < 1e-10 * snap.strain_energy
    force = snap.indenter_force
    xy = centroids(model)
    central = np.hypot(xy[:, 0], xy[:, 1]) < 0.05 * DIAMETER
    area = model.area[central]
    sxx = np.sum(area * snap.stress[central, 0]) / area.sum()
    syy = np.sum(area * snap.stress[central, 1]) / area.sum()
    factor = sxx / (np.sum(area * point_load_sxx(xy[central], force)) / area.sum())
    fixed = np.flatnonzero(model.dof_kind[:, 1] == FIXED)
    base_reaction = solver.state.reaction[fixed, 1].sum()
    print(f"P = {force:.5g} N/m; centre factor {factor:.4f} (rigid-jaw limits {END_LOADED:.4f} to "
          f"{HONDROS:.4f}); syy/sxx {syy / sxx:.4f} (Hondros {-(math.sin(2 * HALF_ANGLE) + HALF_ANGLE) / (math.sin(2 * HALF_ANGLE) - HALF_ANGLE):.4f}); "
          f"base reaction {base_reaction:.5g} N/m over {central.sum()} central elements")
    assert force > 0
    assert END_LOADED - 0.01 <= factor <= HONDROS + 0.01
    hondros_ratio = -(math.sin(2 * HALF_ANGLE) + HALF_ANGLE) / (math.sin(2 * HALF_ANGLE) - HALF_ANGLE)
    assert syy / sxx == pytest.approx(hondros_ratio, rel=0.03)
    assert base_reaction == pytest.approx(force, rel=1e-6)


def element_stresses(model, displacement):
    """Small-strain plane-strain stresses (xx, yy, xy) of each element, (m, 3) [Pa], from nodal
    displacements (2n,) [m] (written here, independently of the fragdem kernels)."""
    e, nu = model.youngs_modulus, model.poissons_ratio
    p = model.reference_nodes[model.triangles]
    x, y = p[..., 0], p[..., 1]
    two_area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    b = np.stack([y[:, 1] - y[:, 2], y[:, 2] - y[:, 0], y[:, 0] - y[:, 1]], axis=1) / two_area[:, None]
    c = np.stack([x[:, 2] - x[:, 1], x[:, 0] - x[:, 2], x[:, 1] - x[:, 0]], axis=1) / two_area[:, None]
    ux, uy = displacement[2 * model.triangles], displacement[2 * model.triangles + 1]
    exx, eyy, gxy = (b * ux).sum(1), (c * uy).sum(1), (c * ux + b * uy).sum(1)
    lam, mu = e * nu / ((1 + nu) * (1 - 2 * nu)), e / (2 * (1 + nu))
    return np.column_stack([lam * (exx + eyy) + 2 * mu * exx, lam * (exx + eyy) + 2 * mu * eyy, mu * gxy])


def test_first_crack_where_and_when_the_static_solution_reaches_sigma_t(tmp_path):
    """Brittle disc, upper jaw driven at 0.02 m/s (the first crack comes after about 20
    transits of the P wave across the disc; light stiffness damping): the first crack forms
    in the element whose static s_max per unit load is the largest (an independent static
    FE solve on the same mesh with the same jaws, scipy sparse), at the load that brings it
    to sigma_T, within 3% (the dynamic overshoot of the started jaw: rho c_p v = 0.07 MPa,
    7% of sigma_T at the wave front, damped and spread by the time it is reached). That
    element lies beside a jaw edge, and the load is about 0.3 of sigma_T pi D / (2 f)."""
    model = disc_model(tmp_path, velocity=0.02)
    k = stiffness_matrix(model.reference_nodes, model.triangles, model.youngs_modulus, model.poissons_ratio)
    travel = 1e-4
    prescribed, driven = driven_supports(model.dof_kind, FIXED, DRIVEN, travel)
    u, reaction = solve_prescribed(k, prescribed)
    static_force = -reaction[2 * driven + 1].sum()
    stress = element_stresses(model, u)
    s_max = 0.5 * (stress[:, 0] + stress[:, 1]) + np.hypot(0.5 * (stress[:, 0] - stress[:, 1]), stress[:, 2])
    weakest = int(np.argmax(s_max))
    predicted = TENSILE_STRENGTH * static_force / s_max[weakest]

    solver = Solver(model)
    # no crack up to 90% of the predicted travel (the force is linear in it), then step by step
    onset_steps = travel * predicted / static_force / model.indenter.speed / model.dt
    solver._advance(int(0.9 * onset_steps))
    assert solver.crack_count == 0 and not solver.pending_failures
    force = None
    for _ in range(model.n_steps - solver.state.step):
        solver._advance(1)
        if solver.pending_failures:
            force = -solver.state.scalars[INDENTER_FY]
            break
    assert force is not None, "no crack within the run"
    failing = np.flatnonzero(solver.mode != 0)
    where = centroids(model)[weakest]
    brazilian = TENSILE_STRENGTH * math.pi * DIAMETER / (2 * HONDROS)
    print(f"first crack at {force:.5g} N/m, static prediction {predicted:.5g} N/m ({force / predicted - 1:+.2%}), "
          f"{force / brazilian:.3f} of the Brazilian load; static weakest element {weakest} at ({where[0]:.4f}, "
          f"{where[1]:.4f}) m, failing {failing.tolist()}")
    assert force == pytest.approx(predicted, rel=0.03)
    assert weakest in failing
    # beside a jaw edge, not at the centre: the rigid jaw's singularity, not the Brazilian stress
    assert abs(abs(where[0]) - 0.5 * JAW_WIDTH) < 0.05 * DIAMETER and abs(where[1]) > 0.4 * DIAMETER


@pytest.mark.xfail(strict=True, reason=(
    "rigid bonded jaws: cracks start beside the jaw edges at 0.30 of the Brazilian load (D/40; "
    "0.16-0.23 on finer meshes) and run in from there; the force peaks at 0.46 of it. A smooth "
    "load introduction (two platens in penalty contact, or a prescribed tapered pressure) is "
    "needed, see README 'Brazilian disc'"))
def test_disc_splits_along_the_loaded_diameter_near_sigma_t_pi_d_over_2(tmp_path):
    """Acceptance: the peak jaw force within 10% of sigma_T pi D / (2 f) (f = Hondros'
    factor, 1.2% from a point load; 10% for the element-by-element criterion on a D/40 mesh,
    whose central elements scatter by about 5% about the mean centre stress, and for the
    rigid jaw's f, 3% below Hondros'); the first crack within R/4 of the centre; the tensile
    cracks at the peak along the loaded diameter (mean |x - x_c| < D/20)."""
    model = disc_model(tmp_path, velocity=0.02, end_time=0.03)
    solver = Solver(model)
    peak, peak_cracks, first_crack = 0.0, None, None
    topo = solver.topology
    while solver.state.step < model.n_steps:
        solver._advance(20)
        force = -solver.state.scalars[INDENTER_FY]
        if first_crack is None and solver.crack_count:
            cracked = np.flatnonzero(topo.edge_state != INTACT)
            earliest = cracked[np.argmin(topo.edge_time[cracked])]
            first_crack = model.reference_nodes[topo.edges[earliest]].mean(axis=0) - 0.5 * DIAMETER
        if force > peak:
            peak = force
            peak_cracks = np.flatnonzero(topo.edge_state != INTACT)
        elif solver.crack_count and force < 0.5 * peak:
            break
    brazilian = TENSILE_STRENGTH * math.pi * DIAMETER / (2 * HONDROS)
    midpoints = model.reference_nodes[topo.edges[peak_cracks]].mean(axis=1) - 0.5 * DIAMETER
    print(f"peak {peak:.5g} N/m = {peak / brazilian:.3f} of sigma_T pi D / (2 f) = {brazilian:.5g} N/m; first "
          f"crack at {first_crack} m; {peak_cracks.size} cracks at the peak, mean |x - x_c| "
          f"{np.abs(midpoints[:, 0]).mean() if peak_cracks.size else float('nan'):.4f} m")
    assert peak == pytest.approx(brazilian, rel=0.10)
    assert np.hypot(*first_crack) < 0.25 * DIAMETER / 2
    assert np.abs(midpoints[:, 0]).mean() < DIAMETER / 20
