"""The compiled incidence kernels (fragdem.kernels.incidence) equal their numpy references."""

import numpy as np

from fragdem.kernels.incidence import node_element_csr
from fragdem.mesh import layer_mesh
from fragdem.mesh import node_element_incidence


def test_counting_sort_incidence_matches_the_numpy_reference():
    for pattern in ("crossed", "unstructured"):
        mesh = layer_mesh(3.0, 1.0, 0.1, pattern)
        reference = node_element_incidence(mesh.triangles, mesh.nodes.shape[0])
        fast = node_element_csr(mesh.triangles, mesh.nodes.shape[0])
        for expected, got in zip(reference, fast):
            assert np.array_equal(expected, got)


def test_counting_order_is_the_stable_argsort():
    """counting_order against np.argsort(kind="stable") on keys with many ties, a key range
    wider than the keys used, one key and none."""
    from fragdem.kernels.incidence import counting_order

    rng = np.random.default_rng(7)
    for keys, n_keys in ((rng.integers(0, 50, 2000), 50), (rng.integers(0, 5, 300), 1000),
                         (np.zeros(17, np.int64), 1), (np.zeros(0, np.int64), 0)):
        keys = np.ascontiguousarray(keys, dtype=np.int64)
        assert np.array_equal(counting_order(keys, n_keys), np.argsort(keys, kind="stable"))
