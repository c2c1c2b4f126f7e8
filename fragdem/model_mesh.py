"""The model builder's mesh: generated for the deck's geometry (a layer or block, a plate with a
hole, a disc) or read from its file, after checking that the element count is sensible."""

from __future__ import annotations

import math

import numpy as np

from fragdem.disc import jaw_half_angle
from fragdem.mesh import Mesh, MeshError, disc_mesh, layer_mesh, plate_mesh, read_mesh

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
