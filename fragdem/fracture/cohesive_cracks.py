"""The solver's cohesive cracks: the per-edge state of the traction-separation law
(fragdem.fracture.cohesive) and the list of edges that carry it, kept between steps and
saved in checkpoints."""

from __future__ import annotations

import numpy as np

from fragdem.fracture.cohesive import edge_corners, open_cohesive_edges, softening_table
from fragdem.kernels.bundles import Cohesive
from fragdem.kernels.enumerations import COHESIVE_LINEAR, N_COH


class CohesiveCracks:
    """Rows by edge id (every edge can crack once); ``edge_list[:count]`` the cracked edges
    in the order they cracked; ``energy`` (2,) the stored and dissipated energy [J/m] after
    the last step. A model without [fracture.cohesive] keeps empty arrays (the step skips the
    law)."""

    def __init__(self, model, topology):
        law = model.cohesive
        self.law = law
        edges = topology.n_edges if law is not None else 0
        self.table = np.zeros((edges, N_COH))
        self.edge_list = np.zeros(edges, np.int64)
        self.count = 0
        self.energy = np.zeros(2)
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

    def bundle(self, topology) -> Cohesive:
        law = self.law
        if law is None:
            return Cohesive(False, COHESIVE_LINEAR, 1.0, 0.0, self.edge_list[:0], topology.edge_elements,
                            self.corners, self.table, self.softening, self.energy)
        return Cohesive(True, law.law, float(law.stiffness), float(law.beta), self.edge_list[: self.count],
                        topology.edge_elements, self.corners, self.table, self.softening, self.energy)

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
