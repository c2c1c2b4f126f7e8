"""The local relabelling of fragments after crack insertion against labelling the whole mesh.

Reference: ``fragment_labels`` (union-find over every intact interior edge). ``split_bodies``
searches only where a new crack closes a loop of the crack graph; after every batch of cracks
its labels must give the same partition of the elements, and its areas (exact sums of area
quanta) the same area for each part as summing the part's elements afresh.
"""

from __future__ import annotations

import numpy as np
import pytest

from fragdem.fracture.fragments import (area_quanta, canonical_labels, crack_graph, fragment_labels,
                                        labelled_quanta, split_bodies)
from fragdem.fracture.topology import build_topology
from fragdem.kernels.enumerations import CRACK_TENSILE
from fragdem.mesh import element_areas, layer_mesh


def _partition(labels):
    """The partition as a canonical array (by lowest element id), for comparing labellings."""
    return canonical_labels(labels, int(labels.max()) + 1)[0]


class _Body:
    """A mesh's topology, its labels and areas, and the local search's state and scratch."""

    def __init__(self, nx=12, pattern="crossed"):
        mesh = layer_mesh(2.0, 1.0, 2.0 / nx, pattern=pattern)
        self.topo = build_topology(mesh.triangles, mesh.nodes.shape[0])
        self.quanta, self.quantum = area_quanta(element_areas(mesh.nodes, mesh.triangles))
        t = self.topo
        self.labels, self.n = fragment_labels(t.element_edges, t.edge_elements, t.edge_state)
        self.label_quanta = labelled_quanta(self.labels, self.quanta, self.labels.shape[0])
        self.graph = crack_graph(t.edges, t.edge_elements, t.edge_state, mesh.nodes.shape[0])
        self.edge_rank = np.full(t.n_edges, -1, np.int64)
        self.region = np.full(t.n_elements, -1, np.int64)

    def crack(self, new_edges):
        """Crack ``new_edges`` (in order) and relabel locally; return the relabelled elements."""
        t = self.topo
        t.edge_state[new_edges] = CRACK_TENSILE
        self.n, moved = split_bodies(t.edges, t.element_edges, t.edge_elements, t.edge_state,
                                     np.asarray(new_edges, np.int64), self.graph, self.labels, self.quanta,
                                     self.label_quanta, self.n, self.edge_rank, self.region)
        return moved


@pytest.mark.parametrize("seed", range(6))
def test_split_bodies_matches_labelling_the_whole_mesh(seed):
    """Random batches of cracked interior edges (1 to 40 per batch, up to every edge): after each
    batch the kept labels partition the elements as ``fragment_labels`` does, every label in use
    is one connected part, the areas are the exact sums of the parts' quanta, and the scratch is
    left clean."""
    rng = np.random.default_rng(seed)
    body = _Body(pattern="crossed" if seed % 2 else "right")
    topo = body.topo
    interior = np.flatnonzero(topo.edge_elements[:, 1] >= 0)
    order = rng.permutation(interior)
    position = 0
    splits = 0
    while position < order.size:
        batch = order[position: position + int(rng.integers(1, 41))]
        position += batch.size
        before = body.n
        moved = body.crack(batch)
        splits += body.n - before
        labels, n = body.labels, body.n
        reference, n_reference = fragment_labels(topo.element_edges, topo.edge_elements, topo.edge_state)
        assert n == n_reference
        np.testing.assert_array_equal(_partition(labels), reference)
        np.testing.assert_array_equal(np.sort(np.unique(labels)), np.arange(n))
        np.testing.assert_array_equal(body.label_quanta[:n], labelled_quanta(labels, body.quanta, n))
        assert np.all(body.label_quanta[n:] == 0)
        assert np.all(body.region == -1) and np.all(body.edge_rank == -1)
        assert np.all(labels[moved] >= before)
    assert n == labels.shape[0] and splits == n - 1       # every element its own fragment at the end


def test_a_crack_that_splits_nothing_moves_nothing():
    """A single interior crack (no part breaks off): no new label, nothing relabelled."""
    body = _Body()
    edge = int(np.flatnonzero(body.topo.edge_elements[:, 1] >= 0)[10])
    moved = body.crack([edge])
    assert body.n == 1 and moved.size == 0 and np.all(body.labels == 0)


def test_a_small_piece_is_cut_off_without_searching_the_body():
    """The three edges of one interior element of a 1,600-element layer, cracked in one batch:
    the last closes the loop and the element alone, the smaller side, takes the new label."""
    body = _Body(nx=40, pattern="right")
    t = body.topo
    element = int(np.flatnonzero(np.all(t.edge_elements[t.element_edges].min(axis=2) >= 0, axis=1))[len(t.triangles) // 2])
    moved = body.crack(t.element_edges[element])
    assert body.n == 2
    np.testing.assert_array_equal(moved, [element])
    assert body.labels[element] == 1 and np.count_nonzero(body.labels == 1) == 1


def test_area_quanta_are_exact_and_close():
    """The quanta of every element sum to the model's area within one quantum per element, and
    the quantum is a power of two with the whole area below 2^52 quanta."""
    mesh = layer_mesh(2.0, 1.0, 0.2, pattern="crossed")
    area = element_areas(mesh.nodes, mesh.triangles)
    quanta, quantum = area_quanta(area)
    assert np.frexp(quantum)[0] == 0.5
    assert quanta.sum() <= 2 ** 52
    np.testing.assert_allclose(quanta * quantum, area, rtol=0, atol=0.5 * quantum)
    with pytest.raises(ValueError, match="finite and positive"):
        area_quanta(np.array([np.nan, 1.0]))


def test_canonical_labels_number_by_lowest_element():
    labels = np.array([2, 2, 0, 1, 0, 3])
    canonical, order = canonical_labels(labels, 4)
    np.testing.assert_array_equal(canonical, [0, 0, 1, 2, 1, 3])
    np.testing.assert_array_equal(order, [2, 0, 1, 3])
