"""Array helpers for contact faces: lengths, boundary nodes and tributary lengths, history remap.

Faces are (F, 2) int64 node ids a -> b with the body on the left (local edge k of an element
runs from corner k to corner (k + 1) % 3, triangles CCW). Numpy (and one kernel, the rows-near
test): these run when the face set changes (model build, crack insertion), not every step.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from fragdem.kernels.incidence import counting_order
from fragdem.kernels.options import JIT_FLAGS


def faces_from_local_edges(triangles, face_element, face_local_edge) -> np.ndarray:
    """Current node ids of faces given as (element, local edge): (F, 2) int64.

    triangles: (m, 3) int64 current corner node ids; face_element, face_local_edge: (F,) int64
    (as returned by ``fragdem.fracture.topology.contact_faces``).
    """
    tri = np.asarray(triangles, dtype=np.int64)
    e = np.asarray(face_element, dtype=np.int64)
    k = np.asarray(face_local_edge, dtype=np.int64)
    return np.stack([tri[e, k], tri[e, (k + 1) % 3]], axis=1)


def face_lengths(x, faces) -> np.ndarray:
    """Lengths [m] of the faces at positions x (n, 2): (F,) float64."""
    faces = np.asarray(faces, dtype=np.int64)
    d = x[faces[:, 1]] - x[faces[:, 0]]
    return np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])


def nodes_on_faces(faces, n_nodes: int) -> np.ndarray:
    """(B,) int64 ascending: the nodes (ids < n_nodes) that are an end of one of ``faces`` (F, 2).
    By counting, not ``np.unique``, which sorts or hashes the 2F ids (1.6 ms against 0.08 ms at
    the end of the Fig. 3 case, where the solver does this after every crack insertion)."""
    faces = np.asarray(faces, dtype=np.int64)
    return np.flatnonzero(np.bincount(faces.ravel(), minlength=n_nodes)).astype(np.int64)


def boundary_nodes_and_tributary(faces, reference_face_length, n_nodes: int):
    """Unique nodes of the faces and their plain tributary lengths (half the summed face
    lengths; the model uses them for the indenter's time-step limit, the contact kernels use
    ``facing_length`` / ``contact_length`` instead).

    faces: (F, 2) int64; reference_face_length: (F,) float64 [m] (lengths in the reference
    configuration, so the contact area of a node does not change as the body deforms);
    n_nodes: number of active nodes (ids < n_nodes).
    Returns (boundary_nodes (B,) int64 ascending, tributary (B,) float64 [m]): half the summed
    lengths of the faces at each node. A crack face counts on its own side only, so the two
    sides of a crack each carry the full crack length.
    """
    faces = np.asarray(faces, dtype=np.int64)
    half = np.repeat(0.5 * np.asarray(reference_face_length, dtype=np.float64), 2)
    per_node = np.bincount(faces.ravel(), weights=half, minlength=n_nodes)
    nodes = nodes_on_faces(faces, n_nodes)
    return nodes, per_node[nodes]


def remap_shear_history(old_boundary_nodes, old_face_keys, slot_face, slot_spring,
                        new_boundary_nodes, new_face_keys, old_to_new=None):
    """Carry shear history across a change of the face set, step by step in numpy: the
    reference that the solver's compiled pass (``fragdem.contact.carry``) is tested against.

    Face ids are positions in the face list, which is rebuilt (in edge order) when cracks are
    inserted, so history keyed by face id must be translated. A face's stable identity is
    its key 3 * element + local edge; node ids of existing nodes do not change on splitting.

    old_boundary_nodes (B0,), new_boundary_nodes (B1,) int64; old_face_keys (F0,),
    new_face_keys (F1,) int64 unique keys; slot_face (B0, S) int64, slot_spring (B0, S, ...)
    float64 (per slot the shear spring's anchor along its face and stretch, fragdem.contact.nearest).
    ``old_to_new``: ``face_map(old_face_keys, new_face_keys)`` if the caller has it already.
    Returns (slot_face (B1, S) int64, slot_spring (B1, S, ...) float64): the old entries of nodes still
    on the boundary whose face still exists, -1 / 0 elsewhere (new nodes start without history).
    """
    old_nodes = np.asarray(old_boundary_nodes, dtype=np.int64)
    new_nodes = np.asarray(new_boundary_nodes, dtype=np.int64)
    old_keys = np.asarray(old_face_keys, dtype=np.int64)
    new_keys = np.asarray(new_face_keys, dtype=np.int64)
    n_slots = slot_face.shape[1]
    out_face = np.full((new_nodes.shape[0], n_slots), -1, np.int64)
    out_anchor = np.zeros((new_nodes.shape[0],) + slot_spring.shape[1:])
    if old_nodes.size == 0 or new_nodes.size == 0:
        return out_face, out_anchor

    old_row = row_map(old_nodes, new_nodes)
    if old_to_new is None:
        old_to_new = face_map(old_keys, new_keys)
    rows = np.nonzero(old_row >= 0)[0]
    src = old_row[rows]
    faces = slot_face[src]
    valid = faces >= 0
    mapped = np.where(valid, old_to_new[np.where(valid, faces, 0)], -1)
    out_face[rows] = mapped
    spring = slot_spring[src]
    spring[mapped < 0] = 0.0            # (rows, slots) mask: the slots whose face is gone
    out_anchor[rows] = spring
    return out_face, out_anchor


def row_map(old_nodes, new_nodes) -> np.ndarray:
    """(B1,) int64: for each new boundary node, its row among the old ones (or -1)."""
    old_nodes = np.asarray(old_nodes, dtype=np.int64)
    new_nodes = np.asarray(new_nodes, dtype=np.int64)
    if old_nodes.size == 0:
        return np.full(new_nodes.shape[0], -1, np.int64)
    order = np.argsort(old_nodes, kind="stable")
    pos = np.clip(np.searchsorted(old_nodes[order], new_nodes), 0, old_nodes.size - 1)
    return np.where(old_nodes[order][pos] == new_nodes, order[pos], -1).astype(np.int64)


def face_map(old_face_keys, new_face_keys) -> np.ndarray:
    """(F0,) int64: for each old face, its id in the new face list (or -1), through the
    stable keys 3 * element + local edge."""
    old_keys = np.asarray(old_face_keys, dtype=np.int64)
    new_keys = np.asarray(new_face_keys, dtype=np.int64)
    old_to_new = np.full(old_keys.shape[0], -1, np.int64)
    if new_keys.size:
        key_order = np.argsort(new_keys, kind="stable")
        sorted_keys = new_keys[key_order]
        kpos = np.clip(np.searchsorted(sorted_keys, old_keys), 0, new_keys.size - 1)
        hit = sorted_keys[kpos] == old_keys
        old_to_new[hit] = key_order[kpos[hit]]
    return old_to_new


def node_face_incidence(faces, boundary_nodes):
    """CSR boundary node -> its faces: (ptr (B + 1,) int64, face ids (2F,) int64 ascending).

    Rows follow ``boundary_nodes`` (ascending node ids, as from boundary_nodes_and_tributary).
    The contact kernels use it to find, per contact, how much of a node's boundary faces the
    surface it touches (``facing_length``)."""
    faces = np.asarray(faces, dtype=np.int64)
    boundary_nodes = np.asarray(boundary_nodes, dtype=np.int64)
    flat = np.ascontiguousarray(faces.ravel())
    if flat.size and flat.min() < 0:
        raise ValueError("node_face_incidence: node ids must be >= 0")
    order = counting_order(flat, int(flat.max()) + 1 if flat.size else 0)   # argsort(flat, stable)
    rows = np.searchsorted(boundary_nodes, flat[order])
    ptr = np.zeros(boundary_nodes.shape[0] + 1, dtype=np.int64)
    ptr[1:] = np.cumsum(np.bincount(rows, minlength=boundary_nodes.shape[0]))
    return ptr, (order // 2).astype(np.int64)


@njit(**JIT_FLAGS)
def _within(points, centers, radius, keys, order, span):
    """(P,) bool: point p lies within ``radius`` of a center (centers bucketed in cells of side
    radius: ``keys`` their cell keys ascending, ``order`` the centers in that order)."""
    taken = np.zeros(points.shape[0], np.bool_)
    limit = radius * radius
    for p in range(points.shape[0]):
        ix = int(np.floor(points[p, 0] / radius))
        iy = int(np.floor(points[p, 1] / radius))
        for dx in range(-1, 2):
            for dy in range(-1, 2):
                key = (ix + dx) * span + (iy + dy)
                q = np.searchsorted(keys, key)
                while q < keys.shape[0] and keys[q] == key and not taken[p]:
                    c = order[q]
                    ex = points[p, 0] - centers[c, 0]
                    ey = points[p, 1] - centers[c, 1]
                    taken[p] = ex * ex + ey * ey <= limit
                    q += 1
    return taken


def rows_near(points, ids, centers, radius: float) -> np.ndarray:
    """The ids (ascending, int64) of the points ``points`` (P, 2) (``ids`` (P,) int64, e.g. the
    rows of boundary nodes) within ``radius`` of any of ``centers`` (C, 2), exactly (``fragdem.
    solver`` evaluates the contact energy of these rows before and after a crack insertion, so
    the set must not depend on how the points were gathered). The centers are bucketed in cells
    of side ``radius``, so each point is tested against the centers of its 3 x 3 cells only."""
    points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
    ids = np.asarray(ids, dtype=np.int64)
    centers = np.ascontiguousarray(centers, dtype=np.float64).reshape(-1, 2)
    if points.shape[0] == 0 or centers.shape[0] == 0:
        return np.zeros(0, np.int64)
    if not (np.isfinite(radius) and radius > 0.0):
        raise ValueError(f"rows_near: radius must be finite and > 0, got {radius}")
    # cells counted from a corner below every point and center (both shifted alike, so a
    # point and a center in one cell get the same key)
    corner = np.minimum(points.min(axis=0), centers.min(axis=0)) - 2.0 * radius
    shifted_points = points - corner
    shifted_centers = centers - corner
    cells = np.floor(shifted_centers / radius).astype(np.int64)
    span = int(np.floor(max(shifted_points[:, 1].max(), shifted_centers[:, 1].max()) / radius)) + 4
    keys = cells[:, 0] * span + cells[:, 1]
    order = np.argsort(keys, kind="stable")
    taken = _within(shifted_points, shifted_centers, float(radius), keys[order], order.astype(np.int64), span)
    return np.sort(ids[taken]).astype(np.int64)


def range_rows(rows, row_range):
    """The CSR offsets (len(rows) + 1,) int64 of the rows ``rows`` (int64) of an array whose row
    k is entries row_range[k, 0] .. row_range[k, 1] - 1, and the position of each of their
    entries in it."""
    rows = np.asarray(rows, dtype=np.int64)
    start = row_range[rows, 0]
    counts = row_range[rows, 1] - start
    sub_ptr = np.zeros(rows.shape[0] + 1, np.int64)
    sub_ptr[1:] = np.cumsum(counts)
    return sub_ptr, np.arange(sub_ptr[-1], dtype=np.int64) + np.repeat(start - sub_ptr[:-1], counts)
