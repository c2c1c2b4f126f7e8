"""The entered-body test of the narrow phase, laid out once per candidate build.

Body contact acts on boundary node i and body B only if i lies inside one of B's elements at
the ends of B's faces near i (``fragdem.contact.nearest``): near means within the reach of
the narrow phase (twice the depth limit), which changes from step to step, but the faces
that can be near are the node's candidates, which only change when the candidate lists are
rebuilt. So at every build, per boundary row k:

- the candidates are grouped by the body their face bounds, groups numbered in the order of
  their first candidate, and copied in that grouping (``group_faces``: group by group, each
  group's faces in candidate order; ``group_end``: row k's group g ends before
  group_end[ptr[k] + g]). The narrow phase then takes each body's nearest face and near bits
  in one pass over a contiguous run, without looking up the body of every candidate;
- per group, the distinct elements at the ends of the group's candidate faces, less those
  that have node i as a corner (i is not inside its own elements) and those farther from i
  than the Verlet skin at the build (``ENTRY_MARGIN``: ``fragdem.contact.grid.CandidateList``
  rebuilds the lists before any node has moved more than half the skin, so until then no
  such element can hold i), are listed once with
  their corners (``entry_corner``) and a bit mask of the candidates whose face ends they are
  at (``entry_mask``, bit q for the row's q-th grouped candidate, words of 64 bits);

The narrow phase ORs the bits of the candidates near the node this step and tests each
listed element whose mask meets them, in one flat branch-free loop: the same elements, and
so the same decision, as testing the fans at each near face's ends one by one (where most
fans hold one to three elements, and the loop overheads and mispredicted exits cost more
than the tests; elements shared by the fans of neighbouring faces are tested once).

The corners are copied from the triangles at build time: the solver rebuilds the candidate
lists after every topology change, which is the only time triangles change.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from fragdem.contact.geometry import triangle_distance_sq
from fragdem.kernels.options import JIT_FLAGS, PARALLEL_JIT_FLAGS
from fragdem.kernels.options import unsigned as _u

ENTRY_MARGIN = 1e-6
"""Relative margin on the entry reach: the solver builds the plan with entry_reach = (1 +
ENTRY_MARGIN) skin, so round-off in the distances cannot drop an element that could hold
its node before the next build (a point and a triangle that each move by at most skin / 2
come at most skin closer: every point of the triangle moves by a mix of its corners' moves)."""

MASK_SHIFT = 6
"""Candidates per mask word (uint64): 2^6 = 64; candidate q is bit q & 63 of word q >> 6
(shifts, not // and %, whose Python semantics for signed integers cost branches)."""
MASK_BITS = 1 << MASK_SHIFT
MASK_LOW = MASK_BITS - 1


@njit(inline="always", **JIT_FLAGS)
def candidate_bit(q):
    """(word, bit) of row-local candidate q >= 0 in a mask."""
    return q >> MASK_SHIFT, np.uint64(1) << np.uint64(q & MASK_LOW)


CORNER_ID_LIMIT = 2 ** 31 - 1
"""Largest node id an int32 entry corner holds (``build_entry_plan``)."""

ROWS_PER_TASK = 128
"""Boundary rows per task of the parallel build (lane j does tasks j, j + T, ...)."""


@njit(inline="always", **JIT_FLAGS)
def _beyond(x, i, t0, t1, t2, reach, reach_sq):
    """Element (t0, t1, t2) lies farther than reach from node i: outside its bounding box
    grown by reach (a few comparisons), else by the exact distance."""
    px = x[i, 0]
    py = x[i, 1]
    if (px < min(x[t0, 0], x[t1, 0], x[t2, 0]) - reach or px > max(x[t0, 0], x[t1, 0], x[t2, 0]) + reach
            or py < min(x[t0, 1], x[t1, 1], x[t2, 1]) - reach or py > max(x[t0, 1], x[t1, 1], x[t2, 1]) + reach):
        return True
    return triangle_distance_sq(px, py, x[t0, 0], x[t0, 1], x[t1, 0], x[t1, 1], x[t2, 0], x[t2, 1]) > reach_sq


@njit(**JIT_FLAGS)
def _row_entries(x, i, start, stop, faces, face_body, triangles, node_elem_range, node_elem_id, face_ids, reach,
                 reach_sq, row_body, row_group, vertex, vertex_mask, owner, slot, out, group_faces, group_end,
                 entry_corner, entry_mask, group_stop):
    """Groups and entries of one row (node i, candidates start .. stop - 1), written from
    index ``out`` of entry_corner / entry_mask (the row's room: at least the summed fan sizes
    of its candidates' face ends), and its grouped candidates to group_faces[start:stop] and
    group_end[start:]. Returns the number of groups; group g's entries end at group_stop[g]
    (row_body[g] its body); elements farther than reach from x_i are left out. row_group
    (stop - start,) is scratch, and so are ``vertex`` and ``vertex_mask``, for twice the row's
    candidates; owner and slot
    (m,) int64 per element the last group that met it (as ``start + g``, unique to the row
    and group; -1 before any) and its entry there (-1: left out, farther from x_i than
    sqrt(reach_sq)).

    Per group, the distinct face ends are collected first with the bits of the candidates that
    end there (neighbouring faces share an end), then each end's fan is listed once: an
    element's mask is the OR of the masks of the group's ends it holds."""
    n_groups = 0
    for p in range(start, stop):
        body = face_body[face_ids[p]]
        g = -1
        for j in range(n_groups):
            if row_body[j] == body:
                g = j
                break
        if g < 0:
            g = n_groups
            row_body[g] = body
            group_end[start + g] = 0
            n_groups += 1
        row_group[p - start] = g
        group_end[start + g] += 1
    # counting sort by group, stable: group g's faces keep their candidate order
    first = start
    for g in range(n_groups):
        size = group_end[start + g]
        group_end[start + g] = first        # where group g's next face goes, for now
        first += size
    for p in range(start, stop):
        g = row_group[p - start]
        group_faces[group_end[start + g]] = face_ids[p]
        group_end[start + g] += 1           # ends as the group's end
    words = entry_mask.shape[1]
    n = out
    group_first = start
    for g in range(n_groups):
        n_vertices = 0
        for p in range(group_first, group_end[start + g]):
            q = p - start
            for end in range(2):
                v = faces[group_faces[p], end]
                m = 0
                while m < n_vertices and vertex[m] != v:
                    m += 1
                if m == n_vertices:
                    vertex[m] = v
                    for w in range(words):
                        vertex_mask[m, w] = 0
                    n_vertices += 1
                word, bit = candidate_bit(q)
                vertex_mask[m, word] |= bit
        for m in range(n_vertices):
            v = vertex[m]
            # the elements at a vertex within reach of the node are within reach (v is a corner)
            dx = x[v, 0] - x[i, 0]
            dy = x[v, 1] - x[i, 1]
            vertex_near = dx * dx + dy * dy <= reach_sq
            for r in range(node_elem_range[v, 0], node_elem_range[v, 1]):
                e = node_elem_id[r]
                t0 = triangles[e, 0]
                t1 = triangles[e, 1]
                t2 = triangles[e, 2]
                if t0 == i or t1 == i or t2 == i:
                    continue
                if owner[e] == start + g:
                    t = slot[e]
                else:
                    owner[e] = start + g
                    if not vertex_near and _beyond(x, i, t0, t1, t2, reach, reach_sq):
                        slot[e] = -1            # cannot hold the node before the next build
                        continue
                    t = n
                    slot[e] = t
                    entry_corner[t, 0] = t0
                    entry_corner[t, 1] = t1
                    entry_corner[t, 2] = t2
                    for w in range(words):
                        entry_mask[t, w] = 0
                    n += 1
                if t < 0:
                    continue
                for w in range(words):
                    entry_mask[t, w] |= vertex_mask[m, w]
        group_stop[g] = n
        group_first = group_end[start + g]
    return n_groups


@njit(**PARALLEL_JIT_FLAGS)
def build_entry_plan(x, faces, face_body, triangles, node_elem_range, node_elem_id, boundary_nodes, ptr, face_ids,
                     entry_reach, n_lanes, min_words):
    """The entered-body plan of the candidate lists (ptr, face_ids) (module docstring).

    x (n, 2) float64 positions at the build [m]; faces (F, 2), face_body (F,), triangles (m, 3),
    node_elem_range (n, 2), node_elem_id, boundary_nodes (B,), ptr (B + 1,), face_ids: int64, as
    ``fragdem.contact.nearest.face_contact`` takes them; entry_reach [m] (>= 0, inf for all):
    elements farther than that from the row's node at x are left out (``ENTRY_MARGIN``);
    n_lanes >= 1 the parallel lanes (the result does not depend on it); min_words >= 1 the least
    number of mask words (tests use 2 to cover wide rows).

    Returns (group_faces, group_end, group_start, group_stop (ptr[B],) int64,
    entry_corner (E, 3) int32, entry_mask (E, W) uint64), W = max(min_words, ceil(most / 64))
    for the longest row's ``most`` candidates; the narrow phase takes them after ptr, in
    place of the candidate faces. Row k's candidates grouped by body are
    group_faces[ptr[k]:ptr[k + 1]], its group g (a row has at most as many groups as
    candidates) ends before group_end[ptr[k] + g] (the last group at ptr[k + 1]; the entries of
    group_end after it are unspecified). Group g's entries are group_start[ptr[k] + g] ..
    group_stop[ptr[k] + g] - 1, in the order first met (the group's face ends in grouped
    order, a face's first end before its second, each end's fan in incidence order). Each row
    has room for the summed fan sizes of its candidates' face ends, so the entry arrays have
    gaps between rows (not compacted: the narrow phase reads each group's run, and a
    compacting pass cost nearly as much as the listing). The corners are node ids as int32
    (hence at most 2^31 - 1 nodes): the entered-body test streams them from an array larger
    than the cache, and at half the bytes the narrow phase took 0.88-1.0 of its time on the
    saved end state of the Fig. 3 case (two runs each on 1 and 2 threads).
    """
    if x.shape[0] > CORNER_ID_LIMIT:
        raise ValueError("build_entry_plan: more nodes than int32 element corners can hold")
    n_rows = boundary_nodes.shape[0]
    n_cand = ptr[n_rows]
    reach_sq = entry_reach * entry_reach
    most = 0
    for k in range(n_rows):
        most = max(most, ptr[k + 1] - ptr[k])
    words = max(min_words, (most + MASK_BITS - 1) // MASK_BITS)
    # room per row: the summed fan sizes of its candidates' face ends (an upper bound)
    face_fans = np.empty(faces.shape[0], np.int64)
    for f in prange(faces.shape[0]):
        a = faces[f, 0]
        b = faces[f, 1]
        face_fans[f] = node_elem_range[a, 1] - node_elem_range[a, 0] + node_elem_range[b, 1] - node_elem_range[b, 0]
    room = np.zeros(n_rows + 1, np.int64)
    for k in prange(n_rows):
        total = 0
        for p in range(ptr[k], ptr[k + 1]):
            total += face_fans[face_ids[p]]
        room[k + 1] = total
    for k in range(n_rows):
        room[k + 1] += room[k]
    group_faces = np.empty(n_cand, np.int64)
    group_end = np.empty(n_cand, np.int64)
    group_start = np.empty(n_cand, np.int64)
    group_stop = np.empty(n_cand, np.int64)
    entry_corner = np.empty((room[n_rows], 3), np.int32)
    entry_mask = np.empty((room[n_rows], words), np.uint64)
    n_tasks = (n_rows + ROWS_PER_TASK - 1) // ROWS_PER_TASK
    for lane in prange(n_lanes):
        row_body = np.empty(max(most, 1), np.int64)
        row_group = np.empty(max(most, 1), np.int64)
        vertex = np.empty(2 * max(most, 1), np.int64)
        vertex_mask = np.empty((2 * max(most, 1), words), np.uint64)
        owner = np.full(triangles.shape[0], -1, np.int64)
        slot = np.empty(triangles.shape[0], np.int64)
        for task in range(lane, n_tasks, n_lanes):
            for k in range(task * ROWS_PER_TASK, min(n_rows, (task + 1) * ROWS_PER_TASK)):
                start = ptr[k]
                stop = ptr[k + 1]
                n_groups = _row_entries(x, boundary_nodes[k], start, stop, faces, face_body, triangles,
                                        node_elem_range, node_elem_id, face_ids, entry_reach, reach_sq, row_body,
                                        row_group, vertex, vertex_mask, owner, slot, room[k], group_faces,
                                        group_end, entry_corner, entry_mask, group_stop[start:stop])
                for g in range(n_groups):
                    group_start[start + g] = room[k] if g == 0 else group_stop[start + g - 1]
    return group_faces, group_end, group_start, group_stop, entry_corner, entry_mask


@njit(inline="always", **JIT_FLAGS)
def _holds(x, entry_corner, e, px, py):
    """Entry e's element (counter-clockwise) holds the point (px, py): it lies on the left of
    (or on) each edge, the three edge cross products are >= 0."""
    t0 = _u(entry_corner[_u(e), 0])
    t1 = _u(entry_corner[_u(e), 1])
    t2 = _u(entry_corner[_u(e), 2])
    ax = x[t0, 0]
    ay = x[t0, 1]
    bx = x[t1, 0]
    by = x[t1, 1]
    cx = x[t2, 0]
    cy = x[t2, 1]
    left0 = (bx - ax) * (py - ay) - (by - ay) * (px - ax) >= 0.0
    left1 = (cx - bx) * (py - by) - (cy - by) * (px - bx) >= 0.0
    left2 = (ax - cx) * (py - cy) - (ay - cy) * (px - cx) >= 0.0
    return left0 & left1 & left2


@njit(inline="always", **JIT_FLAGS)
def inside_entries(x, entry_corner, entry_mask, first, stop, near, i):
    """Node i lies inside (or on) one of the elements entry_corner[first:stop] whose mask
    meets ``near`` (W,) uint64, the bits of the candidates near the node: the element test
    of every fan at the ends of the near faces, without branches (the fans are tiny)."""
    px = x[_u(i), 0]
    py = x[_u(i), 1]
    inside = False
    for e in range(first, stop):
        hit = False
        for w in range(entry_mask.shape[1]):
            hit |= (entry_mask[_u(e), w] & near[w]) != 0
        inside |= hit & _holds(x, entry_corner, e, px, py)
    return inside


def empty_entry_plan():
    """The plan of empty candidate lists."""
    return (np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0, np.int64),
            np.empty((0, 3), np.int32), np.empty((0, 1), np.uint64))
