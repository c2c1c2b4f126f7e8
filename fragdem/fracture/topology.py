"""Topology of a cracking triangle mesh: edges, edge states, node splitting bookkeeping.

The intact body is a conforming CCW triangle mesh with V vertices and m elements. Cracks run
along element edges; a crack separates the nodes at its end vertices (``fragdem.fracture.split``).
This module holds the arrays that describe that state and builds them with numpy only (so the
model build and ``fragdem validate`` need no compilation).

Conventions (docs/contracts.md, "Fracture topology"):

* local edge k of an element runs from corner k to corner (k + 1) % 3, so the body lies on the
  left of each face and its outward normal is (dy, -dx) / length;
* a *vertex* is a node of the original mesh (id < V, never changes); a *node* is a current
  degree-of-freedom carrier. Nodes 0..V-1 start as the vertices; splitting appends nodes;
* node arrays have a fixed capacity of 3m (every corner its own node, the most a fully cracked
  mesh can need) and only the first ``n_nodes`` are active.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fragdem.kernels.enumerations import INTACT
from fragdem.mesh import node_element_incidence, unique_edges


@dataclass
class Topology:
    """Mesh topology plus crack state. Arrays are mutated in place by the fracture kernels.

    Shapes: m elements, E edges, V original vertices, capacity 3m nodes.
    """

    triangles: np.ndarray           # (m, 3) int64 current node id of each corner
    vertex_of_corner: np.ndarray    # (m, 3) int64 original vertex of each corner (static)
    edges: np.ndarray               # (E, 2) int64 original vertex ids, lower id first
    element_edges: np.ndarray       # (m, 3) int64 edge id of local edge k
    edge_elements: np.ndarray       # (E, 2) int64 elements on the edge, lower id first; -1 = outer boundary
    edge_state: np.ndarray          # (E,) int8 INTACT / CRACK_TENSILE / CRACK_SHEAR
    edge_time: np.ndarray           # (E,) float64 time the edge cracked [s]; nan while intact
    edge_misfit: np.ndarray         # (E,) float64 misfit to the ideal plane [rad] in [0, pi/2]; nan while intact
    vertex_elem_ptr: np.ndarray     # (V+1,) int64 CSR offsets vertex -> (element, corner)
    vertex_elem_id: np.ndarray      # (3m,) int64 element ids, ascending within each vertex
    vertex_elem_corner: np.ndarray  # (3m,) int64 corner index of the vertex in that element
    node_origin: np.ndarray         # (3m,) int64 original vertex of each node; -1 beyond n_nodes
    node_parent: np.ndarray         # (3m,) int64 the node each node was split from; -1 for the vertices
    n_nodes: int                    # active nodes

    @property
    def n_elements(self) -> int:
        return int(self.triangles.shape[0])

    @property
    def n_edges(self) -> int:
        return int(self.edges.shape[0])

    @property
    def capacity(self) -> int:
        """Length of every node array (3m)."""
        return int(self.node_origin.shape[0])

    def kernel_arrays(self) -> tuple[np.ndarray, ...]:
        """The arrays in field order, as ``insert_cracks`` takes them after ``density``."""
        return (self.triangles, self.vertex_of_corner, self.edges, self.element_edges,
                self.edge_elements, self.edge_state, self.edge_time, self.edge_misfit,
                self.vertex_elem_ptr, self.vertex_elem_id, self.vertex_elem_corner,
                self.node_origin, self.node_parent)


def _edge_elements(element_edges: np.ndarray, n_edges: int) -> np.ndarray:
    """(E, 2) int64 elements on each edge, lower id first, -1 where there is only one."""
    flat = element_edges.ravel()                   # row 3e + k: edge of local edge k of element e
    order = np.argsort(flat, kind="stable")        # grouped by edge, element ids ascending
    counts = np.bincount(flat, minlength=n_edges)
    if counts.size and counts.max() > 2:
        raise ValueError("non-manifold mesh: an edge is shared by more than two elements")
    start = np.concatenate(([0], np.cumsum(counts)[:-1]))
    out = np.full((n_edges, 2), -1, dtype=np.int64)
    out[:, 0] = order[start] // 3
    shared = counts == 2
    out[shared, 1] = order[start[shared] + 1] // 3
    return out


def build_topology(triangles: np.ndarray, n_vertices: int) -> Topology:
    """Topology of the intact mesh.

    triangles: (m, 3) integer vertex ids, counter-clockwise; n_vertices: V (ids < V). Raises
    ValueError for a non-manifold mesh or ids out of range.
    """
    tri = np.ascontiguousarray(triangles, dtype=np.int64)
    if tri.ndim != 2 or tri.shape[1] != 3:
        raise ValueError(f"triangles must have shape (m, 3), got {tri.shape}")
    m = tri.shape[0]
    capacity = 3 * m
    if m and (tri.min() < 0 or tri.max() >= n_vertices):
        raise ValueError(f"triangle vertex ids must lie in [0, {n_vertices})")
    if n_vertices > capacity:
        raise ValueError(f"{n_vertices} vertices but only {m} elements: unused vertices in the mesh")
    edges, element_edges = unique_edges(tri)
    n_edges = edges.shape[0]
    ptr, elem_id, corner = node_element_incidence(tri, n_vertices)
    node_origin = np.full(capacity, -1, dtype=np.int64)
    node_origin[:n_vertices] = np.arange(n_vertices)
    return Topology(
        triangles=tri.copy(), vertex_of_corner=tri.copy(), edges=edges,
        element_edges=np.ascontiguousarray(element_edges), edge_elements=_edge_elements(element_edges, n_edges),
        edge_state=np.full(n_edges, INTACT, dtype=np.int8),
        edge_time=np.full(n_edges, np.nan), edge_misfit=np.full(n_edges, np.nan),
        vertex_elem_ptr=ptr, vertex_elem_id=elem_id, vertex_elem_corner=corner,
        node_origin=node_origin, node_parent=np.full(capacity, -1, dtype=np.int64), n_nodes=int(n_vertices))


def padded_nodes(array: np.ndarray, capacity: int) -> np.ndarray:
    """Copy of a per-node array (n, ...) grown to (capacity, ...) with zeros after row n.

    Use it once, before the time loop, for x, v, reference positions, mass and dof kinds, so
    that node splitting never reallocates.
    """
    out = np.zeros((capacity,) + array.shape[1:], dtype=array.dtype)
    out[: array.shape[0]] = array
    return out


def crackable_elements(element_edges: np.ndarray, edge_elements: np.ndarray,
                       edge_state: np.ndarray) -> np.ndarray:
    """(m,) bool: the element still has an uncracked interior edge (a crack can be put there)."""
    edge_ok = (edge_elements[:, 1] >= 0) & (edge_state == INTACT)
    return elements_with_edge(edge_ok, element_edges)


def elements_with_edge(edge_flag: np.ndarray, element_edges: np.ndarray) -> np.ndarray:
    """(m,) bool: one of the element's three edges has ``edge_flag`` (E,) bool set. (Three
    gathers and ORs, not ``edge_flag[element_edges].any(axis=1)``, which numpy reduces along
    rows of three at a tenth of the speed: 0.6 ms per crack insertion on 38,400 elements.)"""
    return edge_flag[element_edges[:, 0]] | edge_flag[element_edges[:, 1]] | edge_flag[element_edges[:, 2]]


def contact_faces(topo: Topology) -> tuple[np.ndarray, np.ndarray]:
    """Faces that may touch another body: (face_element, face_local_edge), (F,) int64 each.

    Outer boundary edges give one face; cracked edges give two, one per side. Faces are ordered
    by edge id, then element id.
    """
    interior = topo.edge_elements[:, 1] >= 0
    ids = np.flatnonzero(~interior | (topo.edge_state != INTACT))
    sides = np.where(interior[ids], 2, 1)
    face_edge = np.repeat(ids, sides)
    # side index 0, 1 within each edge's run of faces
    run_start = np.repeat(np.cumsum(sides) - sides, sides)
    side = np.arange(face_edge.size) - run_start
    face_element = topo.edge_elements[face_edge, side]
    own = topo.element_edges[face_element]
    face_local_edge = np.where(own[:, 0] == face_edge, 0, np.where(own[:, 1] == face_edge, 1, 2))
    return face_element.astype(np.int64), face_local_edge.astype(np.int64)


def face_nodes(topo: Topology, face_element: np.ndarray, face_local_edge: np.ndarray) -> np.ndarray:
    """(F, 2) int64 current node ids a -> b of each face (corner k -> k+1: body on the left)."""
    a = topo.triangles[face_element, face_local_edge]
    b = topo.triangles[face_element, (face_local_edge + 1) % 3]
    return np.stack([a, b], axis=1)
