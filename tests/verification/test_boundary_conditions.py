"""Verification of the boundary conditions on groups ([[boundary.condition]], fragdem.conditions).

References:
- Patch test (Irons): a uniform stress field is an exact solution of the linear-element
  equations when the boundary carries the consistent nodal loads of its tractions (t L / 2 to
  each end of an edge). Started at the exact displacement u = eps X and at rest, the model must
  stay there, its stress uniform to round-off, on an irregular mesh: a block in biaxial stress,
  a block in pure shear (tangential tractions on all four sides), and a polygonal disc under
  uniform pressure (inclined edges, the normal of each).
- Energy balance: central differences conserve the leapfrog energy exactly for linear
  forces; the work of loads and prescribed velocities, dt/2 F_n . (v_{n-1/2} + v_{n+1/2}),
  and the dashpots' dissipation dt v_avg . C v_avg are booked in that form, so the balance
  closes to the nonlinearity of the corotational elements (far below 0.5%).
"""

import math

import numpy as np
import pytest

from fragdem.solver import Solver
from tests.conftest import load_model

E, NU, RHO = 1.0e9, 0.25, 2000.0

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


def _plane_strain(sxx: float, syy: float, sxy: float) -> tuple[float, float, float]:
    """(eps_xx, eps_yy, eps_xy) of a plane-strain stress state (eps_zz = 0)."""
    exx = ((1 - NU ** 2) * sxx - NU * (1 + NU) * syy) / E
    eyy = ((1 - NU ** 2) * syy - NU * (1 + NU) * sxx) / E
    return exx, eyy, sxy * (1 + NU) / E


def _stays_at_the_exact_state(model, strain, centre, stress, steps=300):
    """Start at u = strain (X - centre), at rest; march; return the worst deviation of any
    element's stress from ``stress`` (xx, yy, xy) relative to its largest component, and the
    largest speed divided by the speed scale |sigma| / (rho c_p)."""
    solver = Solver(model)
    s = solver.state
    n = s.n_nodes
    exx, eyy, exy = strain
    d = s.reference_x[:n] - np.asarray(centre)
    s.x[:n] = s.reference_x[:n] + np.column_stack([exx * d[:, 0] + exy * d[:, 1], exy * d[:, 0] + eyy * d[:, 1]])
    solver.advance(steps)
    scale = max(abs(value) for value in stress)
    deviation = np.abs(s.stress[:, [0, 1, 3]] - np.asarray(stress)).max() / scale
    c_p = math.sqrt(E * (1 - NU) / (RHO * (1 + NU) * (1 - 2 * NU)))
    speed = np.abs(s.v[:n]).max() / (scale / (RHO * c_p))
    return deviation, speed


def test_patch_biaxial_traction_on_a_block(tmp_path):
    """Block on rollers (base y, left x), a pressure of 2 MPa on the top and a normal traction
    of 1 MPa pulling the right side: sigma_xx = 1 MPa, sigma_yy = -2 MPa, sigma_xy = 0 in every
    element to 1e-9 after 300 steps, the body at rest."""
    text = BLOCK + """
[[boundary.condition]]
group = "base"
y = "fixed"
[[boundary.condition]]
group = "left"
x = "fixed"
[[boundary.condition]]
group = "top"
normal = { pressure = "2 MPa" }
[[boundary.condition]]
group = "right"
normal = { traction = "1 MPa" }
"""
    _, model = load_model(text, tmp_path)
    stress = (1e6, -2e6, 0.0)
    deviation, speed = _stays_at_the_exact_state(model, _plane_strain(*stress), (0.0, 0.0), stress)
    print(f"biaxial patch: stress deviation {deviation:.2e}, speed {speed:.2e}")
    assert deviation < 1e-9
    assert speed < 1e-9


def test_patch_pure_shear_by_tangential_tractions(tmp_path):
    """Free block with tangential tractions tau on the sides and -tau on the top and base
    (the tangent runs counter-clockwise around the body): sigma_xy = tau = 1 MPa, the normal
    stresses 0, uniform to 1e-9; the tractions balance, so no support is needed."""
    text = BLOCK + """
[[boundary.condition]]
group = "right"
tangential = { traction = "1 MPa" }
[[boundary.condition]]
group = "left"
tangential = { traction = "1 MPa" }
[[boundary.condition]]
group = "top"
tangential = { traction = "-1 MPa" }
[[boundary.condition]]
group = "base"
tangential = { traction = "-1 MPa" }
"""
    _, model = load_model(text, tmp_path)
    stress = (0.0, 0.0, 1e6)
    deviation, speed = _stays_at_the_exact_state(model, _plane_strain(*stress), (0.3, 0.5), stress)
    print(f"shear patch: stress deviation {deviation:.2e}, speed {speed:.2e}")
    assert deviation < 1e-9
    assert speed < 1e-9


def test_patch_pressure_on_a_polygonal_disc(tmp_path):
    """A disc (an inscribed polygon, every edge inclined differently) under a uniform pressure
    of 1 MPa on its group "boundary": sigma_xx = sigma_yy = -1 MPa, sigma_xy = 0 to 1e-9."""
    text = """\
[geometry]
kind = "disc"
diameter = "1 m"
[mesh]
kind = "unstructured"
size = "0.1 m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "1 GPa"
poissons_ratio = 0.25
[boundary]
base = "free"
[[boundary.condition]]
group = "boundary"
normal = { pressure = "1 MPa" }
[solver]
end_time = "2 ms"
"""
    _, model = load_model(text, tmp_path)
    stress = (-1e6, -1e6, 0.0)
    deviation, speed = _stays_at_the_exact_state(model, _plane_strain(*stress), (0.5, 0.5), stress)
    print(f"disc pressure patch: stress deviation {deviation:.2e}, speed {speed:.2e}")
    assert deviation < 1e-9
    assert speed < 1e-9


LOADED_BLOCK = BLOCK + """
[[boundary.condition]]
group = "base"
y = "fixed"
[[boundary.condition]]
group = { box = [0, 0, 0, 0] }
x = "fixed"
[[boundary.condition]]
group = "top"
normal = { pressure = "1 MPa", history = { ramp = "0.5 ms" } }
[[boundary.condition]]
group = "right"
x = { velocity = "0.05 m/s", history = { table = [[0, 0], ["0.3 ms", 1], ["1 ms", -0.5], ["1.5 ms", 0]] } }
[[boundary.condition]]
group = { box = [0, 0, 0.01, 1] }
absorbing = true
"""


@pytest.mark.parametrize("mass_damping", [0.0, 200.0])
def test_energy_balance_under_traction_velocity_and_dashpots(tmp_path, mass_damping):
    """An elastic block on a roller base, pressed by a ramped pressure on its top, its right
    side moved by a prescribed velocity with a table history (out, back and to rest), its left
    side absorbing: at every one of 20 samples over 2 ms, |error| / external work below 1e-6
    (0.5% is the standard for elastic cases; measured 4.8e-8 and 4.7e-8, the corotational
    elements' nonlinearity at strains of 1e-3), with and without mass damping (the dashpot
    update corrects the mass damping's work at its nodes). Every term is exercised: load work,
    velocity work of either sign, absorbed energy."""
    _, model = load_model(LOADED_BLOCK, tmp_path, [f"damping.mass_proportional={mass_damping}"])
    solver = Solver(model)
    worst = 0.0
    for step in np.linspace(0, model.n_steps, 21).astype(int)[1:]:
        snap = solver.snapshot_at(int(step))
        worst = max(worst, abs(snap.energy_error) / snap.external_work)
    print(f"alpha = {mass_damping:g}: worst relative error {worst:.2e}; load work {snap.load_work:.4g} J/m, "
          f"velocity work {snap.velocity_work:.4g} J/m, absorbed {snap.absorbed_energy:.4g} J/m")
    assert snap.load_work > 0 and snap.absorbed_energy > 0 and snap.velocity_work != 0
    assert snap.absorbed_energy > 0.01 * snap.external_work
    assert worst < 1e-6


BRITTLE_BLOCK = """\
[geometry]
kind = "block"
width = "0.5 m"
height = "1 m"
[mesh]
kind = "crossed"
size = "0.05 m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "1 GPa"
poissons_ratio = 0.25
cohesion = "2 MPa"
friction_angle = "30 deg"
[fracture]
scheme = "brittle"
tensile_strength = { law = "constant", value = "1 MPa" }
[damping]
stiffness_proportional = "2e-7 s"
[[boundary.condition]]
group = "base"
y = "fixed"
[[boundary.condition]]
group = { box = [0, 0, 0, 0] }
x = "fixed"
[[boundary.condition]]
group = "top"
y = { velocity = "0.5 m/s", history = { ramp = "1 ms" } }
[[boundary.condition]]
group = "left"
normal = { pressure = "0.2 MPa" }
[solver]
end_time = "6 ms"
"""


@pytest.mark.slow
def test_fragmenting_block_pulled_by_a_velocity_keeps_its_ledger(tmp_path):
    """A brittle block (sigma_T = 1 MPa) pulled apart by a velocity on its top, pressed by a
    pressure on its left side, breaks into tens of fragments; nodes split on the loaded and
    the driven boundary keep their conditions (more entries after the splits), and the
    balance holds within 2% (the standard for fragmenting cases; measured 0.22%) at every one
    of 12 samples."""
    _, model = load_model(BRITTLE_BLOCK, tmp_path)
    solver = Solver(model)
    driven, loaded = solver.conditions.velocity_node.size, solver.conditions.load_node.size
    worst = 0.0
    for step in np.linspace(0, model.n_steps, 13).astype(int)[1:]:
        snap = solver.snapshot_at(int(step))
        worst = max(worst, snap.relative_energy_error)
    print(f"{snap.n_fragments} fragments, worst relative error {worst:.2e}; prescribed dofs {driven} -> "
          f"{solver.conditions.velocity_node.size}, loaded nodes {loaded} -> {solver.conditions.load_node.size}")
    assert snap.n_fragments > 20
    assert solver.conditions.velocity_node.size > driven and solver.conditions.load_node.size > loaded
    assert snap.velocity_work > 0 and snap.load_work > 0
    assert worst < 0.02
