"""Local refresh of the contact candidate lists after a crack insertion.

An insertion changes the faces, candidates and entered-body plan of the boundary nodes near
it only (``fragdem.contact.lists.ContactLists.rows_near``: within the cutoff plus the skin plus the
longest edge at the changed nodes). Building every list afresh after each insertion cost
about as much as ten steps of contact at the end of the Fig. 3 case, and insertions come
every few steps; ``refresh_rows`` rebuilds the rows near the change and keeps the others,
their face ids translated to the new face list.

Why the kept rows stay valid: their lists were built at the last full build (time t0, the
reference positions of the Verlet rule) and no face within their reach changed. A new face
has an end at a changed node, so it lies farther than cutoff + skin from a kept row's node
now, and until the next full build every node stays within skin / 2 of its reference, hence
within one skin of where it is now: point and face come at most two skins closer, to no less
than cutoff - skin = twice the depth limit, the narrow phase's reach.

Why the rebuilt rows use a longer cutoff (cutoff + skin) and entry reach (2 skin): they are
built now, at t1, while the rule still measures moves from t0. A node within skin / 2 of its
t0 position has moved at most one skin since t1 (new nodes: skin / 2, from where they were
made), so node and face come at most two skins closer, one more than a full build allows for.

The narrow phase decides each contact from the candidates within its reach and the plan's
elements that can hold the node; candidates and elements beyond those change nothing, and a
row's candidates stay in ascending face id (the new face list keeps the old faces' order),
so the forces are those of a full build, to the bit.
"""

from __future__ import annotations

import numba
import numpy as np

from fragdem.contact.faces import csr_rows
from fragdem.contact.plan import ENTRY_MARGIN, build_entry_plan


def faces_near(x, faces, positions, reach):
    """Ids (ascending) of the faces whose bounding box comes within ``reach`` of the box
    round ``positions`` (P, 2): every face within reach of one of them, among others."""
    if positions.shape[0] == 0 or faces.shape[0] == 0:
        return np.zeros(0, np.int64)
    low = positions.min(axis=0) - reach
    high = positions.max(axis=0) + reach
    a, b = x[faces[:, 0]], x[faces[:, 1]]
    near = ((np.maximum(a[:, 0], b[:, 0]) >= low[0]) & (np.minimum(a[:, 0], b[:, 0]) <= high[0])
            & (np.maximum(a[:, 1], b[:, 1]) >= low[1]) & (np.minimum(a[:, 1], b[:, 1]) <= high[1]))
    return np.flatnonzero(near).astype(np.int64)


def refresh_rows(x, faces, face_element, face_body, triangles, node_elem_ptr, node_elem_id, boundary_nodes,
                 rows, old_row, face_map, old_ptr, old_face_ids, old_plan, n_entries, cutoff, skin, build_candidates):
    """The candidate lists and entered-body plan of the new boundary rows: rows ``rows``
    (ascending) built afresh at x with cutoff + skin and entry reach 2 skin, every other row
    k the old row old_row[k] with its faces translated by ``face_map`` (old face id -> new).

    ``build_candidates(x, faces, face_element, triangles, nodes, cutoff)`` -> (ptr, face_ids)
    builds the rows' lists (``CandidateList``'s broad phase with its capacity handling); it is
    given the faces near the rows only. The old plan's entries stay where they are; the
    rebuilt rows' entries are numbered on from ``n_entries`` (at least the old plan's
    entries). Returns (ptr, face_ids, (group_faces, group_end, group_start, group_stop),
    entry_corner, entry_mask) with the rebuilt rows' entries alone, for the caller to place
    at n_entries; or None when a kept row refers to a face that no longer exists (the
    caller then builds every list afresh)."""
    n_rows = boundary_nodes.shape[0]
    rows = np.asarray(rows, dtype=np.int64)
    kept = np.ones(n_rows, dtype=bool)
    kept[rows] = False
    kept_rows = np.flatnonzero(kept)
    if np.any(old_row[kept_rows] < 0):
        return None
    # the kept rows' candidates, translated (the map keeps ascending order)
    kept_ptr, kept_where = csr_rows(old_row[kept_rows], old_ptr)
    kept_faces = face_map[old_face_ids[kept_where]]
    kept_group_faces = face_map[old_plan[0][kept_where]]
    if np.any(kept_faces < 0) or np.any(kept_group_faces < 0):
        return None
    # the rebuilt rows, from the faces near them
    nodes = boundary_nodes[rows]
    wide = cutoff + skin
    near = faces_near(x, faces, x[nodes], wide)
    sub_ptr, sub_ids = build_candidates(x, faces[near], face_element[near], triangles, nodes, wide)
    sub_ids = near[sub_ids[: sub_ptr[-1]]]
    sub_plan = build_entry_plan(x, faces, face_body, triangles, node_elem_ptr, node_elem_id, nodes, sub_ptr,
                                sub_ids, (1.0 + ENTRY_MARGIN) * 2.0 * skin, numba.get_num_threads(),
                                old_plan[5].shape[1])
    counts = np.zeros(n_rows, np.int64)
    counts[kept_rows] = np.diff(kept_ptr)
    counts[rows] = np.diff(sub_ptr)
    ptr = np.zeros(n_rows + 1, np.int64)
    ptr[1:] = np.cumsum(counts)
    kept_to = csr_rows(kept_rows, ptr)[1]      # new positions of the kept rows' candidates
    sub_to = csr_rows(rows, ptr)[1]
    face_ids = np.empty(ptr[-1], np.int64)
    face_ids[kept_to] = kept_faces
    face_ids[sub_to] = sub_ids
    # group ends are positions in the row's grouped candidates (moved with the row); entry
    # ranges index the entry arrays, the rebuilt rows' numbered on from n_entries
    group_faces = np.empty(ptr[-1], np.int64)
    group_end = np.empty(ptr[-1], np.int64)
    group_start = np.empty(ptr[-1], np.int64)
    group_stop = np.empty(ptr[-1], np.int64)
    group_faces[kept_to] = kept_group_faces
    group_end[kept_to] = old_plan[1][kept_where] + (kept_to - kept_where)
    group_start[kept_to] = old_plan[2][kept_where]
    group_stop[kept_to] = old_plan[3][kept_where]
    group_faces[sub_to] = sub_plan[0]
    group_end[sub_to] = sub_plan[1] + (sub_to - np.arange(sub_ptr[-1], dtype=np.int64))
    group_start[sub_to] = sub_plan[2] + n_entries
    group_stop[sub_to] = sub_plan[3] + n_entries
    return ptr, face_ids, (group_faces, group_end, group_start, group_stop), sub_plan[4], sub_plan[5]
