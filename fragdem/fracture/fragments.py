"""Fragments: connected components of elements through uncracked edges.

``fragment_labels`` labels a whole mesh (at the start, and canonically for output: by lowest
element id). During a run the labels are kept up to date locally: after a crack insertion
``split_bodies`` searches only from the elements beside the new cracks and gives each part
that broke off a body a new label (cracks never join bodies), so the work depends on the
parts that broke off, not on the model's size.

Fragment areas feed the size-dependent strength laws (``fragdem.fracture.size_laws``). They
are kept as integer multiples of an area quantum (``area_quanta``), so a part's area taken
from its body's is exact: the same whichever way the body was split or summed.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fragdem.kernels.enumerations import INTACT
from fragdem.kernels.options import JIT_FLAGS


@njit(**JIT_FLAGS)
def _labels_kernel(element_edges, edge_elements, edge_state, labels):
    """Union-find over intact interior edges; fills ``labels`` and returns the fragment count."""
    m = element_edges.shape[0]
    parent = np.arange(m)
    for edge in range(edge_elements.shape[0]):
        a = edge_elements[edge, 0]
        b = edge_elements[edge, 1]
        if b < 0 or edge_state[edge] != INTACT:
            continue
        # find with path halving
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        while parent[b] != b:
            parent[b] = parent[parent[b]]
            b = parent[b]
        # The smaller id becomes the root, so each root is its fragment's lowest element.
        if a < b:
            parent[b] = a
        elif b < a:
            parent[a] = b
    n = 0
    for e in range(m):
        r = e
        while parent[r] != r:
            r = parent[r]
        if r == e:
            labels[e] = n
            n += 1
        else:
            labels[e] = labels[r]   # r < e, already labelled
    return n


def fragment_labels(element_edges: np.ndarray, edge_elements: np.ndarray,
                    edge_state: np.ndarray) -> tuple[np.ndarray, int]:
    """Fragment of each element: (labels (m,) int64, n_fragments).

    element_edges (m, 3), edge_elements (E, 2) int64, edge_state (E,) int8 as in ``Topology``.
    Fragments are numbered 0.. in order of their lowest element id, so the numbering depends
    only on the crack pattern.
    """
    labels = np.empty(element_edges.shape[0], dtype=np.int64)
    n = _labels_kernel(np.ascontiguousarray(element_edges, dtype=np.int64),
                       np.ascontiguousarray(edge_elements, dtype=np.int64),
                       np.ascontiguousarray(edge_state, dtype=np.int8), labels)
    return labels, int(n)


def fragment_areas(labels: np.ndarray, area: np.ndarray, n_fragments: int) -> np.ndarray:
    """(n_fragments,) float64 fragment areas [m^2] from element areas ``area`` (m,) [m^2]."""
    return np.bincount(labels, weights=area, minlength=n_fragments)


def node_fragments(labels: np.ndarray, triangles: np.ndarray, n_nodes: int) -> np.ndarray:
    """(n_nodes,) int64 fragment of each node, -1 for a node no element uses.

    Raises ValueError if a node is used by elements of two fragments (the splitting invariant
    of ``fragdem.fracture.split`` says this cannot happen).
    """
    corner_label = np.repeat(labels, 3)
    flat = triangles.ravel()
    low = np.full(n_nodes, np.iinfo(np.int64).max)
    high = np.full(n_nodes, -1, dtype=np.int64)
    np.minimum.at(low, flat, corner_label)
    np.maximum.at(high, flat, corner_label)
    used = high >= 0
    if np.any(low[used] != high[used]):
        bad = np.flatnonzero(used & (low != high))
        raise ValueError(f"nodes shared by two fragments: {bad[:10].tolist()}")
    return np.where(used, high, -1)


def fragment_properties(labels: np.ndarray, n_fragments: int, triangles: np.ndarray, x: np.ndarray,
                        v: np.ndarray, mass: np.ndarray, area: np.ndarray) -> dict[str, np.ndarray]:
    """Per-fragment summary for output and size laws.

    labels (m,) int64; triangles (m, 3) int64 current node ids; x, v (>= n, 2) float64 current
    positions [m] and velocities [m/s]; mass (>= n,) float64 lumped masses [kg/m]; area (m,)
    float64 reference element areas [m^2]. Returns arrays of length n_fragments:

    * ``area`` [m^2] (reference), ``size`` = sqrt(4 area / pi) [m], ``n_elements``;
    * ``centroid`` (f, 2) [m]: reference-area-weighted mean of current element centroids;
    * ``mass`` [kg/m] and ``velocity`` (f, 2) [m/s] = sum(m v) / sum(m) over the fragment's
      nodes (each node belongs to exactly one fragment, checked by ``node_fragments``).
    """
    n_nodes = int(triangles.max()) + 1 if triangles.size else 0
    frag_area = fragment_areas(labels, area, n_fragments)
    centres = x[triangles].mean(axis=1)                       # (m, 2)
    centroid = np.stack([np.bincount(labels, weights=area * centres[:, d], minlength=n_fragments)
                         for d in range(2)], axis=1) / frag_area[:, None]
    node_label = node_fragments(labels, triangles, n_nodes)
    used = node_label >= 0
    nl, nm = node_label[used], mass[:n_nodes][used]
    frag_mass = np.bincount(nl, weights=nm, minlength=n_fragments)
    momentum = np.stack([np.bincount(nl, weights=nm * v[:n_nodes][used, d], minlength=n_fragments)
                         for d in range(2)], axis=1)
    return {
        "area": frag_area,
        "size": np.sqrt(4.0 * frag_area / np.pi),
        "n_elements": np.bincount(labels, minlength=n_fragments).astype(np.int64),
        "centroid": centroid,
        "mass": frag_mass,
        "velocity": momentum / frag_mass[:, None],
    }


AREA_BITS = 52
"""The model's whole area is at most 2^AREA_BITS area quanta (``area_quanta``): every sum of
element quanta stays below 2^53, so it converts to a float64 area exactly."""


def area_quanta(area: np.ndarray) -> tuple[np.ndarray, float]:
    """(quanta (m,) int64, quantum [m^2]): each element's area ``area`` (m,) [m^2] as a whole
    number of quanta, the quantum a power of two with sum(area) <= 2^AREA_BITS quanta. A
    fragment's area is quantum * (the sum of its elements' quanta): integer sums do not depend
    on their order, and the product is exact. The rounding moves an element's area by at most
    half a quantum, 2^-53 of the model's area (1e-11 of an element of a 38,400-element mesh)."""
    area = np.asarray(area, dtype=np.float64)
    total = float(np.sum(area))
    if not (np.isfinite(total) and total > 0.0):
        raise ValueError(f"area_quanta: the element areas must be finite and positive (sum {total})")
    quantum = math.ldexp(1.0, math.frexp(total)[1] - AREA_BITS)
    return np.rint(area / quantum).astype(np.int64), quantum


def labelled_quanta(labels: np.ndarray, quanta: np.ndarray, capacity: int) -> np.ndarray:
    """(capacity,) int64 the quanta of each label's elements (0 for unused labels)."""
    out = np.zeros(capacity, np.int64)
    np.add.at(out, labels, quanta)
    return out


@njit(**JIT_FLAGS)
def _root(parent, r):
    while parent[r] != r:
        parent[r] = parent[parent[r]]
        r = parent[r]
    return r


@njit(**JIT_FLAGS)
def split_bodies(element_edges, edge_elements, edge_state, labels, quanta, label_quanta, n_labels, seeds, region,
                 relabelled):
    """Give each part that a crack insertion broke off a body a new label, in place.

    element_edges (m, 3), edge_elements (E, 2), edge_state (E,) as in ``Topology`` after the
    insertion; labels (m,) int64 the labels before it (each label a connected set of elements
    before it); quanta (m,) int64 element areas and label_quanta (capacity,) int64 each label's
    (``area_quanta``), updated; n_labels: labels in use; seeds (s,) int64 the elements beside
    the new cracks, grouped by label (ascending label, then element); region (m,) int64
    scratch, all -1, left all -1; relabelled (m,) int64 out: the elements given new labels.

    Returns (n_labels after, number of relabelled elements).

    Per body: a breadth-first search from each of its seeds, all one layer at a time through
    intact edges; searches that meet merge (union-find). A search that runs out of elements
    has found a whole part. The search stops when at most one search is still running: that
    one (or, when all ran out, the part with the most elements, ties to the first seed's)
    keeps the body's label, every other part takes a new one. The work is about the size of
    the parts that broke off (and of what the running search saw meanwhile), not the body's.
    """
    n_seeds = seeds.shape[0]
    parent = np.empty(max(n_seeds, 1), np.int64)
    count = np.zeros(max(n_seeds, 1), np.int64)
    frontier = np.empty(16, np.int64)
    visited = np.empty(16, np.int64)
    n_relabelled = 0
    first = 0
    while first < n_seeds:
        body = labels[seeds[first]]
        stop = first
        while stop < n_seeds and labels[seeds[stop]] == body:
            stop += 1
        # searches: one per distinct seed (local ids j = 0 .. k-1)
        k = 0
        n_front = 0
        n_visited = 0
        for p in range(first, stop):
            e = seeds[p]
            if region[e] >= 0:
                continue
            region[e] = k
            parent[k] = k
            count[k] = 1
            if n_front == frontier.shape[0]:
                frontier = _grown(frontier)
            frontier[n_front] = e
            n_front += 1
            if n_visited == visited.shape[0]:
                visited = _grown(visited)
            visited[n_visited] = e
            n_visited += 1
            k += 1
        layer_start = 0
        layer_stop = n_front
        while True:
            # running searches: the distinct roots on the current layer
            running = -1
            n_running = 0
            for q in range(layer_start, layer_stop):
                r = _root(parent, region[frontier[q]])
                if r != running:
                    if n_running == 0:
                        running = r
                        n_running = 1
                    elif r != running:
                        n_running = 2
                        break
            if n_running <= 1:
                break
            # the next layer is appended after this one
            for q in range(layer_start, layer_stop):
                e = frontier[q]
                r = _root(parent, region[e])
                for side in range(3):
                    edge = element_edges[e, side]
                    if edge_state[edge] != INTACT:
                        continue
                    f = edge_elements[edge, 1] if edge_elements[edge, 0] == e else edge_elements[edge, 0]
                    if f < 0:
                        continue
                    if region[f] < 0:
                        region[f] = r
                        count[r] += 1
                        if n_front == frontier.shape[0]:
                            frontier = _grown(frontier)
                        frontier[n_front] = f
                        n_front += 1
                        if n_visited == visited.shape[0]:
                            visited = _grown(visited)
                        visited[n_visited] = f
                        n_visited += 1
                    else:
                        rf = _root(parent, region[f])
                        if rf != r:
                            low = min(r, rf)
                            high = max(r, rf)
                            parent[high] = low
                            count[low] += count[high]
                            r = low
            layer_start = layer_stop
            layer_stop = n_front
        # the part that keeps the label
        keep = running
        if n_running == 0:
            keep = -1
            for j in range(k):
                if _root(parent, j) == j and (keep < 0 or count[j] > count[keep]):
                    keep = j
        # every other part: a new label, its area taken from the body's
        for j in range(k):
            if _root(parent, j) != j or j == keep:
                continue
            new = n_labels
            n_labels += 1
            moved = 0
            for q in range(n_visited):
                e = visited[q]
                if _root(parent, region[e]) == j:
                    labels[e] = new
                    moved += quanta[e]
                    relabelled[n_relabelled] = e
                    n_relabelled += 1
            label_quanta[new] = moved
            label_quanta[body] -= moved
        for q in range(n_visited):
            region[visited[q]] = -1
        first = stop
    return n_labels, n_relabelled


@njit(**JIT_FLAGS)
def _grown(array):
    out = np.empty(2 * array.shape[0], array.dtype)
    out[: array.shape[0]] = array
    return out


def canonical_labels(labels: np.ndarray, n_fragments: int) -> tuple[np.ndarray, np.ndarray]:
    """(labels (m,), order (n_fragments,)): the fragments numbered as ``fragment_labels``
    numbers them (by lowest element id), whatever labels ``labels`` gave them; order[k] is the
    old label of new fragment k, so per-fragment arrays renumber as array[order]."""
    m = labels.shape[0]
    lowest = np.full(n_fragments, m, np.int64)
    np.minimum.at(lowest, labels, np.arange(m, dtype=np.int64))
    order = np.argsort(lowest, kind="stable")
    rank = np.empty(n_fragments, np.int64)
    rank[order] = np.arange(n_fragments, dtype=np.int64)
    return rank[labels], order
