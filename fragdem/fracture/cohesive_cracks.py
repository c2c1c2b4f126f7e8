"""The solver's cohesive cracks: the per-edge state of the traction-separation law
(fragdem.fracture.cohesive), the cracked edges in order, and the live ones (not yet fully
softened) that the step evaluates, kept between steps and saved in checkpoints."""

from __future__ import annotations

import numpy as np

from fragdem.fracture.cohesive import edge_corners, open_cohesive_edges, retire_softened, softening_table
from fragdem.kernels.bundles import Cohesive
from fragdem.kernels.enumerations import COHESIVE_LINEAR, N_COH

STORED, LIVE_DISSIPATED, NEWLY_SOFTENED = range(3)
"""Slots of ``CohesiveCracks.energy``, which the step writes (``Cohesive.energy``)."""


class CohesiveCracks:
    """Rows by edge id (every edge can crack once); ``edge_list[:count]`` the cracked edges
    in the order they cracked; ``live[:live_count]`` those not yet fully softened, in the same
    order (the step's cohesive forces run over them only: a fully softened edge carries no
    traction, its faces are ordinary contact faces); ``energy`` (3,) the stored energy and the
    dissipation of the live edges [J/m] after the last step and how many of them it softened
    fully; ``retired`` [J/m] what the edges moved out of the live list dissipated. A model
    without [fracture.cohesive] keeps empty arrays (the step skips the law)."""

    def __init__(self, model, topology):
        law = model.cohesive
        self.law = law
        edges = topology.n_edges if law is not None else 0
        self.table = np.zeros((edges, N_COH))
        self.edge_list = np.zeros(edges, np.int64)
        self.count = 0
        self.live = np.zeros(edges, np.int64)
        self.live_count = 0
        self.energy = np.zeros(3)
        self.retired = 0.0
        self.remake(topology)

    def remake(self, topology) -> None:
        """The arrays derived from the mesh (after construction and on restore)."""
        law = self.law
        if law is None:
            self.corners = np.zeros((0, 4), np.int64)
            self.softening = np.zeros(1)
            return
        self.corners = edge_corners(topology.vertex_of_corner, topology.edges, topology.element_edges,
                                    topology.edge_elements)
        self.softening = softening_table(law.law)

    @property
    def active(self) -> bool:
        return self.law is not None

    def bundle(self, topology) -> Cohesive:
        law = self.law
        if law is None:
            return Cohesive(False, COHESIVE_LINEAR, 1.0, 0.0, self.live[:0], topology.edge_elements,
                            self.corners, self.table, self.softening, self.energy)
        return Cohesive(True, law.law, float(law.stiffness), float(law.beta), self.live[: self.live_count],
                        topology.edge_elements, self.corners, self.table, self.softening, self.energy)

    def totals(self) -> np.ndarray:
        """(2,) the energy stored in the cohesive springs and dissipated by softening [J/m]."""
        return np.array([self.energy[STORED], self.retired + self.energy[LIVE_DISSIPATED]])

    def open(self, new_edges: np.ndarray, state, topology) -> None:
        """Give the edges that have just cracked their law, from the traction of their
        elements' stress (their faces start together, carrying nothing, so an insertion
        changes no cohesive energy). Nothing without [fracture.cohesive]."""
        if self.law is None or new_edges.size == 0:
            return
        n = state.n_nodes
        open_cohesive_edges(new_edges, self.table, state.x[:n], topology.triangles, topology.edge_elements,
                            self.corners, state.stress, state.reference_x[:n], self.law)
        self.edge_list[self.count: self.count + new_edges.size] = new_edges
        self.count += int(new_edges.size)
        self.live[self.live_count: self.live_count + new_edges.size] = new_edges
        self.live_count += int(new_edges.size)

    def retire(self) -> np.ndarray:
        """Move the edges the last step softened fully out of the live list; return them
        (int64, in the order they cracked). Their dissipation, G L each, moves from the live
        sum to ``retired``, so ``totals`` is unchanged but for round-off."""
        if self.law is None or self.energy[NEWLY_SOFTENED] == 0.0:
            return np.zeros(0, np.int64)
        law = self.law
        out = np.empty(self.live_count, np.int64)
        self.live_count, moved, spent = retire_softened(self.live, self.live_count, self.table, law.law,
                                                        float(law.stiffness), self.softening, out)
        self.retired += spent
        self.energy[LIVE_DISSIPATED] -= spent
        self.energy[NEWLY_SOFTENED] = 0.0
        return out[:moved]
