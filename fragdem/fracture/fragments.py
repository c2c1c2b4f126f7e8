"""Fragments: connected components of elements through uncracked edges.

``fragment_labels`` labels a whole mesh (at the start, and canonically for output: by lowest
element id). During a run the labels are kept up to date locally: after a crack insertion
``split_bodies`` finds the new cracks that close a loop and gives the part each of them cut
off a new label (cracks never join bodies), so the work depends on the parts that broke off,
not on the model's size.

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
def crack_graph(edges, edge_elements, edge_state, n_vertices):
    """(V,) int64 union-find parents over the mesh vertices, joining the ends of every outer
    boundary edge and every cracked edge: the crack graph that ``split_bodies`` grows."""
    parent = np.arange(n_vertices)
    for edge in range(edges.shape[0]):
        if edge_elements[edge, 1] < 0 or edge_state[edge] != INTACT:
            a = _root(parent, edges[edge, 0])
            b = _root(parent, edges[edge, 1])
            if a != b:
                parent[max(a, b)] = min(a, b)
    return parent


@njit(**JIT_FLAGS)
def split_bodies(edges, element_edges, edge_elements, edge_state, new_edges, graph, labels, quanta, label_quanta,
                 n_labels, edge_rank, region):
    """Give each part that a crack insertion broke off a body a new label, in place.

    edges (E, 2) vertex ids, element_edges (m, 3), edge_elements (E, 2), edge_state (E,) as in
    ``Topology`` after the insertion; new_edges (k,) int64 the edges it cracked, in order;
    graph (V,) int64 the crack graph before it (``crack_graph``), updated; labels (m,) int64
    the labels before it (each a connected set of elements), updated; quanta (m,) int64 the
    element areas and label_quanta (capacity,) int64 each label's (``area_quanta``), updated;
    n_labels: labels in use; edge_rank (E,) and region (m,) int64 scratch, all -1, left so.

    Returns (n_labels after, the elements given new labels (an element may appear twice when
    a part that broke off broke again)).

    Why it is local: the cracks and the outer boundary form a planar graph on the vertices,
    and the bodies are its faces. A new crack edge splits a body exactly when it closes a cycle
    of that graph, i.e. when its ends are already joined (one union-find query); the edge then
    has one of the two new parts on each side. Edges are taken in order, each on the topology
    as it was when it cracked (the later new edges still intact), so each closing edge splits
    one body in two; a search from each of its sides, one element at a time in turn, through
    the edges intact at that moment, runs out on the smaller part (they cannot meet) after
    about twice that part's size, and the part it ran out on takes a new label. An edge that
    closes no cycle costs one query.
    """
    k = new_edges.shape[0]
    for j in range(k):
        edge_rank[new_edges[j]] = j
    queue = np.empty(16, np.int64)
    relabelled = np.empty(16, np.int64)
    n_relabelled = 0
    for j in range(k):
        edge = new_edges[j]
        a = _root(graph, edges[edge, 0])
        b = _root(graph, edges[edge, 1])
        if a != b:
            graph[max(a, b)] = min(a, b)
            continue
        sides = edge_elements[edge]
        # two searches in one queue array: side s keeps its elements in its own slots 2 i + s
        heads = np.zeros(2, np.int64)
        tails = np.ones(2, np.int64)
        if queue.shape[0] < 2:
            queue = _grown(queue)
        queue[0] = sides[0]
        queue[1] = sides[1]
        region[sides[0]] = 0
        region[sides[1]] = 1
        done = -1
        while done < 0:
            for s in range(2):
                if heads[s] == tails[s]:
                    done = s
                    break
                e = queue[2 * heads[s] + s]
                heads[s] += 1
                for corner in range(3):
                    through = element_edges[e, corner]
                    if edge_state[through] != INTACT and not edge_rank[through] > j:
                        continue
                    f = edge_elements[through, 1] if edge_elements[through, 0] == e else edge_elements[through, 0]
                    if f < 0 or region[f] == s:
                        continue
                    if region[f] >= 0:          # the other side: not split (the graph says it is)
                        done = 2
                        break
                    region[f] = s
                    while 2 * tails[s] + s >= queue.shape[0]:
                        queue = _grown(queue)
                    queue[2 * tails[s] + s] = f
                    tails[s] += 1
                if done >= 0:
                    break
        if done < 2:
            body = labels[sides[done]]
            new = n_labels
            n_labels += 1
            moved = 0
            for i in range(tails[done]):
                e = queue[2 * i + done]
                labels[e] = new
                moved += quanta[e]
                if n_relabelled == relabelled.shape[0]:
                    relabelled = _grown(relabelled)
                relabelled[n_relabelled] = e
                n_relabelled += 1
            label_quanta[new] = moved
            label_quanta[body] -= moved
        for s in range(2):
            for i in range(tails[s]):
                region[queue[2 * i + s]] = -1
    for j in range(k):
        edge_rank[new_edges[j]] = -1
    return n_labels, relabelled[:n_relabelled]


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
