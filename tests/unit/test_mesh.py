"""Unit tests of fragdem.mesh: Mesh validation, layer generators, import, quality, boundary."""

from __future__ import annotations

import pickle
import textwrap

import meshio
import numpy as np
import pytest

from fragdem.mesh import (
    Mesh,
    MeshError,
    MeshQuality,
    boundary_edges,
    disc_mesh,
    element_altitudes,
    element_areas,
    layer_mesh,
    mesh_quality,
    read_mesh,
    unique_edges,
)

LENGTH, THICKNESS, SIZE = 2.0, 0.5, 0.1
NX, NY = 20, 5  # round(LENGTH / SIZE), round(THICKNESS / SIZE)
PATTERNS = ("right", "crossed", "unstructured")

UNIT_SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
UNIT_SQUARE_TRIANGLES = np.array([[0, 1, 2], [0, 2, 3]])


@pytest.fixture(scope="module", params=PATTERNS)
def layer(request) -> Mesh:
    return layer_mesh(LENGTH, THICKNESS, SIZE, request.param)


# --- Mesh type ---------------------------------------------------------------------------------


def test_mesh_fixes_dtypes_and_is_read_only():
    mesh = Mesh(UNIT_SQUARE.astype(np.float32), UNIT_SQUARE_TRIANGLES.astype(np.int32))
    assert mesh.nodes.dtype == np.float64 and mesh.nodes.flags.c_contiguous
    assert mesh.triangles.dtype == np.int64
    assert all(ids.dtype == np.int64 for ids in mesh.groups.values())
    with pytest.raises(ValueError):
        mesh.nodes[0, 0] = 5.0
    with pytest.raises(ValueError):
        mesh.triangles[0, 0] = 1
    with pytest.raises(ValueError):
        mesh.groups["base"][0] = 3
    with pytest.raises(TypeError):
        mesh.groups["base"] = np.array([0])
    with pytest.raises(AttributeError):
        mesh.nodes = UNIT_SQUARE


def test_mesh_copies_its_inputs():
    nodes = UNIT_SQUARE.copy()
    mesh = Mesh(nodes, UNIT_SQUARE_TRIANGLES)
    nodes[0] = 99.0
    assert mesh.nodes[0, 0] == 0.0


def test_mesh_default_groups_come_from_bounding_box():
    mesh = Mesh(UNIT_SQUARE, UNIT_SQUARE_TRIANGLES)
    assert {k: v.tolist() for k, v in mesh.groups.items()} == {
        "base": [0, 1],
        "left": [0, 3],
        "right": [1, 2],
        "top": [2, 3],
    }


def test_mesh_given_groups_are_completed_sorted_and_unique():
    mesh = Mesh(UNIT_SQUARE, UNIT_SQUARE_TRIANGLES, {"base": [1, 0, 1], "notch": [2]})
    assert mesh.groups["base"].tolist() == [0, 1]
    assert mesh.groups["notch"].tolist() == [2]
    for name in ("left", "right", "top"):
        assert mesh.groups[name].size == 0


def test_mesh_pickles():
    mesh = layer_mesh(1.0, 0.5, 0.25, "crossed")
    clone = pickle.loads(pickle.dumps(mesh))
    np.testing.assert_array_equal(clone.nodes, mesh.nodes)
    np.testing.assert_array_equal(clone.triangles, mesh.triangles)
    assert clone.groups.keys() == mesh.groups.keys()
    assert not clone.nodes.flags.writeable


def test_clockwise_triangle_is_rejected_with_its_id():
    triangles = np.array([[0, 1, 2], [0, 3, 2]])  # element 1 is clockwise
    with pytest.raises(MeshError) as info:
        Mesh(UNIT_SQUARE, triangles)
    assert len(info.value.errors) == 1
    message = info.value.errors[0]
    assert "clockwise" in message and "elements 1" in message


def test_degenerate_triangle_is_rejected_with_its_id():
    nodes = np.vstack([UNIT_SQUARE, [[2.0, 2.0]]])  # node 4 is collinear with nodes 0 and 2
    triangles = np.array([[0, 1, 2], [0, 2, 3], [0, 2, 4]])
    with pytest.raises(MeshError) as info:
        Mesh(nodes, triangles)
    assert any("degenerate" in e and "elements 2" in e for e in info.value.errors)


@pytest.mark.parametrize(
    ("nodes", "triangles", "expected"),
    [
        (UNIT_SQUARE, [[0, 1, 2], [0, 2, 7]], "outside [0, 3] in elements 1"),
        (UNIT_SQUARE, [[0, 1, 2], [0, 2, 3], [2, 0, 1]], "duplicate elements"),
        (np.vstack([UNIT_SQUARE, [[5.0, 5.0]]]), UNIT_SQUARE_TRIANGLES, "used by no element: 4"),
        (
            [[0, 0], [1, 0], [np.nan, 1], [0, 1]],
            UNIT_SQUARE_TRIANGLES,
            "non-finite coordinates at nodes 2",
        ),
        (UNIT_SQUARE, [[0, 1, 1], [0, 1, 2], [0, 2, 3]], "degenerate (zero-area) elements 0"),
        (UNIT_SQUARE, [[0.0, 1.0, 2.0]], "integer node ids"),
        (UNIT_SQUARE[:, :1], UNIT_SQUARE_TRIANGLES, "shape (n, 2)"),
        (UNIT_SQUARE, np.empty((0, 3), np.int64), "at least one triangle"),
    ],
)
def test_invalid_meshes_are_rejected(nodes, triangles, expected):
    with pytest.raises(MeshError) as info:
        Mesh(np.asarray(nodes, dtype=float), np.asarray(triangles))
    assert any(expected in e for e in info.value.errors), info.value.errors


def test_error_lists_first_ids_and_count():
    mesh = layer_mesh(1.0, 1.0, 0.1, "right")
    flipped = mesh.triangles[:, [0, 2, 1]]
    with pytest.raises(MeshError) as info:
        Mesh(mesh.nodes, flipped)
    assert "0, 1, 2, 3, 4, 5, 6, 7, ... (200 in total)" in str(info.value)


def test_all_problems_are_reported_together():
    nodes = np.vstack([UNIT_SQUARE, [[5.0, 5.0]]])
    with pytest.raises(MeshError) as info:
        Mesh(nodes, np.array([[0, 1, 2], [0, 3, 2]]), {"base": [9]})
    text = " | ".join(info.value.errors)
    assert "clockwise" in text and "used by no element" in text and "group 'base'" in text


# --- layer generators --------------------------------------------------------------------------


def test_right_pattern_counts():
    mesh = layer_mesh(LENGTH, THICKNESS, SIZE, "right")
    assert mesh.n_elements == 2 * NX * NY
    assert mesh.n_nodes == (NX + 1) * (NY + 1)


def test_crossed_pattern_counts():
    mesh = layer_mesh(LENGTH, THICKNESS, SIZE, "crossed")
    assert mesh.n_elements == 4 * NX * NY
    assert mesh.n_nodes == (NX + 1) * (NY + 1) + NX * NY


def test_at_least_one_cell_each_way():
    mesh = layer_mesh(1.0, 0.01, 0.5, "crossed")  # thickness / size rounds to 0
    assert mesh.n_elements == 4 * 2 * 1


def test_layer_area_and_orientation(layer):
    areas = element_areas(layer.nodes, layer.triangles)
    assert (areas > 0).all()
    assert abs(areas.sum() - LENGTH * THICKNESS) <= 1e-12 * LENGTH * THICKNESS


def test_layer_bounds(layer):
    assert layer.bounds == (0.0, 0.0, LENGTH, THICKNESS)


def test_layer_groups(layer):
    x, y = layer.nodes[:, 0], layer.nodes[:, 1]
    expected = {
        "base": np.flatnonzero(y == 0.0),
        "left": np.flatnonzero(x == 0.0),
        "right": np.flatnonzero(x == LENGTH),
        "top": np.flatnonzero(y == THICKNESS),
    }
    for name, ids in expected.items():
        np.testing.assert_array_equal(layer.groups[name], ids, err_msg=name)
    # Every corner is in both of its sides.
    corners = {(0.0, 0.0): ("base", "left"), (LENGTH, 0.0): ("base", "right"),
               (LENGTH, THICKNESS): ("top", "right"), (0.0, THICKNESS): ("top", "left")}
    for (cx, cy), sides in corners.items():
        corner = np.flatnonzero((x == cx) & (y == cy))
        assert corner.size == 1
        assert all(corner[0] in layer.groups[side] for side in sides)


@pytest.mark.parametrize("pattern", ["right", "crossed"])
def test_structured_group_counts(pattern):
    mesh = layer_mesh(LENGTH, THICKNESS, SIZE, pattern)
    assert mesh.groups["base"].size == mesh.groups["top"].size == NX + 1
    assert mesh.groups["left"].size == mesh.groups["right"].size == NY + 1


def test_right_pattern_alternates_diagonals():
    mesh = layer_mesh(1.0, 1.0, 0.25, "right")  # 4 x 4 cells
    edges, _ = unique_edges(mesh.triangles)
    d = mesh.nodes[edges[:, 1]] - mesh.nodes[edges[:, 0]]
    diagonal = (np.abs(d[:, 0]) > 1e-12) & (np.abs(d[:, 1]) > 1e-12)
    rising = np.sign(d[diagonal, 0]) == np.sign(d[diagonal, 1])
    assert diagonal.sum() == 16
    assert rising.sum() == 8  # half the cells each way: no global bias


def test_right_pattern_quality():
    q = mesh_quality(layer_mesh(LENGTH, THICKNESS, SIZE, "right"))
    h = SIZE
    assert q.min_angle_deg == pytest.approx(45.0)
    assert q.max_angle_deg == pytest.approx(90.0)
    assert q.min_altitude == pytest.approx(h / np.sqrt(2.0))
    assert q.max_edge == pytest.approx(h * np.sqrt(2.0))
    assert (q.n_nodes, q.n_elements) == ((NX + 1) * (NY + 1), 2 * NX * NY)


def test_crossed_pattern_quality():
    q = mesh_quality(layer_mesh(LENGTH, THICKNESS, SIZE, "crossed"))
    h = SIZE
    assert isinstance(q, MeshQuality)
    assert q.min_angle_deg == pytest.approx(45.0)
    assert q.max_angle_deg == pytest.approx(90.0)
    assert q.min_altitude == pytest.approx(h / 2.0)
    assert q.max_edge == pytest.approx(h)
    n_axis = NX * (NY + 1) + NY * (NX + 1)  # grid edges, length h
    n_half_diagonals = 4 * NX * NY  # centre to corner, length h / sqrt(2)
    expected_mean = (n_axis * h + n_half_diagonals * h / np.sqrt(2.0)) / (n_axis + n_half_diagonals)
    assert q.mean_edge == pytest.approx(expected_mean)


def test_unstructured_quality_and_size():
    mesh = layer_mesh(LENGTH, THICKNESS, SIZE, "unstructured")
    q = mesh_quality(mesh)
    assert q.min_angle_deg >= 30.0 - 1e-9
    max_area = np.sqrt(3.0) / 4.0 * SIZE**2
    assert element_areas(mesh.nodes, mesh.triangles).max() <= max_area * (1 + 1e-9)


def test_unstructured_min_angle_argument():
    mesh = layer_mesh(LENGTH, THICKNESS, SIZE, "unstructured", min_angle_deg=20.0)
    assert mesh_quality(mesh).min_angle_deg >= 20.0 - 1e-9


def test_unstructured_is_deterministic():
    a = layer_mesh(LENGTH, THICKNESS, SIZE, "unstructured")
    b = layer_mesh(LENGTH, THICKNESS, SIZE, "unstructured")
    np.testing.assert_array_equal(a.nodes, b.nodes)
    np.testing.assert_array_equal(a.triangles, b.triangles)


def test_large_crossed_mesh_builds():
    mesh = layer_mesh(3.0, 1.0, 1.0 / 160, "crossed")
    assert mesh.n_elements == 4 * 480 * 160 >= 300_000


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        ((1.0, 1.0, 0.1, "hexagonal"), "unknown mesh pattern"),
        ((1.0, 1.0, -0.1, "right"), "size must be"),
        ((float("nan"), 1.0, 0.1, "right"), "length must be"),
        ((1.0, 1.0, 0.1, "unstructured", 40.0), "min_angle_deg"),
    ],
)
def test_layer_mesh_rejects_bad_arguments(args, expected):
    with pytest.raises(MeshError, match=expected):
        layer_mesh(*args)


# --- disc --------------------------------------------------------------------------------------

DIAMETER, DISC_SIZE = 1.0, 0.05
JAW_HALF_ANGLE = np.arcsin(0.1 / DIAMETER)  # a jaw of chord 0.1 m


@pytest.fixture(scope="module")
def disc() -> Mesh:
    return disc_mesh(DIAMETER, DISC_SIZE, arc_half_angle=JAW_HALF_ANGLE)


def test_disc_quality_size_and_area(disc):
    q = mesh_quality(disc)
    assert q.min_angle_deg >= 30.0 - 1e-9
    assert element_areas(disc.nodes, disc.triangles).max() <= np.sqrt(3.0) / 4.0 * DISC_SIZE**2 * (1 + 1e-9)
    # the inscribed polygon of ~63 segments: area short of pi R^2 by about (2 pi^2 / 3) / N^2
    area = element_areas(disc.nodes, disc.triangles).sum()
    assert area == pytest.approx(np.pi / 4 * DIAMETER**2, rel=2e-3) and area < np.pi / 4 * DIAMETER**2


def test_disc_boundary_is_on_the_circle_and_the_boundary_group(disc):
    edges = boundary_edges(disc.triangles)
    np.testing.assert_array_equal(np.unique(edges), disc.groups["boundary"])
    radius = np.hypot(*(disc.nodes[disc.groups["boundary"]] - DIAMETER / 2).T)
    # vertices on the circle; points triangle adds on a segment lie at most its sagitta inside
    assert np.all(radius <= DIAMETER / 2 + 1e-12)
    assert np.all(radius >= DIAMETER / 2 - DISC_SIZE**2 / (4 * DIAMETER))
    assert disc.bounds == pytest.approx((0.0, 0.0, DIAMETER, DIAMETER), abs=DISC_SIZE**2 / DIAMETER)
    # counter-clockwise outer loop (positive shoelace area), as for the layer
    p, q = disc.nodes[edges[:, 0]], disc.nodes[edges[:, 1]]
    assert 0.5 * np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]) > 0


def test_disc_jaw_arcs_end_on_nodes_symmetrically(disc):
    """Vertices at +-a from the top and bottom of the vertical diameter, so a jaw of chord
    2 R sin(a) holds exactly its arc; the polygon is symmetric about the vertical diameter."""
    boundary = disc.nodes[disc.groups["boundary"]] - DIAMETER / 2
    for y_sign in (1.0, -1.0):
        for x_sign in (1.0, -1.0):
            end = DIAMETER / 2 * np.array([x_sign * np.sin(JAW_HALF_ANGLE), y_sign * np.cos(JAW_HALF_ANGLE)])
            assert np.min(np.linalg.norm(boundary - end, axis=1)) < 1e-12
    mirrored = boundary * np.array([-1.0, 1.0])
    distance = np.linalg.norm(mirrored[:, None, :] - boundary[None, :, :], axis=2).min(axis=1)
    on_circle = np.abs(np.hypot(*boundary.T) - DIAMETER / 2) < 1e-12   # the polygon's own vertices
    assert distance[on_circle].max() < 1e-12


def test_disc_is_deterministic():
    a = disc_mesh(DIAMETER, DISC_SIZE)
    b = disc_mesh(DIAMETER, DISC_SIZE)
    np.testing.assert_array_equal(a.nodes, b.nodes)
    np.testing.assert_array_equal(a.triangles, b.triangles)


@pytest.mark.parametrize(
    ("args", "kwargs", "expected"),
    [
        ((-1.0, 0.1), {}, "diameter must be"),
        ((1.0, float("inf")), {}, "size must be"),
        ((1.0, 0.1), {"min_angle_deg": 40.0}, "min_angle_deg"),
        ((1.0, 0.1), {"arc_half_angle": 2.0}, "arc_half_angle must be in"),
        ((1.0, 0.5), {}, "needs at least 8 segments"),
    ],
)
def test_disc_mesh_rejects_bad_arguments(args, kwargs, expected):
    with pytest.raises(MeshError, match=expected):
        disc_mesh(*args, **kwargs)


# --- geometry helpers --------------------------------------------------------------------------


def test_element_altitudes_of_right_triangle():
    nodes = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]])
    assert element_altitudes(nodes, np.array([[0, 1, 2]])) == pytest.approx([12.0 / 5.0])


@pytest.mark.parametrize("pattern", PATTERNS)
def test_boundary_edges_form_closed_ccw_loop(pattern):
    mesh = layer_mesh(LENGTH, THICKNESS, SIZE, pattern)
    edges = boundary_edges(mesh.triangles)
    assert edges.dtype == np.int64 and edges.shape[1] == 2
    # Each boundary node starts exactly one edge and ends exactly one edge ...
    assert np.array_equal(np.sort(edges[:, 0]), np.sort(edges[:, 1]))
    assert np.unique(edges[:, 0]).size == len(edges)
    # ... and following the edges from any node visits all of them before coming back.
    successor = dict(edges.tolist())
    node, steps = int(edges[0, 0]), 0
    while True:
        node, steps = successor[node], steps + 1
        if node == edges[0, 0]:
            break
        assert steps < len(edges)
    assert steps == len(edges)
    p, q = mesh.nodes[edges[:, 0]], mesh.nodes[edges[:, 1]]
    assert np.linalg.norm(q - p, axis=1).sum() == pytest.approx(2 * (LENGTH + THICKNESS))
    # Body on the left: the outer loop is counter-clockwise (positive shoelace area).
    shoelace = 0.5 * np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1])
    assert shoelace == pytest.approx(LENGTH * THICKNESS)


def test_unique_edges_maps_elements_to_edges():
    mesh = layer_mesh(1.0, 1.0, 0.5, "crossed")
    edges, element_edges = unique_edges(mesh.triangles)
    assert element_edges.shape == mesh.triangles.shape
    local = np.sort(np.stack([mesh.triangles, np.roll(mesh.triangles, -1, axis=1)], 2), axis=2)
    np.testing.assert_array_equal(edges[element_edges], local)
    # Euler: V - E + F = 1 for a disc.
    assert mesh.n_nodes - len(edges) + mesh.n_elements == 1


# --- read_mesh ---------------------------------------------------------------------------------

GMSH22 = """\
$MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
4
1 1 "base"
1 2 "sides"
1 3 "top"
2 4 "layer"
$EndPhysicalNames
$Nodes
7
1 0 0 0
2 1 0 0
3 2 0 0
4 0 1 0
5 1 1 0
6 2 1 0
7 5 5 0
$EndNodes
$Elements
11
1 15 2 0 7 7
2 1 2 1 1 1 2
3 1 2 1 1 2 3
4 1 2 2 2 1 4
5 1 2 2 3 3 6
6 1 2 3 4 4 5
7 1 2 3 4 5 6
8 2 2 4 1 1 2 5
9 2 2 4 1 1 5 4
10 2 2 4 1 2 3 6
11 2 2 4 1 2 5 6
$EndElements
"""

# Unit square, Gmsh 4.1: curves 1 (base, physical "Base"), 2 (top), 3 (left); no right group.
GMSH41 = """\
$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
4
1 1 "Base"
1 2 "top"
2 3 "layer"
1 4 "left"
$EndPhysicalNames
$Entities
0 3 1 0
1 0 0 0 1 0 0 1 1 0
2 0 1 0 1 1 0 1 2 0
3 0 0 0 0 1 0 1 4 0
1 0 0 0 1 1 0 1 3 0
$EndEntities
$Nodes
1 4 1 4
2 1 0 4
1
2
3
4
0 0 0
1 0 0
1 1 0
0 1 0
$EndNodes
$Elements
4 5 1 5
1 1 1 1
1 1 2
1 2 1 1
2 3 4
1 3 1 1
3 4 1
2 1 2 2
4 1 2 3
5 1 3 4
$EndElements
"""


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def _groups(mesh):
    return {name: ids.tolist() for name, ids in mesh.groups.items()}


def test_read_gmsh22_with_physical_groups(tmp_path):
    mesh = read_mesh(_write(tmp_path, "layer.msh", GMSH22))
    # Node 7 (used by no triangle) is dropped, the rest keep their file order.
    np.testing.assert_array_equal(
        mesh.nodes, [[0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1]]
    )
    assert mesh.n_elements == 4
    assert (element_areas(mesh.nodes, mesh.triangles) > 0).all()  # element 11 was clockwise
    groups = _groups(mesh)
    assert groups["base"] == [0, 1, 2]
    assert groups["top"] == [3, 4, 5]
    assert groups["left"] == [0, 3]  # "sides" split by the nearer side of the bounding box
    assert groups["right"] == [2, 5]
    assert groups["sides"] == [0, 2, 3, 5]
    assert "layer" not in groups  # surface groups are not node groups


def test_read_gmsh41_groups_and_box_fallback(tmp_path):
    mesh = read_mesh(_write(tmp_path, "square.msh", GMSH41))
    groups = _groups(mesh)
    assert groups["base"] == [0, 1]  # "Base" matched case-insensitively
    assert groups["top"] == [2, 3]
    assert groups["left"] == [0, 3]
    assert groups["right"] == [1, 2]  # not in the file: from the bounding box


def test_read_vtu_round_trip(tmp_path):
    original = layer_mesh(LENGTH, THICKNESS, SIZE, "crossed")
    points = np.column_stack([original.nodes, np.full(original.n_nodes, 0.25)])
    clockwise = original.triangles[:, [0, 2, 1]]
    path = tmp_path / "layer.vtu"
    meshio.write(path, meshio.Mesh(points, [("triangle", clockwise)]))
    mesh = read_mesh(path)
    np.testing.assert_array_equal(mesh.nodes, original.nodes)
    # Reoriented counter-clockwise: same vertex sets, positive areas.
    np.testing.assert_array_equal(np.sort(mesh.triangles, 1), np.sort(original.triangles, 1))
    assert (element_areas(mesh.nodes, mesh.triangles) > 0).all()
    for name in ("base", "left", "right", "top"):
        np.testing.assert_array_equal(mesh.groups[name], original.groups[name], err_msg=name)


def test_read_missing_file(tmp_path):
    with pytest.raises(MeshError, match="not found"):
        read_mesh(tmp_path / "nothing.msh")


def test_read_unreadable_files(tmp_path):
    with pytest.raises(MeshError, match="cannot read mesh file"):
        read_mesh(_write(tmp_path, "junk.msh", "this is not a mesh\n"))
    with pytest.raises(MeshError, match="cannot read mesh file"):
        read_mesh(_write(tmp_path, "mesh.unknown-format", "1 2 3\n"))


def test_read_file_without_triangles(tmp_path):
    path = tmp_path / "quads.vtu"
    points = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    meshio.write(path, meshio.Mesh(points, [("quad", [[0, 1, 2, 3]]), ("line", [[0, 1]])]))
    with pytest.raises(MeshError) as info:
        read_mesh(path)
    message = str(info.value)
    assert "no triangle cells" in message and "line, quad" in message


def test_read_degenerate_triangle_names_element(tmp_path):
    points = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 2, 0]], dtype=float)
    triangles = [[0, 1, 2], [0, 2, 3], [0, 2, 4]]
    path = tmp_path / "bad.vtu"
    meshio.write(path, meshio.Mesh(points, [("triangle", triangles)]))
    with pytest.raises(MeshError) as info:
        read_mesh(path)
    errors = info.value.errors
    assert any("degenerate" in e and "elements 2" in e and str(path) in e for e in errors)


def test_read_rejects_non_planar_mesh(tmp_path):
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 1]], dtype=float)
    path = tmp_path / "xz.vtu"
    meshio.write(path, meshio.Mesh(points, [("triangle", [[0, 1, 2]])]))
    with pytest.raises(MeshError, match="not plane"):
        read_mesh(path)


def test_read_gmsh41_with_untagged_curve_explains_meshio_limit(tmp_path):
    untagged = GMSH41.replace("3 0 0 0 0 1 0 1 4 0\n", "3 0 0 0 0 1 0 0 0\n")
    with pytest.raises(MeshError, match="physical group"):
        read_mesh(_write(tmp_path, "untagged.msh", untagged))
