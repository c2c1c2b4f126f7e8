"""The local relabelling of fragments after crack insertion against labelling the whole mesh.

Reference: ``fragment_labels`` (union-find over every intact interior edge). ``split_bodies``
searches only from the elements beside the new cracks; after every batch of cracks its labels
must give the same partition of the elements, and its areas (exact sums of area quanta) the
same area for each part as summing the part's elements afresh.
"""

from __future__ import annotations

import numpy as np
import pytest

from fragdem.fracture.fragments import (area_quanta, canonical_labels, fragment_labels, labelled_quanta,
                                        split_bodies)
from fragdem.fracture.topology import build_topology
from fragdem.kernels.enumerations import CRACK_TENSILE
from fragdem.mesh import element_areas, layer_mesh


def _partition(labels):
    """The partition as a canonical array (by lowest element id), for comparing labellings."""
    return canonical_labels(labels, int(labels.max()) + 1)[0]


def _topology(nx=12, pattern="crossed"):
    mesh = layer_mesh(2.0, 1.0, 2.0 / nx, pattern=pattern)
    return build_topology(mesh.triangles, mesh.nodes.shape[0]), element_areas(mesh.nodes, mesh.triangles)


def _split(topo, labels, quanta, label_quanta, n, new_edges, region):
    sides = topo.edge_elements[new_edges].ravel()
    seeds = np.unique(sides[sides >= 0])
    seeds = seeds[np.lexsort((seeds, labels[seeds]))]
    relabelled = np.empty(labels.shape[0], np.int64)
    n, moved = split_bodies(topo.element_edges, topo.edge_elements, topo.edge_state, labels, quanta, label_quanta,
                            n, seeds, region, relabelled)
    return n, relabelled[:moved]


@pytest.mark.parametrize("seed", range(6))
def test_split_bodies_matches_labelling_the_whole_mesh(seed):
    """Random batches of cracked interior edges (1 to 40 per batch, up to every edge): after each
    batch the kept labels partition the elements as ``fragment_labels`` does, every label in use
    is one connected part, the areas are the exact sums of the parts' quanta, and the scratch is
    left clean."""
    rng = np.random.default_rng(seed)
    topo, area = _topology(pattern="crossed" if seed % 2 else "right")
    quanta, quantum = area_quanta(area)
    labels, n = fragment_labels(topo.element_edges, topo.edge_elements, topo.edge_state)
    label_quanta = labelled_quanta(labels, quanta, labels.shape[0])
    region = np.full(labels.shape[0], -1, np.int64)
    interior = np.flatnonzero(topo.edge_elements[:, 1] >= 0)
    order = rng.permutation(interior)
    position = 0
    splits = 0
    while position < order.size:
        batch = order[position: position + int(rng.integers(1, 41))]
        position += batch.size
        topo.edge_state[batch] = CRACK_TENSILE
        before = n
        n, moved = _split(topo, labels, quanta, label_quanta, n, batch, region)
        splits += n - before
        reference, n_reference = fragment_labels(topo.element_edges, topo.edge_elements, topo.edge_state)
        assert n == n_reference
        np.testing.assert_array_equal(_partition(labels), reference)
        np.testing.assert_array_equal(np.sort(np.unique(labels)), np.arange(n))
        np.testing.assert_array_equal(label_quanta[:n], labelled_quanta(labels, quanta, n))
        assert np.all(label_quanta[n:] == 0)
        assert np.all(region == -1)
        assert np.all(labels[moved] >= before)
    assert n == labels.shape[0] and splits == n - 1       # every element its own fragment at the end


def test_a_crack_that_splits_nothing_moves_nothing():
    """A single interior crack (no part breaks off): no new label, nothing relabelled."""
    topo, area = _topology()
    quanta, _ = area_quanta(area)
    labels, n = fragment_labels(topo.element_edges, topo.edge_elements, topo.edge_state)
    label_quanta = labelled_quanta(labels, quanta, labels.shape[0])
    edge = int(np.flatnonzero(topo.edge_elements[:, 1] >= 0)[10])
    topo.edge_state[edge] = CRACK_TENSILE
    n, moved = _split(topo, labels, quanta, label_quanta, n, np.array([edge]), np.full(labels.size, -1, np.int64))
    assert n == 1 and moved.size == 0 and np.all(labels == 0)


def test_area_quanta_are_exact_and_close():
    """The quanta of every element sum to the model's area within one quantum per element, and
    the quantum is a power of two with the whole area below 2^52 quanta."""
    _, area = _topology()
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
