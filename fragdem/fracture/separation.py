"""Fragments of a model with cohesive cracks: bounded by the fully softened cracks and the
outer boundary.

A cohesive crack separates two contact bodies from the moment it cracks: its two faces are
contact faces, so the penalty acts when they close. It does not separate two fragments until
its traction-separation law has softened fully at both ends (fragdem.fracture.cohesive):
until then the faces are bound and the material across them is one piece. The fragments the
size law sizes and the output counts are therefore the connected sets of elements across the
edges that are intact or cracked but still live, and every contact body lies within one
fragment. They are kept the way the solver keeps the bodies: labels are not renumbered, and
when a crack softens fully, ``separate`` gives the part it cut off a fragment a new label
(``fragdem.fracture.fragments.split_bodies`` on the separated edges in place of the cracked).
"""

from __future__ import annotations

import numpy as np

from fragdem.fracture.fragments import crack_graph, fragment_labels, labelled_quanta, split_bodies

SEPARATED = np.int8(1)
"""``edge_separated`` of an edge whose crack has fully softened (0: intact or still bound)."""


class SeparatedFragments:
    """``label`` (m,) int64 the fragment of each element (labels < ``count``), ``quanta``
    each label's area in exact quanta, ``edge_separated`` (E,) int8 and ``graph`` the
    union-find of the separated edges and the outer boundary over the mesh vertices
    (``crack_graph``). Empty arrays for a model without cohesive cracks, whose fragments are
    its bodies."""

    def __init__(self, topology, separated_edges: np.ndarray, area_quanta: np.ndarray, n_vertices: int,
                 active: bool):
        if not active:
            self.edge_separated = np.zeros(0, np.int8)
            self.label = self.graph = self.quanta = np.zeros(0, np.int64)
            self.count = 0
            return
        self.edge_separated = np.zeros(topology.n_edges, np.int8)
        self.edge_separated[separated_edges] = SEPARATED
        self.label, self.count = fragment_labels(topology.element_edges, topology.edge_elements, self.edge_separated)
        self.graph = crack_graph(topology.edges, topology.edge_elements, self.edge_separated, n_vertices)
        self.quanta = labelled_quanta(self.label, area_quanta, self.label.shape[0])

    def separate(self, topology, edges: np.ndarray, area_quanta: np.ndarray, edge_rank: np.ndarray,
                 region: np.ndarray) -> np.ndarray:
        """The cracks of ``edges`` (in the order they cracked) have fully softened: the parts
        they cut off a fragment take new labels. Returns the elements relabelled (an element
        may appear twice). ``edge_rank`` and ``region``: split_bodies' scratch."""
        self.edge_separated[edges] = SEPARATED
        self.count, moved = split_bodies(topology.edges, topology.element_edges, topology.edge_elements,
                                         self.edge_separated, edges, self.graph, self.label, area_quanta,
                                         self.quanta, self.count, edge_rank, region)
        return moved
