"""Verification of the constraints along the normal and the tangent of a boundary (rotated
constraints, fragdem.conditions_normals): rollers on inclined and curved boundaries, and
prescribed normal and tangential velocities.

References:
- Equivalence: on a straight side along y the node normal is (-1, 0) exactly, so a roller
  ``normal = "fixed"`` there is the constraint ``x = "fixed"``; the step sets the same
  velocities and positions in the same arithmetic, so the two runs agree bit for bit.
- Patch test (Irons) on a rotated block: a uniform stress with principal axes along the
  block's sides is an exact solution of the linear-element equations with rollers on two
  adjacent sides (u . n = 0 there, since u = eps X has no component across a side through the
  origin) and the consistent nodal loads of normal tractions on the other two. Started at
  that displacement and at rest, the model must stay there to round-off.
- A hole with a roller wall (u_r = 0 at r = a, no shear) in an infinite plate under a far-field
  pressure p, plane strain: u_r = A r + B / r with B = -A a^2 and 2 (lambda + mu) A = -p, so
  with q = a^2 / r^2 and k = mu / (lambda + mu) (1/2 at nu = 1/4)
      sigma_rr = -p (1 + k q),  sigma_tt = -p (1 - k q),
  -1.5 p and -0.5 p at the wall (a free wall would give 0 and -2 p).
- Energy balance: the reaction of a rotated constraint, m (target - v* . e) / dt along e, is
  booked as dt/2 R (v_{n-1/2} . e + v_{n+1/2} . e), the leapfrog form of every other term, so
  the balance closes far below the issue's 0.5% (the bounds are set from the measured values).
"""

import math

import numpy as np
import pytest

from fragdem.mesh import layer_mesh
from fragdem.solver import Solver
from tests.conftest import load_model
from tests.verification.test_boundary_conditions import BLOCK, E, NU, RHO, _plane_strain
from tests.verification.test_kirsch_lame import PLATE, RADIUS, _decay_errors, _relaxed, _wall_fit

SUPPORTED_BLOCK = BLOCK.replace('end_time = "2 ms"', 'end_time = "2 ms"\ngravity = "9.81 m/s^2"') + """
[damping]
mass_proportional = "300 1/s"
[[boundary.condition]]
group = "base"
y = "fixed"
[[boundary.condition]]
group = "left"
{left}
[[boundary.condition]]
group = "top"
normal = {{ pressure = "1 MPa", history = {{ ramp = "0.5 ms" }} }}
[[boundary.condition]]
group = "right"
tangential = {{ traction = "0.3 MPa" }}
[[boundary.condition]]
group = "left"
absorbing = true
"""


def test_a_roller_on_a_straight_side_is_the_global_constraint_bit_for_bit(tmp_path):
    """A block on a roller base, pressed by a ramped pressure on its top, sheared by a
    tangential traction on its right side, under gravity and mass damping, its left side
    absorbing: ``normal = "fixed"`` on its left side gives the same positions, velocities,
    stresses and energy ledger (damping, load and velocity work, absorbed energy, error) as
    ``x = "fixed"`` there, bit for bit, at every one of 5 samples over 2 ms (the corner with the
    base, x by the roller and y by the base, included; the dashpots along the free direction)."""
    runs = []
    for left in ('x = "fixed"', 'normal = "fixed"'):
        _, model = load_model(SUPPORTED_BLOCK.format(left=left), tmp_path, name=f"{left.split()[0]}.toml")
        solver = Solver(model)
        samples = []
        for step in np.linspace(0, model.n_steps, 6).astype(int)[1:]:
            snap = solver.snapshot_at(int(step))
            s = solver.state
            samples.append((s.x[:s.n_nodes].copy(), s.v[:s.n_nodes].copy(), s.stress.copy(),
                            np.array([snap.damping_energy, snap.load_work, snap.velocity_work, snap.absorbed_energy,
                                      snap.energy_error])))
        runs.append((model, solver, samples))
    (axis_model, _, axis_samples), (rotated_model, rotated_solver, rotated_samples) = runs
    assert rotated_solver.conditions.rotated_node.size == axis_model.mesh.groups["left"].size
    assert not (rotated_model.dof_kind[:, 0] != 0).any()
    moved = np.abs(axis_samples[-1][0] - axis_model.reference_nodes).max()
    print(f"largest displacement {moved:.3e} m, absorbed {axis_samples[-1][3][3]:.3e} J/m")
    assert moved > 1e-5 and axis_samples[-1][3][3] > 0
    for axis, rotated in zip(axis_samples, rotated_samples):
        for a, b in zip(axis, rotated):
            np.testing.assert_array_equal(a, b)


def _gmsh22(mesh, nodes) -> str:
    """A Gmsh 2.2 text file of ``mesh`` at ``nodes`` with its four side groups as physical
    lines (each group's edges: the element edges with both ends in it, all on its side)."""
    names = ("base", "right", "top", "left")
    lines, elements = [], []
    tri = mesh.triangles
    for tag, name in enumerate(names, start=1):
        member = np.zeros(mesh.n_nodes, bool)
        member[mesh.groups[name]] = True
        for a, b in zip(tri.ravel(), tri[:, [1, 2, 0]].ravel()):
            if member[a] and member[b]:
                lines.append((tag, a, b))
    out = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat", "$PhysicalNames", str(len(names) + 1)]
    out += [f'1 {tag} "{name}"' for tag, name in enumerate(names, start=1)] + ['2 9 "body"', "$EndPhysicalNames"]
    out += ["$Nodes", str(mesh.n_nodes)] + [f"{i + 1} {float(x)!r} {float(y)!r} 0" for i, (x, y) in enumerate(nodes)]
    out += ["$EndNodes"]
    elements += [f"1 2 {tag} {tag} {a + 1} {b + 1}" for tag, a, b in lines]
    elements += [f"2 2 9 1 {a + 1} {b + 1} {c + 1}" for a, b, c in tri]
    out += ["$Elements", str(len(elements))] + [f"{k + 1} {text}" for k, text in enumerate(elements)]
    return "\n".join(out + ["$EndElements", ""])


ANGLE = math.radians(30.0)
ROTATION = np.array([[math.cos(ANGLE), -math.sin(ANGLE)], [math.sin(ANGLE), math.cos(ANGLE)]])


def rotated_block_deck(tmp_path, conditions: str) -> str:
    """A deck on a 0.6 m x 1 m block meshed unstructured at 0.1 m and turned by 30 deg about
    the origin (its base corner), read from a Gmsh file with the groups base, right, top, left."""
    mesh = layer_mesh(0.6, 1.0, 0.1, "unstructured")
    (tmp_path / "rotated.msh").write_text(_gmsh22(mesh, mesh.nodes @ ROTATION.T), encoding="utf-8")
    return BLOCK.replace('kind = "unstructured"\nsize = "0.1 m"', 'kind = "file"\nfile = "rotated.msh"') + conditions


def test_patch_on_a_rotated_block_on_rollers(tmp_path):
    """The block turned by 30 deg, on rollers (normal = "fixed") on its base and left side,
    their corner held in both directions by the two orthogonal rollers, pulled by normal
    tractions of 1 MPa on its right side and pressed by 2 MPa on its top: the stress is
    R diag(1, -2) MPa R^T in every element to 1e-9 of 2 MPa after 300 steps and the body is at
    rest (measured 1.5e-11 and 1.5e-11; round-off, as in the axis-aligned patch tests)."""
    text = rotated_block_deck(tmp_path, """
[[boundary.condition]]
group = "base"
normal = "fixed"
[[boundary.condition]]
group = "left"
normal = "fixed"
[[boundary.condition]]
group = "right"
normal = { traction = "1 MPa" }
[[boundary.condition]]
group = "top"
normal = { pressure = "2 MPa" }
""")
    _, model = load_model(text, tmp_path)
    solver = Solver(model)
    held = solver.conditions.rotated_held
    assert held.sum(axis=1).max() == 2 and model.dof_kind.max() == 0
    local_strain = _plane_strain(1e6, -2e6, 0.0)
    strain = ROTATION @ np.array([[local_strain[0], local_strain[2]], [local_strain[2], local_strain[1]]]) @ ROTATION.T
    stress = ROTATION @ np.diag([1e6, -2e6]) @ ROTATION.T
    s = solver.state
    n = s.n_nodes
    s.x[:n] = s.reference_x[:n] + s.reference_x[:n] @ strain.T
    solver.advance(300)
    expected = np.array([stress[0, 0], stress[1, 1], stress[0, 1]])
    deviation = np.abs(s.stress[:, [0, 1, 3]] - expected).max() / 2e6
    c_p = math.sqrt(E * (1 - NU) / (RHO * (1 + NU) * (1 - 2 * NU)))
    speed = np.abs(s.v[:n]).max() / (2e6 / (RHO * c_p))
    print(f"rotated patch: stress deviation {deviation:.2e}, speed {speed:.2e}")
    assert deviation < 1e-9
    assert speed < 1e-9


@pytest.mark.slow
def test_roller_hole_under_far_field_pressure(tmp_path):
    """The plate of the Kirsch tests (40a across, meshed at a/20 on the wall) under a pressure
    p = 1 MPa on its four sides (ramped), its hole wall on a roller (normal = "fixed"): the
    wall's hoop stress -p (1 - k) = -0.5 p all round (fit c0 measured -0.4895 p, 2.1% off: the
    wall ring's elements take in the steep radial strain over their height, as in the Lame
    test's 1.85%; the cos and sin 2 theta terms 0.0006 p and 0.0001 p), and sigma_rr, sigma_tt
    against the closed form along both axes within 0.22% of p (measured). The tolerance is the
    issue's 3% of the Kirsch and Lame tests, whose mesh and relaxation this is (the wall's error
    is a discretisation error of this mesh, 1.4 times under it); a free wall would give -2 p."""
    p = 1e6
    text = PLATE + "".join(f'[[boundary.condition]]\ngroup = "{side}"\nnormal = {{ pressure = "1 MPa", history = '
                           '{ ramp = "2 ms" } }\n' for side in ("base", "right", "top", "left"))
    text += '[[boundary.condition]]\ngroup = "hole"\nnormal = "fixed"\n'
    r, theta, s_rr, s_tt, ring = _relaxed(text, tmp_path)
    c0, c2, s2 = _wall_fit(theta, s_tt, ring)
    k = 0.5
    q = RADIUS ** 2 / r ** 2
    decay = [_decay_errors(r, theta, s_rr, s_tt, ring, -p * (1 + k * q), -p * (1 - k * q), angle, p)
             for angle in (0, math.pi / 2)]
    print(f"roller hole: wall c0 {c0 / p:.4f}, c2 {c2 / p:.4f}, s2 {s2 / p:.4f}; decay (rr, tt) at 0: "
          f"{decay[0][0]:.4f}, {decay[0][1]:.4f}; at 90 deg: {decay[1][0]:.4f}, {decay[1][1]:.4f}")
    assert abs(c0 / p + 0.5) < 0.03
    assert abs(c2) < 0.03 * p and abs(s2) < 0.03 * p
    assert max(max(pair) for pair in decay) < 0.03


HOLE_PLATE = """\
[geometry]
kind = "plate"
width = "1 m"
height = "1 m"
hole = { radius = "0.1 m", size = "0.03 m", growth = 0.25 }
[mesh]
kind = "unstructured"
size = "0.12 m"
[material]
density = "2500 kg/m^3"
youngs_modulus = "10 GPa"
poissons_ratio = 0.25
[solver]
end_time = "1.5 ms"
[output]
frames = 2
history_points = 10
[[boundary.condition]]
group = "hole"
normal = { velocity = "0.2 m/s", history = { table = [[0, 0], ["0.2 ms", 1], ["0.6 ms", -0.5], ["1 ms", 0]] } }
tangential = { velocity = "0.1 m/s", history = { ramp = "0.4 ms" } }
[[boundary.condition]]
group = "base"
y = "fixed"
[[boundary.condition]]
group = "right"
normal = { pressure = "1 MPa" }
"""


@pytest.mark.parametrize("mass_damping", [0.0, 300.0])
def test_energy_balance_with_prescribed_normal_and_tangential_velocities(tmp_path, mass_damping):
    """A plate whose hole wall is driven along its normal (out, back in and to rest: a table
    history) and twisted along its tangent (a ramp), on a roller base, pressed on its right
    side: at every one of 20 samples over 1.5 ms, |error| / external work below 5e-8 (measured
    5.6e-9 both times; the issue's bound for elastic cases is 0.5%; with the loads 1000 times
    smaller it is 1.9e-9, so not all of it is the elements' nonlinearity), with and without
    mass damping; the
    velocity work is the larger term and changes sign, and a rotated node moves along its
    normal and tangent at the prescribed speeds."""
    _, model = load_model(HOLE_PLATE, tmp_path, [f"damping.mass_proportional={mass_damping}"])
    solver = Solver(model)
    worst = 0.0
    signs = set()
    for step in np.linspace(0, model.n_steps, 21).astype(int)[1:]:
        snap = solver.snapshot_at(int(step))
        worst = max(worst, abs(snap.energy_error) / snap.external_work)
        signs.add(np.sign(snap.velocity_work))
    c = solver.conditions
    print(f"alpha = {mass_damping:g}: worst relative error {worst:.2e}; velocity work {snap.velocity_work:.4g} J/m, "
          f"load work {snap.load_work:.4g} J/m")
    assert c.rotated_node.size == model.mesh.groups["hole"].size and (c.rotated_held == 1).all()
    v = solver.state.v[c.rotated_node]
    n = c.rotated_normal
    t = np.column_stack([-n[:, 1], n[:, 0]])
    np.testing.assert_allclose(np.einsum("ij,ij->i", v, n), 0.0, atol=1e-15)
    np.testing.assert_allclose(np.einsum("ij,ij->i", v, t), 0.1, rtol=1e-13)
    assert abs(snap.velocity_work) > snap.load_work > 0
    assert worst < 5e-8


ABSORBING_HOLE = HOLE_PLATE[:HOLE_PLATE.index("[[boundary.condition]]")] + """
[[boundary.condition]]
group = "hole"
normal = "fixed"
[[boundary.condition]]
group = "hole"
absorbing = true
[[boundary.condition]]
group = "base"
y = "fixed"
[[boundary.condition]]
group = "right"
normal = { pressure = "1 MPa", history = { table = [[0, 0], ["0.1 ms", 1], ["0.2 ms", 0]] } }
"""


def test_energy_balance_of_dashpots_on_a_roller_hole(tmp_path):
    """A pressure pulse from the right side of a plate reaches its hole, on a roller and
    absorbing: the dashpots act along the wall's tangent alone (the normal velocity stays 0 to
    round-off) and take energy out (absorbed above 1% of the work), and at every one of 20
    samples over 1.5 ms |error| / external work is below 3e-7 (measured 3.3e-8; the corotational
    elements' nonlinearity, as in the other balances; the issue's bound is 0.5%)."""
    _, model = load_model(ABSORBING_HOLE, tmp_path)
    solver = Solver(model)
    worst = 0.0
    for step in np.linspace(0, model.n_steps, 21).astype(int)[1:]:
        snap = solver.snapshot_at(int(step))
        worst = max(worst, abs(snap.energy_error) / snap.external_work)
    c = solver.conditions
    v = solver.state.v[c.rotated_node]
    print(f"roller hole with dashpots: worst relative error {worst:.2e}; absorbed {snap.absorbed_energy:.4g} J/m "
          f"of {snap.external_work:.4g} J/m")
    assert (c.dashpot_rotated >= 0).all()
    np.testing.assert_allclose(np.einsum("ij,ij->i", v, c.rotated_normal), 0.0, atol=1e-15)
    assert snap.absorbed_energy > 0.01 * snap.external_work
    assert worst < 3e-7

