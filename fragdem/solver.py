"""Time loop driver: owns the State, the fracture topology and the contact lists, advances
them, and takes snapshots (fragdem.snapshot says what a snapshot reports).

Fragmentation happens between steps: when the compiled loop reports failing elements, the
solver inserts cracks (node splitting) for all of them at once, gives the parts that broke
off a body new fragment labels (``fragdem.fracture.fragments.split_bodies``: labels are kept,
not renumbered, so the work is local to the change; snapshots number fragments canonically),
updates their strengths, and updates the node incidence and the contact lists where it
cracked (``relist_node_elements``, ``ContactLists.update``). Splitting copies
positions and velocities and partitions masses, so it changes no energy; the contact energy
it changes at fixed positions is booked as insertion energy. With cohesive cracks a step that
softens cracks fully ends the compiled loop too: the solver retires them from the law's live
list and splits the fragments they now bound (``separate_softened``; bodies and fragments are
then different sets, ``fragdem.fracture.separation``).
"""

from __future__ import annotations

import math
import time

import numpy as np

from fragdem.conditions import condition_bundle
from fragdem.contact.lists import ContactLists
from fragdem.fracture.cohesive_cracks import NEWLY_SOFTENED, CohesiveCracks
from fragdem.fracture.fragments import area_quanta, crack_graph, fragment_labels, labelled_quanta, split_bodies
from fragdem.fracture.separation import SeparatedFragments
from fragdem.fracture.split import insert_cracks_into, processing_order
from fragdem.fracture.topology import build_topology, crackable_elements
from fragdem.integrator.step import advance
from fragdem.kernels.bundles import Elements, Fracture, Loading, Nodes, StepParameters, Viscoplastic
from fragdem.kernels.enumerations import (BONDED_INDENTER, CONTACT_REBUILD, CUSHIONED_INDENTER, DRIVEN,
                                          ELEMENTS_FAILED, INSERTION_ENERGY, INTACT, N_CUSHION, N_VP, NO_INDENTER,
                                          RIGID_INDENTER, TIME, TRAVEL, VH_TENSILE_FACTOR)
from fragdem.kernels.incidence import node_element_csr, relist_node_elements
from fragdem.platens import platen_arrays
from fragdem.snapshot import Snapshot, energy_floor, solver_snapshot
from fragdem.state import State


class Solver:
    """Explicit dynamics of one Model. Use ``snapshot_at(step)`` to march and sample."""

    def __init__(self, model):
        self.model = model
        self.state = State.initial(model)
        s = self.state
        self.energy_floor = energy_floor(model)
        # kinetic energy given at t = 0 (nodes tied to a moving indenter start with its speed)
        self.initial_energy = 0.5 * float(np.sum(s.mass[:, None] * s.v ** 2))
        self.params = StepParameters(dt=float(model.dt), lam=float(model.lam), mu=float(model.mu),
                                     alpha=float(model.alpha), beta=float(model.beta),
                                     gravity_x=float(model.gravity[0]), gravity_y=float(model.gravity[1]),
                                     flows=bool(model.flows), prestressed=model.initial_stress is not None)
        m = model.n_elements
        self.topology = build_topology(model.triangles, model.n_nodes)
        # earliest time each element may crack: inf without an uncracked interior edge, and
        # after a crack in it or a neighbour, not before the crack could have run across it
        self.locked_until = np.zeros(m)
        # element areas in exact quanta (fragment areas are their sums) and the local search's scratch
        self.area_quanta, self.area_quantum = area_quanta(model.area)
        self.search_region = np.full(m, -1, np.int64)
        self.search_edge_rank = np.full(self.topology.n_edges, -1, np.int64)
        self.insertion_touched = np.zeros(m, bool)
        phi = model.friction_angle
        self.fracture = Fracture(
            active=bool(model.fragmenting), kp=math.tan(0.25 * math.pi + 0.5 * phi) ** 2 if model.fragmenting else 0.0,
            shear_offset=0.25 * math.pi - 0.5 * phi if model.fragmenting else 0.0, seed=int(model.seed),
            tensile_states_only=bool(model.fragmenting and model.flows), fragment=np.zeros(m, np.int64),
            tensile_strength=np.full(m, np.nan), compressive_strength=np.full(m, np.nan), crack_after=np.full(m, np.inf),
            strength_factor=np.ones(m) if model.strength_factor is None else model.strength_factor,
            mode=np.zeros(m, dtype=np.int8), ratio=np.zeros(m), plane_angle=np.zeros(m))
        if model.flows:
            self.vp_params = model.viscoplastic_parameters
            self.softening = tuple(np.ascontiguousarray(table, dtype=np.float64) for table in model.softening)
        else:   # placeholders of the right types (the elastic kernel does not read them)
            self.vp_params = np.zeros(N_VP)
            self.softening = tuple(np.zeros(1) for _ in range(3)) + (np.ones(1),)
        self.contact = ContactLists(model)
        self.cohesive = CohesiveCracks(model, self.topology)
        self.pending_failures = False
        # wall time [s] of the solver's stages so far (read by the benches): the compiled loop,
        # crack insertion in all (of it, the contact lists and the insertion energy), and the
        # candidate rebuilds of the Verlet rule; and the number of insertions
        self.stage_time = {"step": 0.0, "insertion": 0.0, "lists": 0.0, "energy": 0.0, "rebuild": 0.0}
        self.insertions = 0
        self.relabel()
        self.rebuild_lists()

    @property
    def viscoplastic(self) -> Viscoplastic:
        """The viscoplastic bundle over the state's arrays (made on demand: a bundle kept
        between calls would hold views, which a checkpoint would save as copies)."""
        s = self.state
        return Viscoplastic(self.vp_params, *self.softening, s.strain, s.vp_strain, s.vp_rate, s.vp_history,
                            s.vp_work, s.vp_history[:, VH_TENSILE_FACTOR])

    @property
    def fragment(self) -> np.ndarray:
        """(m,) int64 the body label of each element: the sets of elements bounded by the
        cracks, which contact tells apart (labels < n_fragments, kept as bodies split: not
        numbered by lowest element, see ``Snapshot.fragment`` for that). Without cohesive
        cracks they are the fragments; with them, the fragments are ``separation``'s, and
        every body lies within one."""
        return self.fracture.fragment

    @property
    def fragment_area(self) -> np.ndarray:
        """(n_fragments,) float64 reference area of each body label [m^2]."""
        return self.fragment_quanta[: self.n_fragments] * self.area_quantum

    @property
    def crack_count(self) -> int:
        """Cracked edges so far."""
        return int(np.count_nonzero(self.topology.edge_state != INTACT))

    # ---------------------------------------------------------------- topology bookkeeping
    def relabel(self) -> None:
        """Fragments of the whole mesh, their strengths and which elements can still crack
        (at the start; crack insertion updates them locally, ``_split_fragments``)."""
        topo, fr = self.topology, self.fracture
        labels, self.n_fragments = fragment_labels(topo.element_edges, topo.edge_elements, topo.edge_state)
        fr.fragment[:] = labels
        self.crack_graph = crack_graph(topo.edges, topo.edge_elements, topo.edge_state, self.model.n_nodes)
        self.fragment_quanta = labelled_quanta(labels, self.area_quanta, labels.shape[0])
        # an element of each body: the size law reaches a body's fragment through it
        self.body_element = np.zeros(labels.shape[0], np.int64)
        self.body_element[labels] = np.arange(labels.shape[0])
        cohesive = self.cohesive
        separated = np.setdiff1d(np.flatnonzero(topo.edge_state != INTACT), cohesive.live[: cohesive.live_count])
        self.separation = SeparatedFragments(topo, separated, self.area_quanta, self.model.n_nodes, cohesive.active)
        self._update_strengths(np.arange(self.n_fragments))
        if self.model.fragmenting:
            crackable = crackable_elements(topo.element_edges, topo.edge_elements, topo.edge_state)
            fr.crack_after[:] = np.where(crackable, self.locked_until, np.inf)

    def _update_strengths(self, labels: np.ndarray) -> None:
        """sigma_T(A) and sigma_c(A) of the bodies ``labels`` from the areas of their
        fragments: their own, or with cohesive cracks those of the fragments they lie in."""
        model, fr = self.model, self.fracture
        if model.fragmenting and labels.size:
            if self.cohesive.active:
                sep = self.separation
                area = sep.quanta[sep.label[self.body_element[labels]]] * self.area_quantum
            else:
                area = self.fragment_quanta[labels] * self.area_quantum
            fr.tensile_strength[labels] = model.tensile_strength(area)
            fr.compressive_strength[labels] = model.compressive_strength(area)

    def separate_softened(self) -> None:
        """After a step that softened cohesive cracks fully: retire them from the live list,
        give the parts they cut off a fragment new fragment labels, and the bodies of every
        fragment that changed the strengths of its new area."""
        softened = self.cohesive.retire()
        if softened.size == 0:
            return
        topo, sep = self.topology, self.separation
        sides = topo.edge_elements[softened].ravel()
        first_new = sep.count
        moved = sep.separate(topo, softened, self.area_quanta, self.search_edge_rank, self.search_region)
        if sep.count > first_new:
            changed = np.union1d(sep.label[sides], sep.label[moved])
            bodies = np.flatnonzero(np.isin(sep.label[self.body_element[: self.n_fragments]], changed))
            self._update_strengths(bodies)

    def _split_fragments(self, new_edges: np.ndarray, sides: np.ndarray, touched: np.ndarray) -> np.ndarray:
        """After an insertion that cracked ``new_edges`` (beside the elements ``sides``): new
        labels for the parts that broke off a body, their strengths and the strengths of the
        bodies they left, and whether the elements ``touched`` (sides and neighbours, whose
        crack delay changed) can still crack. Returns the relabelled elements."""
        topo, fr = self.topology, self.fracture
        bodies = np.unique(fr.fragment[sides])
        first_new = self.n_fragments
        self.n_fragments, moved = split_bodies(topo.edges, topo.element_edges, topo.edge_elements, topo.edge_state,
                                               new_edges, self.crack_graph, fr.fragment, self.area_quanta,
                                               self.fragment_quanta, self.n_fragments, self.search_edge_rank,
                                               self.search_region)
        if self.n_fragments > first_new:
            # the bodies that split keep their labels on the side of their last split
            elements = np.concatenate([sides, moved])
            labels, first = np.unique(fr.fragment[elements], return_index=True)
            self.body_element[labels] = elements[first]
            self._update_strengths(np.concatenate([bodies, np.arange(first_new, self.n_fragments)]))
        if self.model.fragmenting:
            own = topo.element_edges[touched]
            crackable = np.any((topo.edge_elements[own, 1] >= 0) & (topo.edge_state[own] == INTACT), axis=1)
            fr.crack_after[touched] = np.where(crackable, self.locked_until[touched], np.inf)
        return moved

    def rebuild_lists(self, split_parents: np.ndarray | None = None) -> None:
        """Node incidence, loading nodes and the whole contact lists after a topology change
        (``ContactLists.rebuild``: at the start, or after cracks put in by hand); crack
        insertion updates them where it cracked instead (``insert_pending``)."""
        s, topo = self.state, self.topology
        n = s.n_nodes
        self._incidence()
        self.contact.rebuild(topo, self.fragment, self.n_fragments, s.x[:n], s.reference_x[:n], s.node_elem_range,
                             s.node_elem_id, split_parents)

    def _incidence(self) -> None:
        """The node -> element incidence of the current topology, and what follows from it
        (``_node_bundles``)."""
        s, n = self.state, self.state.n_nodes
        ptr, s.node_elem_id, s.node_elem_corner = node_element_csr(self.topology.triangles, n)
        s.node_elem_range = np.zeros((self.topology.capacity, 2), np.int64)
        s.node_elem_range[:n, 0] = ptr[:-1]
        s.node_elem_range[:n, 1] = ptr[1:]
        s.node_elem_used = int(ptr[-1])
        self._node_bundles()

    def _incidence_after_split(self, old_n: int, parents: np.ndarray) -> None:
        """The incidence after an insertion that made the nodes old_n .. n - 1 by splitting
        ``parents``: those nodes listed again (``relist_node_elements``), nothing else."""
        s, topo = self.state, self.topology
        nodes = np.unique(np.concatenate([np.arange(old_n, s.n_nodes), parents[parents >= 0]]))
        origin = topo.node_origin[nodes]
        need = s.node_elem_used + int(np.sum(topo.vertex_elem_ptr[origin + 1] - topo.vertex_elem_ptr[origin]))
        if need > s.node_elem_id.shape[0]:
            room = max(need, 2 * s.node_elem_id.shape[0])
            s.node_elem_id = np.concatenate([s.node_elem_id, np.empty(room - s.node_elem_id.shape[0], np.int64)])
            s.node_elem_corner = np.concatenate([s.node_elem_corner,
                                                 np.empty(room - s.node_elem_corner.shape[0], np.int64)])
        s.node_elem_used = int(relist_node_elements(nodes, topo.node_origin, topo.triangles, topo.vertex_elem_ptr,
                                                    topo.vertex_elem_id, topo.vertex_elem_corner, s.node_elem_range,
                                                    s.node_elem_id, s.node_elem_corner, s.node_elem_used))
        self._node_bundles(old_n)

    def _node_bundles(self, first_new: int = 0) -> None:
        """The loading nodes and the boundary conditions' bundle of the current nodes (the
        nodes from ``first_new`` on new since the last call)."""
        s, topo = self.state, self.topology
        n = s.n_nodes
        self.loading = self._loading(first_new)
        self.conditions = condition_bundle(self.model.conditions, topo.triangles, topo.node_origin[:n], s.dof_kind[:n])

    def _loading(self, first_new: int = 0) -> Loading:
        """The loading bundle of the current nodes; ``first_new``: only the nodes from there on
        are new since the last bundle (a split copies its parent's dof kinds and changes no
        old node's, so the driven nodes, ascending, are the old ones and the new driven)."""
        s, ind = self.state, self.model.indenter
        n = s.n_nodes
        kinds = s.dof_kind[first_new:n]
        driven = first_new + np.flatnonzero((kinds[:, 0] == DRIVEN) | (kinds[:, 1] == DRIVEN)).astype(np.int64)
        if first_new > 0:
            driven = np.concatenate([self.loading.driven_nodes, driven])
        # a split arc node's copies keep the cushion shares of their own elements' arc edges
        if self.model.cushion is None:
            cushion_nodes, cushion = np.zeros(0, np.int64), np.zeros((0, N_CUSHION))
        else:
            cushion_nodes, cushion = self.model.cushion.node_arrays(self.topology.triangles, s.reference_x)
        platens = platen_arrays(self.model.platens)
        if ind is None:
            return Loading(NO_INDENTER, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, driven, cushion_nodes, cushion, **platens)
        kind = CUSHIONED_INDENTER if ind.cushioned else BONDED_INDENTER if ind.bonded else RIGID_INDENTER
        return Loading(kind, float(ind.centre_x - 0.5 * ind.width), float(ind.centre_x + 0.5 * ind.width),
                       float(ind.bottom_y), float(ind.height), float(ind.speed), float(ind.stop_travel), driven,
                       cushion_nodes, cushion, **platens)

    def insert_pending(self) -> None:
        """Crack the failing elements of the last step, all in one insertion (descending
        overstress, ties by id)."""
        self.pending_failures = False
        fr = self.fracture
        failing = np.flatnonzero(fr.mode != 0)
        if failing.size == 0:
            return
        started = time.perf_counter()
        order = failing[processing_order(failing, fr.ratio[failing])]
        s, model, topo = self.state, self.model, self.topology
        old_n = s.n_nodes
        now = float(s.scalars[TIME])
        new_edges = insert_cracks_into(
            topo, order.astype(np.int64), fr.mode[order], fr.plane_angle[order],
            now, s.x, s.v, s.reference_x, s.mass, s.dof_kind, model.area, model.density, self.insertion_touched)
        if new_edges.size == 0:
            self.stage_time["insertion"] += time.perf_counter() - started
            return
        self.insertions += 1
        # the elements on both sides of each new crack and their neighbours wait until a
        # crack running at max_crack_speed could have crossed them (fracture.max_crack_speed)
        sides = topo.edge_elements[new_edges].ravel()
        sides = sides[sides >= 0]
        around = topo.edge_elements[topo.element_edges[sides].ravel()].ravel()
        touched = np.unique(np.concatenate([sides, around[around >= 0]]))
        self.locked_until[touched] = np.maximum(self.locked_until[touched], now + model.crack_delay[touched])
        s.n_nodes = topo.n_nodes
        self.cohesive.open(new_edges, s, topo)
        moved = self._split_fragments(new_edges, sides, touched)
        parents = self.split_parents(old_n)
        changed = self._changed_nodes(sides, old_n, parents, moved)
        listed = time.perf_counter()
        self._incidence_after_split(old_n, parents)
        n = s.n_nodes
        x, travel = s.x[:n], float(s.scalars[TRAVEL])
        lists = self.contact
        rows_before = lists.n_rows
        rows = lists.update(topo, self.fragment, x, s.reference_x[:n], s.node_elem_range, s.node_elem_id,
                            s.node_elem_corner, new_edges, parents, moved, changed)
        evaluated = time.perf_counter()
        before_rows = lists.rows_near(x, changed, topo.triangles, s.node_elem_range, s.node_elem_id, rows_before)
        with lists.state_before() as old_contact:
            before = lists.energy(old_contact, x, travel, self.loading, before_rows, s.platen_state)
        after = lists.energy(lists.bundle(), x, travel, self.loading, rows, s.platen_state)
        s.scalars[INSERTION_ENERGY] += before - after
        done = time.perf_counter()
        self.stage_time["lists"] += evaluated - listed
        self.stage_time["energy"] += done - evaluated
        self.stage_time["insertion"] += done - started

    def split_parents(self, old_n: int) -> np.ndarray:
        """(new,) int64 the node each node created by the last insertion (ids old_n..n-1) was
        split from, followed back to a node that existed before it (a node split twice in one
        insertion: its second copy's parent is the first copy's)."""
        parent = self.topology.node_parent[old_n:self.state.n_nodes].copy()
        for k in range(parent.size):        # parents precede their copies
            if parent[k] >= old_n:
                parent[k] = parent[parent[k] - old_n]
        return parent

    def _changed_nodes(self, sides, old_n: int, parents, moved) -> np.ndarray:
        """Nodes whose surroundings an insertion changed: the corners of the elements on both
        sides of the new crack edges (their faces are new, their fans regrouped), the new
        nodes and their parents, and the corners of the elements ``moved`` to new fragment
        labels: the faces of a body that split now bound several bodies, which the narrow
        phase tells apart, and a row tells them apart only if it has candidates on two of
        them, hence near every part but the one that kept the body's label."""
        tri = self.topology.triangles
        pieces = [tri[sides].ravel(), np.arange(old_n, self.state.n_nodes), parents[parents >= 0], tri[moved].ravel()]
        return np.unique(np.concatenate(pieces)).astype(np.int64)

    # ---------------------------------------------------------------- time stepping
    def warm_up(self) -> None:
        """Compile (or load from cache) the step kernel without advancing."""
        self.step_kernel(0)

    def advance(self, n_steps: int) -> None:
        """March ``n_steps`` steps, inserting cracks and rebuilding contact lists as they come."""
        remaining = n_steps
        while remaining > 0:
            if self.pending_failures:
                self.insert_pending()
            started = time.perf_counter()
            done, reason = self.step_kernel(remaining)
            self.stage_time["step"] += time.perf_counter() - started
            self.state.step += done
            remaining -= done
            if self.cohesive.energy[NEWLY_SOFTENED] > 0.0:
                self.separate_softened()
            if reason == ELEMENTS_FAILED:
                self.pending_failures = True
            elif reason == CONTACT_REBUILD:
                s = self.state
                started = time.perf_counter()
                self.contact.rebuild_candidates(s.x[: s.n_nodes], self.topology.triangles, s.node_elem_range,
                                                s.node_elem_id)
                self.stage_time["rebuild"] += time.perf_counter() - started

    def step_kernel(self, n_steps: int):
        """One call of the compiled loop for at most ``n_steps`` steps: (steps done, reason)."""
        s = self.state
        n = s.n_nodes
        nodes = Nodes(s.x[:n], s.v[:n], s.mass[:n], s.dof_kind[:n], s.node_force[:n], s.contact_force[:n],
                      s.reaction[:n], s.node_damping[:n])
        elements = Elements(self.topology.triangles, self.model.grad_n, self.model.area, s.node_elem_range[:n],
                            s.node_elem_id, s.node_elem_corner, s.stress, s.elem_force, s.elem_damping,
                            s.damping_stress, self.model.element_initial_stress)
        return advance(n_steps, s.step, self.params, nodes, elements, self.viscoplastic, self.contact.bundle(),
                       self.contact.law, self.loading, self.fracture, self.cohesive.bundle(self.topology),
                       self.conditions, s.scalars, s.ledger, s.platen_state)

    def snapshot_at(self, step: int) -> Snapshot:
        """March to ``step`` (>= the current step) and return the state at t_step."""
        if step < self.state.step:
            raise ValueError(f"cannot go back from step {self.state.step} to {step}")
        self.advance(step - self.state.step)
        if self.pending_failures:
            self.insert_pending()
        n = self.state.n_nodes
        x_n = self.state.x[:n].copy()
        v_before = self.state.v[:n].copy()
        self.advance(1)   # any failure of this step is inserted after the snapshot
        return solver_snapshot(self, step, x_n, v_before)
