"""Point-to-segment and point-to-triangle distances of the broad phase and the entered-body plan."""

from __future__ import annotations

from numba import njit

from fragdem.kernels.options import JIT_FLAGS


@njit(**JIT_FLAGS)
def segment_distance_sq(px, py, ax, ay, bx, by):
    """Squared distance [m^2] from point p to segment a-b (a point if a == b)."""
    dx = bx - ax
    dy = by - ay
    rx = px - ax
    ry = py - ay
    length_sq = dx * dx + dy * dy
    s = 0.0
    if length_sq > 0.0:
        s = (rx * dx + ry * dy) / length_sq
        if s < 0.0:
            s = 0.0
        elif s > 1.0:
            s = 1.0
    ex = rx - s * dx
    ey = ry - s * dy
    return ex * ex + ey * ey


@njit(**JIT_FLAGS)
def triangle_distance_sq(px, py, ax, ay, bx, by, cx, cy):
    """Squared distance [m^2] from point p to the triangle a, b, c as a point set (its convex
    hull, whichever way round its corners run): 0 inside or on it, else the nearest edge's."""
    c0 = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
    c1 = (cx - bx) * (py - by) - (cy - by) * (px - bx)
    c2 = (ax - cx) * (py - cy) - (ay - cy) * (px - cx)
    if (c0 >= 0.0 and c1 >= 0.0 and c2 >= 0.0) or (c0 <= 0.0 and c1 <= 0.0 and c2 <= 0.0):
        return 0.0
    return min(segment_distance_sq(px, py, ax, ay, bx, by), segment_distance_sq(px, py, bx, by, cx, cy),
               segment_distance_sq(px, py, cx, cy, ax, ay))
