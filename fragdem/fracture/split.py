"""Crack insertion along element edges by node splitting.

``insert_cracks`` is a serial numba kernel over plain arrays: it processes failing elements in
the order given, cracks one edge per element and splits the nodes at both ends of the crack.
Serial on purpose: each insertion changes the topology seen by the next, and a fixed order
makes runs reproducible.

Invariant kept by the kernel (and relied on by contact and fragment labelling): at every
original vertex V, the current nodes at V correspond one-to-one to the *fans* at V, the groups
of elements around V connected through uncracked edges that contain V. Cracking an edge only
changes the fans at its two end vertices, so re-splitting those two keeps the invariant. Two
elements on either side of an uncracked edge therefore always share both of its nodes, and a
node is never shared by two fragments.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fragdem.kernels.enumerations import INTACT
from fragdem.kernels.incidence import node_fan
from fragdem.kernels.options import JIT_FLAGS


def processing_order(elements: np.ndarray, overstress: np.ndarray) -> np.ndarray:
    """(k,) int64 permutation of the failing elements: descending overstress, ties by element id.

    elements: (k,) int64 element ids; overstress: (k,) float64 ratios (>= 1 for failure).
    Apply it to the ids, modes and plane angles before calling ``insert_cracks``.
    """
    return np.lexsort((np.asarray(elements), -np.asarray(overstress, dtype=np.float64))).astype(np.int64)


@njit(**JIT_FLAGS)
def _find(parent, a):
    """Root of ``a`` in a union-find forest, halving the path on the way."""
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(**JIT_FLAGS)
def _near_touched(e, element_edges, edge_elements, touched):
    """True if element ``e`` or an element sharing an edge with it (cracked or not) is touched."""
    if touched[e]:
        return True
    for k in range(3):
        edge = element_edges[e, k]
        for side in range(2):
            other = edge_elements[edge, side]
            if other >= 0 and touched[other]:
                return True
    return False


@njit(**JIT_FLAGS)
def _best_edge(e, theta, x, triangles, element_edges, edge_elements, edge_state):
    """Local edge of ``e`` to crack and its misfit [rad]; (-1, nan) if none is crackable.

    Only uncracked interior edges qualify (outer boundary edges are already free surfaces).
    The direction comes from the current node positions, since the element may have rotated.
    Strict ``<`` gives ties to the lower local edge index.
    """
    best = -1
    best_misfit = np.nan
    for k in range(3):
        edge = element_edges[e, k]
        if edge_elements[edge, 1] < 0 or edge_state[edge] != INTACT:
            continue
        a = triangles[e, k]
        b = triangles[e, (k + 1) % 3]
        angle = math.atan2(x[b, 1] - x[a, 1], x[b, 0] - x[a, 0])
        d = (angle - theta) % math.pi          # in [0, pi]: directions are defined mod pi
        misfit = min(d, math.pi - d)           # folded to [0, pi/2]
        if best < 0 or misfit < best_misfit:
            best = k
            best_misfit = misfit
    return best, best_misfit


@njit(**JIT_FLAGS)
def _split_vertex(e, corner, x, v, reference_x, mass, dof_kind, area, density, triangles,
                  vertex_of_corner, element_edges, edge_elements, edge_state, vertex_elem_ptr,
                  vertex_elem_id, vertex_elem_corner, node_origin, node_parent, n_nodes):
    """Split the node at corner ``corner`` of element ``e`` into one node per fan; return n_nodes.

    The fan with the lowest element id keeps the node; the others get new nodes (copies of
    position, velocity, reference position and dof kinds) in order of their lowest element id.
    If the node still has a single fan nothing changes.
    """
    vertex = vertex_of_corner[e, corner]
    node = triangles[e, corner]
    start = vertex_elem_ptr[vertex]
    degree = vertex_elem_ptr[vertex + 1] - start
    # The elements that hold this node, ascending element id (the CSR is sorted).
    elems = np.empty(degree, dtype=np.int64)
    corners = np.empty(degree, dtype=np.int64)
    n = node_fan(node, vertex, triangles, vertex_elem_ptr, vertex_elem_id, vertex_elem_corner, elems, corners, 0)
    # Union through uncracked interior edges containing the vertex: local edges c (c -> c+1)
    # and c+2 (c+2 -> c) of each element. Linking the larger root under the smaller makes every
    # root the fan's member with the lowest element id.
    parent = np.arange(n)
    for a in range(n):
        el = elems[a]
        for t in range(2):
            local = corners[a] if t == 0 else (corners[a] + 2) % 3
            edge = element_edges[el, local]
            if edge_elements[edge, 1] < 0 or edge_state[edge] != INTACT:
                continue
            other = edge_elements[edge, 0] + edge_elements[edge, 1] - el
            for b in range(n):
                if elems[b] == other:
                    ra = _find(parent, a)
                    rb = _find(parent, b)
                    if ra < rb:
                        parent[rb] = ra
                    elif rb < ra:
                        parent[ra] = rb
                    break
    # One node per fan, heads in ascending element id.
    fan_node = np.empty(n, dtype=np.int64)
    n_fans = 0
    for a in range(n):
        root = _find(parent, a)
        if root == a:
            if n_fans == 0:
                fan_node[a] = node
            else:
                if n_nodes >= node_origin.shape[0]:
                    raise RuntimeError("insert_cracks: node capacity (3 m) exceeded")
                new = n_nodes
                n_nodes += 1
                x[new, 0] = x[node, 0]
                x[new, 1] = x[node, 1]
                v[new, 0] = v[node, 0]
                v[new, 1] = v[node, 1]
                reference_x[new, 0] = reference_x[node, 0]
                reference_x[new, 1] = reference_x[node, 1]
                dof_kind[new, 0] = dof_kind[node, 0]
                dof_kind[new, 1] = dof_kind[node, 1]
                node_origin[new] = node_origin[node]
                node_parent[new] = node
                fan_node[a] = new
            n_fans += 1
        else:
            fan_node[a] = fan_node[root]
    if n_fans > 1:
        # Lumped mass from each fan's own elements: the fan masses sum to the old node mass and
        # every fan keeps the old velocity, so mass and momentum are conserved to round-off.
        mass[node] = 0.0
        for a in range(n):
            p = fan_node[a]
            if p != node:
                mass[p] = 0.0
        for a in range(n):
            p = fan_node[a]
            triangles[elems[a], corners[a]] = p
            mass[p] += density * area[elems[a]] / 3.0
    return n_nodes


@njit(**JIT_FLAGS)
def insert_cracks(candidates, modes, plane_angles, time, x, v, reference_x, mass, dof_kind,
                  area, density, triangles, vertex_of_corner, edges, element_edges,
                  edge_elements, edge_state, edge_time, edge_misfit, vertex_elem_ptr,
                  vertex_elem_id, vertex_elem_corner, node_origin, node_parent, n_nodes, touched, cracked):
    """Crack one edge per candidate element and split the nodes; return (n_nodes, n_inserted).

    candidates: (k,) int64 element ids in processing order (see ``processing_order``);
    modes: (k,) int8 CRACK_TENSILE / CRACK_SHEAR written to the edge; plane_angles: (k,) float64
    ideal crack plane [rad from +x, mod pi]; time: current time [s].
    Node arrays, capacity cap = 3m, active rows < n_nodes, updated in place: x, v,
    reference_x (cap, 2) float64 [m, m/s, m]; mass (cap,) float64 [kg/m]; dof_kind (cap, 2) int8.
    area: (m,) float64 reference element areas [m^2]; density [kg/m^3].
    Topology arrays: as ``Topology`` fields (``edges`` is unused, kept so the argument list is
    the field list). touched: (m,) bool scratch, all False (and left so: only the entries this
    call sets are cleared, so the work is local to the cracks); cracked: (k,) int64 out, the
    edges cracked, in order (the first n_inserted entries).

    A candidate is skipped when it, or an element sharing an edge with it, was touched earlier
    in this call (the crack's two elements are touched), or when it has no uncracked interior
    edge; stress then redistributes before the next call.
    """
    n_inserted = 0
    for i in range(candidates.shape[0]):
        e = candidates[i]
        if _near_touched(e, element_edges, edge_elements, touched):
            continue
        k, misfit = _best_edge(e, plane_angles[i], x, triangles, element_edges, edge_elements, edge_state)
        if k < 0:
            continue
        edge = element_edges[e, k]
        edge_state[edge] = modes[i]
        edge_time[edge] = time
        edge_misfit[edge] = misfit
        touched[edge_elements[edge, 0]] = True
        touched[edge_elements[edge, 1]] = True
        cracked[n_inserted] = edge
        for corner in (k, (k + 1) % 3):
            n_nodes = _split_vertex(e, corner, x, v, reference_x, mass, dof_kind, area, density,
                                    triangles, vertex_of_corner, element_edges, edge_elements,
                                    edge_state, vertex_elem_ptr, vertex_elem_id,
                                    vertex_elem_corner, node_origin, node_parent, n_nodes)
        n_inserted += 1
    for i in range(n_inserted):
        touched[edge_elements[cracked[i], 0]] = False
        touched[edge_elements[cracked[i], 1]] = False
    return n_nodes, n_inserted


def insert_cracks_into(topo, candidates, modes, plane_angles, time, x, v, reference_x, mass,
                       dof_kind, area, density, touched: np.ndarray | None = None) -> np.ndarray:
    """Python wrapper of ``insert_cracks`` for a ``Topology``; updates ``topo.n_nodes``.

    Arguments as in ``insert_cracks``; node arrays must already have ``topo.capacity`` rows
    (``fragdem.fracture.topology.padded_nodes``); ``touched`` (m,) bool all False, kept by a
    caller that inserts often (one is made otherwise). Returns the edges cracked, (n_inserted,)
    int64 in order.
    """
    cap = topo.capacity
    for name, array, shape, dtype in (
        ("x", x, (cap, 2), np.float64), ("v", v, (cap, 2), np.float64),
        ("reference_x", reference_x, (cap, 2), np.float64), ("mass", mass, (cap,), np.float64),
        ("dof_kind", dof_kind, (cap, 2), np.int8), ("area", area, (topo.n_elements,), np.float64),
    ):
        if array.shape != shape or array.dtype != dtype:
            raise ValueError(f"{name}: expected shape {shape} {np.dtype(dtype)}, got {array.shape} {array.dtype}")
    candidates = np.ascontiguousarray(candidates, dtype=np.int64)
    modes = np.ascontiguousarray(modes, dtype=np.int8)
    plane_angles = np.ascontiguousarray(plane_angles, dtype=np.float64)
    if not candidates.shape == modes.shape == plane_angles.shape:
        raise ValueError("candidates, modes and plane_angles must have the same length")
    if touched is None:
        touched = np.zeros(topo.n_elements, dtype=np.bool_)
    elif touched.shape != (topo.n_elements,) or touched.dtype != np.bool_:
        raise ValueError(f"touched: expected shape ({topo.n_elements},) bool, got {touched.shape} {touched.dtype}")
    cracked = np.empty(candidates.shape[0], np.int64)
    n_nodes, n_inserted = insert_cracks(
        candidates, modes, plane_angles, float(time), x, v, reference_x, mass, dof_kind, area,
        float(density), *topo.kernel_arrays(), topo.n_nodes, touched, cracked)
    topo.n_nodes = int(n_nodes)
    return cracked[:n_inserted]
