"""The contact lists of a cracking model, kept up to date as its topology changes.

``ContactLists`` owns everything contact needs that depends on the topology: the boundary
faces (outer surface and crack faces) and their nodes (the boundary rows), each row's faces,
the candidate lists and their entered-body plan (fragdem.contact.grid.CandidateList), the
shear histories of the indenter and of body contact, and the fixed-point force lanes. After a
crack insertion ``rebuild`` works them out for the new topology and carries the histories
over (by node id, and by a face key that survives renumbering); ``energy`` evaluates the
energy stored in the contact springs with the same dispatch as the step
(fragdem.contact.dispatch.contact_forces).
"""

from __future__ import annotations

import numba
import numpy as np

from fragdem.contact.dispatch import contact_forces
from fragdem.contact.carry import carry_histories, dense_face_map
from fragdem.contact.faces import csr_rows, node_face_incidence, nodes_on_faces, rows_near
from fragdem.contact.grid import CandidateList
from fragdem.contact.nearest import contact_lanes
from fragdem.contact.nearest_terms import force_quantum
from fragdem.contact.springs import empty_shear_history
from fragdem.fracture.topology import contact_faces, face_nodes
from fragdem.kernels.bundles import Contact, ContactLaw, EntryPlan
from fragdem.kernels.enumerations import INTACT, N_SCALARS, SHEAR_SLOTS
from fragdem.mesh.geometry import element_edge_lengths


class ContactLists:
    """Contact faces, boundary rows, candidate lists and histories of one model (see module).

    Arrays (F faces, B boundary rows): ``faces`` (F, 2), ``face_element`` (F,), ``face_id``
    (F,) the stable key 3 e + k of element e's local edge k, ``face_length`` and
    ``indenter_face_length`` (F,) reference lengths (the latter 0 on crack faces),
    ``face_body`` (F,), ``boundary_nodes`` (B,) ascending, ``node_face_ptr`` / ``node_face_ids``
    the CSR of each row's faces, ``indenter_shear`` (B, 3), ``slot_face`` / ``slot_spring``
    the body-contact history (B, SHEAR_SLOTS[, 2]); ``bodies_touch``: body contact is on."""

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
        self.faces = np.zeros((0, 2), np.int64)
        self.face_element = np.zeros(0, np.int64)
        self.face_id = np.zeros(0, np.int64)
        self.face_length = np.zeros(0)
        self.indenter_face_length = np.zeros(0)
        self.face_body = np.zeros(0, np.int64)
        self.boundary_nodes = np.zeros(0, np.int64)
        self.node_face_ptr = np.zeros(1, np.int64)
        self.node_face_ids = np.zeros(0, np.int64)
        self.indenter_shear = np.zeros((0, 3))
        self.slot_face, self.slot_spring = empty_shear_history(0, SHEAR_SLOTS)
        self.lane_force = contact_lanes(0, 1)
        self.bodies_touch = False

    def bundle(self) -> Contact:
        """The lists as the step takes them (views: the step advances the histories in place).
        Crack insertion replaces these arrays rather than writing into them (and moves no
        node), so a bundle taken before an insertion still describes the contact before it."""
        c = self.candidates
        return Contact(self.bodies_touch, self.boundary_nodes, _ranges(self.node_face_ptr), self.node_face_ids,
                       self.faces, self.face_body, self.face_length, self.indenter_face_length, self.indenter_shear,
                       self.slot_face, self.slot_spring, _ranges(c.ptr), EntryPlan(*c.plan), self.lane_force,
                       self.quantum, c.watched_nodes, c.reference_x)

    def rebuild(self, topo, fragment, n_fragments: int, x, reference_x, node_elem_ptr, node_elem_id,
                split_parents: np.ndarray | None = None, changed: np.ndarray | None = None) -> np.ndarray | None:
        """Faces, boundary rows, contact histories and candidate lists after a topology change.

        ``x``, ``reference_x`` (n, 2) the active node rows; ``node_elem_ptr``, ``node_elem_id``
        the node -> element incidence of the new topology; ``fragment`` (m,) the fragment of
        each element. ``split_parents`` (new,) int64: the parent of each node just created by
        splitting (ids n_old..n-1, -1 for none); a copy inherits its parent's contact history,
        since it sits where the parent was and touches what the parent touched. ``changed``:
        the nodes whose surroundings changed; with them the candidate lists of the rows near
        them are rebuilt and the others kept (``CandidateList.refresh``), when they can be,
        instead of building every list afresh, and those rows (``rows_near``) are returned
        (None without ``changed``)."""
        n = x.shape[0]
        face_element, face_local_edge = contact_faces(topo)
        faces = face_nodes(topo, face_element, face_local_edge)
        reference_length = np.linalg.norm(reference_x[faces[:, 1]] - reference_x[faces[:, 0]], axis=1)
        boundary = nodes_on_faces(faces, n)
        node_face_ptr, node_face_ids = node_face_incidence(faces, boundary)
        # carry contact histories over by node id and by stable face key (3 element + local edge)
        keys = 3 * face_element + face_local_edge
        old_to_new = dense_face_map(self.face_id, keys, 3 * topo.n_elements)   # old face id -> new (or -1)
        parents = np.zeros(0, np.int64) if split_parents is None else np.asarray(split_parents, dtype=np.int64)
        indenter_shear, slot_face, slot_spring, old_row = carry_histories(
            self.boundary_nodes, self.indenter_shear, self.slot_face, self.slot_spring, parents, n - parents.size,
            boundary, old_to_new)
        self.indenter_shear, self.slot_face, self.slot_spring = indenter_shear, slot_face, slot_spring
        self.boundary_nodes, self.face_id = boundary, keys
        self.node_face_ptr, self.node_face_ids = node_face_ptr, node_face_ids
        # one fixed-point force sum per thread (fragdem.contact.nearest.face_contact), kept
        # until the nodes change
        self.lane_force = contact_lanes(n, numba.get_num_threads())
        self.face_body = fragment[face_element]
        self.faces, self.face_element, self.face_length = faces, face_element, reference_length
        # the rigid indenter presses on the outer surface: crack faces (which run into the
        # body from a split surface node) add nothing to a node's tributary length for it
        outer = topo.edge_elements[topo.element_edges[face_element, face_local_edge], 1] < 0
        self.indenter_face_length = np.where(outer, reference_length, 0.0)
        # faces take part in contact as soon as there is a crack (its faces start coincident
        # and must not interpenetrate) or more than one body
        self.bodies_touch = bool(n_fragments > 1 or np.any(topo.edge_state != INTACT))
        rows = None
        if changed is not None:
            rows = self.rows_near(x, changed, topo.triangles, node_elem_ptr, node_elem_id)
        if rows is not None and self.bodies_touch and self.candidates.refresh(
                x, self.faces, self.face_element, topo.triangles, self.boundary_nodes, self.face_body,
                node_elem_ptr, node_elem_id, rows, old_row, old_to_new):
            return rows
        self.rebuild_candidates(x, topo.triangles, node_elem_ptr, node_elem_id)
        return rows

    def rebuild_candidates(self, x, triangles, node_elem_ptr, node_elem_id) -> None:
        """Build the candidate lists afresh at positions x (nothing to do without body contact)."""
        if not self.bodies_touch:
            return
        self.candidates.build(x, self.faces, self.face_element, triangles, self.boundary_nodes, self.face_body,
                              node_elem_ptr, node_elem_id)

    def rows_near(self, x, changed, triangles, node_elem_ptr, node_elem_id,
                  boundary_nodes: np.ndarray | None = None) -> np.ndarray:
        """The rows of ``boundary_nodes`` (the current rows by default) whose contact lists
        and energy an insertion that changed the nodes ``changed`` can have changed: rows
        within cutoff + skin + L of a changed node, L the longest current edge of the elements
        at the changed nodes.

        Why that reach: a row's energy is a function of its own faces, its candidate faces
        (within the cutoff of its node; a changed face has a changed end and is an edge of an
        element at it), the fans at their ends and the elements of its plan (within the skin
        of its node: a changed element has a changed corner), and the grouping of its
        candidates by body (a split body's corners are all changed nodes). A row beyond the
        reach has the same data before and after, so its energy cancels from the difference
        (to round-off: face and body ids are renumbered)."""
        boundary_nodes = self.boundary_nodes if boundary_nodes is None else boundary_nodes
        if changed.size == 0 or boundary_nodes.size == 0:
            return np.zeros(0, np.int64)
        fans = node_elem_id[csr_rows(changed, node_elem_ptr)[1]]
        corners = x[triangles[fans]]
        longest = float(np.max(np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2)))
        reach = self.candidates.cutoff + self.law.skin + longest
        return rows_near(x, boundary_nodes, x[changed], reach)

    def energy(self, contact: Contact, x, travel: float, loading, rows: np.ndarray | None = None) -> float:
        """Energy stored in the contact springs (indenter and body contact) of the boundary rows
        ``rows`` (all by default) at positions x (n, 2), with the contact lists ``contact``
        (a ``bundle``, possibly of an earlier topology), evaluated on copies of the shear
        histories (nothing in the state changes). Crack insertion compares it before and
        after: node-to-face contact is not continuous across a topology change (a new crack
        face beside a node pressed into the surface can be nearer than the face it pressed
        on), and the difference is booked as insertion energy. The cushion springs are left
        out: a split arc node's copies keep their own elements' shares of its stiffness and
        stand where it stood, so an insertion does not change their energy."""
        n = x.shape[0]
        if rows is not None:        # the rows alone (their ranges point into the whole lists)
            contact = contact._replace(boundary_nodes=contact.boundary_nodes[rows],
                                       node_face_range=contact.node_face_range[rows],
                                       indenter_shear=contact.indenter_shear[rows],
                                       slot_face=contact.slot_face[rows], slot_spring=contact.slot_spring[rows],
                                       candidate_range=contact.candidate_range[rows])
        contact = contact._replace(indenter_shear=contact.indenter_shear.copy(), slot_face=contact.slot_face.copy(),
                                   slot_spring=contact.slot_spring.copy(), lane_force=self.lane_force)
        no_cushion = loading._replace(cushion_nodes=loading.cushion_nodes[:0], cushion=loading.cushion[:0])
        return float(contact_forces(x, travel, contact, self.law, no_cushion, np.zeros((n, 2)),
                                    np.zeros(N_SCALARS), np.empty(4))[2])


def _ranges(ptr: np.ndarray) -> np.ndarray:
    """(B, 2) int64 [start, stop) of each row of CSR offsets ``ptr`` (B + 1,)."""
    return np.stack([ptr[:-1], ptr[1:]], axis=1)
