"""Verification of the initial state ([initial], fragdem.initial): an in-situ stress held by the
traction of the initial stress (``initial_traction``), under gravity, an initial velocity, and
the energy balance with an initial stress.

References:
- Equilibrium of a linear stress field: for sigma0 linear in space with div sigma0 + rho g = 0,
  the CST's internal forces of the centroid value are the exact integral of B^T sigma0, the
  lumped gravity forces A rho g / 3 per corner are the consistent load of the body force, and
  the linear traction sigma0 n along each boundary edge gives the exact consistent loads
  L/6 (2 t_a + t_b), L/6 (t_a + 2 t_b); so the discrete model is in equilibrium to round-off
  and, started at rest, stays there (the issue's bar: kinetic energy under 1e-6 of the strain
  energy over 2000 steps).
- A rigid translation has no strain: every node keeps its velocity and 1/2 m v^2 its value.
- The energy balance (fragdem.snapshot) books the strain energy of the initial stress as
  energy given at t = 0: with sigma = sigma0 + C eps, 1/2 sigma : C^-1 : sigma = E0 + sigma0 :
  eps + 1/2 eps : C : eps, and the tractions that hold sigma0 pay for sigma0 : eps.
Tolerances are about 10x the measured values (stated in each test) and say what sets them.
"""

import math

import numpy as np
import pytest

from fragdem.kernels.enumerations import FAIL_TENSILE
from fragdem.solver import Solver
from tests.conftest import load_model

E, NU, RHO = 1.0e9, 0.25, 2000.0
C_P = math.sqrt(E * (1 - NU) / (RHO * (1 + NU) * (1 - 2 * NU)))

BLOCK = """\
[geometry]
kind = "block"
width = "0.6 m"
height = "1 m"
[mesh]
kind = "unstructured"
size = "0.1 m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "1 GPa"
poissons_ratio = 0.25
[solver]
end_time = "2 ms"
[output]
frames = 2
history_points = 10
"""


def _held(*groups: str) -> str:
    return "".join(f'[[boundary.condition]]\ngroup = "{group}"\ninitial_traction = "constant"\n' for group in groups)


def _stays_at_rest(model, steps: int = 2000) -> tuple[float, float, float]:
    """March ``steps`` from rest; return the largest change of any element's stress relative
    to the largest initial stress component, the largest speed relative to the speed scale
    |sigma0| / (rho c_p) (what releasing sigma0 would give), and kinetic over strain energy."""
    solver = Solver(model)
    solver.advance(steps)
    s = solver.state
    scale = float(np.abs(model.initial_stress).max())
    deviation = float(np.abs(s.stress - model.initial_stress).max()) / scale
    speed = float(np.abs(s.v[: s.n_nodes]).max()) / (scale / (RHO * C_P))
    snapshot = solver.snapshot_at(steps + 1)
    return deviation, speed, snapshot.kinetic_energy / snapshot.strain_energy


def test_a_block_in_in_situ_stress_held_by_its_tractions_stays_at_rest(tmp_path):
    """Free block (no support), sigma0 = (-1, -2, 0.5) MPa (xx, yy, xy), the initial stress's
    traction on all four sides: after 2000 steps the stress has changed by 6.9e-11 of |sigma0|
    and the speed is 5.6e-11 of |sigma0| / (rho c_p) (measured); bound 5e-10, round-off of the
    force sums growing over the steps. Kinetic energy 1e-22 of the strain energy (bar 1e-6)."""
    text = BLOCK + '[initial.stress]\nxx = "-1 MPa"\nyy = "-2 MPa"\nxy = "0.5 MPa"\n'
    _, model = load_model(text + _held("base", "top", "left", "right"), tmp_path)
    deviation, speed, kinetic = _stays_at_rest(model)
    print(f"in-situ block: stress change {deviation:.2e}, speed {speed:.2e}, kinetic/strain {kinetic:.2e}")
    assert deviation < 5e-10
    assert speed < 5e-10
    assert kinetic < 1e-6


def test_a_column_under_gravity_with_a_lateral_ratio_stays_at_rest(tmp_path):
    """A 0.4 m x 2 m column under gravity on a roller base, sigma0 gravity-consistent with
    K0 = 0.5 (syy = -0.2 MPa + rho g (y - 2 m), sxx = -0.1 MPa + K0 rho g (y - 2 m)), the
    initial stress's traction (linear along the sides) on the top and both sides: stress change
    4.0e-10 of |sigma0| and speed 6.2e-10 of |sigma0| / (rho c_p) after 2000 steps (measured);
    bound 5e-9. Kinetic energy 3e-20 of the strain energy (bar 1e-6). Lumping the sides'
    traction as sigma0(midpoint) n L / 2 per end instead (the defect this guards against) leaves
    forces of order L^2 |d sxx/dy| / 12 out of balance at the side nodes: stress change 7.2e-4,
    speed 5.8e-4 (measured with that defect put in)."""
    column = BLOCK.replace('width = "0.6 m"\nheight = "1 m"', 'width = "0.4 m"\nheight = "2 m"').replace(
        "[solver]", '[solver]\ngravity = "9.81 m/s^2"')
    text = column + ('[boundary]\nbase = "roller"\n[initial.stress]\nxx = "-0.1 MPa"\nyy = "-0.2 MPa"\n'
                     'lateral_ratio = 0.5\ndatum_y = "2 m"\n')
    _, model = load_model(text + _held("top", "left", "right"), tmp_path)
    centroid_y = model.reference_nodes[model.triangles].mean(axis=1)[:, 1]
    rho_g = RHO * 9.81
    assert np.allclose(model.initial_stress[:, 1], -0.2e6 + rho_g * (centroid_y - 2.0), rtol=1e-14)
    assert np.allclose(model.initial_stress[:, 0], -0.1e6 + 0.5 * rho_g * (centroid_y - 2.0), rtol=1e-14)
    deviation, speed, kinetic = _stays_at_rest(model)
    print(f"gravity column: stress change {deviation:.2e}, speed {speed:.2e}, kinetic/strain {kinetic:.2e}")
    assert deviation < 5e-9
    assert speed < 5e-9
    assert kinetic < 1e-6


def test_a_uniform_initial_velocity_translates_a_free_block_rigidly(tmp_path):
    """Free block, v0 = (1, -0.5) m/s: after 2000 steps 1/2 m v^2 is unchanged to 4.5e-16, the
    velocities to 6.7e-11 m/s, the displacement is v0 t to 2.3e-15 m and the stress 1e-4 Pa
    (measured: the round-off of positions growing by v0 t); bounds 1e-14, 1e-9 m/s, 1e-13 m
    and 1e-2 Pa (1e-11 of E)."""
    _, model = load_model(BLOCK + '[initial.velocity]\nuniform = ["1 m/s", "-0.5 m/s"]\n', tmp_path)
    solver = Solver(model)
    expected = 0.5 * float(np.sum(model.mass)) * (1.0 ** 2 + 0.5 ** 2)
    assert solver.initial_energy == pytest.approx(expected, rel=1e-14)
    snapshot = solver.snapshot_at(2000)
    n = solver.state.n_nodes
    velocity_error = float(np.abs(solver.state.v[:n] - [1.0, -0.5]).max())
    drift = float(np.abs(snapshot.x - snapshot.reference_x - np.array([1.0, -0.5]) * snapshot.time).max())
    kinetic_error = abs(snapshot.kinetic_energy - expected) / expected
    print(f"translation: kinetic {kinetic_error:.2e}, velocity {velocity_error:.2e} m/s, displacement {drift:.2e} m, "
          f"stress {np.abs(snapshot.stress).max():.2e} Pa")
    assert kinetic_error < 1e-14
    assert velocity_error < 1e-9
    assert drift < 1e-13
    assert np.abs(snapshot.stress).max() < 1e-2
    assert snapshot.relative_energy_error < 1e-14


def test_the_energy_balance_closes_with_an_initial_stress(tmp_path):
    """Block on a roller base in sigma0 = (-1, -2) MPa, held by its traction on the sides, the
    top's released over 0.5 ms (an excavation of the top): the block springs up and rings.
    The balance W_ext = E0 + W_loads = E_kinetic + E_strain closes to 1.3e-6 of the energy
    exchanged, max(|W_loads|, E_kinetic) (measured at steps 500, 1000 and 2000: the loads' time
    history and the leapfrog pairing); bound 1.5e-5 (the issue's bar for elastic cases is
    5e-3), and the run's own relative error (history.csv's) under it too. Two defects this
    catches: leaving E0 out of W_ext makes the error E0 itself, 1.25 to 2.3 times the energy
    exchanged here; and the element forces R S without their skew part (fragdem.kernels.
    elements.prestressed_element_forces: S0 need not commute with U) left 1.0e-5 here, and
    2.8e-3 in the coarsened tunnel case (tests/cli/test_cases.py), measured."""
    text = BLOCK + '[boundary]\nbase = "roller"\n[initial.stress]\nxx = "-1 MPa"\nyy = "-2 MPa"\n'
    text += _held("left", "right") + ('[[boundary.condition]]\ngroup = "top"\n'
                                      'initial_traction = { table = [[0, 1], ["0.5 ms", 0]] }\n')
    _, model = load_model(text, tmp_path)
    solver = Solver(model)
    e0 = model.initial_strain_energy
    assert e0 > 0
    worst = 0.0
    for step in (500, 1000, 2000):
        snapshot = solver.snapshot_at(step)
        exchanged = max(abs(snapshot.external_work - e0), snapshot.kinetic_energy)
        assert exchanged > 0.05 * e0      # the release did work: the check is not on a body at rest
        worst = max(worst, abs(snapshot.energy_error) / exchanged)
        print(f"t = {snapshot.time:.2e} s: E0 / exchanged {e0 / exchanged:.2f}")
        assert snapshot.relative_energy_error < 1.5e-5
    print(f"energy balance with an initial stress: worst error {worst:.2e} of the energy exchanged; E0 {e0:.4g} J/m")
    assert worst < 1.5e-5


def test_the_fracture_criteria_see_the_initial_stress(tmp_path):
    """Brittle block, sigma_T = 1 MPa (eq 10), held in a uniform in-situ tension sxx by its
    traction: at 0.9 sigma_T no element cracks in 300 steps (the stress stays 0.9 MPa to
    1.0e-5 Pa, measured; bound 1e-3 Pa, 1e-9 of it); at 1.1 sigma_T every element fails in the first step, in tension, its crack
    plane normal to x (the criteria take the total stress sigma0 + C eps)."""
    brittle = BLOCK.replace('poissons_ratio = 0.25\n', 'poissons_ratio = 0.25\nfriction_angle = "30 deg"\n').replace(
        "[solver]", '[fracture]\nscheme = "brittle"\ntensile_strength = { law = "constant", value = "1 MPa" }\n'
        'compressive_strength = { law = "constant", value = "10 MPa" }\n[solver]')
    held = _held("base", "top", "left", "right")
    _, below = load_model(brittle + '[initial.stress]\nxx = "0.9 MPa"\n' + held, tmp_path, name="below.toml")
    solver = Solver(below)
    solver.advance(300)
    assert solver.crack_count == 0
    print(f"held below sigma_T: stress change {np.abs(solver.state.stress[:, 0] - 0.9e6).max():.2e} Pa")
    assert np.abs(solver.state.stress[:, 0] - 0.9e6).max() < 1e-3
    _, above = load_model(brittle + '[initial.stress]\nxx = "1.1 MPa"\n' + held, tmp_path, name="above.toml")
    solver = Solver(above)
    done, _ = solver.step_kernel(10)
    assert done == 1                                  # the loop stops after the first step's failures
    assert np.all(solver.fracture.mode == FAIL_TENSILE)
    angle = np.mod(solver.fracture.plane_angle, np.pi)
    assert np.allclose(np.minimum(np.abs(angle - 0.5 * np.pi), np.pi - np.abs(angle - 0.5 * np.pi)), 0.0, atol=1e-6)
