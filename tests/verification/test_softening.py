"""Softening of the viscoplastic material (``material.softening``) and the tension cut-off flow.

References (closed forms, numpy eigen-decompositions, independent of the kernels' formulas):
the Mohr-Coulomb yield function of paper eq 5 in principal stresses,
F = (s1 - s3)/2 + (s1 + s3)/2 sin(phi) - c cos(phi), with c and phi interpolated piecewise
linearly in the effective viscoplastic strain eps_eff = sum sqrt(2/3 d(eps_vp):d(eps_vp)) from
the deck's table (np.interp); the Perzyna rate of eq 2, gamma <F/F0> dF/dsigma (power law,
N = 1, F0 the peak c cos(phi)); and the Rankine cut-off F_T = sigma_max - factor(eps_eff)
sigma_T, whose flow stops where sigma_max equals the softened tensile strength. The tables go
from the deck through ``fragdem.model.build_model`` into the single-element kernel (one CST
driven by a prescribed strain, ``Element`` of test_viscoplasticity).
"""

import math

import numpy as np
import pytest

from fragdem.kernels.enumerations import VH_EFFECTIVE, VH_TENSILE_FACTOR
from tests.conftest import SMALL_DECK, load_model
from tests.verification.test_viscoplasticity import LAM, MU, Element, tensor

SOFTENING = """
[material.softening]
strain = [0, 2e-4, 1e-3]
cohesion = ["1.5 MPa", "1.0 MPa", "0.6 MPa"]
friction_angle = ["30 deg", "25 deg", "20 deg"]
tensile_strength_factor = [1, 0.6, 0.2]
"""


def softening_deck(cohesion="1.5 MPa", cutoff=None, softening=SOFTENING):
    material = f'''poissons_ratio = 0.35
cohesion = "{cohesion}"
friction_angle = "30 deg"
[material.viscoplastic]
fluidity = "10 1/s"
flow_function = "power"
exponent = 1
''' + (f'tension_cutoff = "{cutoff}"\n' if cutoff else "") + softening
    return SMALL_DECK.replace("poissons_ratio = 0.35", material).replace('scheme = "elastic"',
                                                                          'scheme = "viscoplastic"')


def principal_mc(stress4, cohesion, phi):
    """Eq 5 in principal stresses and its gradient (xx, yy, zz, xy) at the given c, phi."""
    values, vectors = np.linalg.eigh(tensor(stress4))
    s3, s1 = values[0], values[2]
    e3, e1 = vectors[:, 0], vectors[:, 2]
    sin = math.sin(phi)
    f = 0.5 * (s1 - s3) + 0.5 * (s1 + s3) * sin - cohesion * math.cos(phi)
    g = 0.5 * (1 + sin) * np.outer(e1, e1) - 0.5 * (1 - sin) * np.outer(e3, e3)
    return f, np.array([g[0, 0], g[1, 1], g[2, 2], g[0, 1]])


def table_at(model, eff):
    """(c, phi, tensile factor) at eps_eff from the model's tables by np.interp."""
    strain, cohesion, friction, factor = model.softening
    return (float(np.interp(eff, strain, cohesion)), float(np.interp(eff, strain, friction)),
            float(np.interp(eff, strain, factor)))


def effective_increment(d):
    return math.sqrt(2.0 / 3.0 * (d[0] ** 2 + d[1] ** 2 + d[2] ** 2 + 2.0 * d[3] ** 2))


# confined shear above yield (the state of test_viscoplasticity), |Lode angle| well inside the
# rounding angle, no principal stress tensile
PRESTRAIN = (-2e-4, -2e-4, 1.1e-3)
DT = 1e-6   # s, below the eq 21 limit (~1.1e-4 s at gamma = 10 1/s)


def test_model_tables_are_the_decks_softening_table(tmp_path):
    """The deck's table reaches the model in SI units, one array per column; columns left out
    are constant at the peak value."""
    _, model = load_model(softening_deck(), tmp_path)
    strain, cohesion, friction, factor = model.softening
    np.testing.assert_array_equal(strain, [0.0, 2e-4, 1e-3])
    np.testing.assert_allclose(cohesion, [1.5e6, 1.0e6, 0.6e6], rtol=1e-15)
    np.testing.assert_allclose(friction, np.radians([30.0, 25.0, 20.0]), rtol=1e-15)
    np.testing.assert_array_equal(factor, [1.0, 0.6, 0.2])
    partial = '\n[material.softening]\nstrain = [0, 1e-3]\ncohesion = ["1.5 MPa", "0.5 MPa"]\n'
    _, model = load_model(softening_deck(softening=partial), tmp_path, name="partial.toml")
    np.testing.assert_allclose(model.softening[2], np.radians([30.0, 30.0]), rtol=1e-15)
    np.testing.assert_array_equal(model.softening[3], [1.0, 1.0])


def test_softened_rate_and_yield_surface_of_one_element(tmp_path):
    """Held strain above yield, Mohr-Coulomb flow only (no cut-off), softening c and phi.

    At every tenth step the kernel's rate equals gamma (F/F0) dF/dsigma of the closed form at the
    softened c(eps_eff), phi(eps_eff) (to 1e-9 relative: round-off of the principal-stress
    forms), eps_eff is the running sum of the increments (1e-12) and the tensile factor is
    the table's at eps_eff (1e-12). The flow stops on the softened surface: at the end
    F(c(eps_eff), phi(eps_eff)) = 0 within 1e-12 F0, while the peak surface's F is far below
    zero. Measured: rate error 8e-13 at worst (bound 1e-11, round-off of the two principal-
    stress forms), |F| 3e-16 F0 after 3000 steps (the held-strain relaxation has converged
    to round-off; bound 1e-12 F0), F at the peak values -0.59 F0."""
    _, model = load_model(softening_deck(), tmp_path)
    params = model.viscoplastic_parameters
    gamma, f0 = 10.0, 1.5e6 * math.cos(math.radians(30.0))
    element = Element(params, softening=model.softening)
    element.step(*PRESTRAIN, DT)            # the elastic jump at t = 0
    eff = 0.0
    worst_rate = 0.0
    for step in range(3000):
        vp_before = element.vp[0].copy()
        sigma = element.step(*PRESTRAIN, DT)
        eff += effective_increment(element.vp[0] - vp_before)
        if step % 10:
            continue            # the closed forms at every tenth step
        assert element.history[0, VH_EFFECTIVE] == pytest.approx(eff, rel=1e-12)
        c, phi, factor = table_at(model, eff)
        assert element.history[0, VH_TENSILE_FACTOR] == pytest.approx(factor, rel=1e-12)
        f, gradient = principal_mc(sigma, c, phi)
        expected = gamma * max(f, 0.0) / f0 * gradient
        scale = max(np.abs(expected).max(), 1e-300)
        if f > 1e-3 * f0:
            worst_rate = max(worst_rate, np.abs(element.rate[0] - expected).max() / scale)
    c, phi, _ = table_at(model, eff)
    f_soft = principal_mc(sigma, c, phi)[0]
    f_peak = principal_mc(sigma, 1.5e6, math.radians(30.0))[0]
    print(f"eps_eff {eff:.4e}: c {c:.4g} Pa, phi {math.degrees(phi):.3f} deg; F softened {f_soft / f0:.2e} F0, "
          f"F at peak {f_peak / f0:.3f} F0; worst rate error {worst_rate:.2e}")
    assert 2e-4 < eff < 1e-3                 # on the table's second segment: interpolation used
    assert worst_rate < 1e-11
    assert abs(f_soft) < 1e-12 * f0
    assert f_peak < -0.1 * f0


def test_tension_cutoff_flow_stops_at_the_softened_tensile_strength(tmp_path):
    """Held strain with sigma_max above the cut-off sigma_T and the Mohr-Coulomb surface well
    inside (c = 5 MPa, phi = 60 deg, so the strongly compressed y direction keeps F < 0):
    only the cut-off flows; its tensile factor softens with eps_eff, and the flow stops where
    sigma_max = factor(eps_eff) sigma_T (closed form: the largest principal stress by numpy,
    factor by np.interp of the deck's table) within 1e-12 sigma_T (measured 6e-15: the
    relaxation converges to round-off); just below the cut-off no flow at all. The rate at the
    first step is gamma F_T / F0 along sigma_max: F_T is exact, but the direction e1 e1 is
    rounded by hyperbolas of radius r = 0.05 F0 (between s1 and sigma_zz, and between the
    in-plane pair), which lowers the xx component by about (r / (s1 - sigma_zz))^2 = 1.4e-3
    here (measured 1.6e-3); the bound is twice that leading term."""
    sigma_t = 0.5e6
    deck = softening_deck(cohesion="5 MPa", cutoff="0.5 MPa", softening=SOFTENING.replace(
        '"1.5 MPa", "1.0 MPa", "0.6 MPa"', '"5 MPa", "5 MPa", "5 MPa"').replace(
        '"30 deg", "25 deg", "20 deg"', '"60 deg", "60 deg", "60 deg"')).replace(
        'friction_angle = "30 deg"', 'friction_angle = "60 deg"')
    _, model = load_model(deck, tmp_path)
    params = model.viscoplastic_parameters
    f0 = 5e6 * math.cos(math.radians(60.0))
    gamma = 10.0
    # tension along x, strong compression along y: sigma_max = sigma_xx
    strain = (1.3e-3, -2e-3, 0.0)
    element = Element(params, softening=model.softening)
    sigma = element.step(*strain, DT)
    s_max = np.linalg.eigvalsh(tensor(sigma))[-1]
    assert s_max == pytest.approx(sigma[0]) and s_max > 2 * sigma_t
    assert principal_mc(sigma, 5e6, math.radians(60.0))[0] < -0.2 * f0
    first_rate = element.rate[0, 0] / (gamma * (s_max - sigma_t) / f0)
    assert first_rate == pytest.approx(1.0, rel=2 * (0.05 * f0 / (sigma[0] - sigma[2])) ** 2)
    eff = 0.0
    for _ in range(3000):
        vp_before = element.vp[0].copy()
        sigma = element.step(*strain, DT)
        eff += effective_increment(element.vp[0] - vp_before)
    s_max = np.linalg.eigvalsh(tensor(sigma))[-1]
    factor = table_at(model, eff)[2]
    print(f"first rate / closed form {first_rate:.6f}; eps_eff {eff:.4e}, factor {factor:.4f}: sigma_max - softened sigma_T "
          f"{(s_max - factor * sigma_t) / sigma_t:.2e} sigma_T, F {principal_mc(sigma, 5e6, math.radians(60.0))[0] / f0:.3f} F0")
    assert 0.2 < factor < 0.99
    assert element.history[0, VH_TENSILE_FACTOR] == pytest.approx(factor, rel=1e-12)
    assert s_max == pytest.approx(factor * sigma_t, abs=1e-12 * sigma_t)
    # below the cut-off: elastic
    scale = 0.99 * sigma_t / np.linalg.eigvalsh(tensor(Element(params, softening=model.softening).step(*strain, DT)))[-1]
    below = Element(params, softening=model.softening)
    for _ in range(3):
        below.step(strain[0] * scale, strain[1] * scale, 0.0, DT)
    assert np.all(below.rate[0] == 0.0) and below.history[0, VH_EFFECTIVE] == 0.0
