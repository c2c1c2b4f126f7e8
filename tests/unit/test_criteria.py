"""Fragmentation criteria (eqs 7-11) and size laws (paper section 7) at chosen values."""

import math

import numpy as np
import pytest

from fragdem.fracture.size_laws import StrengthLaw
from fragdem.kernels.criteria import evaluate_criteria, random_sign
from fragdem.kernels.enumerations import FAIL_SHEAR, FAIL_TENSILE, NO_FAILURE

PHI = math.radians(30.0)
KP = math.tan(math.pi / 4 + PHI / 2) ** 2
OFFSET = math.pi / 4 - PHI / 2


def evaluate(stress, sigma_t=0.5e6, sigma_c=1.5e6, seed=1, step=0, tensile_factor=1.0, tensile_states_only=False,
             strength_factor=1.0):
    stress = np.atleast_2d(np.asarray(stress, dtype=float))
    m = stress.shape[0]
    mode, ratio, angle = np.zeros(m, np.int8), np.zeros(m), np.zeros(m)
    n = evaluate_criteria(stress, np.arange(m), np.full(m, sigma_t), np.full(m, tensile_factor), np.full(m, sigma_c),
                          np.full(m, strength_factor), np.zeros(m), 0.0, KP, OFFSET, True, True, tensile_states_only, seed, step, mode, ratio,
                          angle)
    return n, mode, ratio, angle


@pytest.mark.parametrize("theta_deg", [0.0, 25.0, 90.0, 137.0])
def test_tensile_plane_is_normal_to_the_major_principal_stress(theta_deg):
    """Eq 10-11: uniaxial tension s along direction theta fails at s = sigma_T with the plane
    at theta + 90 deg (parallel to the most compressive direction)."""
    t = math.radians(theta_deg)
    s = 0.6e6
    c, si = math.cos(t), math.sin(t)
    n, mode, ratio, angle = evaluate([s * c * c, s * si * si, 0.0, s * c * si], sigma_c=50e6)
    assert (n, mode[0]) == (1, FAIL_TENSILE)
    assert ratio[0] == pytest.approx(s / 0.5e6)
    assert math.degrees(angle[0]) == pytest.approx((theta_deg + 90.0) % 180.0, abs=1e-9)


def test_mohr_coulomb_surface_and_conjugate_planes():
    """Eq 7 in paper convention (compression positive): sigma_1 = sigma_c + sigma_3 K_p is the
    failure surface; planes at the sigma_1 direction +- (pi/4 - phi/2), sign from the hash."""
    sigma3 = 0.4e6                       # paper: compressive minor stress
    sigma1 = 1.5e6 + sigma3 * KP         # on the surface
    stress = [-sigma3, -sigma1 * 1.0000001, 0.0, 0.0]   # tension positive, sigma_1 along y
    angles = set()
    for step in range(40):
        n, mode, ratio, angle = evaluate(stress, step=step)
        assert mode[0] == FAIL_SHEAR
        assert ratio[0] == pytest.approx(1.0, abs=1e-6)
        angles.add(round(math.degrees(angle[0]), 9))
    assert angles == {round(90.0 - 30.0, 9), round(90.0 + 30.0, 9)}
    n, mode, _, _ = evaluate([-sigma3, -sigma1 * 0.999, 0.0, 0.0])
    assert mode[0] == NO_FAILURE


def test_eq8_default_compressive_strength():
    """sigma_c = 2 c cos(phi) / (1 - sin(phi)) (eq 8) is what build_model derives without a law."""
    from fragdem.model_material import fracture_settings
    from types import SimpleNamespace as NS

    deck = NS(fracture=NS(scheme="brittle", compressive_strength=None, max_crack_speed="auto", heterogeneity=None,
                          cohesive=None,
                          tensile_strength=NS(law="constant", value=0.5e6)),
              material=NS(friction_angle=PHI, cohesion=1.5e6, youngs_modulus=3500e6, poissons_ratio=0.35,
                          density=2000.0))
    settings = fracture_settings(deck, np.ones(1))
    law = settings["compressive_strength"]
    # "auto" crack speed: the Rayleigh wave speed, c_s (0.862 + 1.14 nu) / (1 + nu) (Viktorov)
    c_s = math.sqrt(3500e6 / (2 * 1.35 * 2000.0))
    assert settings["max_crack_speed"] == pytest.approx(c_s * (0.862 + 1.14 * 0.35) / 1.35, rel=1e-12)
    assert law(np.array([1.0]))[0] == pytest.approx(2 * 1.5e6 * math.cos(PHI) / (1 - math.sin(PHI)))


def test_random_sign_is_balanced_and_reproducible():
    signs = np.array([random_sign(7, e, 3) for e in range(20000)])
    assert abs(signs.mean()) < 4 / math.sqrt(signs.size)
    assert np.array_equal(signs, [random_sign(7, e, 3) for e in range(20000)])
    assert not np.array_equal(signs, [random_sign(8, e, 3) for e in range(20000)])


def test_size_laws_match_their_formulas():
    """Paper section 7: sigma_T = 0.3125 / A MPa for A <= 0.625 m^2, 0.5 MPa above; power law;
    tables in area and in equivalent size d = sqrt(4 A / pi)."""
    areas = np.array([0.01, 0.1, 0.625, 1.0, 24.0])
    paper = StrengthLaw("inverse-area", coefficient=0.3125e6, area_limit=0.625)
    assert np.allclose(paper(areas), [31.25e6, 3.125e6, 0.5e6, 0.5e6, 0.5e6], rtol=1e-14)
    power = StrengthLaw("power", reference=1e6, reference_area=0.5, exponent=0.5, floor=0.3e6)
    assert np.allclose(power(areas), np.maximum(0.3e6, 1e6 * (0.5 / areas) ** 0.5), rtol=1e-14)
    table = StrengthLaw("table", table_variable="area", table_x=(0.1, 1.0), table_y=(2e6, 1e6))
    assert np.allclose(table(areas), [2e6, 2e6, 2e6 - 1e6 * (0.525 / 0.9), 1e6, 1e6])
    by_size = StrengthLaw("table", table_variable="size", table_x=(0.0, 2.0), table_y=(4e6, 2e6))
    d = np.sqrt(4 * areas / np.pi)
    assert np.allclose(by_size(areas), np.interp(d, [0.0, 2.0], [4e6, 2e6]))
    assert np.allclose(StrengthLaw("constant", value=7.0)(areas), 7.0)


def test_an_element_waits_until_its_crack_after_time():
    """Reference: criteria.py ``evaluate_criteria`` (crack_after): an element whose stress fails
    the criterion is not reported before its crack_after time, and never when that is inf."""
    stress = np.array([[1.0e6, 0.0, 0.0, 0.0]] * 3)       # twice sigma_T in tension
    mode, ratio, angle = np.zeros(3, np.int8), np.zeros(3), np.zeros(3)
    crack_after = np.array([0.0, 2e-3, np.inf])
    for time, expected in ((1e-3, [FAIL_TENSILE, NO_FAILURE, NO_FAILURE]),
                           (2e-3, [FAIL_TENSILE, FAIL_TENSILE, NO_FAILURE])):
        n = evaluate_criteria(stress, np.arange(3), np.full(3, 0.5e6), np.ones(3), np.full(3, 1.5e6), np.ones(3),
                              crack_after, time, KP,
                              OFFSET, True, True, False, 1, 0, mode, ratio, angle)
        assert n == sum(1 for m in expected if m != NO_FAILURE)
        np.testing.assert_array_equal(mode, expected)


def test_brittle_viscoplastic_fragments_only_where_a_principal_stress_is_tensile():
    """Paper 3.1 points 1-2: with both in-plane principal stresses compressive there is no
    fragmentation (the material flows instead), even beyond the shear criterion; with one
    tensile, both criteria apply. The softened (post-peak) tensile strength is sigma_T times
    the element's factor."""
    crushing = [-5e6, -0.1e6, -2e6, 0.0]             # eq 7 ratio > 1, both compressive
    assert evaluate(crushing)[0] == 1
    assert evaluate(crushing, tensile_states_only=True)[0] == 0
    mixed = [-5e6, 0.05e6, -2e6, 0.0]                # one tensile: shear failure allowed
    n, mode, _, _ = evaluate(mixed, tensile_states_only=True)
    assert n == 1 and mode[0] == FAIL_SHEAR
    pulled = [0.3e6, 0.0, 0.1e6, 0.0]                # below sigma_T = 0.5 MPa, above 0.5 * 0.5 MPa
    assert evaluate(pulled, tensile_states_only=True)[0] == 0
    n, mode, ratio, _ = evaluate(pulled, tensile_factor=0.5, tensile_states_only=True)
    assert n == 1 and mode[0] == FAIL_TENSILE and ratio[0] == pytest.approx(0.3e6 / 0.25e6)
