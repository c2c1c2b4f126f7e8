"""The candidate lists of the narrow phase and their entered-body plan, kept between builds.

A full ``build`` runs the broad phase (``fragdem.contact.grid.build_candidates``) over every
boundary row and lays out the entered-body plan (``fragdem.contact.plan.build_entry_plan``).
After a crack insertion ``refresh`` rebuilds the lists of the rows near the change only
(why that is exact: below) and keeps every other row's as it is:
faces and rows keep their ids from one insertion to the next (``fragdem.contact.lists``), so a
kept row's list needs no translation. Each row's grouped candidates are a range
[start, stop) of the plan's group arrays (``ranges``); a refreshed row's new list is appended
to those arrays, its old one left in place, until a full build lays them out afresh.

An insertion changes the faces, candidates and entered-body plan of the boundary nodes near
it only (``fragdem.contact.lists.ContactLists.rows_near``: within the cutoff plus the skin plus the
longest edge at the changed nodes). Building every list afresh after each insertion cost
about as much as ten steps of contact at the end of the Fig. 3 case, and insertions come
every few steps; ``fragdem.contact.candidates.CandidateList.refresh`` rebuilds the rows near
the change and keeps the others as they are (faces and rows keep their ids).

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
row's candidates are in ascending face id either way, so the forces are those of a full
build, to the bit.
"""

from __future__ import annotations

import numba
import numpy as np

from fragdem.contact.grid import build_candidates, moved_more_than
from fragdem.contact.plan import ENTRY_MARGIN, build_entry_plan, empty_entry_plan

ENTRY_GROWTH = 3
"""Refreshes append the rebuilt rows' plan entries and grouped candidates; beyond this many
times those of the last full build, the lists are built afresh instead (which compacts them)."""


def with_room(array: np.ndarray, need: int) -> np.ndarray:
    """``array`` with room for at least ``need`` rows (doubling), its rows kept."""
    if need <= array.shape[0]:
        return array
    out = np.empty((max(need, 2 * array.shape[0]),) + array.shape[1:], array.dtype)
    out[: array.shape[0]] = array
    return out


class CandidateList:
    """Verlet candidate lists of boundary row -> faces with their entered-body plan.

    ``cutoff`` [m] at least 2 depth_limit + skin (``fragdem.contact.grid``); ``skin`` [m], if
    given, lets the plan leave out the elements farther than the skin from a row's node
    (``fragdem.contact.plan.ENTRY_MARGIN``), and then the rebuild rule watches every node (the
    elements' corners too), not only the boundary nodes. After ``build``: ``ptr`` (B + 1,) and
    ``face_ids`` the broad phase's CSR lists of the last full build; ``ranges`` (B, 2) int64
    each row's grouped candidates in the plan's group arrays; ``plan`` the entered-body plan
    (a tuple of arrays: group_faces, group_end, group_start, group_stop, entry_corner,
    entry_mask, as ``fragdem.contact.nearest.face_contact`` takes them; None for the broad
    phase alone, without the bodies and incidence); ``watched_nodes`` (W,) int64 and
    ``reference_x`` (W, 2) the nodes whose moves ask for a rebuild and their positions at
    the build; counters ``n_builds``, ``n_refreshes``, ``n_overflows``; ``capacity`` of the
    broad phase's list.
    """

    def __init__(self, cutoff: float, capacity: int = 0, skin: float | None = None):
        self.cutoff = float(cutoff)
        self.capacity = int(capacity)
        self.skin = None if skin is None else float(skin)
        self.entry_reach = np.inf if skin is None else (1.0 + ENTRY_MARGIN) * float(skin)
        self.ptr = np.zeros(1, np.int64)
        self.face_ids = np.empty(0, np.int64)
        self.range_buffer = np.zeros((0, 2), np.int64)     # ``ranges``: its first n_ranges rows
        self.n_ranges = 0
        self.boundary_nodes = np.empty(0, np.int64)
        self.watched_nodes = np.empty(0, np.int64)
        self.reference_x = np.empty((0, 2))
        self.n_builds = 0
        self.n_refreshes = 0
        self.n_overflows = 0
        self._valid = False
        # the plan lives in buffers that refreshes append to: the grouped candidates (four
        # arrays, _n_grouped used) and the entries (corners and masks, _n_entries used); the
        # last full build used _built_grouped and _built_entries of them
        empty = empty_entry_plan()
        self.group_faces_buffer = self.group_end_buffer = np.empty(0, np.int64)
        self.group_start_buffer = self.group_stop_buffer = np.empty(0, np.int64)
        self.corner_buffer, self.mask_buffer = empty[4], empty[5]
        self._n_grouped = self._built_grouped = 0
        self._n_entries = self._built_entries = 0
        self._n_watched = 0
        self.plan = empty

    @property
    def ranges(self) -> np.ndarray:
        """(B, 2) int64 each row's grouped candidates [start, stop) in the plan's group arrays."""
        return self.range_buffer[: self.n_ranges]

    @property
    def n_candidates(self) -> int:
        return int(self.ptr[-1])

    def views(self) -> tuple | None:
        """The plan as views of the buffers' used parts."""
        return (*(b[: self._n_grouped] for b in self._group_buffers()), self.corner_buffer[: self._n_entries],
                self.mask_buffer[: self._n_entries])

    def _group_buffers(self) -> tuple:
        return self.group_faces_buffer, self.group_end_buffer, self.group_start_buffer, self.group_stop_buffer

    def build(self, x, faces, face_element, triangles, boundary_nodes, face_body=None, node_elem_range=None,
              node_elem_id=None) -> None:
        """(Re)build every row's list at positions x; on overflow double the capacity and rebuild.

        The first build with capacity 0 starts at 8 candidates per boundary node. With
        face_body (F,) and the node -> element incidence (node_elem_range, node_elem_id) the
        entered-body plan is built too (the solver always passes them; the broad phase alone
        needs none of them)."""
        boundary_nodes = np.ascontiguousarray(boundary_nodes, dtype=np.int64)
        if self.capacity <= 0:
            self.capacity = 8 * max(1, boundary_nodes.shape[0])
        faces = np.ascontiguousarray(faces, dtype=np.int64)
        triangles = np.ascontiguousarray(triangles, dtype=np.int64)
        ptr, face_ids, self.capacity = self._broad_phase(x, faces, face_element, triangles, boundary_nodes,
                                                         self.cutoff, self.capacity)
        self.ptr, self.face_ids = ptr, face_ids
        self.range_buffer = np.stack([ptr[:-1], ptr[1:]], axis=1)
        self.n_ranges = self.range_buffer.shape[0]
        self.plan = None
        watched = boundary_nodes
        if face_body is not None:
            plan = build_entry_plan(x, faces, np.ascontiguousarray(face_body, dtype=np.int64), triangles,
                                    np.ascontiguousarray(node_elem_range, dtype=np.int64),
                                    np.ascontiguousarray(node_elem_id, dtype=np.int64), boundary_nodes, ptr,
                                    face_ids, self.entry_reach, numba.get_num_threads(), 1)
            (self.group_faces_buffer, self.group_end_buffer, self.group_start_buffer,
             self.group_stop_buffer) = plan[:4]
            self.corner_buffer, self.mask_buffer = plan[4], plan[5]
            self._n_grouped = self._built_grouped = int(ptr[-1])
            self._n_entries = self._built_entries = plan[4].shape[0]
            self.plan = plan
            if np.isfinite(self.entry_reach):
                watched = np.arange(x.shape[0], dtype=np.int64)
        self.boundary_nodes = boundary_nodes.copy()
        self.watched_nodes = watched.copy()
        self.reference_x = np.array(x[watched], dtype=np.float64)
        self._n_watched = watched.shape[0]
        self.n_builds += 1
        self._valid = True

    def _broad_phase(self, x, faces, face_element, triangles, nodes, cutoff, capacity):
        """(ptr, face_ids, capacity) of ``build_candidates`` from ``capacity`` on, doubled until
        the lists fit (one more call on overflow)."""
        args = (x, faces, np.ascontiguousarray(face_element, dtype=np.int64), triangles, nodes, cutoff)
        ptr, face_ids, overflow = build_candidates(*args, capacity)
        if overflow:
            self.n_overflows += 1
            while capacity < ptr[-1]:
                capacity *= 2
            ptr, face_ids, overflow = build_candidates(*args, capacity)
            assert not overflow
        return ptr, face_ids, capacity

    def refresh(self, x, faces, face_element, face_body, triangles, node_elem_range, node_elem_id, boundary_nodes,
                rows, near_faces) -> np.ndarray | None:
        """After a change of the faces near the boundary rows ``rows`` (e.g. a crack insertion),
        rebuild those rows' lists and plan at x, with cutoff + skin and entry reach 2 skin
        (module docstring), and keep every other row's. ``boundary_nodes`` are the
        rows now: the rows since the last call are new (they must be among ``rows``); nodes
        added since are watched from where they are now. ``near_faces``: ids of faces that
        include every face within cutoff + skin of the rows' nodes.

        The caller has checked the rebuild rule (``needs_rebuild``: no node beyond it). Returns
        the rows' ranges before the refresh ((len(rows), 2); [0, 0) for new rows), for the
        caller to put back while it evaluates the state before the change; or None, changing
        nothing, when the lists cannot be refreshed: no skin, no valid lists, wider masks, or more entries or grouped candidates than
        ENTRY_GROWTH times the last build's: the caller then builds every list afresh."""
        if self.skin is None or self.plan is None or not self._valid:
            return None
        n_old_rows = self.ranges.shape[0]
        if self._n_watched > x.shape[0] or boundary_nodes.shape[0] < n_old_rows:
            return None
        rows = np.asarray(rows, dtype=np.int64)
        new_rows = boundary_nodes.shape[0] - n_old_rows
        if new_rows and np.count_nonzero(rows >= n_old_rows) != new_rows:
            raise ValueError("CandidateList.refresh: every new row must be among the rows refreshed")
        faces = np.ascontiguousarray(faces, dtype=np.int64)
        nodes = np.ascontiguousarray(boundary_nodes[rows], dtype=np.int64)
        wide = self.cutoff + self.skin
        near = np.ascontiguousarray(near_faces, dtype=np.int64)
        sub_ptr, sub_ids = self._broad_phase(x, faces[near], face_element[near],
                                             np.ascontiguousarray(triangles, dtype=np.int64), nodes, wide,
                                             16 * max(1, nodes.shape[0]))[:2]
        sub_ids = near[sub_ids[: sub_ptr[-1]]]
        sub = build_entry_plan(x, faces, np.ascontiguousarray(face_body, dtype=np.int64), triangles,
                               np.ascontiguousarray(node_elem_range, dtype=np.int64),
                               np.ascontiguousarray(node_elem_id, dtype=np.int64), nodes, sub_ptr, sub_ids,
                               (1.0 + ENTRY_MARGIN) * 2.0 * self.skin, numba.get_num_threads(),
                               self.mask_buffer.shape[1])
        grouped = self._n_grouped + int(sub_ptr[-1])
        entries = self._n_entries + sub[4].shape[0]
        if (sub[5].shape[1] != self.mask_buffer.shape[1]
                or entries > ENTRY_GROWTH * max(self._built_entries, 1)
                or grouped > ENTRY_GROWTH * max(self._built_grouped, 1)):
            return None
        # the rows' new lists after the used parts of the buffers (views of the old buffers,
        # an earlier plan, stay valid when a buffer grows)
        start, first_entry = self._n_grouped, self._n_entries
        faces_buffer, end_buffer, start_buffer, stop_buffer = (with_room(b, grouped) for b in self._group_buffers())
        (self.group_faces_buffer, self.group_end_buffer, self.group_start_buffer,
         self.group_stop_buffer) = faces_buffer, end_buffer, start_buffer, stop_buffer
        faces_buffer[start:grouped] = sub[0]
        end_buffer[start:grouped] = sub[1] + start      # positions in the grouped candidates
        start_buffer[start:grouped] = sub[2] + first_entry
        stop_buffer[start:grouped] = sub[3] + first_entry
        self.corner_buffer = with_room(self.corner_buffer, entries)
        self.mask_buffer = with_room(self.mask_buffer, entries)
        self.corner_buffer[first_entry:entries] = sub[4]
        self.mask_buffer[first_entry:entries] = sub[5]
        self._n_grouped, self._n_entries = grouped, entries
        before = np.zeros((rows.shape[0], 2), np.int64)
        old = rows < n_old_rows
        before[old] = self.ranges[rows[old]]
        self.range_buffer = with_room(self.range_buffer, boundary_nodes.shape[0])
        self.n_ranges = boundary_nodes.shape[0]
        self.ranges[rows, 0] = sub_ptr[:-1] + start
        self.ranges[rows, 1] = sub_ptr[1:] + start
        self.plan = self.views()
        self.boundary_nodes = boundary_nodes
        # nodes made since the last call are watched from where they are now
        n = x.shape[0]
        if n > self._n_watched:
            self.watched_nodes = with_room(self.watched_nodes, n)
            self.reference_x = with_room(self.reference_x, n)
            self.watched_nodes[self._n_watched:n] = np.arange(self._n_watched, n)
            self.reference_x[self._n_watched:n] = x[self._n_watched:n]
            self._n_watched = n
        self.n_refreshes += 1
        return before

    def restore_ranges(self, rows: np.ndarray, ranges: np.ndarray) -> np.ndarray:
        """Put ``ranges`` back as the ranges of ``rows`` (existing rows); return the ranges they
        replace (for a caller that swaps the state before a refresh in and out)."""
        current = self.ranges[rows].copy()
        self.ranges[rows] = ranges
        return current

    def watched(self) -> tuple[np.ndarray, np.ndarray]:
        """(watched nodes, their reference positions): views of what the rebuild rule checks."""
        return self.watched_nodes[: self._n_watched], self.reference_x[: self._n_watched]

    def invalidate(self) -> None:
        """Mark the lists stale (the faces or boundary nodes changed)."""
        self._valid = False

    def needs_rebuild(self, x, skin: float) -> bool:
        """True if never built, invalidated, or a watched node moved more than skin / 2."""
        if not self._valid:
            return True
        nodes, reference = self.watched()
        return bool(moved_more_than(x, nodes, reference, 0.5 * skin))
