"""Vectorised per-element geometry of triangle meshes.

Free functions over plain arrays (not over ``Mesh``) so that the model build, the fracture code
and the quality report can use them on reference or current coordinates alike.

Conventions shared by every function here:

* ``nodes``: (n, 2) float64, coordinates in m.
* ``triangles``: (m, 3) integer node ids; local edge ``k`` of an element runs from vertex ``k``
  to vertex ``(k + 1) % 3``, so for a counter-clockwise element the body lies on the left of
  each of its edges.
"""

from __future__ import annotations

import numpy as np


def _edge_vectors(nodes: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Edge vectors, (m, 3, 2) float64 in m; ``[e, k]`` = vertex k+1 minus vertex k of element e."""
    corners = nodes[triangles]  # (m, 3, 2)
    return np.roll(corners, -1, axis=1) - corners


def element_areas(nodes: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Signed element areas, (m,) float64 in m^2.

    Positive for counter-clockwise elements, negative for clockwise ones, zero for degenerate
    ones. Every element of a valid ``Mesh`` has a positive area.
    """
    p = nodes[triangles]
    # Half the cross product of two edges from vertex 0.
    return 0.5 * (
        (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
        - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1])
    )


def element_edge_lengths(nodes: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Edge lengths, (m, 3) float64 in m; column k is local edge k (vertex k to vertex k+1)."""
    return np.linalg.norm(_edge_vectors(nodes, triangles), axis=2)


def _longest_edge(nodes: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Longest edge of each element, (m,) float64 in m."""
    lengths = element_edge_lengths(nodes, triangles)
    return np.maximum(np.maximum(lengths[:, 0], lengths[:, 1]), lengths[:, 2])


def element_altitudes(nodes: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Smallest altitude of each element, (m,) float64 in m.

    The smallest altitude is the one onto the longest edge: 2 |A| / L_max. It is the length L of
    the critical time step (eq 27, the stable step docs/model.md describes). Degenerate elements (all vertices coincident) give 0.
    """
    longest = _longest_edge(nodes, triangles)
    twice_area = 2.0 * np.abs(element_areas(nodes, triangles))
    out = np.zeros_like(twice_area)
    np.divide(twice_area, longest, out=out, where=longest > 0.0)
    return out


def element_angles(nodes: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Interior angles, (m, 3) float64 in radians; column k is the angle at vertex k.

    Uses atan2(|cross|, dot) rather than arccos so that angles near 0 and pi stay accurate.
    """
    edges = _edge_vectors(nodes, triangles)
    outgoing = edges  # vertex k -> k+1
    incoming = -np.roll(edges, 1, axis=1)  # vertex k -> k-1
    cross = outgoing[..., 0] * incoming[..., 1] - outgoing[..., 1] * incoming[..., 0]
    dot = np.einsum("ekd,ekd->ek", outgoing, incoming)
    return np.arctan2(np.abs(cross), dot)


def _directed_edges(triangles: np.ndarray) -> np.ndarray:
    """All element edges in element order, (3m, 2) int64; row 3e+k is local edge k of element e."""
    tri = np.asarray(triangles, dtype=np.int64)
    return np.stack([tri, np.roll(tri, -1, axis=1)], axis=2).reshape(-1, 2)


def _undirected_keys(edges: np.ndarray, n_nodes: int) -> np.ndarray:
    """One int64 key per edge, equal for (a, b) and (b, a): min * n + max (exact for n < 3e9)."""
    # np.minimum of two columns is several times faster than a reduction along a length-2 axis.
    lo = np.minimum(edges[:, 0], edges[:, 1])
    hi = np.maximum(edges[:, 0], edges[:, 1])
    return lo * np.int64(n_nodes) + hi


def unique_edges(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges of the mesh, each listed once.

    Returns ``(edges, element_edges)``:

    * ``edges``: (k, 2) int64 node ids, lower id first, sorted by (lower, higher);
    * ``element_edges``: (m, 3) int64, ``element_edges[e, j]`` is the row of ``edges`` that is
      local edge j of element e.
    """
    directed = _directed_edges(triangles)
    if directed.size == 0:
        return np.empty((0, 2), np.int64), np.empty((0, 3), np.int64)
    keys = _undirected_keys(directed, int(directed.max()) + 1)
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    edges = np.sort(directed[first], axis=1)
    return edges, inverse.reshape(-1, 3).astype(np.int64)


def boundary_edges(triangles: np.ndarray) -> np.ndarray:
    """Edges that belong to exactly one element, (k, 2) int64 node ids.

    Each edge keeps the direction it has in its element, so for a counter-clockwise mesh the body
    is on the left: the outer boundary runs counter-clockwise and hole boundaries clockwise.
    Rows are in element order (element id, then local edge), so the result is deterministic.
    """
    directed = _directed_edges(triangles)
    if directed.size == 0:
        return np.empty((0, 2), np.int64)
    keys = _undirected_keys(directed, int(directed.max()) + 1)
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    return directed[counts[inverse] == 1]


def node_element_incidence(triangles: np.ndarray, n_nodes: int):
    """CSR incidence node -> (element, corner), elements ascending within each node."""
    flat = triangles.ravel()
    order = np.argsort(flat, kind="stable")
    ptr = np.zeros(n_nodes + 1, dtype=np.int64)
    ptr[1:] = np.cumsum(np.bincount(flat, minlength=n_nodes))
    return ptr, (order // 3).astype(np.int64), (order % 3).astype(np.int64)
