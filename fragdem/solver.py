"""Time loop driver: owns the State and the fracture topology, advances them, takes snapshots.

A snapshot at step s reports the state at t_s: positions x_s, velocities
v_s = (v_{s-1/2} + v_{s+1/2}) / 2, stress at x_s, and the energy balance

    W_ext = W_indenter + W_gravity + E_kinetic(t = 0)
    error = W_ext - (E_kinetic + E_strain + E_contact + D_damping + D_friction + D_viscoplastic + D_insertion)

(E_contact includes the springs of a disc's cushioned jaws, W_indenter their work on the
upper jaw's travel), with the leapfrog kinetic energy E_kinetic = v_{s-1/2} . M v_{s+1/2} / 2, the form for which
central differences conserve the energy of a linear system exactly (it differs from
|v_s|^2 M / 2 by O((omega dt)^2), which matters for stiff contact springs near the limit).
Taking a snapshot needs step s itself (v_{s+1/2} comes out of it), so the solver copies x and
v just before that step.

Fragmentation happens between steps: when the compiled loop reports failing elements, the
solver inserts cracks (node splitting), relabels fragments, updates their strengths and
rebuilds the node incidence, the contact faces and the candidate lists. Splitting copies
positions and velocities and partitions masses, so it changes no energy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from fragdem.contact.faces import (csr_rows, face_map, node_face_incidence, nodes_on_faces, plan_rows,
                                   remap_shear_history, row_map, rows_near)
from fragdem.contact.pairs import empty_shear_history
from fragdem.contact.grid import CandidateList
from fragdem.contact.indenter import indenter_contact
from fragdem.contact.nearest import contact_lanes, face_contact, force_quantum
from fragdem.fracture.fragments import fragment_areas, fragment_labels
from fragdem.fracture.split import insert_cracks_into, processing_order
from fragdem.fracture.topology import (build_topology, contact_faces, crackable_elements, elements_with_edge,
                                      face_nodes)
from fragdem.kernels.elements import strain_energy
from fragdem.kernels.enumerations import (CRACK_SHEAR, CRACK_TENSILE, DRIVEN, INTACT, N_CUSHION, N_VP,
                                          VH_DISSIPATION, VH_EFFECTIVE, VH_TENSILE_FACTOR)
from fragdem.kernels.viscoplastic import yield_values
from fragdem.kernels.step import (CONTACT_REBUILD, ELEMENTS_FAILED, FR_ACTIVE, FR_KP, FR_SEED,
                                  FR_SHEAR_OFFSET, FR_TENSILE_STATES_ONLY, IND_BONDED, IND_BOTTOM, IND_CUSHIONED,
                                  IND_HEIGHT, IND_PRESENT, IND_SPEED, IND_STOP, IND_XMAX, IND_XMIN, N_FRACTURE,
                                  N_INDENTER, advance)
from fragdem.kernels.incidence import node_element_csr
from fragdem.kernels.stress import element_rotations
from fragdem.mesh.geometry import element_edge_lengths
from fragdem.state import (CONTACT_ENERGY, EXTERNAL_WORK, FRICTION_ENERGY, INDENTER_FX, INDENTER_FY,
                           INDENTER_SPEED, INSERTION_ENERGY, POWER_PLUS, SHEAR_SLOTS, TIME, TRAVEL, State)

ROUNDOFF_STRAIN = 1e-8
"""Energy scales below that of this uniform strain over the body are round-off: the relative
energy error is not formed below them (reference coordinates alone carry ~1e-16 strains)."""


@dataclass(frozen=True)
class Snapshot:
    """State and energy balance at t_n. Arrays are copies; energies in J per metre thickness."""

    step: int
    time: float
    x: np.ndarray                 # (n, 2) [m]
    reference_x: np.ndarray       # (n, 2) [m]
    velocity: np.ndarray          # (n, 2) [m/s]
    mass: np.ndarray              # (n,) [kg/m]
    triangles: np.ndarray         # (m, 3) current node ids
    stress: np.ndarray            # (m, 4) [Pa]
    indenter_travel: float        # [m]
    indenter_force: float         # downward push of the indenter on the layer [N/m]
    indenter_force_x: float       # [N/m]
    kinetic_energy: float
    strain_energy: float
    contact_energy: float
    damping_energy: float
    friction_energy: float
    viscoplastic_energy: float    # viscoplastic dissipation
    insertion_energy: float       # contact energy removed by crack insertions at fixed positions
    external_work: float
    energy_error: float           # W_ext - sum of the energies above
    relative_energy_error: float  # |error| / max(|W_ext|, sum of energies)
    finite: bool                  # every position, velocity and stress is finite
    fragment: np.ndarray          # (m,) int64 fragment id of each element
    n_fragments: int
    fragment_area: np.ndarray     # (n_fragments,) reference areas [m^2]
    tensile_strength: np.ndarray  # (m,) current sigma_T [Pa], softened after flow (nan for non-fragmenting schemes)
    compressive_strength: np.ndarray  # (m,) current sigma_c [Pa]
    element_state: np.ndarray     # (m,) int8: 0 intact, 1 cracked in tension, 2 in shear, 3 both
    cracks: dict                  # edge arrays of the cracked edges: nodes (c,2), mode, time, misfit
    crack_counts: tuple[int, int]  # (tensile, shear)
    yield_function: np.ndarray    # (m,) Mohr-Coulomb F (eq 5) [Pa] (nan for schemes without flow)
    vp_effective_strain: np.ndarray  # (m,) effective viscoplastic strain
    vp_strain: np.ndarray         # (m, 4) viscoplastic strain (xx, yy, zz, xy), global frame
    yielding: np.ndarray          # (m,) int8 1 where the material flows (rate not zero)


class Solver:
    """Explicit dynamics of one Model. Use ``snapshot_at(step)`` to march and sample."""

    def __init__(self, model):
        self.model = model
        self.state = State.initial(model)
        s = self.state
        self.energy_floor = 0.5 * model.youngs_modulus * ROUNDOFF_STRAIN ** 2 * float(np.sum(model.area))
        # kinetic energy given at t = 0 (nodes tied to a moving indenter start with its speed)
        self.initial_energy = 0.5 * float(np.sum(s.mass[:, None] * s.v ** 2))
        self.indenter = self._indenter_vector(model)
        self.fracture = np.zeros(N_FRACTURE)
        m = model.n_elements
        self.topology = build_topology(model.triangles, model.n_nodes)
        self.tensile_strength = np.full(m, np.nan)
        self.compressive_strength = np.full(m, np.nan)
        # earliest time each element may crack: inf without an uncracked interior edge, and
        # after a crack in it or a neighbour, not before the crack could have run across it
        self.crack_after = np.full(m, np.inf)
        self.locked_until = np.zeros(m)
        self.mode = np.zeros(m, dtype=np.int8)
        self.ratio = np.zeros(m)
        self.plane_angle = np.zeros(m)
        self.pending_failures = False
        # faces up to twice the deepest accepted depth weigh in a contact's tributary length
        # (fragdem.contact.nearest), hence cutoff >= 2 depth_limit + skin
        self.candidates = CandidateList(cutoff=2.0 * model.contact_depth_limit + model.contact_skin,
                                        skin=model.contact_skin)
        # the fixed-point unit of the body-contact force sums, from the longest edge (any face)
        longest = float(np.max(element_edge_lengths(model.reference_nodes, model.triangles)))
        self.contact_quantum = force_quantum(model.normal_stiffness, model.contact_depth_limit, model.adhesion,
                                             longest)
        if model.fragmenting:
            self.fracture[FR_ACTIVE] = 1.0
            phi = model.friction_angle
            self.fracture[FR_KP] = math.tan(0.25 * math.pi + 0.5 * phi) ** 2
            self.fracture[FR_SHEAR_OFFSET] = 0.25 * math.pi - 0.5 * phi
            self.fracture[FR_SEED] = float(model.seed)
            self.fracture[FR_TENSILE_STATES_ONLY] = 1.0 if model.flows else 0.0
        if model.flows:
            self.vp_params = model.viscoplastic_parameters
            self.softening = tuple(np.ascontiguousarray(table, dtype=np.float64) for table in model.softening)
        else:   # placeholders of the right types (the elastic kernel does not read them)
            self.vp_params = np.zeros(N_VP)
            self.softening = tuple(np.zeros(1) for _ in range(3)) + (np.ones(1),)
        self._relabel()
        self._rebuild_lists()

    @staticmethod
    def _indenter_vector(model) -> np.ndarray:
        vector = np.zeros(N_INDENTER)
        ind = model.indenter
        if ind is not None:
            vector[IND_PRESENT] = 1.0
            vector[IND_BONDED] = 1.0 if ind.bonded else 0.0
            vector[IND_XMIN] = ind.centre_x - 0.5 * ind.width
            vector[IND_XMAX] = ind.centre_x + 0.5 * ind.width
            vector[IND_BOTTOM] = ind.bottom_y
            vector[IND_HEIGHT] = ind.height
            vector[IND_SPEED] = ind.speed
            vector[IND_STOP] = ind.stop_travel
            vector[IND_CUSHIONED] = 1.0 if ind.cushioned else 0.0
        return vector

    # ---------------------------------------------------------------- topology bookkeeping
    @property
    def crack_count(self) -> int:
        return int(np.count_nonzero(self.topology.edge_state != INTACT))

    def _relabel(self) -> None:
        """Fragments, their strengths and which elements can still crack."""
        topo, model = self.topology, self.model
        self.fragment, self.n_fragments = fragment_labels(topo.element_edges, topo.edge_elements, topo.edge_state)
        self.fragment_area = fragment_areas(self.fragment, model.area, self.n_fragments)
        if model.fragmenting:
            element_area = self.fragment_area[self.fragment]
            self.tensile_strength[:] = model.tensile_strength(element_area)
            self.compressive_strength[:] = model.compressive_strength(element_area)
            crackable = crackable_elements(topo.element_edges, topo.edge_elements, topo.edge_state)
            self.crack_after[:] = np.where(crackable, self.locked_until, np.inf)

    def _rebuild_lists(self, split_parents: np.ndarray | None = None,
                       changed: np.ndarray | None = None) -> np.ndarray | None:
        """Node incidence, contact faces, boundary nodes and contact histories after a change.

        ``split_parents`` (new,) int64: the parent of each node just created by splitting
        (ids n_old..n-1); a copy inherits its parent's contact history, since it sits where
        the parent was and touches what the parent touched. ``changed``: the nodes whose
        surroundings changed (``_changed_nodes``); with them the candidate lists of the rows
        near them are rebuilt and the others kept (``CandidateList.refresh``), when they can
        be, instead of building every list afresh, and those rows (``_rows_near``) are
        returned (None without ``changed``)."""
        s, topo = self.state, self.topology
        n = s.n_nodes
        s.node_elem_ptr, s.node_elem_id, s.node_elem_corner = node_element_csr(topo.triangles, n)
        self.driven_nodes = np.flatnonzero((s.dof_kind[:n, 0] == DRIVEN) | (s.dof_kind[:n, 1] == DRIVEN)).astype(np.int64)
        # a split arc node's copies keep the cushion shares of their own elements' arc edges
        if self.model.cushion is None:
            self.cushion_nodes, self.cushion_data = np.zeros(0, np.int64), np.zeros((0, N_CUSHION))
        else:
            self.cushion_nodes, self.cushion_data = self.model.cushion.node_arrays(topo.triangles, s.reference_x)
        face_element, face_local_edge = contact_faces(topo)
        faces = face_nodes(topo, face_element, face_local_edge)
        reference_length = np.linalg.norm(s.reference_x[faces[:, 1]] - s.reference_x[faces[:, 0]], axis=1)
        boundary = nodes_on_faces(faces, n)
        s.node_face_ptr, s.node_face_ids = node_face_incidence(faces, boundary)
        # carry contact histories over by node id and by stable face key (3 element + local edge)
        keys = 3 * face_element + face_local_edge
        old_nodes, old_shear = s.boundary_nodes, s.indenter_shear
        old_slot_face, old_slot_spring = s.slot_face, s.slot_spring
        if split_parents is not None and old_nodes.size:
            # copies of split nodes inherit their parents' rows
            row = np.searchsorted(old_nodes, split_parents)
            found = (split_parents >= 0) & (row < old_nodes.size)
            found[found] = old_nodes[row[found]] == split_parents[found]
            copies = np.arange(n - split_parents.size, n)[found]
            old_nodes = np.concatenate([old_nodes, copies])
            old_shear = np.concatenate([old_shear, old_shear[row[found]]])
            old_slot_face = np.concatenate([old_slot_face, old_slot_face[row[found]]])
            old_slot_spring = np.concatenate([old_slot_spring, old_slot_spring[row[found]]])
            order = np.argsort(old_nodes, kind="stable")
            old_nodes, old_shear = old_nodes[order], old_shear[order]
            old_slot_face, old_slot_spring = old_slot_face[order], old_slot_spring[order]
        indenter_shear = np.zeros((boundary.shape[0], 3))
        indenter_shear[:, 1] = -1.0       # no side yet (fragdem.contact.indenter)
        if old_nodes.size:
            where = np.searchsorted(boundary, old_nodes)
            keep = (where < boundary.size) & (boundary[np.minimum(where, boundary.size - 1)] == old_nodes)
            indenter_shear[where[keep]] = old_shear[keep]
        s.indenter_shear = indenter_shear
        old_to_new = face_map(s.face_id, keys)          # old face id -> new (or -1)
        if old_slot_face.shape[0] == 0:
            s.slot_face, s.slot_spring = empty_shear_history(boundary.shape[0], SHEAR_SLOTS)
        else:
            s.slot_face, s.slot_spring = remap_shear_history(old_nodes, s.face_id, old_slot_face, old_slot_spring,
                                                          boundary, keys, old_to_new)
        old_boundary = s.boundary_nodes
        s.boundary_nodes, s.face_id = boundary, keys
        # one fixed-point force sum per thread (fragdem.contact.nearest.face_contact), kept
        # until the nodes change
        self.contact_lane_force = contact_lanes(n, numba.get_num_threads())
        s.face_body = self.fragment[face_element]
        s.faces, s.face_element, s.face_length = faces, face_element, reference_length
        # the rigid indenter presses on the outer surface: crack faces (which run into the
        # body from a split surface node) add nothing to a node's tributary length for it
        outer = topo.edge_elements[topo.element_edges[face_element, face_local_edge], 1] < 0
        s.indenter_face_length = np.where(outer, reference_length, 0.0)
        # faces take part in contact as soon as there is a crack (its faces start coincident
        # and must not interpenetrate) or more than one body
        self.face_contact_on = bool(self.n_fragments > 1 or self.crack_count > 0)
        rows = None if changed is None else self._rows_near(s.boundary_nodes, changed)
        if rows is not None and self.face_contact_on and self.candidates.refresh(
                s.x[:n], s.faces, s.face_element, topo.triangles, s.boundary_nodes, s.face_body, s.node_elem_ptr,
                s.node_elem_id, rows, row_map(old_boundary, s.boundary_nodes), old_to_new):
            return rows
        self._rebuild_candidates()
        return rows

    def _rebuild_candidates(self) -> None:
        s = self.state
        if not self.face_contact_on:
            return
        self.candidates.build(s.x[: s.n_nodes], s.faces, s.face_element, self.topology.triangles,
                              s.boundary_nodes, s.face_body, s.node_elem_ptr, s.node_elem_id)

    def _insert_failures(self) -> None:
        """Crack the failing elements of the last step (descending overstress, ties by id)."""
        self.pending_failures = False
        failing = np.flatnonzero(self.mode != 0)
        if failing.size == 0:
            return
        order = failing[processing_order(failing, self.ratio[failing])]
        s, model, topo = self.state, self.model, self.topology
        old_n = s.n_nodes
        was_intact = topo.edge_state == INTACT
        now = float(s.scalars[TIME])
        old_contact, old_fragment = self._contact_inputs(), self.fragment
        inserted = insert_cracks_into(
            topo, order.astype(np.int64), self.mode[order], self.plane_angle[order],
            now, s.x, s.v, s.reference_x, s.mass, s.dof_kind, model.area, model.density)
        if inserted:
            # the elements on both sides of each new crack and their neighbours wait until a
            # crack running at max_crack_speed could have crossed them (fracture.max_crack_speed)
            new_edges = np.flatnonzero(was_intact & (topo.edge_state != INTACT))
            sides = topo.edge_elements[new_edges].ravel()
            sides = sides[sides >= 0]
            around = topo.edge_elements[topo.element_edges[sides].ravel()].ravel()
            touched = np.unique(np.concatenate([sides, around[around >= 0]]))
            self.locked_until[touched] = np.maximum(self.locked_until[touched], now + model.crack_delay[touched])
            s.n_nodes = self.topology.n_nodes
            self._relabel()
            parents = self._split_parents(old_n)
            changed = self._changed_nodes(sides, old_n, parents, old_fragment)
            rows = self._rebuild_lists(split_parents=parents, changed=changed)
            before = self._contact_energy_now(old_contact, self._rows_near(old_contact[1], changed))
            after = self._contact_energy_now(self._contact_inputs(), rows)
            s.scalars[INSERTION_ENERGY] += before - after

    def _contact_inputs(self) -> tuple:
        """The contact lists of the current topology, as ``_contact_energy_now`` takes them.
        Crack insertion replaces these arrays rather than writing into them (and moves no
        node), so the tuple still describes the contact before an insertion after it."""
        s, c = self.state, self.candidates
        return (self.face_contact_on, s.boundary_nodes, s.node_face_ptr, s.node_face_ids, s.faces, s.face_body,
                s.face_length, s.indenter_face_length, s.indenter_shear, c.ptr, c.plan, s.slot_face, s.slot_spring)

    def _changed_nodes(self, sides, old_n: int, parents, old_fragment) -> np.ndarray:
        """Nodes whose surroundings an insertion changed: the corners of the elements on both
        sides of the new crack edges (their faces are new, their fans regrouped), the new
        nodes and their parents, and, of each body that the insertion split, the corners of
        every part but the largest (its faces now bound several bodies, which the narrow
        phase tells apart)."""
        s, tri = self.state, self.topology.triangles
        pieces = [tri[sides].ravel(), np.arange(old_n, s.n_nodes), parents[parents >= 0]]
        # an old body split if its elements now carry more than one fragment label; a row
        # tells the parts apart only if it has candidates on two of them, hence near every
        # part but the largest, whose corners are all that need to count
        if self.n_fragments > old_fragment.max(initial=-1) + 1:         # cracks never join bodies
            # the parts of each old body (labels are 0 .. count - 1), their sizes in elements
            pair, size = np.unique(old_fragment * self.n_fragments + self.fragment, return_counts=True)
            body = pair // self.n_fragments
            parts = np.bincount(body)[body]
            split = parts > 1
            body, part, size = body[split], pair[split] % self.n_fragments, size[split]
            # per split body, all parts but its largest (the first of the largest)
            order = np.lexsort((-size, body))
            later = np.zeros(order.size, dtype=bool)
            later[1:] = body[order[1:]] == body[order[:-1]]
            pieces.append(tri[np.isin(self.fragment, part[order[later]])].ravel())
        return np.unique(np.concatenate(pieces)).astype(np.int64)

    def _rows_near(self, boundary_nodes: np.ndarray, changed: np.ndarray) -> np.ndarray:
        """The rows of ``boundary_nodes`` whose contact lists and energy an insertion that
        changed the nodes ``changed`` can have changed: rows within cutoff + skin + L of a changed
        node, L the longest current edge of the elements at the changed nodes.

        Why that reach: a row's energy is a function of its own faces, its candidate faces
        (within the cutoff of its node; a changed face has a changed end and is an edge of an
        element at it), the fans at their ends and the elements of its plan (within the skin
        of its node: a changed element has a changed corner), and the grouping of its
        candidates by body (a split body's corners are all changed nodes). A row beyond the
        reach has the same data before and after, so its energy cancels from the difference
        (to round-off: face and body ids are renumbered)."""
        if changed.size == 0 or boundary_nodes.size == 0:
            return np.zeros(0, np.int64)
        s = self.state
        x = s.x[: s.n_nodes]
        fans = s.node_elem_id[csr_rows(changed, s.node_elem_ptr)[1]]
        corners = x[self.topology.triangles[fans]]
        longest = float(np.max(np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2)))
        reach = self.candidates.cutoff + self.model.contact_skin + longest
        return rows_near(x, boundary_nodes, x[changed], reach)

    def _contact_energy_now(self, contact: tuple | None = None, rows: np.ndarray | None = None) -> float:
        """Energy stored in the contact springs (indenter and body contact) of the boundary rows
        ``rows`` (all by default) at the current positions, with the contact lists ``contact``
        (``_contact_inputs``; the current ones by default), evaluated on copies of the shear
        histories (nothing in the state changes). Crack insertion compares it
        before and after: node-to-face contact is not continuous across a topology change (a
        new crack face beside a node pressed into the surface can be nearer than the face it
        pressed on), and the difference is booked as insertion energy. Only the rows near the
        change are evaluated (``_rows_near``); the others cancel from the difference."""
        s, m = self.state, self.model
        (face_contact_on, boundary_nodes, node_face_ptr, node_face_ids, faces, face_body, face_length,
         indenter_face_length, indenter_shear, ptr, plan, slot_face, slot_spring) = (
            self._contact_inputs() if contact is None else contact)
        n = s.n_nodes
        if rows is not None:        # the rows alone: their nodes' faces, candidates and histories
            face_ptr, where = csr_rows(rows, node_face_ptr)
            boundary_nodes, node_face_ptr, node_face_ids = boundary_nodes[rows], face_ptr, node_face_ids[where]
            indenter_shear, slot_face, slot_spring = indenter_shear[rows], slot_face[rows], slot_spring[rows]
            if face_contact_on:
                ptr, plan = plan_rows(rows, ptr, plan)
        scratch = np.zeros((n, 2))
        stored = 0.0
        ind = self.indenter
        if ind[IND_PRESENT] > 0.0 and ind[IND_BONDED] == 0.0 and ind[IND_CUSHIONED] == 0.0:
            bottom = self.indenter[IND_BOTTOM] - s.scalars[TRAVEL]
            box = np.array([self.indenter[IND_XMIN], self.indenter[IND_XMAX], bottom,
                            bottom + self.indenter[IND_HEIGHT]])
            stored += indenter_contact(s.x[:n], boundary_nodes, node_face_ptr, node_face_ids, faces,
                                       indenter_face_length, box, m.normal_stiffness, m.shear_stiffness,
                                       m.friction, m.adhesion, indenter_shear.copy(), scratch)[2]
        if face_contact_on:
            stored += face_contact(s.x[:n], faces, face_body, boundary_nodes, node_face_ptr, node_face_ids,
                                   face_length, ptr, *plan, m.normal_stiffness, m.shear_stiffness, m.friction,
                                   m.adhesion, m.contact_depth_limit, slot_face.copy(), slot_spring.copy(), scratch,
                                   self.contact_lane_force, self.contact_quantum)[0]
        return float(stored)

    def _split_parents(self, old_n: int) -> np.ndarray:
        """(new,) int64 parent of each node created by the last insertion (ids old_n..n-1):
        the older node with the same original vertex at exactly the same position."""
        s, origin = self.state, self.topology.node_origin
        new = np.arange(old_n, s.n_nodes)
        parents = np.full(new.size, -1, dtype=np.int64)
        older = np.arange(old_n)
        by_origin = {}
        for node in older[np.isin(origin[:old_n], origin[new])]:
            by_origin.setdefault(int(origin[node]), []).append(int(node))
        for k, q in enumerate(new):
            for candidate in by_origin.get(int(origin[q]), ()):
                if s.x[candidate, 0] == s.x[q, 0] and s.x[candidate, 1] == s.x[q, 1]:
                    parents[k] = candidate
                    break
        return parents

    # ---------------------------------------------------------------- time stepping
    def warm_up(self) -> None:
        """Compile (or load from cache) the step kernel without advancing."""
        self._call_advance(0)

    def _advance(self, n_steps: int) -> None:
        remaining = n_steps
        while remaining > 0:
            if self.pending_failures:
                self._insert_failures()
            done, reason = self._call_advance(remaining)
            self.state.step += done
            remaining -= done
            if reason == ELEMENTS_FAILED:
                self.pending_failures = True
            elif reason == CONTACT_REBUILD:
                self._rebuild_candidates()

    def _call_advance(self, n_steps: int):
        m, s, c = self.model, self.state, self.candidates
        n = s.n_nodes
        return advance(
            n_steps, s.step, m.dt, s.x[:n], s.v[:n], self.topology.triangles, m.grad_n, m.area, m.lam, m.mu,
            m.alpha, m.beta, m.gravity[0], m.gravity[1], s.mass[:n], s.node_elem_ptr, s.node_elem_id, s.node_elem_corner,
            s.dof_kind[:n], self.driven_nodes, self.cushion_nodes, self.cushion_data, s.boundary_nodes, s.node_face_ptr, s.node_face_ids, s.faces,
            s.face_body, s.face_length, s.indenter_face_length,
            self.face_contact_on, s.indenter_shear, c.ptr, *c.plan, self.contact_lane_force, self.contact_quantum, s.slot_face, s.slot_spring, c.watched_nodes, c.reference_x, m.contact_skin, m.contact_depth_limit,
            m.normal_stiffness, m.shear_stiffness, m.friction, m.adhesion, self.indenter, self.fracture,
            self.tensile_strength, self.compressive_strength, self.crack_after, self.mode, self.ratio,
            self.plane_angle, m.flows, self.vp_params, *self.softening, s.strain, s.vp_strain, s.vp_rate,
            s.vp_history, s.vp_work, s.vp_history[:, VH_TENSILE_FACTOR], s.stress, s.elem_force, s.node_force[:n], s.contact_force[:n],
            s.reaction[:n], s.elem_damping, s.damping_stress, s.node_damping[:n], s.scalars)

    def snapshot_at(self, step: int) -> Snapshot:
        """March to ``step`` (>= the current step) and return the state at t_step."""
        if step < self.state.step:
            raise ValueError(f"cannot go back from step {self.state.step} to {step}")
        self._advance(step - self.state.step)
        if self.pending_failures:
            self._insert_failures()
        n = self.state.n_nodes
        x_n = self.state.x[:n].copy()
        v_before = self.state.v[:n].copy()
        self._advance(1)   # any failure of this step is inserted after the snapshot
        return self._snapshot(step, x_n, v_before)

    def _snapshot(self, step: int, x_n: np.ndarray, v_before: np.ndarray) -> Snapshot:
        m, s, topo = self.model, self.state, self.topology
        n = x_n.shape[0]
        mass = s.mass[:n]
        v_after = s.v[:n]
        velocity = 0.5 * (v_before + v_after)
        sc = s.scalars
        kinetic = 0.5 * float(np.sum(mass * np.einsum("ij,ij->i", v_before, v_after)))
        strain = float(strain_energy(s.stress, m.area, m.youngs_modulus, m.poissons_ratio))
        # the mass damping of step s counts with v_{s-1/2} only, as the external work does
        pending = 0.5 * m.dt * m.alpha * float(np.sum(mass * np.einsum("ij,ij->i", v_before, v_after)))
        damping = float(np.sum(s.elem_damping) + np.sum(s.node_damping[:n])) - pending
        friction = float(sc[FRICTION_ENERGY])
        # a sum, not np.dot: a BLAS call wakes BLAS's worker threads, which then spin on the
        # cores the step kernel needs (fragdem.run._single_threaded_blas)
        viscoplastic = float(np.sum(s.vp_history[:, VH_DISSIPATION] * m.area))
        contact = float(sc[CONTACT_ENERGY])
        gravity_work = float(np.sum(mass[:, None] * (x_n - s.reference_x[:n]) * np.asarray(m.gravity)))
        indenter_work = float(sc[EXTERNAL_WORK] - 0.5 * m.dt * sc[POWER_PLUS])
        external = indenter_work + gravity_work + self.initial_energy
        insertion = float(sc[INSERTION_ENERGY])
        held = kinetic + strain + contact + damping + friction + viscoplastic + insertion
        error = external - held
        scale = max(abs(external), held)
        relative = abs(error) / scale if scale > self.energy_floor else 0.0
        finite = bool(np.isfinite(x_n).all() and np.isfinite(velocity).all() and np.isfinite(s.stress).all()
                      and np.isfinite(error))
        cracked = np.flatnonzero(topo.edge_state != INTACT)
        crack_side = topo.edge_elements[cracked, 0]
        local = np.argmax(topo.element_edges[crack_side] == cracked[:, None], axis=1)
        crack_nodes = np.column_stack([topo.triangles[crack_side, local],
                                       topo.triangles[crack_side, (local + 1) % 3]])
        modes = topo.edge_state[cracked]
        state_flags = np.zeros(m.n_elements, dtype=np.int8)
        for value, flag in ((CRACK_TENSILE, 1), (CRACK_SHEAR, 2)):
            edge_has = topo.edge_state == value
            state_flags |= np.where(elements_with_edge(edge_has, topo.element_edges), flag, 0).astype(np.int8)
        return Snapshot(
            step=step, time=step * m.dt, x=x_n, reference_x=s.reference_x[:n].copy(), velocity=velocity,
            mass=mass.copy(), triangles=topo.triangles.copy(), stress=s.stress.copy(),
            indenter_travel=float(sc[TRAVEL] - sc[INDENTER_SPEED] * m.dt),
            indenter_force=-float(sc[INDENTER_FY]), indenter_force_x=float(sc[INDENTER_FX]),
            kinetic_energy=kinetic, strain_energy=strain, contact_energy=contact,
            damping_energy=damping, friction_energy=friction, viscoplastic_energy=viscoplastic,
            insertion_energy=insertion, external_work=external,
            energy_error=error, relative_energy_error=relative, finite=finite,
            fragment=self.fragment.copy(), n_fragments=int(self.n_fragments),
            fragment_area=self.fragment_area.copy(),
            tensile_strength=self.tensile_strength * s.vp_history[:, VH_TENSILE_FACTOR],
            compressive_strength=self.compressive_strength.copy(), element_state=state_flags,
            cracks={"nodes": crack_nodes, "mode": modes.copy(), "time": topo.edge_time[cracked].copy(),
                    "misfit": topo.edge_misfit[cracked].copy()},
            crack_counts=(int(np.count_nonzero(modes == CRACK_TENSILE)),
                          int(np.count_nonzero(modes == CRACK_SHEAR))),
            **self._viscoplastic_fields(x_n))

    def _viscoplastic_fields(self, x_n: np.ndarray) -> dict:
        """Cell data of the viscoplastic schemes; eps_vp rotated to the global frame with the
        rotation of the last force evaluation (the one its stress used)."""
        s, m = self.state, self.model
        if not m.flows:
            nan = np.full(m.n_elements, np.nan)
            return {"yield_function": nan, "vp_effective_strain": np.zeros(m.n_elements),
                    "vp_strain": np.zeros((m.n_elements, 4)), "yielding": np.zeros(m.n_elements, np.int8)}
        c, sn = element_rotations(x_n, self.topology.triangles, m.grad_n)
        vp = s.vp_strain
        cc, ss, cs = c * c, sn * sn, c * sn
        rotated = np.column_stack([cc * vp[:, 0] - 2 * cs * vp[:, 3] + ss * vp[:, 1],
                                   ss * vp[:, 0] + 2 * cs * vp[:, 3] + cc * vp[:, 1], vp[:, 2],
                                   cs * (vp[:, 0] - vp[:, 1]) + (cc - ss) * vp[:, 3]])
        yield_function = np.empty(m.n_elements)
        yield_values(s.stress, s.vp_history, self.vp_params, *self.softening, yield_function)
        return {"yield_function": yield_function, "vp_effective_strain": s.vp_history[:, VH_EFFECTIVE].copy(),
                "vp_strain": rotated, "yielding": (np.abs(s.vp_rate).sum(axis=1) > 0).astype(np.int8)}
