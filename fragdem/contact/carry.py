"""Contact histories carried across a crack insertion, in one compiled pass.

After an insertion the boundary rows are those of the new faces. A row keeps the history of
the same node's old row; a node just made by splitting (ids from ``first_new`` on) takes its
parent's, since it stands where the parent stood and touches what the parent touched. The
indenter's stick point is carried as it is (each platen's too: carry_platen_histories); a body-contact slot keeps its spring if its face
still exists (its id moved to the new face list by ``face_map``), and is cleared otherwise.
The result equals the numpy reference (``fragdem.contact.faces.remap_shear_history`` with
the copies' rows appended, tests/unit/test_contact_carry.py).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from fragdem.kernels.options import JIT_FLAGS


@njit(**JIT_FLAGS)
def _row_of(nodes, node):
    """The row of ``node`` in the ascending ``nodes``, or -1."""
    r = np.searchsorted(nodes, node)
    if r < nodes.shape[0] and nodes[r] == node:
        return r
    return -1


@njit(**JIT_FLAGS)
def carry_histories(old_nodes, old_shear, old_slot_face, old_slot_spring, parents, first_new, new_nodes,
                    face_map):
    """(indenter_shear (B1, 3), slot_face (B1, S) int64, slot_spring (B1, S, 2), same_row (B1,)
    int64) of the new boundary rows ``new_nodes`` (ascending), from the old rows ``old_nodes``
    (ascending) and their histories; ``parents`` (new,) int64 the node each node from
    ``first_new`` on was split from (-1: none); ``face_map`` (F0,) int64 old face id -> new
    (-1: gone). ``same_row[k]`` is the old row of the same node (-1 for a new node or one that
    was not on the boundary): the candidate lists' row map."""
    n_rows = new_nodes.shape[0]
    n_slots = old_slot_face.shape[1]
    shear = np.zeros((n_rows, 3))
    slot_face = np.full((n_rows, n_slots), -1, np.int64)
    slot_spring = np.zeros((n_rows, n_slots, 2))
    same_row = np.full(n_rows, -1, np.int64)
    for k in range(n_rows):
        shear[k, 1] = -1.0              # no side yet (fragdem.contact.indenter)
    if old_nodes.shape[0] == 0:
        return shear, slot_face, slot_spring, same_row
    for k in range(n_rows):
        node = new_nodes[k]
        source = node
        if node >= first_new:
            source = parents[node - first_new]
            if source < 0:
                continue
        else:
            same_row[k] = _row_of(old_nodes, node)
        r = same_row[k] if node < first_new else _row_of(old_nodes, source)
        if r < 0:
            continue
        shear[k, 0] = old_shear[r, 0]
        shear[k, 1] = old_shear[r, 1]
        shear[k, 2] = old_shear[r, 2]
        for s in range(n_slots):
            f = old_slot_face[r, s]
            mapped = face_map[f] if f >= 0 else -1
            slot_face[k, s] = mapped
            if mapped >= 0:
                slot_spring[k, s, 0] = old_slot_spring[r, s, 0]
                slot_spring[k, s, 1] = old_slot_spring[r, s, 1]
    return shear, slot_face, slot_spring, same_row


def carry_platen_histories(old_nodes, old_platen_shear, parents, first_new, new_nodes, face_map) -> np.ndarray:
    """(B1, P, 3) the platens' shear histories of the new rows, each platen's carried as the
    indenter's is (``carry_histories``, without body-contact slots); ``old_platen_shear``
    (B0, P, 3) in the order of ``old_nodes``."""
    n_old, n_platens = old_platen_shear.shape[0], old_platen_shear.shape[1]
    carried = np.zeros((new_nodes.shape[0], n_platens, 3))
    no_slots, no_springs = np.zeros((n_old, 0), np.int64), np.zeros((n_old, 0, 2))
    for p in range(n_platens):
        carried[:, p] = carry_histories(old_nodes, np.ascontiguousarray(old_platen_shear[:, p]), no_slots, no_springs,
                                        parents, first_new, new_nodes, face_map)[0]
    return carried


def dense_face_map(old_face_keys, new_face_keys, n_keys: int) -> np.ndarray:
    """(F0,) int64 old face id -> new id (-1: gone), through the stable keys 3 e + k (< n_keys):
    ``fragdem.contact.faces.face_map`` by a lookup table instead of a sort."""
    slot_of_key = np.full(n_keys, -1, np.int64)
    slot_of_key[new_face_keys] = np.arange(new_face_keys.shape[0], dtype=np.int64)
    return slot_of_key[old_face_keys]
