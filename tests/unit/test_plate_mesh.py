"""The plate with a circular hole (fragdem.mesh.plate_mesh) and its model.

Reference: the geometry itself. The hole's vertices lie on the circle and the outer sides'
on the lines of the rectangle (to round-off); the elements fill the rectangle less the hole's
polygon (area to round-off); the wall's edges have the wall's element size and the far
elements mesh.size; Triangle keeps its minimum angle; and the same arguments give the same
mesh.
"""

import math

import numpy as np

from fragdem.mesh import element_areas, element_edge_lengths, mesh_quality, plate_mesh
from tests.conftest import load_model

WIDTH, HEIGHT, SIZE, CENTRE, RADIUS = 2.0, 1.5, 0.1, (0.8, 0.7), 0.2


def _hole_edges(mesh):
    """(k, 2) node pairs of the boundary edges with both ends in the group "hole"."""
    from fragdem.conditions import outer_edges

    element, edge = outer_edges(mesh.triangles)
    a, b = mesh.triangles[element, edge], mesh.triangles[element, (edge + 1) % 3]
    member = np.zeros(mesh.n_nodes, bool)
    member[mesh.groups["hole"]] = True
    on = member[a] & member[b]
    return np.column_stack([a[on], b[on]])


def test_the_plate_has_its_groups_on_the_rectangle_and_the_circle():
    mesh = plate_mesh(WIDTH, HEIGHT, SIZE, CENTRE, RADIUS, hole_size=0.02, growth=0.25)
    x, y = mesh.nodes.T
    hole = mesh.groups["hole"]
    assert np.allclose(np.hypot(x[hole] - CENTRE[0], y[hole] - CENTRE[1]), RADIUS, rtol=0, atol=1e-13)
    assert np.allclose(y[mesh.groups["base"]], 0.0, atol=1e-15)
    assert np.allclose(y[mesh.groups["top"]], HEIGHT, atol=1e-15)
    assert np.allclose(x[mesh.groups["left"]], 0.0, atol=1e-15)
    assert np.allclose(x[mesh.groups["right"]], WIDTH, atol=1e-15)
    # no node inside the hole, every element counter-clockwise
    assert np.all(np.hypot(x - CENTRE[0], y - CENTRE[1]) >= RADIUS * (1 - 1e-12))
    assert np.all(element_areas(mesh.nodes, mesh.triangles) > 0)
    # the area: the rectangle less the hole's polygon (n sides on the circle)
    n = round(2 * math.pi * RADIUS / 0.02)
    assert hole.size == n == _hole_edges(mesh).shape[0]
    polygon = 0.5 * n * RADIUS ** 2 * math.sin(2 * math.pi / n)
    assert math.isclose(element_areas(mesh.nodes, mesh.triangles).sum(), WIDTH * HEIGHT - polygon, rel_tol=1e-13)


def test_the_mesh_is_graded_from_the_wall_and_keeps_its_angles():
    """Wall edges 2 pi a / n = 0.0200 m (0.02 asked); elements beyond the grading distance
    (size - hole_size) / growth = 0.32 m no longer than 1.5 x mesh.size (Triangle's area bound
    allows edges up to about that); elements at the wall far smaller; min angle 30 deg."""
    mesh = plate_mesh(WIDTH, HEIGHT, SIZE, CENTRE, RADIUS, hole_size=0.02, growth=0.25)
    a, b = _hole_edges(mesh).T
    wall = np.linalg.norm(mesh.nodes[a] - mesh.nodes[b], axis=1)
    assert np.allclose(wall, 2 * RADIUS * math.sin(math.pi / wall.size), rtol=1e-12)
    assert abs(wall.mean() - 0.02) < 0.001
    centroid = mesh.nodes[mesh.triangles].mean(axis=1)
    distance = np.hypot(centroid[:, 0] - CENTRE[0], centroid[:, 1] - CENTRE[1]) - RADIUS
    longest = element_edge_lengths(mesh.nodes, mesh.triangles).max(axis=1)
    assert longest[distance > 0.4].max() < 1.5 * SIZE
    assert longest[distance < 0.03].max() < 0.05
    assert mesh_quality(mesh).min_angle_deg >= 30.0 - 1e-9
    uniform = plate_mesh(WIDTH, HEIGHT, SIZE, CENTRE, RADIUS)
    assert mesh.n_elements > 1.5 * uniform.n_elements     # 1829 against 1060


def test_the_plate_mesh_is_deterministic():
    first = plate_mesh(WIDTH, HEIGHT, SIZE, CENTRE, RADIUS, hole_size=0.03)
    second = plate_mesh(WIDTH, HEIGHT, SIZE, CENTRE, RADIUS, hole_size=0.03)
    assert np.array_equal(first.nodes, second.nodes)
    assert np.array_equal(first.triangles, second.triangles)


PLATE = """\
[geometry]
kind = "plate"
width = "2 m"
height = "2 m"
hole = { radius = "0.2 m", size = "0.04 m" }
[mesh]
kind = "unstructured"
size = "0.2 m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "1 GPa"
poissons_ratio = 0.25
[[boundary.condition]]
group = "hole"
normal = { pressure = "1 MPa" }
[solver]
end_time = "1 ms"
"""


def test_a_pressure_on_the_hole_of_a_plate_model_sums_to_zero(tmp_path):
    """The deck's plate: centred hole, free supports by default, and a uniform pressure on the
    hole whose nodal loads sum to zero (a closed polygon) and whose radial parts, pushing away
    from the hole, sum to p x perimeter x cos(pi / n) (each node's two edges are inclined by
    pi / n to its radius)."""
    from fragdem.conditions import condition_bundle

    deck, model = load_model(PLATE, tmp_path)
    assert (deck.boundary.base, deck.boundary.sides) == ("free", "free")
    assert np.all(model.dof_kind == 0)
    bundle = condition_bundle(model.conditions, model.triangles, np.arange(model.n_nodes), model.dof_kind)
    hole = model.mesh.groups["hole"]
    assert np.array_equal(np.sort(bundle.load_node), np.sort(hole))
    assert np.allclose(bundle.load_force.sum(axis=0), 0.0, atol=1e-9)
    radial = model.reference_nodes[bundle.load_node] - 1.0
    radial /= np.linalg.norm(radial, axis=1)[:, None]
    outward = np.einsum("ij,ij->i", bundle.load_force, radial).sum()     # pushing into the body, away from the hole
    a, b = _hole_edges(model.mesh).T
    perimeter = np.linalg.norm(model.reference_nodes[a] - model.reference_nodes[b], axis=1).sum()
    assert math.isclose(outward, 1e6 * perimeter * math.cos(math.pi / hole.size), rel_tol=1e-12)
