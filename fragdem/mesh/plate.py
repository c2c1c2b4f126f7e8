"""Mesh of a rectangular plate [0, width] x [0, height] with a circular hole (a tunnel or a
borehole in a plane-strain section), by Triangle.

What holds, and why:
- The hole is the inscribed polygon of its circle, with n = max(16, round(2 pi a / h_hole))
  vertices on the circle (a the radius, h_hole the element size at the wall), so its boundary
  is resolved at the wall's element size whatever the element size elsewhere.
- The element size grows with distance d from the wall: h(d) = min(size, h_hole + growth d),
  linear grading from h_hole at the wall to ``size`` at d = (size - h_hole) / growth. Triangle
  meshes to the uniform bound of ``size`` first; then each triangle larger than 1.5 x the
  equilateral area of h at its centroid is refined (Triangle's per-triangle area bounds, the
  ``r`` and ``a`` switches), until none is (a few passes). With h_hole = size the first mesh
  is the last.
- The outer sides are pre-divided into segments of about ``size`` (as the unstructured layer)
  and carry markers, so the groups "base", "right", "top", "left" are the node sets of their
  segments (corners in both sides they join) and "hole" is the node set of the circle's
  segments. Triangle is deterministic: the same arguments give the same mesh.
"""

from __future__ import annotations

import math

import numpy as np
import triangle

from .core import Mesh
from .errors import MeshError

MIN_HOLE_SEGMENTS = 16
"""The hole's polygon has at least this many sides (a 16-gon's area is 2.6% short of the circle's)."""
GRADING_SLACK = 1.5
"""A triangle is refined again when its area exceeds this many times the target area at its centroid."""
MAX_GRADING_PASSES = 12
"""Refinement passes of the grading at most (each pass at least halves the oversized triangles' areas)."""
_MARKERS = {"base": 1, "right": 2, "top": 3, "left": 4, "hole": 5}


def plate_mesh(width: float, height: float, size: float, centre: tuple[float, float], radius: float,
               hole_size: float | None = None, growth: float = 0.25, min_angle_deg: float = 30.0) -> Mesh:
    """Triangulate the plate [0, width] x [0, height] (m) minus the disc of ``radius`` about
    ``centre`` (module docstring): element size ``size`` away from the hole, ``hole_size``
    (default ``size``) at its wall, growing by ``growth`` (m per m of distance) in between; no
    angle below ``min_angle_deg``. Groups "base", "right", "top", "left", "hole". Raises
    ``MeshError`` for arguments that give no plate (the deck checks them first, by key)."""
    hole_size = size if hole_size is None else hole_size
    cx, cy = centre
    errors = [f"{name} must be a finite number > 0, got {value!r}"
              for name, value in (("width", width), ("height", height), ("size", size), ("radius", radius),
                                  ("hole_size", hole_size), ("growth", growth))
              if not (math.isfinite(value) and value > 0)]
    if not errors and not (radius < cx < width - radius and radius < cy < height - radius):
        errors.append(f"the hole of radius {radius:g} m about ({cx:g}, {cy:g}) m does not lie inside the plate "
                      f"[0, {width:g}] x [0, {height:g}] m")
    if errors:
        raise MeshError(errors)
    nx, ny = max(1, round(width / size)), max(1, round(height / size))
    xs, ys = np.linspace(0.0, width, nx + 1), np.linspace(0.0, height, ny + 1)
    outer = np.vstack([np.column_stack([xs[:-1], np.zeros(nx)]),            # base, left to right
                       np.column_stack([np.full(ny, width), ys[:-1]]),      # right side, upwards
                       np.column_stack([xs[:0:-1], np.full(nx, height)]),   # top, right to left
                       np.column_stack([np.zeros(ny), ys[:0:-1]])])         # left side, downwards
    n_hole = max(MIN_HOLE_SEGMENTS, round(2.0 * math.pi * radius / min(hole_size, size)))
    angles = 2.0 * math.pi * np.arange(n_hole) / n_hole
    circle = np.column_stack([cx + radius * np.cos(angles), cy + radius * np.sin(angles)])
    k = outer.shape[0]
    ring = np.arange(n_hole)
    segments = np.vstack([np.column_stack([np.arange(k), (np.arange(k) + 1) % k]),
                          k + np.column_stack([ring, (ring + 1) % n_hole])])
    markers = np.concatenate([np.repeat([_MARKERS[side] for side in ("base", "right", "top", "left")],
                                        [nx, ny, nx, ny]), np.full(n_hole, _MARKERS["hole"])])
    angle = np.format_float_positional(min_angle_deg, trim="-")
    area = np.format_float_positional(math.sqrt(3.0) / 4.0 * size ** 2, trim="-")
    holes = np.array([[cx, cy]])
    mesh = triangle.triangulate({"vertices": np.vstack([outer, circle]), "segments": segments,
                                 "segment_markers": markers[:, None], "holes": holes}, f"pq{angle}a{area}")
    for _ in range(MAX_GRADING_PASSES if hole_size < size else 0):
        target = _target_areas(mesh["vertices"], mesh["triangles"], size, hole_size, growth, centre, radius)
        if np.all(_areas(mesh["vertices"], mesh["triangles"]) <= GRADING_SLACK * target):
            break
        mesh = triangle.triangulate({"vertices": mesh["vertices"], "triangles": mesh["triangles"],
                                     "segments": mesh["segments"], "segment_markers": mesh["segment_markers"],
                                     "triangle_max_area": target, "holes": holes}, f"rpq{angle}a")
    nodes = np.ascontiguousarray(mesh["vertices"], dtype=np.float64)
    out_segments = np.asarray(mesh["segments"], dtype=np.int64)
    out_markers = np.asarray(mesh["segment_markers"]).ravel()
    groups = {name: np.unique(out_segments[out_markers == marker]) for name, marker in _MARKERS.items()}
    return Mesh(nodes, np.asarray(mesh["triangles"], dtype=np.int64), groups)


def _areas(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    p = vertices[triangles]
    return 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                        - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))


def _target_areas(vertices, triangles, size, hole_size, growth, centre, radius) -> np.ndarray:
    """Equilateral area of the graded element size h(d) at each triangle's centroid."""
    c = vertices[triangles].mean(axis=1)
    distance = np.maximum(np.hypot(c[:, 0] - centre[0], c[:, 1] - centre[1]) - radius, 0.0)
    h = np.minimum(size, hole_size + growth * distance)
    return math.sqrt(3.0) / 4.0 * h ** 2
