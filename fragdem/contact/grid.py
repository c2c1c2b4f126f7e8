"""Broad phase of contact between bodies: boundary node -> nearby faces, on a uniform cell grid.

Modelled on the fixed-capacity neighbour lists of jax-md (``partition.py``): the candidate
list is a CSR array with a fixed capacity and an overflow flag, built with a cutoff that
includes a Verlet skin, and rebuilt only when some boundary node has moved more than
skin / 2 since the last build (or when the faces changed, e.g. after crack insertion). With
the entered-body plan (``CandidateList`` given the skin) every node is watched, since the
plan's elements have interior corners and it leaves out those beyond the skin.

Why skin / 2 is enough: the distance from a point to a segment changes by at most
max(|da|, |db|) when the segment's end points move by da, db, and by at most |dp| when the
point moves by dp. If no boundary node moved more than skin / 2, no node-face distance
changed by more than skin, so every pair now closer than ``cutoff - skin`` was within
``cutoff`` at the build. The narrow phase weighs the faces within twice ``depth_limit`` of
the node (fragdem.contact.nearest), hence the rule **cutoff >= 2 depth_limit + skin**.

Grid: cell size h = max(longest face, cutoff) over the bounding box of the boundary nodes.
Each face is binned into every cell that its bounding box, expanded by the cutoff, overlaps
(about 4 x 4 cells at most, since h >= face length and h >= cutoff); each boundary node then
scans only its own cell. Building is O(B + F) in time and memory (the number of cells is capped at
about 4 B by growing h when the boxed region is sparse, e.g. after fragments fly apart).

Conventions (docs/contracts.md, "Contact between bodies"): faces (F, 2) int64 node ids
a -> b, body on the left; face_element (F,) int64 the element owning each face; triangles
(m, 3) int64 current node ids; boundary_nodes (B,) int64 the unique nodes of the faces.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from fragdem.contact.geometry import segment_distance_sq
from fragdem.kernels.options import JIT_FLAGS, PARALLEL_JIT_FLAGS

# Upper bound on cells per boundary node; growing h beyond the face length only lengthens
# the per-cell scans, never changes the result.
_CELLS_PER_NODE = 4
_MIN_CELLS = 64


# inline="always": a real call per (node, face) test would incref/decref the arrays, which
# costs more than the test itself.
@njit(inline="always", **JIT_FLAGS)
def _excluded(i, f, faces, face_element, triangles):
    """True if node i belongs to face f or to the element that owns it."""
    if faces[f, 0] == i or faces[f, 1] == i:
        return True
    e = face_element[f]
    # A node of the face's own element is glued to the face through that element: contact
    # with it would be a self-contact spring fighting the element stiffness.
    return triangles[e, 0] == i or triangles[e, 1] == i or triangles[e, 2] == i


@njit(inline="always", **JIT_FLAGS)
def _accepts(px, py, cell_seg, p, cutoff_sq):
    """Distance test of point p against cell entry p: box rejection, then the exact distance."""
    if px < cell_seg[p, 0] or px > cell_seg[p, 1] or py < cell_seg[p, 2] or py > cell_seg[p, 3]:
        return False
    return segment_distance_sq(px, py, cell_seg[p, 4], cell_seg[p, 5],
                               cell_seg[p, 6], cell_seg[p, 7]) <= cutoff_sq


@njit(**JIT_FLAGS)
def _cell_index(value, origin, h, n):
    """Cell index of a coordinate, clamped to [0, n - 1]."""
    c = int(math.floor((value - origin) / h))
    if c < 0:
        return 0
    if c > n - 1:
        return n - 1
    return c


@njit(**PARALLEL_JIT_FLAGS)
def build_candidates(x, faces, face_element, triangles, boundary_nodes, cutoff, capacity):
    """Candidate faces of every boundary node within ``cutoff``, on a uniform cell grid.

    x: (n, 2) float64 current positions [m]
    faces: (F, 2) int64 node ids a -> b; face_element: (F,) int64; triangles: (m, 3) int64
    boundary_nodes: (B,) int64; cutoff: float [m] (>= 2 depth_limit + skin); capacity: int >= 0

    Face f is a candidate of boundary node i = boundary_nodes[k] when the point-segment
    distance from x_i to [x_a, x_b] is <= cutoff, i is not a or b, and i is not a corner of
    triangles[face_element[f]].

    Returns ``(ptr, face_ids, overflow)``:
      ptr: (B + 1,) int64 CSR offsets, candidates of node k are face_ids[ptr[k]:ptr[k + 1]],
           sorted by face id; ptr[B] is the number of candidates even on overflow;
      face_ids: (capacity,) int64, entries past ptr[B] are unspecified;
      overflow: True if ptr[B] > capacity, in which case face_ids is NOT filled and the caller
           must rebuild with capacity >= ptr[B] (``CandidateList`` does this).

    One scan per node, writing its accepted faces into its own stretch of a scratch list (as
    long as its cell's list, an upper bound), then a copy to the counted offsets: each node
    writes only its own entries, so the result is bitwise identical for any number of
    threads. (Counting first and scanning again to fill took 1.6-1.7x as long.)
    """
    n_boundary = boundary_nodes.shape[0]
    n_faces = faces.shape[0]
    ptr = np.zeros(n_boundary + 1, np.int64)
    face_ids = np.empty(max(capacity, 0), np.int64)
    if n_boundary == 0 or n_faces == 0:
        return ptr, face_ids, False
    if not cutoff >= 0.0:
        raise ValueError("build_candidates: cutoff must be >= 0")
    cutoff_sq = cutoff * cutoff

    # --- grid over the bounding box of the boundary nodes (faces are made of them)
    xmin = np.inf
    xmax = -np.inf
    ymin = np.inf
    ymax = -np.inf
    for k in range(n_boundary):
        i = boundary_nodes[k]
        xmin = min(xmin, x[i, 0])
        xmax = max(xmax, x[i, 0])
        ymin = min(ymin, x[i, 1])
        ymax = max(ymax, x[i, 1])
    if not (np.isfinite(xmin) and np.isfinite(xmax) and np.isfinite(ymin) and np.isfinite(ymax)):
        raise ValueError("build_candidates: non-finite boundary node positions")
    longest_sq = 0.0
    for f in range(n_faces):
        a = faces[f, 0]
        b = faces[f, 1]
        dx = x[b, 0] - x[a, 0]
        dy = x[b, 1] - x[a, 1]
        longest_sq = max(longest_sq, dx * dx + dy * dy)
    h = max(math.sqrt(longest_sq), cutoff)
    if not h > 0.0:
        h = 1.0  # every face is a point and the cutoff is zero: any cell size is correct
    max_cells = _CELLS_PER_NODE * n_boundary + _MIN_CELLS
    fnx = math.floor((xmax - xmin) / h) + 1.0
    fny = math.floor((ymax - ymin) / h) + 1.0
    while fnx * fny > max_cells:
        h *= 1.05 * math.sqrt(fnx * fny / max_cells)
        fnx = math.floor((xmax - xmin) / h) + 1.0
        fny = math.floor((ymax - ymin) / h) + 1.0
    nx = int(fnx)
    ny = int(fny)

    # Faces are binned and box-tested with their box expanded by `reach`, a hair more than
    # the cutoff, so round-off in the box arithmetic can never drop a pair that the exact
    # distance test would accept.
    reach = cutoff + 1e-9 * h

    # --- bin faces (serial, in face order, so every cell list is sorted by face id)
    cell_ptr = np.zeros(nx * ny + 1, np.int64)
    for f in range(n_faces):
        a = faces[f, 0]
        b = faces[f, 1]
        i0 = _cell_index(min(x[a, 0], x[b, 0]) - reach, xmin, h, nx)
        i1 = _cell_index(max(x[a, 0], x[b, 0]) + reach, xmin, h, nx)
        j0 = _cell_index(min(x[a, 1], x[b, 1]) - reach, ymin, h, ny)
        j1 = _cell_index(max(x[a, 1], x[b, 1]) + reach, ymin, h, ny)
        for j in range(j0, j1 + 1):
            for ii in range(i0, i1 + 1):
                cell_ptr[j * nx + ii + 1] += 1
    for c in range(nx * ny):
        cell_ptr[c + 1] += cell_ptr[c]
    cell_fill = cell_ptr[:-1].copy()
    cell_faces = np.empty(cell_ptr[nx * ny], np.int64)
    # Per entry: the face's expanded box, then its end points. The node scans below stream
    # through this contiguous array and reject most entries with four comparisons instead of
    # gathering x[a], x[b] and evaluating a distance.
    cell_seg = np.empty((cell_ptr[nx * ny], 8))
    for f in range(n_faces):
        a = faces[f, 0]
        b = faces[f, 1]
        i0 = _cell_index(min(x[a, 0], x[b, 0]) - reach, xmin, h, nx)
        i1 = _cell_index(max(x[a, 0], x[b, 0]) + reach, xmin, h, nx)
        j0 = _cell_index(min(x[a, 1], x[b, 1]) - reach, ymin, h, ny)
        j1 = _cell_index(max(x[a, 1], x[b, 1]) + reach, ymin, h, ny)
        for j in range(j0, j1 + 1):
            for ii in range(i0, i1 + 1):
                q = cell_fill[j * nx + ii]
                cell_faces[q] = f
                cell_seg[q, 0] = min(x[a, 0], x[b, 0]) - reach
                cell_seg[q, 1] = max(x[a, 0], x[b, 0]) + reach
                cell_seg[q, 2] = min(x[a, 1], x[b, 1]) - reach
                cell_seg[q, 3] = max(x[a, 1], x[b, 1]) + reach
                cell_seg[q, 4] = x[a, 0]
                cell_seg[q, 5] = x[a, 1]
                cell_seg[q, 6] = x[b, 0]
                cell_seg[q, 7] = x[b, 1]
                cell_fill[j * nx + ii] = q + 1

    # --- scan: each node's accepted faces into its own stretch of scratch (its cell's length)
    node_cell = np.empty(n_boundary, np.int64)
    room = np.zeros(n_boundary + 1, np.int64)
    for k in prange(n_boundary):
        i = boundary_nodes[k]
        c = _cell_index(x[i, 1], ymin, h, ny) * nx + _cell_index(x[i, 0], xmin, h, nx)
        node_cell[k] = c
        room[k + 1] = cell_ptr[c + 1] - cell_ptr[c]
    for k in range(n_boundary):
        room[k + 1] += room[k]
    scratch = np.empty(room[n_boundary], np.int64)
    for k in prange(n_boundary):
        i = boundary_nodes[k]
        c = node_cell[k]
        px = x[i, 0]
        py = x[i, 1]
        q = room[k]
        for p in range(cell_ptr[c], cell_ptr[c + 1]):
            if _accepts(px, py, cell_seg, p, cutoff_sq) and not _excluded(i, cell_faces[p], faces,
                                                                          face_element, triangles):
                scratch[q] = cell_faces[p]      # cell order = ascending face id
                q += 1
        ptr[k + 1] = q - room[k]
    for k in range(n_boundary):
        ptr[k + 1] += ptr[k]
    if ptr[n_boundary] > capacity:
        return ptr, face_ids, True

    # --- copy to the counted offsets
    for k in prange(n_boundary):
        first = room[k]
        for q in range(ptr[k + 1] - ptr[k]):
            face_ids[ptr[k] + q] = scratch[first + q]
    return ptr, face_ids, False


@njit(**JIT_FLAGS)
def moved_more_than(x, nodes, reference_x, distance):
    """True if one of ``nodes`` moved more than ``distance`` [m] since the reference.

    x: (n, 2) float64 current positions; nodes: (W,) int64 the watched nodes
    (``CandidateList.watched_nodes``); reference_x: (W, 2) float64 their positions at the
    last build. Serial with an early exit; callable from compiled time loops (break out to
    rebuild).
    """
    limit_sq = distance * distance
    for k in range(nodes.shape[0]):
        i = nodes[k]
        dx = x[i, 0] - reference_x[k, 0]
        dy = x[i, 1] - reference_x[k, 1]
        # "not <=" so that a NaN position also asks for a rebuild (which then reports it)
        if not dx * dx + dy * dy <= limit_sq:
            return True
    return False


def brute_force_candidates(x, faces, face_element, triangles, boundary_nodes, cutoff):
    """O(B F) numpy reference of ``build_candidates`` (tests only): (ptr, face_ids)."""
    x = np.asarray(x, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    nodes = np.asarray(boundary_nodes, dtype=np.int64)
    p = x[nodes][:, None, :]                      # (B, 1, 2)
    a = x[faces[:, 0]][None, :, :]                # (1, F, 2)
    d = (x[faces[:, 1]] - x[faces[:, 0]])[None]   # (1, F, 2)
    r = p - a
    length_sq = np.sum(d * d, axis=2)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(length_sq > 0.0, np.sum(r * d, axis=2) / length_sq, 0.0)
    s = np.clip(s, 0.0, 1.0)
    e = r - s[..., None] * d
    close = e[..., 0] * e[..., 0] + e[..., 1] * e[..., 1] <= cutoff * cutoff
    tri = np.asarray(triangles, dtype=np.int64)[np.asarray(face_element, dtype=np.int64)]  # (F, 3)
    own = (faces[None, :, 0] == nodes[:, None]) | (faces[None, :, 1] == nodes[:, None])
    own |= np.any(tri[None, :, :] == nodes[:, None, None], axis=2)
    mask = close & ~own
    counts = mask.sum(axis=1)
    ptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    face_ids = np.nonzero(mask)[1].astype(np.int64)   # row-major: per node, ascending face id
    return ptr, face_ids
