"""Node -> element incidence: built by counting sort (O(m)), and listed again locally after
a crack insertion.

``node_element_csr`` gives exactly the CSR of ``fragdem.mesh.node_element_incidence``
(elements ascending within each node), which stays numpy-only for the model build;
``relist_node_elements`` lists again the nodes a crack insertion split or made (the solver
keeps each node's incidences as a range [start, stop), so one node's can be replaced);
``counting_order`` is the stable sort of small non-negative keys that
``fragdem.contact.faces.node_face_incidence`` takes.
"""

import numpy as np
from numba import njit

from fragdem.kernels.options import JIT_FLAGS


@njit(**JIT_FLAGS)
def node_element_csr(triangles, n_nodes):
    """triangles: (m, 3) int64 node ids; returns (ptr (n+1,), element (3m,), corner (3m,)) int64."""
    m = triangles.shape[0]
    ptr = np.zeros(n_nodes + 1, dtype=np.int64)
    for e in range(m):
        for a in range(3):
            ptr[triangles[e, a] + 1] += 1
    for i in range(n_nodes):
        ptr[i + 1] += ptr[i]
    fill = ptr[:-1].copy()
    element = np.empty(3 * m, dtype=np.int64)
    corner = np.empty(3 * m, dtype=np.int64)
    for e in range(m):
        for a in range(3):
            node = triangles[e, a]
            element[fill[node]] = e
            corner[fill[node]] = a
            fill[node] += 1
    return ptr, element, corner


@njit(**JIT_FLAGS)
def counting_order(keys, n_keys):
    """The stable sorting permutation of ``keys`` (k,) int64, each in [0, n_keys): the same as
    ``np.argsort(keys, kind="stable")``, in O(k + n_keys) (which takes 0.8 ms on the 26k face
    ends at the end of the Fig. 3 case, once per crack insertion)."""
    start = np.zeros(n_keys + 1, dtype=np.int64)
    for j in range(keys.shape[0]):
        start[keys[j] + 1] += 1
    for key in range(n_keys):
        start[key + 1] += start[key]
    order = np.empty(keys.shape[0], dtype=np.int64)
    for j in range(keys.shape[0]):
        order[start[keys[j]]] = j
        start[keys[j]] += 1
    return order


@njit(inline="always", **JIT_FLAGS)
def node_fan(node, vertex, triangles, vertex_elem_ptr, vertex_elem_id, vertex_elem_corner, elements, corners, at):
    """Write the (element, corner) pairs of ``vertex``'s fan (``Topology.vertex_elem_*``) whose
    corner is now ``node`` to elements / corners from position ``at``, ascending element;
    return the position after them."""
    for r in range(vertex_elem_ptr[vertex], vertex_elem_ptr[vertex + 1]):
        e = vertex_elem_id[r]
        c = vertex_elem_corner[r]
        if triangles[e, c] == node:
            elements[at] = e
            corners[at] = c
            at += 1
    return at


@njit(**JIT_FLAGS)
def relist_node_elements(nodes, node_origin, triangles, vertex_elem_ptr, vertex_elem_id, vertex_elem_corner,
                         node_elem_range, node_elem_id, node_elem_corner, used):
    """List again the incidences of ``nodes`` (int64) after their fans changed (a crack
    insertion split them or made them): each node's (element, corner) pairs are those of its
    vertex's fan (``Topology.vertex_elem_*``, elements ascending) whose corner is now that
    node, so they come in ascending element order, as ``node_element_csr`` lists them. They
    are written from position ``used`` of node_elem_id / node_elem_corner (which must have
    room for the nodes' vertex fans) and node_elem_range[i] points at them; the entries they
    replace stay unused. Returns the new ``used``."""
    for k in range(nodes.shape[0]):
        i = nodes[k]
        node_elem_range[i, 0] = used
        used = node_fan(i, node_origin[i], triangles, vertex_elem_ptr, vertex_elem_id, vertex_elem_corner,
                        node_elem_id, node_elem_corner, used)
        node_elem_range[i, 1] = used
    return used
