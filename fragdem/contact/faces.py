"""Array helpers for contact faces: lengths, boundary nodes and tributary lengths, history remap.

Faces are (F, 2) int64 node ids a -> b with the body on the left (local edge k of an element
runs from corner k to corner (k + 1) % 3, triangles CCW). Plain numpy: these run when the
face set changes (model build, crack insertion), not every step.
"""

from __future__ import annotations

import numpy as np

from fragdem.kernels.incidence import counting_order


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


def rows_near(x, node_row, centers, radius: float) -> np.ndarray:
    """Rows (ascending, int64) of the nodes within ``radius`` of any of ``centers`` (C, 2), at
    positions x (n, 2), and possibly some up to 2 sqrt(2) radius away: ``node_row`` (n,) int64
    is the row of each node (-1: none, e.g. an interior node). A node is taken when a center
    lies in its own or one of the 8 neighbouring cells of a grid of that spacing (a superset is
    all the callers need; ``fragdem.solver`` evaluates the contact energy of these rows before
    and after a crack insertion). The box round the centers is tested on x first, so only the
    nodes near them are gathered."""
    node_row = np.asarray(node_row, dtype=np.int64)
    centers = np.asarray(centers, dtype=np.float64).reshape(-1, 2)
    if node_row.shape[0] == 0 or centers.shape[0] == 0:
        return np.zeros(0, np.int64)
    if not (np.isfinite(radius) and radius > 0.0):
        raise ValueError(f"rows_near: radius must be finite and > 0, got {radius}")
    low = centers.min(axis=0) - radius
    high = centers.max(axis=0) + radius
    px, py = x[:, 0], x[:, 1]
    boxed = np.flatnonzero((px >= low[0]) & (px <= high[0]) & (py >= low[1]) & (py <= high[1]))
    boxed = boxed[node_row[boxed] >= 0]
    # cells from ``low``: the centers' are >= 1 and the boxed nodes' >= 0, so keys are unique
    center_cells = np.floor((centers - low) / radius).astype(np.int64)
    row_cells = np.floor((x[boxed] - low) / radius).astype(np.int64)
    span = int(max(center_cells[:, 1].max(), row_cells[:, 1].max(initial=0))) + 2
    around = np.unique(np.concatenate([(center_cells[:, 0] + dx) * span + (center_cells[:, 1] + dy)
                                       for dx in (-1, 0, 1) for dy in (-1, 0, 1)]))
    taken = boxed[np.isin(row_cells[:, 0] * span + row_cells[:, 1], around)]
    return np.sort(node_row[taken]).astype(np.int64)


def csr_rows(rows, row_ptr):
    """The CSR offsets (len(rows) + 1,) int64 of the rows ``rows`` (int64) of a CSR array with
    offsets ``row_ptr``, and the position in the full array of each of their entries."""
    rows = np.asarray(rows, dtype=np.int64)
    row_ptr = np.asarray(row_ptr, dtype=np.int64)
    counts = row_ptr[rows + 1] - row_ptr[rows]
    sub_ptr = np.zeros(rows.shape[0] + 1, np.int64)
    sub_ptr[1:] = np.cumsum(counts)
    return sub_ptr, np.arange(sub_ptr[-1], dtype=np.int64) + np.repeat(row_ptr[rows] - sub_ptr[:-1], counts)


def plan_rows(rows, ptr, plan):
    """The candidate offsets and entered-body plan (``fragdem.contact.plan.build_entry_plan``)
    of the boundary rows ``rows`` alone, for ``fragdem.contact.nearest.face_contact``: each
    row's grouped candidates and group ends (positions in them, moved with the row; the
    unused tail of a row's group ends is unspecified and stays unused), its groups' entry
    ranges and the entry arrays as they are. A row's contacts depend on its own data alone,
    so the rows' energies are those of the full call."""
    sub_ptr, where = csr_rows(rows, ptr)
    shift = where - np.arange(where.shape[0], dtype=np.int64)     # old position - new
    group_faces, group_end, group_start, group_stop, entry_corner, entry_mask = plan
    return sub_ptr, (group_faces[where], group_end[where] - shift, group_start[where], group_stop[where],
                     entry_corner, entry_mask)
