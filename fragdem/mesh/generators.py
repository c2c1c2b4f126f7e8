"""Meshes of the rectangular layer [0, length] x [0, thickness] (the indentation specimen) and of
the disc of the Brazilian test.

Node numbering of the structured patterns: grid node (i, j), 0 <= i <= nx, 0 <= j <= ny, has id
``j * (nx + 1) + i`` (x varies fastest); the "crossed" pattern appends one centre node per cell,
cell (i, j) -> ``(nx + 1) * (ny + 1) + j * nx + i``. Elements are listed cell by cell in the same
order. Everything is built with array arithmetic (no per-element Python loop), so a 300k-element
mesh takes a fraction of a second.
"""

from __future__ import annotations

import math

import numpy as np
import triangle

from .core import Mesh
from .errors import MeshError
from .groups import bounding_box_groups

PATTERNS = ("right", "crossed", "unstructured")

#: Triangle's Ruppert refinement is only guaranteed to terminate up to about 34 degrees.
MAX_MIN_ANGLE_DEG = 34.0

#: Segment markers of the layer sides in the triangle input (0 is triangle's "unmarked").
_SIDE_MARKERS = {"base": 1, "right": 2, "top": 3, "left": 4}


def layer_mesh(
    length: float,
    thickness: float,
    size: float,
    pattern: str,
    min_angle_deg: float = 30.0,
) -> Mesh:
    """Triangulate the layer [0, length] x [0, thickness] (m) with target edge length ``size`` (m).

    The structured patterns use nx = max(1, round(length / size)) by
    ny = max(1, round(thickness / size)) cells:

    * ``"right"``: each cell is cut into two right triangles (2 nx ny elements). The diagonal
      alternates in a checkerboard (cells with i + j even run lower-left to upper-right, the
      others lower-right to upper-left), so the mesh has no preferred diagonal: a single
      diagonal direction would make the layer stiffer in one shear sense and bias the crack
      paths, which can only run along element edges.
    * ``"crossed"`` ("union-jack"): each cell gets a centre node and four triangles
      (4 nx ny elements, (nx + 1)(ny + 1) + nx ny nodes). Edges in four directions (0, 45, 90,
      135 degrees) keep the misfit between ideal and available crack planes small.
    * ``"unstructured"``: quality Delaunay triangulation by the ``triangle`` library, no angle
      below ``min_angle_deg`` and no area above sqrt(3)/4 size^2 (an equilateral triangle of
      edge ``size``); the sides are pre-divided into segments of length about ``size``. Triangle
      is deterministic, so the same arguments always give the same mesh.

    ``min_angle_deg`` is only used by "unstructured" and must lie in (0, 34]. Raises
    ``MeshError`` for invalid arguments.
    """
    errors = [
        f"{name} must be a finite number > 0, got {value!r}"
        for name, value in (("length", length), ("thickness", thickness), ("size", size))
        if not _positive(value)
    ]
    if pattern not in PATTERNS:
        errors.append(f"unknown mesh pattern {pattern!r}; expected one of {', '.join(PATTERNS)}")
    if pattern == "unstructured" and not (
        _positive(min_angle_deg) and min_angle_deg <= MAX_MIN_ANGLE_DEG
    ):
        errors.append(
            f"min_angle_deg must be in (0, {MAX_MIN_ANGLE_DEG:g}] degrees, got {min_angle_deg!r}"
        )
    if errors:
        raise MeshError(errors)

    nx = max(1, round(length / size))
    ny = max(1, round(thickness / size))
    if pattern == "right":
        return _right_mesh(length, thickness, nx, ny)
    if pattern == "crossed":
        return _crossed_mesh(length, thickness, nx, ny)
    return _unstructured_mesh(length, thickness, size, nx, ny, min_angle_deg)


def _positive(value) -> bool:
    try:
        return math.isfinite(value) and value > 0
    except TypeError:
        return False


def _grid(length: float, thickness: float, nx: int, ny: int):
    """Grid nodes ((nx+1)(ny+1), 2) and the four corner ids of every cell, each (ny, nx)."""
    # linspace puts the last node exactly on x = length and y = thickness, so the side groups
    # can be found by exact comparison and the total area is exact to round-off.
    x, y = np.meshgrid(np.linspace(0.0, length, nx + 1), np.linspace(0.0, thickness, ny + 1))
    nodes = np.column_stack([x.ravel(), y.ravel()])
    ids = np.arange((nx + 1) * (ny + 1), dtype=np.int64).reshape(ny + 1, nx + 1)
    lower_left, lower_right = ids[:-1, :-1], ids[:-1, 1:]
    upper_right, upper_left = ids[1:, 1:], ids[1:, :-1]
    return nodes, lower_left, lower_right, upper_right, upper_left


def _right_mesh(length: float, thickness: float, nx: int, ny: int) -> Mesh:
    nodes, a, b, c, d = _grid(length, thickness, nx, ny)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    rising = ((i + j) % 2 == 0)[..., None]  # diagonal a-c; otherwise b-d
    # Two counter-clockwise triangles per cell: (a, b, c) + (a, c, d) or (a, b, d) + (b, c, d).
    first = np.where(rising, np.stack([a, b, c], -1), np.stack([a, b, d], -1))
    second = np.where(rising, np.stack([a, c, d], -1), np.stack([b, c, d], -1))
    triangles = np.stack([first, second], axis=2).reshape(-1, 3)
    return Mesh(nodes, triangles, bounding_box_groups(nodes))


def _crossed_mesh(length: float, thickness: float, nx: int, ny: int) -> Mesh:
    grid_nodes, a, b, c, d = _grid(length, thickness, nx, ny)
    hx, hy = length / nx, thickness / ny
    cx, cy = np.meshgrid((np.arange(nx) + 0.5) * hx, (np.arange(ny) + 0.5) * hy)
    nodes = np.vstack([grid_nodes, np.column_stack([cx.ravel(), cy.ravel()])])
    e = grid_nodes.shape[0] + np.arange(nx * ny, dtype=np.int64).reshape(ny, nx)
    # Four counter-clockwise triangles per cell, one on each side, all sharing the centre e.
    triangles = np.stack(
        [np.stack(corners, -1) for corners in ((a, b, e), (b, c, e), (c, d, e), (d, a, e))],
        axis=2,
    ).reshape(-1, 3)
    return Mesh(nodes, triangles, bounding_box_groups(nodes))


def _unstructured_mesh(
    length: float, thickness: float, size: float, nx: int, ny: int, min_angle_deg: float
) -> Mesh:
    # Boundary points at about `size` spacing so the boundary edges match the interior size
    # (otherwise only the area bound refines them and they come out coarse).
    xs = np.linspace(0.0, length, nx + 1)
    ys = np.linspace(0.0, thickness, ny + 1)
    loop = np.vstack(
        [
            np.column_stack([xs[:-1], np.zeros(nx)]),  # base, left to right
            np.column_stack([np.full(ny, length), ys[:-1]]),  # right side, upwards
            np.column_stack([xs[:0:-1], np.full(nx, thickness)]),  # top, right to left
            np.column_stack([np.zeros(ny), ys[:0:-1]]),  # left side, downwards
        ]
    )
    k = loop.shape[0]
    segments = np.column_stack([np.arange(k), (np.arange(k) + 1) % k])
    markers = np.repeat(
        [_SIDE_MARKERS[side] for side in ("base", "right", "top", "left")], [nx, ny, nx, ny]
    )
    nodes, triangles, out_segments, out_markers = _quality_triangulation(
        loop, segments, markers, size, min_angle_deg
    )
    # Triangle splits the marked segments and passes each marker on to the pieces, so a side
    # group is the node set of its segments; corners end up in both adjacent sides.
    groups = {
        name: np.unique(out_segments[out_markers == marker])
        for name, marker in _SIDE_MARKERS.items()
    }
    return Mesh(nodes, triangles, groups)


def _quality_triangulation(
    vertices: np.ndarray, segments: np.ndarray, markers: np.ndarray, size: float, min_angle_deg: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Quality Delaunay triangulation of the polygon (vertices (k, 2) in m, segments (k, 2) ids,
    markers (k,) int) by ``triangle``: no angle below ``min_angle_deg``, no area above
    sqrt(3)/4 size^2 (an equilateral triangle of edge ``size``).

    Returns nodes (n, 2) float64 [m], triangles (m, 3) int64 (counter-clockwise), and the
    boundary segments after refinement, (s, 2) int64 node ids, with their markers (s,).
    """
    max_area = math.sqrt(3.0) / 4.0 * size**2
    # Triangle's option parser reads plain decimals only (no exponent): format positionally.
    area = np.format_float_positional(max_area, trim="-")
    angle = np.format_float_positional(min_angle_deg, trim="-")
    result = triangle.triangulate(
        {"vertices": vertices, "segments": segments, "segment_markers": markers[:, None]},
        f"pq{angle}a{area}",
    )
    return (
        np.ascontiguousarray(result["vertices"], dtype=np.float64),
        np.asarray(result["triangles"], dtype=np.int64),
        np.asarray(result["segments"], dtype=np.int64),
        np.asarray(result["segment_markers"]).ravel(),
    )


#: Segment marker of the circle of a disc in the triangle input.
_CIRCLE_MARKER = 1


def disc_mesh(
    diameter: float,
    size: float,
    min_angle_deg: float = 30.0,
    arc_half_angle: float = 0.0,
) -> Mesh:
    """Quality Delaunay triangulation of the disc of ``diameter`` (m) centred at (D/2, D/2).

    The disc occupies the square [0, D] x [0, D], as the layer occupies [0, length] x
    [0, thickness], so coordinates stay positive and "mid-span" is the vertical diameter.
    Its boundary is the inscribed polygon of the circle, with vertices on the circle about
    ``size`` apart; the interior is meshed by ``triangle`` as for the unstructured layer (no
    angle below ``min_angle_deg``, no area above sqrt(3)/4 size^2). Deterministic.

    ``arc_half_angle`` (rad, 0 <= a < pi/2): when positive, the polygon has vertices at
    +-a from the top and bottom of the vertical diameter, so loading arcs of half-angle a
    (the jaws of a Brazilian test) end exactly on nodes; each of the four arcs between these
    points is divided evenly, so the boundary is symmetric about the vertical diameter.
    Otherwise the vertices are evenly spaced from the top of the disc.

    Groups: "boundary" (every node on the polygon, including any vertex ``triangle`` adds to
    a boundary segment) and the bounding-box sides "base", "left", "right", "top" that every
    ``Mesh`` has (here the few nodes at the extreme points of the circle). Raises
    ``MeshError`` for invalid arguments.
    """
    errors = [
        f"{name} must be a finite number > 0, got {value!r}"
        for name, value in (("diameter", diameter), ("size", size))
        if not _positive(value)
    ]
    if not (_positive(min_angle_deg) and min_angle_deg <= MAX_MIN_ANGLE_DEG):
        errors.append(
            f"min_angle_deg must be in (0, {MAX_MIN_ANGLE_DEG:g}] degrees, got {min_angle_deg!r}"
        )
    if not (isinstance(arc_half_angle, (int, float)) and 0.0 <= arc_half_angle < 0.5 * math.pi):
        errors.append(f"arc_half_angle must be in [0, pi/2) rad, got {arc_half_angle!r}")
    if errors:
        raise MeshError(errors)
    if _positive(diameter) and _positive(size) and math.pi * diameter / size < 8:
        raise MeshError(
            f"size {size!r} m is too coarse for a disc of diameter {diameter!r} m: the circle "
            "needs at least 8 segments (size <= pi D / 8)"
        )

    radius = 0.5 * diameter
    angles = _circle_vertex_angles(radius, size, arc_half_angle)
    loop = radius * np.column_stack([np.cos(angles), np.sin(angles)]) + radius
    k = loop.shape[0]
    segments = np.column_stack([np.arange(k), (np.arange(k) + 1) % k])
    markers = np.full(k, _CIRCLE_MARKER)
    nodes, triangles, out_segments, out_markers = _quality_triangulation(
        loop, segments, markers, size, min_angle_deg
    )
    groups = bounding_box_groups(nodes)
    groups["boundary"] = np.unique(out_segments[out_markers == _CIRCLE_MARKER])
    return Mesh(nodes, triangles, groups)


def _circle_vertex_angles(radius: float, size: float, arc_half_angle: float) -> np.ndarray:
    """Polar angles (rad, counter-clockwise from +x, starting at the top) of the polygon vertices.

    With a loading arc, the circle is cut at pi/2 +- a and 3 pi/2 +- a and each of the four
    arcs gets max(1, round(arc length / size)) equal segments; the top arc and the two sides
    mirror each other about the vertical diameter.
    """
    top = 0.5 * math.pi
    if arc_half_angle <= 0.0:
        count = round(2.0 * math.pi * radius / size)
        return top + 2.0 * math.pi * np.arange(count) / count
    a = arc_half_angle
    # (start angle, span) of the top arc, the left side, the bottom arc and the right side
    pieces = ((top - a, 2 * a), (top + a, math.pi - 2 * a), (3 * top - a, 2 * a), (3 * top + a, math.pi - 2 * a))
    angles = []
    for start, span in pieces:
        count = max(1, round(radius * span / size))
        angles.append(start + span * np.arange(count) / count)
    return np.concatenate(angles)
