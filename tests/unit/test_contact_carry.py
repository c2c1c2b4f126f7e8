"""The compiled carry of contact histories across an insertion (fragdem.contact.carry) against
the numpy reference: remap_shear_history and the indenter's rows looked up by node, with the
copies of split nodes appended under their parents' rows (brute force over random cases)."""

import numpy as np
import pytest

from fragdem.contact.carry import carry_histories, dense_face_map
from fragdem.contact.faces import face_map, remap_shear_history, row_map


def reference(old_nodes, old_shear, old_slot_face, old_slot_spring, parents, first_new, new_nodes, old_keys,
              new_keys):
    """The carry done step by step in numpy (the solver's way before the compiled pass)."""
    row = np.searchsorted(old_nodes, parents)
    found = (parents >= 0) & (row < old_nodes.size)
    found[found] = old_nodes[row[found]] == parents[found]
    copies = np.arange(first_new, first_new + parents.size)[found]
    nodes = np.concatenate([old_nodes, copies])
    shear = np.concatenate([old_shear, old_shear[row[found]]])
    slot_face = np.concatenate([old_slot_face, old_slot_face[row[found]]])
    slot_spring = np.concatenate([old_slot_spring, old_slot_spring[row[found]]])
    out_shear = np.zeros((new_nodes.size, 3))
    out_shear[:, 1] = -1.0
    where = np.searchsorted(new_nodes, nodes)
    keep = (where < new_nodes.size) & (new_nodes[np.minimum(where, new_nodes.size - 1)] == nodes)
    out_shear[where[keep]] = shear[keep]
    out_face, out_spring = remap_shear_history(nodes, old_keys, slot_face, slot_spring, new_nodes, new_keys,
                                               face_map(old_keys, new_keys))
    return out_shear, out_face, out_spring, row_map(old_nodes, new_nodes)


@pytest.mark.parametrize("seed", range(20))
def test_carry_equals_the_numpy_reference(seed):
    rng = np.random.default_rng(seed)
    first_new = int(rng.integers(20, 200))
    n_new = int(rng.integers(0, 30))
    old_nodes = np.sort(rng.choice(first_new, size=int(rng.integers(1, first_new)), replace=False)).astype(np.int64)
    parents = np.where(rng.random(n_new) < 0.8, rng.integers(0, first_new, n_new), -1).astype(np.int64)
    everything = np.arange(first_new + n_new)
    new_nodes = np.sort(rng.choice(everything, size=int(rng.integers(1, everything.size)), replace=False))
    n_keys = 600
    old_keys = rng.choice(n_keys, size=int(rng.integers(1, 200)), replace=False).astype(np.int64)
    new_keys = rng.choice(n_keys, size=int(rng.integers(1, 200)), replace=False).astype(np.int64)
    b0 = old_nodes.size
    old_shear = rng.random((b0, 3))
    old_slot_face = np.where(rng.random((b0, 4)) < 0.6, rng.integers(0, old_keys.size, (b0, 4)), -1).astype(np.int64)
    old_slot_spring = rng.random((b0, 4, 2))
    fast = carry_histories(old_nodes, old_shear, old_slot_face, old_slot_spring, parents, first_new,
                           new_nodes.astype(np.int64), dense_face_map(old_keys, new_keys, n_keys))
    slow = reference(old_nodes, old_shear, old_slot_face, old_slot_spring, parents, first_new, new_nodes, old_keys,
                     new_keys)
    for got, expected in zip(fast, slow):
        np.testing.assert_array_equal(got, expected)
    np.testing.assert_array_equal(dense_face_map(old_keys, new_keys, n_keys), face_map(old_keys, new_keys))
