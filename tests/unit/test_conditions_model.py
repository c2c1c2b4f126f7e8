"""Boundary conditions on the model side (fragdem.conditions): consistent nodal loads, the
mapping of loads, dashpots and prescribed velocities to the current nodes after a node split,
and checkpoints of a run with conditions.

References: a uniform traction t on an edge of length L is the nodal force t L / 2 at each
end; splitting a node (fragdem.fracture.split) hands each copy its own elements, so each copy
must carry the shares of its own edges and the total must not change; a restored solver
continues bit for bit (fragdem.persist)."""

import numpy as np
import pytest

from fragdem.conditions import condition_bundle
from fragdem.kernels.enumerations import FIXED, PRESCRIBED
from fragdem.persist import restore_solver, solver_arrays
from fragdem.solver import Solver
from tests.conftest import load_model

BLOCK = """\
[geometry]
kind = "block"
width = "1 m"
height = "0.5 m"
[mesh]
kind = "right"
size = "0.25 m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "1 GPa"
poissons_ratio = 0.25
[solver]
end_time = "1 ms"
[[boundary.condition]]
group = "base"
y = "fixed"
[[boundary.condition]]
group = "top"
normal = { pressure = "2 MPa" }
y = { velocity = "-0.1 m/s", history = { ramp = "0.2 ms" } }
[[boundary.condition]]
group = { box = [1, 1, 0, 0.4] }
absorbing = true
"""


def _split(model, node: int):
    """Triangles, node origins and dof kinds with ``node`` split: the first element holding it
    gets a new node (id n), a copy with the same dof kinds, as the split kernel makes."""
    triangles = model.triangles.copy()
    n = model.n_nodes
    element, corner = np.argwhere(triangles == node)[0]
    triangles[element, corner] = n
    origin = np.append(np.arange(n), node)
    dof_kind = np.vstack([model.dof_kind, model.dof_kind[node]])
    return triangles, origin, dof_kind, element


def test_pressure_gives_half_of_each_edge_to_its_ends(tmp_path):
    _, model = load_model(BLOCK, tmp_path)
    bundle = condition_bundle(model.conditions, model.triangles, np.arange(model.n_nodes), model.dof_kind)
    top = np.sort(model.mesh.groups["top"])
    assert np.array_equal(bundle.load_node, top)
    # 0.25 m edges under 2 MPa: 0.25 MN/m at the two corners, 0.5 MN/m between, all downwards
    assert np.allclose(bundle.load_force[:, 0], 0.0, atol=1e-9)
    assert np.allclose(bundle.load_force[:, 1], [-2.5e5, -5e5, -5e5, -5e5, -2.5e5], rtol=1e-14)
    assert np.array_equal(bundle.velocity_node, top) and np.all(bundle.velocity_dof == 1)
    assert np.all(model.dof_kind[top, 1] == PRESCRIBED) and np.all(model.dof_kind[model.mesh.groups["base"], 1] == FIXED)
    # the dashpots: rho c_p on the normal (x on the right side), rho c_s along it, times L / 2
    c_p, c_s = np.sqrt((model.lam + 2 * model.mu) / model.density), np.sqrt(model.mu / model.density)
    # the box holds the lower two nodes of the right side, so one edge
    right = np.sort(model.mesh.groups["right"])[:2]
    assert np.array_equal(bundle.dashpot_node, right)
    assert np.allclose(bundle.dashpot_matrix[:, 0], model.density * c_p * 0.125, rtol=1e-14)
    assert np.allclose(bundle.dashpot_matrix[:, 2], model.density * c_s * 0.125, rtol=1e-14)
    assert np.allclose(bundle.dashpot_matrix[:, 1], 0.0, atol=1e-6)


def test_a_split_node_keeps_the_shares_of_its_own_edges(tmp_path):
    _, model = load_model(BLOCK, tmp_path)
    top = np.sort(model.mesh.groups["top"])
    node = int(top[2])                      # mid-top: two loaded edges meet there
    before = condition_bundle(model.conditions, model.triangles, np.arange(model.n_nodes), model.dof_kind)
    triangles, origin, dof_kind, element = _split(model, node)
    after = condition_bundle(model.conditions, triangles, origin, dof_kind)
    assert np.allclose(after.load_force.sum(axis=0), before.load_force.sum(axis=0), rtol=1e-14)
    share = {int(i): after.load_force[k, 1] for k, i in enumerate(after.load_node)}
    new = model.n_nodes
    # the split element has one top edge at this node if it lies on the top, else none
    on_top = np.count_nonzero(np.isin(model.triangles[element], top)) >= 2
    assert share.get(new, 0.0) == pytest.approx(-2.5e5 if on_top else 0.0)
    assert share[node] + share.get(new, 0.0) == pytest.approx(-5e5)
    # the copy is prescribed like its vertex
    rows = np.flatnonzero(after.velocity_node == new)
    assert rows.size == 1 and after.velocity_value[rows[0]] == -0.1


def test_a_restored_solver_with_conditions_continues_bit_for_bit(tmp_path):
    _, model = load_model(BLOCK, tmp_path)
    first = Solver(model)
    first.advance(40)
    arrays, values = solver_arrays(first)
    copies = {key: value.copy() for key, value in arrays.items()}
    second = Solver(model)
    restore_solver(second, copies, values)
    first.advance(60)
    second.advance(60)
    n = first.state.n_nodes
    assert np.array_equal(first.state.x[:n], second.state.x[:n])
    assert np.array_equal(first.state.v[:n], second.state.v[:n])
    assert np.array_equal(first.state.ledger, second.state.ledger)
    assert first.state.ledger.any()


ROTATED_BLOCK = BLOCK.replace('''[[boundary.condition]]
group = "top"
normal = { pressure = "2 MPa" }
y = { velocity = "-0.1 m/s", history = { ramp = "0.2 ms" } }''', '''[[boundary.condition]]
group = "top"
normal = { velocity = "-0.1 m/s", history = { ramp = "0.2 ms" } }
[[boundary.condition]]
group = "right"
normal = { pressure = "2 MPa", follower = true }
[[boundary.condition]]
group = "left"
normal = "fixed"''')
"""The block with a roller on its left side, its top pushed along its normal and a follower
pressure on its right side (where the box's dashpots are: they add)."""


def test_rotated_constraints_and_followers_map_to_split_nodes(tmp_path):
    """A rotated constraint belongs to a vertex: a copy of a split top node carries the frame,
    the held components and the velocity of its vertex. A follower pressure belongs to an edge:
    after the split its entries name the current end nodes of their elements' edges. At the
    corner (0, 0.5) the roller (normal (-1, 0)) and the top's normal velocity (normal (0, 1))
    are orthogonal, so the corner holds both."""
    _, model = load_model(ROTATED_BLOCK, tmp_path)
    top = np.sort(model.mesh.groups["top"])
    node = int(top[2])
    triangles, origin, dof_kind, element = _split(model, node)
    after = condition_bundle(model.conditions, triangles, origin, dof_kind)
    rows = {int(i): k for k, i in enumerate(after.rotated_node)}
    new = model.n_nodes
    assert new in rows and node in rows
    for field in (after.rotated_normal, after.rotated_held, after.rotated_value, after.rotated_history):
        assert np.array_equal(field[rows[new]], field[rows[node]])
    assert np.array_equal(after.rotated_normal[rows[node]], [0.0, 1.0])
    assert after.rotated_value[rows[node], 0] == -0.1 and after.rotated_held[rows[node]].tolist() == [1, 0]
    corner = int(np.flatnonzero((model.reference_nodes == [0.0, 0.5]).all(axis=1))[0])
    assert after.rotated_held[rows[corner]].tolist() == [1, 1]
    # each follower edge joins its element's current corners k and k + 1
    c = model.conditions
    assert np.array_equal(after.follower_first, triangles[c.follower_element, c.follower_edge])
    assert np.array_equal(after.follower_second, triangles[c.follower_element, (c.follower_edge + 1) % 3])
    assert after.follower_first.size == 2 and (after.dashpot_rotated == -1).all()


def test_a_restored_solver_with_rotated_constraints_continues_bit_for_bit(tmp_path):
    _, model = load_model(ROTATED_BLOCK, tmp_path)
    first = Solver(model)
    first.advance(40)
    arrays, values = solver_arrays(first)
    copies = {key: value.copy() for key, value in arrays.items()}
    second = Solver(model)
    restore_solver(second, copies, values)
    first.advance(60)
    second.advance(60)
    n = first.state.n_nodes
    assert np.array_equal(first.state.x[:n], second.state.x[:n])
    assert np.array_equal(first.state.v[:n], second.state.v[:n])
    assert np.array_equal(first.state.ledger, second.state.ledger)
    assert first.state.ledger.any()
