"""The model builder's mesh: generated for the deck's geometry (a layer or block, a plate with a
hole, a disc) or read from its file, after checking that the element count is sensible; and
what the builder derives from it (element areas and shape gradients, the boundary's
tributary lengths, the bodies and the nodes where bodies meet at a vertex only)."""

from __future__ import annotations

import math

import numpy as np

from fragdem.contact.faces import boundary_nodes_and_tributary
from fragdem.disc import jaw_half_angle
from fragdem.mesh import (Mesh, MeshError, boundary_edges, disc_mesh, layer_mesh, plate_mesh, read_mesh,
                          unique_edges)

MAX_ELEMENTS = 20_000_000
"""A generated mesh may not have more elements than this (about 10 GB of state): a larger one
is almost always a unit slip in mesh.size or the geometry, refused before any memory is taken."""

EQUILATERAL = math.sqrt(3.0) / 4.0
"""Area of the equilateral triangle of unit edge."""


def hole_layout(geometry, size: float) -> tuple[tuple[float, float], float, float, float]:
    """(centre, radius, wall element size, growth) of a plate's hole, the defaults filled in."""
    hole = geometry.hole
    centre = tuple(hole.centre) if hole.centre is not None else (0.5 * geometry.width, 0.5 * geometry.height)
    return centre, hole.radius, hole.size if hole.size is not None else size, hole.growth


def _plate_elements(geometry, size: float) -> float:
    """About how many elements the graded plate mesh has: the integral of 1 / (equilateral area
    of h(d)) over the plate, h graded from the wall (fragdem.mesh.plate)."""
    _, radius, wall, growth = hole_layout(geometry, size)
    uniform = (geometry.width * geometry.height - math.pi * radius ** 2) / (EQUILATERAL * size ** 2)
    if wall >= size:
        return uniform
    d = np.linspace(0.0, (size - wall) / growth, 257)
    ring = 2.0 * math.pi * (radius + d)
    graded = ring / (EQUILATERAL * (wall + growth * d) ** 2) - ring / (EQUILATERAL * size ** 2)
    return uniform + float(np.sum(0.5 * (graded[1:] + graded[:-1]) * np.diff(d)))


def generated_elements(deck) -> float:
    """About how many elements mesh.size gives the geometry (checked before generating it)."""
    size = deck.mesh.size
    if deck.geometry.kind == "disc":
        return math.pi * deck.geometry.diameter ** 2 / 4.0 / (EQUILATERAL * size ** 2)
    if deck.geometry.kind == "plate":
        return _plate_elements(deck.geometry, size)
    per_cell = {"right": 2.0, "crossed": 4.0}.get(deck.mesh.kind, 2.0 / math.sqrt(3.0))
    along_x, along_y = deck.geometry.extent()
    return per_cell * max(1.0, along_x / size) * max(1.0, along_y / size)


def build_mesh(deck) -> tuple[Mesh, str]:
    """(mesh, description) of the deck's body; raises MeshError."""
    spec = deck.mesh
    if spec.kind == "file":
        return read_mesh(spec.file), f"file {spec.file}"
    geometry = deck.geometry
    expected = generated_elements(deck)
    if expected > MAX_ELEMENTS:
        keys = {"disc": ("diameter",), "block": ("width", "height"),
                "plate": ("width", "height")}.get(geometry.kind, ("length", "thickness"))
        dims = ", ".join(f"geometry.{key} = {getattr(geometry, key):g} m" for key in keys)
        if geometry.kind == "plate" and geometry.hole.size is not None:
            dims += f", geometry.hole.size = {geometry.hole.size:g} m"
        raise MeshError([f"size = {spec.size:g} m on {dims} gives about {expected:.3g} "
                         f"elements (more than {MAX_ELEMENTS:.0e}); check the units of mesh.size and of the "
                         f"geometry, or coarsen the mesh"])
    min_angle = math.degrees(spec.min_angle)
    if geometry.kind == "disc":
        diameter = geometry.diameter
        # the loaded arcs end on polygon vertices, so the jaws hold exactly the arc of the deck
        half_angle = jaw_half_angle(diameter, deck.indenter.width) if deck.indenter is not None else 0.0
        return (disc_mesh(diameter, spec.size, min_angle_deg=min_angle, arc_half_angle=half_angle),
                f"disc of diameter {diameter:g} m, unstructured, size {spec.size:g} m")
    along_x, along_y = geometry.extent()
    if geometry.kind == "plate":
        centre, radius, wall, growth = hole_layout(geometry, spec.size)
        grading = f", {wall:g} m at the hole growing by {growth:g} per m" if wall < spec.size else ""
        return (plate_mesh(along_x, along_y, spec.size, centre, radius, hole_size=wall, growth=growth,
                           min_angle_deg=min_angle),
                f"plate {along_x:g} m x {along_y:g} m with a hole of radius {radius:g} m at ({centre[0]:g}, "
                f"{centre[1]:g}) m, unstructured, size {spec.size:g} m{grading}")
    block = f"block {along_x:g} m x {along_y:g} m, " if geometry.kind == "block" else ""
    return (layer_mesh(along_x, along_y, spec.size, spec.kind, min_angle_deg=min_angle),
            f"{block}{spec.kind}, size {spec.size:g} m")


def shape_gradients(nodes: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Areas (m,) [m^2] and CST shape-function gradients (m, 3, 2) [1/m] of CCW triangles."""
    p = nodes[triangles]                                   # (m, 3, 2)
    x, y = p[..., 0], p[..., 1]
    two_area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    grad = np.empty(p.shape)
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        grad[:, a, 0] = (y[:, b] - y[:, c]) / two_area
        grad[:, a, 1] = (x[:, c] - x[:, b]) / two_area
    return 0.5 * two_area, grad


def outer_tributary_lengths(nodes: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Boundary nodes and half the summed lengths of their boundary edges [m] (for the
    indenter's contact time-step limit)."""
    edges = boundary_edges(triangles)
    lengths = np.linalg.norm(nodes[edges[:, 1]] - nodes[edges[:, 0]], axis=1)
    return boundary_nodes_and_tributary(edges, lengths, nodes.shape[0])


def body_labels(triangles: np.ndarray) -> np.ndarray:
    """Body (connected through shared edges, as fragments are) of each element, (m,) int64:
    min-label propagation with pointer jumping, numpy only."""
    _, element_edges = unique_edges(triangles)
    flat = element_edges.ravel()
    order = np.argsort(flat, kind="stable")
    sorted_edges = flat[order]
    shared = np.flatnonzero(sorted_edges[1:] == sorted_edges[:-1])
    first, second = order[shared] // 3, order[shared + 1] // 3     # element pairs across edges
    label = np.arange(triangles.shape[0])
    while True:
        smaller = np.minimum(label[first], label[second])
        updated = label.copy()
        np.minimum.at(updated, first, smaller)
        np.minimum.at(updated, second, smaller)
        updated = updated[updated]
        if np.array_equal(updated, label):
            return label
        label = updated


def vertex_only_joints(triangles: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Nodes shared by elements of different bodies (bodies touching at a single vertex)."""
    flat_nodes = triangles.ravel()
    flat_labels = np.repeat(labels, 3)
    n = int(flat_nodes.max()) + 1
    low = np.full(n, np.iinfo(np.int64).max)
    high = np.full(n, -1)
    np.minimum.at(low, flat_nodes, flat_labels)
    np.maximum.at(high, flat_nodes, flat_labels)
    return np.flatnonzero(low != high)
