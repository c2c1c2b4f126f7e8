"""The contact lists of a cracking model, kept up to date as its topology changes.

``ContactLists`` owns everything contact needs that depends on the topology: the boundary
faces (outer surface and crack faces) and their nodes (the boundary rows), each row's faces,
the candidate lists and their entered-body plan (fragdem.contact.candidates.CandidateList),
the shear histories of the indenter, of each platen and of body contact, and the fixed-point
force lanes.

Faces and rows keep their ids for the whole run, so a crack insertion changes the lists where
it cracked (``update``), not everywhere: a crack appends its two faces, a split node's
faces take the copy's id, a node that joins the boundary (a split copy, or an interior node at
the end of a new crack) appends a row, and the rows whose faces changed get new face lists.
A copy's row starts from its parent's contact history, since it stands where the parent stood
and touches what the parent touched. Faces and rows are numbered in the order they appear
(the first build: the faces by edge, the rows by node id). ``energy`` evaluates the energy
stored in the contact springs with the same dispatch as the step
(fragdem.contact.dispatch.contact_forces); ``state_before`` puts the lists of before the last
update back for as long as the insertion needs them to book its energy.
"""

from __future__ import annotations

from contextlib import contextmanager

import numba
import numpy as np

from fragdem.contact.carry import carry_histories, carry_platen_histories, dense_face_map
from fragdem.contact.candidates import CandidateList, with_room
from fragdem.contact.dispatch import contact_forces
from fragdem.contact.faces import node_face_incidence, nodes_on_faces, range_rows, rows_near
from fragdem.contact.nearest import contact_lanes
from fragdem.contact.nearest_terms import force_quantum
from fragdem.contact.rowgrid import RowGrid, longest_edge
from fragdem.fracture.topology import contact_faces
from fragdem.kernels.bundles import Contact, ContactLaw, EntryPlan
from fragdem.kernels.enumerations import INTACT, N_PLATEN, N_SCALARS, SHEAR_SLOTS
from fragdem.mesh.geometry import element_edge_lengths


EVERY = np.zeros(0, np.int64)
"""``Contact.faces_used`` / ``nodes_used`` of a bundle over every row: every face and node."""


class ContactLists:
    """Contact faces, boundary rows, candidate lists and histories of one model (see module).

    Buffers with room for every face and row the mesh can have (3 m: every element edge a face
    on each side, every corner its own node), of which the first ``n_faces`` / ``n_rows`` are in
    use; the properties are views of those. Faces: ``faces`` (F, 2) node ids a -> b,
    ``face_element``, ``face_local_edge``, ``face_length`` and ``indenter_face_length``
    reference lengths (the latter 0 on crack faces), ``face_body``; ``face_of`` (m, 3) the face
    of each element edge (-1: none). Rows: ``boundary_nodes`` (B,), ``node_row`` (3m,) the row
    of each node (-1: none), ``node_face_range`` (B, 2) each row's faces in ``node_face_ids``
    (ascending), ``indenter_shear`` (B, 3), ``platen_shear`` (B, P, 3) the same per platen
    (fragdem.platens), ``slot_face`` / ``slot_spring`` the body-contact
    history (B, SHEAR_SLOTS[, 2]); ``bodies_touch``: body contact is on."""

    def __init__(self, model):
        self.law = ContactLaw(normal_stiffness=float(model.normal_stiffness),
                              shear_stiffness=float(model.shear_stiffness), friction=float(model.friction),
                              adhesion=float(model.adhesion), depth_limit=float(model.contact_depth_limit),
                              skin=float(model.contact_skin))
        # faces up to twice the deepest accepted depth weigh in a contact's tributary length
        # (fragdem.contact.nearest), hence cutoff >= 2 depth_limit + skin
        self.candidates = CandidateList(cutoff=2.0 * model.contact_depth_limit + model.contact_skin,
                                        skin=model.contact_skin)
        # the fixed-point unit of the body-contact force sums, from the longest edge (any face)
        longest = float(np.max(element_edge_lengths(model.reference_nodes, model.triangles)))
        self.quantum = force_quantum(model.normal_stiffness, model.contact_depth_limit, model.adhesion, longest)
        m = int(model.n_elements)
        room = 3 * m
        self.n_faces = 0
        self.face_buffer = np.zeros((room, 2), np.int64)
        self.face_element_buffer = np.zeros(room, np.int64)
        self.face_local_edge_buffer = np.zeros(room, np.int64)
        self.face_length_buffer = np.zeros(room)
        self.indenter_face_length_buffer = np.zeros(room)
        self.face_body_buffer = np.zeros(room, np.int64)
        self.face_of = np.full((m, 3), -1, np.int64)
        self.n_rows = 0
        self.row_node_buffer = np.zeros(room, np.int64)
        self.node_row = np.full(room, -1, np.int64)
        self.node_face_range_buffer = np.zeros((room, 2), np.int64)
        self.node_face_pool = np.zeros(0, np.int64)
        self.n_pool = 0
        self.indenter_shear_buffer = np.zeros((room, 3))
        self.platen_shear_buffer = np.zeros((room, len(model.platens), 3))
        self.slot_face_buffer = np.full((room, SHEAR_SLOTS), -1, np.int64)
        self.slot_spring_buffer = np.zeros((room, SHEAR_SLOTS, 2))
        self.lane_force = contact_lanes(0, 1)
        self.bodies_touch = False
        self._undo = None
        # the rows by cell, with every full build of the candidate lists (positions within
        # skin / 2 of the cells', and one step's move: hence a slack of one skin), and a bound on
        # any element edge's current length until the next full build (its length then + skin)
        self.row_grid = RowGrid(room, slack=float(model.contact_skin))
        self.edge_bound = 0.0
        self.energy_force = np.zeros((room, 2))      # scratch forces of ``energy`` (zero between calls)

    # ------------------------------------------------------------------ views of the buffers
    faces = property(lambda self: self.face_buffer[: self.n_faces])
    face_element = property(lambda self: self.face_element_buffer[: self.n_faces])
    face_local_edge = property(lambda self: self.face_local_edge_buffer[: self.n_faces])
    face_length = property(lambda self: self.face_length_buffer[: self.n_faces])
    indenter_face_length = property(lambda self: self.indenter_face_length_buffer[: self.n_faces])
    face_body = property(lambda self: self.face_body_buffer[: self.n_faces])
    boundary_nodes = property(lambda self: self.row_node_buffer[: self.n_rows])
    node_face_range = property(lambda self: self.node_face_range_buffer[: self.n_rows])
    node_face_ids = property(lambda self: self.node_face_pool[: self.n_pool])
    indenter_shear = property(lambda self: self.indenter_shear_buffer[: self.n_rows])
    platen_shear = property(lambda self: self.platen_shear_buffer[: self.n_rows])
    slot_face = property(lambda self: self.slot_face_buffer[: self.n_rows])
    slot_spring = property(lambda self: self.slot_spring_buffer[: self.n_rows])

    def bundle(self) -> Contact:
        """The lists as the step takes them (views: the step advances the histories in place)."""
        c = self.candidates
        watched, watched_x = c.watched()
        return Contact(self.bodies_touch, self.boundary_nodes, self.node_face_range, self.node_face_ids, self.faces,
                       self.face_body, self.face_length, self.indenter_face_length, self.indenter_shear,
                       self.platen_shear, self.slot_face, self.slot_spring, c.ranges, EntryPlan(*c.plan), self.lane_force, self.quantum,
                       watched, watched_x, EVERY, EVERY)

    # ------------------------------------------------------------------ the whole lists
    def rebuild(self, topo, fragment, n_fragments: int, x, reference_x, node_elem_range, node_elem_id,
                split_parents: np.ndarray | None = None) -> None:
        """Faces, rows, histories and candidate lists worked out from the whole topology (at the
        start, or after cracks put in by hand). Histories carry over by node id and by face
        (element and local edge); ``split_parents`` (new,) the parent of each node made since
        the last call (ids from n - new on), whose history a copy takes."""
        n = x.shape[0]
        face_element, face_local_edge = contact_faces(topo)
        faces = np.stack([topo.triangles[face_element, face_local_edge],
                          topo.triangles[face_element, (face_local_edge + 1) % 3]], axis=1)
        boundary = nodes_on_faces(faces, n)
        node_face_ptr, node_face_ids = node_face_incidence(faces, boundary)
        old_to_new = dense_face_map(3 * self.face_element + self.face_local_edge, 3 * face_element + face_local_edge,
                                    3 * topo.n_elements)
        parents = np.zeros(0, np.int64) if split_parents is None else np.asarray(split_parents, dtype=np.int64)
        by_node = np.argsort(self.boundary_nodes, kind="stable")       # the carry takes rows in node order
        shear, slot_face, slot_spring, _ = carry_histories(self.boundary_nodes[by_node], self.indenter_shear[by_node],
                                                           self.slot_face[by_node], self.slot_spring[by_node],
                                                           parents, n - parents.size, boundary, old_to_new)
        platen_shear = carry_platen_histories(self.boundary_nodes[by_node], self.platen_shear[by_node], parents,
                                              n - parents.size, boundary, old_to_new)
        f, b = faces.shape[0], boundary.shape[0]
        self.n_faces, self.n_rows = f, b
        self.face_buffer[:f] = faces
        self.face_element_buffer[:f] = face_element
        self.face_local_edge_buffer[:f] = face_local_edge
        self.face_of[:] = -1
        self.face_of[face_element, face_local_edge] = np.arange(f)
        reference_length = np.linalg.norm(reference_x[faces[:, 1]] - reference_x[faces[:, 0]], axis=1)
        self.face_length_buffer[:f] = reference_length
        # the rigid indenter presses on the outer surface: crack faces (which run into the
        # body from a split surface node) add nothing to a node's tributary length for it
        outer = topo.edge_elements[topo.element_edges[face_element, face_local_edge], 1] < 0
        self.indenter_face_length_buffer[:f] = np.where(outer, reference_length, 0.0)
        self.face_body_buffer[:f] = fragment[face_element]
        self.row_node_buffer[:b] = boundary
        self.node_row[:] = -1
        self.node_row[boundary] = np.arange(b)
        self.node_face_pool = node_face_ids.copy()
        self.n_pool = node_face_ids.shape[0]
        self.node_face_range_buffer[:b, 0] = node_face_ptr[:-1]
        self.node_face_range_buffer[:b, 1] = node_face_ptr[1:]
        self.indenter_shear_buffer[:b] = shear
        self.platen_shear_buffer[:b] = platen_shear
        self.slot_face_buffer[:b] = slot_face
        self.slot_spring_buffer[:b] = slot_spring
        self.lane_force = contact_lanes(n, numba.get_num_threads())
        # faces take part in contact as soon as there is a crack (its faces start coincident
        # and must not interpenetrate) or more than one body
        self.bodies_touch = bool(n_fragments > 1 or np.any(topo.edge_state != INTACT))
        self._undo = None
        self.rebuild_candidates(x, topo.triangles, node_elem_range, node_elem_id)

    def rebuild_candidates(self, x, triangles, node_elem_range, node_elem_id) -> None:
        """Build the candidate lists afresh at positions x, and the rows' grid with them
        (nothing to do without body contact)."""
        if not self.bodies_touch:
            return
        self.candidates.build(x, self.faces, self.face_element, triangles, self.boundary_nodes, self.face_body,
                              node_elem_range, node_elem_id)
        self.edge_bound = float(longest_edge(x, triangles)) + self.law.skin
        self.row_grid.build(x, self.boundary_nodes, self.candidates.cutoff + self.law.skin + self.edge_bound)

    def remake_row_grid(self, x) -> None:
        """The rows' grid again (after a restore), at the positions the rebuild rule measures
        from (x (n, 2) for a node it does not watch): the same rows near any change as with the
        grid the run had (``rows_near`` is exact; the grid only gathers)."""
        if self.bodies_touch:
            at = np.array(x, dtype=np.float64)
            nodes, reference = self.candidates.watched()
            at[nodes] = reference
            self.row_grid.build(at, self.boundary_nodes, self.candidates.cutoff + self.law.skin + self.edge_bound)

    # ------------------------------------------------------------------ a crack insertion
    def update(self, topo, fragment, x, reference_x, node_elem_range, node_elem_id, node_elem_corner, new_edges,
               parents, moved, changed) -> np.ndarray:
        """The lists after a crack insertion, changed where it cracked (module docstring).

        ``new_edges`` the edges it cracked; ``parents`` (new,) the node each node it made
        (ids n - new .. n - 1) was split from; ``moved`` the elements that took new fragment
        labels; ``changed`` the nodes whose surroundings changed (``fragdem.solver``). The
        incidence arrays are those of the new topology. Returns the rows near ``changed``
        (``rows_near``), whose candidate lists were rebuilt (all were, when the lists could not
        be refreshed) and whose energy the insertion compares."""
        tri, n = topo.triangles, x.shape[0]
        first_face, first_row, old_n = self.n_faces, self.n_rows, n - parents.shape[0]
        # the new crack faces, side 0 then side 1 of each edge
        side_element = topo.edge_elements[new_edges].ravel()
        side_edge = np.repeat(new_edges, 2)
        local = np.argmax(topo.element_edges[side_element] == side_edge[:, None], axis=1)
        new_faces = np.arange(first_face, first_face + side_element.shape[0])
        self.n_faces += new_faces.shape[0]
        self.face_element_buffer[new_faces] = side_element
        self.face_local_edge_buffer[new_faces] = local
        self.face_of[side_element, local] = new_faces
        # faces whose ends changed: the new ones, and those of the elements now at a new node
        fans = node_elem_id[range_rows(np.arange(old_n, n), node_elem_range)[1]]
        touched_faces = self.face_of[fans].ravel()
        dirty = np.unique(np.concatenate([touched_faces[touched_faces >= 0], new_faces]))
        old_dirty = dirty[dirty < first_face]
        undo = {"faces": (old_dirty, self.face_buffer[old_dirty].copy())}
        old_ends = self.face_buffer[old_dirty].ravel()
        e, k = self.face_element_buffer[dirty], self.face_local_edge_buffer[dirty]
        self.face_buffer[dirty, 0] = tri[e, k]
        self.face_buffer[dirty, 1] = tri[e, (k + 1) % 3]
        ends = self.face_buffer[new_faces]
        self.face_length_buffer[new_faces] = np.linalg.norm(reference_x[ends[:, 1]] - reference_x[ends[:, 0]], axis=1)
        self.indenter_face_length_buffer[new_faces] = 0.0
        # the bodies of the faces that changed or whose element took a new label
        moved_faces = self.face_of[moved].ravel()
        relabel = np.unique(np.concatenate([dirty, moved_faces[moved_faces >= 0]]))
        kept = relabel[relabel < first_face]
        undo["face_body"] = (kept, self.face_body_buffer[kept].copy())
        self.face_body_buffer[relabel] = fragment[self.face_element_buffer[relabel]]
        # rows for the nodes that joined the boundary, in node order; a copy takes its
        # parent's history
        new_ends = np.unique(self.face_buffer[dirty].ravel())
        joining = new_ends[self.node_row[new_ends] < 0]
        rows = np.arange(first_row, first_row + joining.shape[0])
        self.n_rows += joining.shape[0]
        self.row_node_buffer[rows] = joining
        self.node_row[joining] = rows
        self.indenter_shear_buffer[rows] = (0.0, -1.0, 0.0)     # no side yet (fragdem.contact.indenter)
        self.platen_shear_buffer[rows] = (0.0, -1.0, 0.0)
        self.slot_face_buffer[rows] = -1
        self.slot_spring_buffer[rows] = 0.0
        copies = joining >= old_n
        parent_rows = self.node_row[parents[joining[copies] - old_n]]
        inherit = parent_rows >= 0
        to, source = rows[copies][inherit], parent_rows[inherit]
        self.indenter_shear_buffer[to] = self.indenter_shear_buffer[source]
        self.platen_shear_buffer[to] = self.platen_shear_buffer[source]
        self.slot_face_buffer[to] = self.slot_face_buffer[source]
        self.slot_spring_buffer[to] = self.slot_spring_buffer[source]
        # new face lists of the rows whose faces changed
        affected = np.unique(self.node_row[np.concatenate([old_ends, new_ends])])
        undo["node_face_range"] = (affected[affected < first_row],
                                   self.node_face_range_buffer[affected[affected < first_row]].copy())
        self._list_faces(affected, node_elem_range, node_elem_id, node_elem_corner)
        if self.lane_force.shape[1] != n:
            self.lane_force = contact_lanes(n, numba.get_num_threads())
        undo["bodies_touch"] = self.bodies_touch
        self.bodies_touch = True
        undo["sizes"] = (first_face, first_row)
        # the candidate lists: the rows near the change refreshed, or all built afresh
        c = self.candidates
        undo["plan"] = (c.ranges, c.plan)       # the lists before (kept as they are by a full build)
        undo["candidates"] = None
        self._undo = undo
        if c.needs_rebuild(x, self.law.skin):
            self.rebuild_candidates(x, tri, node_elem_range, node_elem_id)
            return self.rows_near(x, changed, tri, node_elem_range, node_elem_id)
        self.row_grid.add(x, rows, joining)
        near = self.rows_near(x, changed, tri, node_elem_range, node_elem_id)
        nodes = self.row_node_buffer[near]
        # every face within the refresh's cutoff of a row has an end (a row) within that plus
        # the longest edge of it
        around = self.row_grid.near(x[nodes], c.cutoff + self.law.skin + self.edge_bound)
        near_faces = np.unique(self.node_face_pool[range_rows(around, self.node_face_range_buffer)[1]])
        before = c.refresh(x, self.faces, self.face_element, self.face_body, tri, node_elem_range, node_elem_id,
                           self.boundary_nodes, near, near_faces)
        if before is None:
            self.rebuild_candidates(x, tri, node_elem_range, node_elem_id)
        else:
            undo["candidates"] = (near[near < first_row], before[near < first_row])
        return near

    def _list_faces(self, rows, node_elem_range, node_elem_id, node_elem_corner) -> None:
        """Append the face lists of ``rows`` (ascending face ids: the faces of the elements at
        the row's node that start or end at the node) to the pool and point the rows at them."""
        nodes = self.row_node_buffer[rows]
        owner, where = range_rows(nodes, node_elem_range)
        owner = np.repeat(np.arange(rows.shape[0]), np.diff(owner))
        e, corner = node_elem_id[where], node_elem_corner[where]
        both = np.concatenate([self.face_of[e, corner], self.face_of[e, (corner + 2) % 3]])
        owner = np.concatenate([owner, owner])
        keep = both >= 0
        both, owner = both[keep], owner[keep]
        order = np.lexsort((both, owner))
        both, owner = both[order], owner[order]
        counts = np.bincount(owner, minlength=rows.shape[0])
        start = self.n_pool
        self.node_face_pool = with_room(self.node_face_pool, start + both.shape[0])
        self.node_face_pool[start:start + both.shape[0]] = both
        self.n_pool = start + both.shape[0]
        offsets = start + np.concatenate([[0], np.cumsum(counts)])
        self.node_face_range_buffer[rows, 0] = offsets[:-1]
        self.node_face_range_buffer[rows, 1] = offsets[1:]

    @contextmanager
    def state_before(self):
        """The lists as they were before the last ``update`` (the bundle they make), for as
        long as the block runs; the updated lists are put back after it."""
        undo = self._undo
        if undo is None:
            raise RuntimeError("ContactLists.state_before: no update to undo")
        swapped = []
        for name, buffer in (("faces", self.face_buffer), ("face_body", self.face_body_buffer),
                             ("node_face_range", self.node_face_range_buffer)):
            index, values = undo[name]
            swapped.append((buffer, index, buffer[index].copy()))
            buffer[index] = values
        sizes = (self.n_faces, self.n_rows)
        self.n_faces, self.n_rows = undo["sizes"]
        c = self.candidates
        ranges, plan = undo["plan"]
        if undo["candidates"] is not None:          # refreshed in place: the old ranges back
            rows, old = undo["candidates"]
            current = c.restore_ranges(rows, old)
        try:
            bundle = self.bundle()._replace(bodies_touch=undo["bodies_touch"], candidate_range=ranges[: self.n_rows],
                                            plan=EntryPlan(*plan))
            yield bundle
        finally:
            if undo["candidates"] is not None:
                c.restore_ranges(rows, current)
            self.n_faces, self.n_rows = sizes
            for buffer, index, values in swapped:
                buffer[index] = values

    # ------------------------------------------------------------------ rows and energies
    def rows_near(self, x, changed, triangles, node_elem_range, node_elem_id, n_rows: int | None = None) -> np.ndarray:
        """The rows (ascending; of the first ``n_rows``, all by default) whose contact lists
        and energy an insertion that changed the nodes ``changed`` can have changed: rows
        within cutoff + skin + L of a changed node, L the longest current edge of the elements
        at the changed nodes.

        Why that reach: a row's energy is a function of its own faces, its candidate faces
        (within the cutoff of its node; a changed face has a changed end and is an edge of an
        element at it), the fans at their ends and the elements of its plan (within the skin
        of its node: a changed element has a changed corner), and the grouping of its
        candidates by body (a split body's corners are all changed nodes). A row beyond the
        reach has the same data before and after, so its energy cancels from the difference."""
        n_rows = self.n_rows if n_rows is None else n_rows
        if changed.size == 0 or n_rows == 0:
            return np.zeros(0, np.int64)
        fans = node_elem_id[range_rows(changed, node_elem_range)[1]]
        corners = x[triangles[fans]]
        longest = float(np.max(np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2)))
        reach = self.candidates.cutoff + self.law.skin + longest
        around = self.row_grid.near(x[changed], reach)
        rows = rows_near(x[self.row_node_buffer[around]], around, x[changed], reach)
        return rows[rows < n_rows]

    def energy(self, contact: Contact, x, travel: float, loading, rows: np.ndarray | None = None,
               platen_state: np.ndarray | None = None) -> float:
        """Energy stored in the contact springs (indenter, platens where ``platen_state`` puts
        them, and body contact) of the boundary rows
        ``rows`` (all by default) at positions x (n, 2), with the contact lists ``contact``
        (a ``bundle``, or the lists before an insertion, ``state_before``), evaluated on copies
        of the shear histories (nothing in the state changes). Crack insertion compares it
        before and after: node-to-face contact is not continuous across a topology change (a
        new crack face beside a node pressed into the surface can be nearer than the face it
        pressed on), and the difference is booked as insertion energy. The cushion springs are
        left out: a split arc node's copies keep their own elements' shares of its stiffness
        and stand where it stood, so an insertion does not change their energy."""
        n = x.shape[0]
        if rows is None:
            force = np.zeros((n, 2))
        else:                       # the rows alone (their ranges point into the whole lists)
            contact = contact._replace(boundary_nodes=contact.boundary_nodes[rows],
                                       node_face_range=contact.node_face_range[rows],
                                       indenter_shear=contact.indenter_shear[rows],
                                       platen_shear=contact.platen_shear[rows],
                                       slot_face=contact.slot_face[rows], slot_spring=contact.slot_spring[rows])
            faces = [contact.node_face_ids[range_rows(np.arange(rows.shape[0]), contact.node_face_range)[1]],
                     contact.slot_face[contact.slot_face >= 0]]
            if contact.bodies_touch:        # (no candidate lists before the first crack)
                candidate_range = contact.candidate_range[rows]
                faces.append(contact.plan.face_ids[range_rows(np.arange(rows.shape[0]), candidate_range)[1]])
                contact = contact._replace(candidate_range=candidate_range)
            faces_used = np.unique(np.concatenate(faces))
            nodes_used = np.unique(np.concatenate([contact.boundary_nodes, contact.faces[faces_used].ravel()]))
            contact = contact._replace(faces_used=faces_used, nodes_used=nodes_used)
            force = self.energy_force[:n]
        contact = contact._replace(indenter_shear=contact.indenter_shear.copy(),
                                   platen_shear=contact.platen_shear.copy(), slot_face=contact.slot_face.copy(),
                                   slot_spring=contact.slot_spring.copy(), lane_force=self.lane_force)
        no_cushion = loading._replace(cushion_nodes=loading.cushion_nodes[:0], cushion=loading.cushion[:0])
        if platen_state is None and loading.platen_box.shape[0] > 0:
            raise ValueError("ContactLists.energy: the loading has platens; pass their platen_state")
        platens = np.zeros((0, N_PLATEN)) if platen_state is None else platen_state.copy()
        stored = float(contact_forces(x, travel, contact, self.law, no_cushion, force, np.zeros(N_SCALARS),
                                      np.empty(4), platens)[2])
        if rows is not None:
            force[contact.nodes_used] = 0.0
        return stored
