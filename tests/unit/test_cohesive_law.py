"""The cohesive law of one cracked edge (fragdem.fracture.cohesive), against its definition.

References: the traction-separation curves in closed form (linear: Camacho & Ortiz 1996; the
Evans-Marathe curve of Munjiza's Y2D, z(D) of ``munjiza_curve``), the work of the traction
along a monotonic opening (the area under the curve, which the law sets to G), and central
differences of the stored energy (the forces are its exact gradient while the damage is fixed).
"""

import math

import numpy as np
import pytest

from fragdem.fracture.cohesive import (CohesiveLaw, cohesive_forces, munjiza_curve, open_cohesive_edges,
                                       retire_softened, softening_area, softening_table)
from fragdem.kernels.enumerations import (COH_LENGTH, COH_PEAK_A, COH_PEAK_B, COH_STRENGTH, COH_WIDTH,
                                          COHESIVE_LINEAR, COHESIVE_MUNJIZA, N_COH)

EDGE = 0.5          # reference edge length [m]
STIFFNESS = 1e10    # K [Pa/m]
STRENGTH = 1e6      # sigma_c [Pa]: sigma_c^2 / (2 K) = 50 J/m^2, a quarter of G
ENERGY = 200.0      # G [J/m^2]

# Two elements on one edge, split: e1 = (1, 0, 2) below, e2 = (4, 5, 3) above (4, 5 the copies
# of vertices 0, 1). The edge runs a = vertex 1 -> b = vertex 0 in e1 (its local edge 0), so n
# points up, into e2.
TRIANGLES = np.array([[1, 0, 2], [4, 5, 3]], np.int64)
ELEMENTS = np.array([[0, 1]], np.int64)
CORNERS = np.array([[0, 1, 1, 0]], np.int64)
REFERENCE = np.array([[0.0, 0.0], [EDGE, 0.0], [0.25, -0.4], [0.25, 0.4], [0.0, 0.0], [EDGE, 0.0]])


def law(code, beta=1.0, shear_energy=ENERGY):
    return CohesiveLaw(law=code, tensile_energy=ENERGY, shear_energy=shear_energy, beta=beta, stiffness=STIFFNESS,
                       area=softening_area(code))


def opened_table(settings, traction):
    """The table of the edge as crack insertion fills it, with the elements' stress giving the
    traction (T_x, T_y) on the edge (n = +y)."""
    table = np.zeros((1, N_COH))
    stress = np.array([[0.0, traction[1], 0.0, traction[0]]] * 2)
    open_cohesive_edges(np.array([0]), table, REFERENCE.copy(), TRIANGLES, ELEMENTS, CORNERS, stress, REFERENCE,
                        settings)
    return table


def evaluate(x, table, settings):
    """(force (6, 2), stored, dissipated, fully softened edges) of the edge at positions x (the
    table's peaks advance)."""
    force = np.zeros((6, 2))
    stored, dissipated, separated = cohesive_forces(x, TRIANGLES, np.array([0]), ELEMENTS, CORNERS, table,
                                                    settings.law, settings.stiffness, settings.beta,
                                                    softening_table(settings.law), force)
    return force, stored, dissipated, separated


def test_insertion_takes_strength_and_mode_mix_from_the_traction():
    """sigma_c = sqrt(<T_n>^2 + T_t^2 / beta^2); the width makes sigma_c^2 / (2K) + sigma_c w
    int z = G with G mixed by psi = atan2(|T_t| / beta, <T_n>); the reference length; no damage."""
    settings = law(COHESIVE_LINEAR, beta=2.0, shear_energy=3 * ENERGY)
    table = opened_table(settings, (1.2e6, 1.6e6))
    strength = math.hypot(1.6e6, 1.2e6 / 2.0)
    psi = math.atan2(1.2e6 / 2.0, 1.6e6)
    energy = ENERGY * math.cos(psi) ** 2 + 3 * ENERGY * math.sin(psi) ** 2
    assert table[0, COH_STRENGTH] == pytest.approx(strength, rel=1e-14)
    width = (energy - 0.5 * strength ** 2 / STIFFNESS) / (strength * 0.5)
    assert table[0, COH_WIDTH] == pytest.approx(width, rel=1e-12)
    assert table[0, COH_LENGTH] == pytest.approx(EDGE, rel=1e-15)
    assert table[0, COH_PEAK_A] == table[0, COH_PEAK_B] == 0.0


def test_munjiza_area_and_curve():
    """z(0) = 1, z(1) = 0; int_0^1 z = 0.387 (so Y2D's width o_t = 3 G / f_t gives 1.16 G, as
    published), tabulated to 1e-12 against a fine trapezoid sum."""
    assert munjiza_curve(0.0) == pytest.approx(1.0, abs=1e-15)
    assert munjiza_curve(1.0) == pytest.approx(0.0, abs=1e-15)
    fine = np.linspace(0.0, 1.0, 2_000_001)
    reference = np.trapezoid(munjiza_curve(fine), fine)
    assert softening_area(COHESIVE_MUNJIZA) == pytest.approx(reference, abs=1e-11)
    assert 3.0 * softening_area(COHESIVE_MUNJIZA) == pytest.approx(1.16, abs=0.005)


@pytest.mark.parametrize("code", [COHESIVE_LINEAR, COHESIVE_MUNJIZA])
@pytest.mark.parametrize("direction", [(0.0, 1.0), (1.0, 0.0), (0.6, 0.8)], ids=["mode-I", "mode-II", "mixed"])
def test_monotonic_opening_dissipates_G_and_follows_the_curve(code, direction):
    """Opening the edge's upper side rigidly along ``direction`` in small increments: the
    work of the traction (trapezoid rule over the increments) is G L within 1e-6 (the
    rule's error), the law's dissipated energy is G L to round-off once the edge has fully
    softened, and along the way the effective traction is the curve's: K s, then
    sigma_c z((s - delta_0) / w). The edge counts as fully softened from the first opening
    past delta_0 + w on, and not before; retiring it then moves out exactly the dissipation
    the step summed for it."""
    settings = law(code)
    direction = np.asarray(direction) / np.linalg.norm(direction)
    table = opened_table(settings, STRENGTH * direction)         # fails under a traction along the opening
    strength, width = table[0, COH_STRENGTH], table[0, COH_WIDTH]
    delta_0 = strength / STIFFNESS
    assert strength == pytest.approx(STRENGTH, rel=1e-14)
    x = REFERENCE.copy()
    openings = np.linspace(0.0, 1.05 * (delta_0 + width), 20_001)
    work, last_force, last = 0.0, 0.0, 0.0
    for s in openings[1:]:
        x[[3, 4, 5]] = REFERENCE[[3, 4, 5]] + s * direction
        force, stored, dissipated, separated = evaluate(x, table, settings)
        assert separated == (1 if s >= delta_0 + width else 0)
        pull = -float(np.sum(force[[3, 4, 5]] @ direction))      # the traction's resultant against the opening
        work += 0.5 * (pull + last_force) * (s - last)
        last_force, last = pull, s
        traction = pull / EDGE
        if s <= delta_0:
            expected = STIFFNESS * s
        elif s < delta_0 + width:
            damage = (s - delta_0) / width
            expected = strength * (1.0 - damage if code == COHESIVE_LINEAR else munjiza_curve(damage))
        else:
            expected = 0.0
        assert traction == pytest.approx(expected, rel=1e-9, abs=1e-6 * strength)
        assert stored + dissipated == pytest.approx(work, rel=2e-5, abs=1e-9)
    assert dissipated == pytest.approx(ENERGY * EDGE, rel=1e-12)
    assert work == pytest.approx(ENERGY * EDGE, rel=1e-6)
    live, out = np.array([0]), np.empty(1, np.int64)
    kept, moved, retired = retire_softened(live, 1, table, settings.law, settings.stiffness,
                                           softening_table(settings.law), out)
    assert (kept, moved, out[0]) == (0, 1, 0)
    assert retired == dissipated


@pytest.mark.parametrize("softened", [False, True], ids=["elastic", "softened"])
def test_forces_are_the_gradient_of_the_stored_energy(softened):
    """At fixed damage (every end below its s_max), the force on each of the six nodes is minus
    the central difference of the stored energy (step 1e-9 m), within 1e-6 of the largest
    force: the frame's turning is in the gradient."""
    settings = law(COHESIVE_LINEAR, beta=0.7)
    table = opened_table(settings, (0.5e6, 1.5e6))
    delta_0 = table[0, COH_STRENGTH] / STIFFNESS
    rng = np.random.default_rng(4)
    x = REFERENCE + rng.uniform(-0.02, 0.02, REFERENCE.shape)
    x[[4, 5]] = x[[0, 1]] + rng.uniform(0.1, 0.4, (2, 2)) * delta_0      # openings below delta_0
    # the ends' s_max: before the peak (elastic, kappa = K) or half way down the softening
    peak = delta_0 + 0.5 * table[0, COH_WIDTH] if softened else delta_0
    table[0, COH_PEAK_A] = table[0, COH_PEAK_B] = peak
    force, _, _, _ = evaluate(x, table.copy(), settings)
    step = 1e-9
    gradient = np.zeros_like(x)
    for node in range(6):
        for axis in range(2):
            plus, minus = x.copy(), x.copy()
            plus[node, axis] += step
            minus[node, axis] -= step
            gradient[node, axis] = (evaluate(plus, table.copy(), settings)[1]
                                    - evaluate(minus, table.copy(), settings)[1]) / (2 * step)
    scale = np.abs(force).max()
    assert scale > 0.0
    np.testing.assert_allclose(force, -gradient, atol=1e-6 * scale)
    np.testing.assert_allclose(force.sum(axis=0), 0.0, atol=1e-9 * scale)      # no net force
