"""Fragments: connected components of elements through uncracked edges.

Relabelled after each batch of crack insertions; fragment areas feed the size-dependent
strength laws (``fragdem.fracture.size_laws``) and the final ``fragments.csv``.
"""

from __future__ import annotations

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
