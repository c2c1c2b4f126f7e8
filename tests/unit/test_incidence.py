"""The compiled node -> element incidence equals the numpy reference (fragdem.model)."""

import numpy as np

from fragdem.kernels.incidence import node_element_csr
from fragdem.mesh import layer_mesh
from fragdem.model import node_element_incidence


def test_counting_sort_incidence_matches_the_numpy_reference():
    for pattern in ("crossed", "unstructured"):
        mesh = layer_mesh(3.0, 1.0, 0.1, pattern)
        reference = node_element_incidence(mesh.triangles, mesh.nodes.shape[0])
        fast = node_element_csr(mesh.triangles, mesh.nodes.shape[0])
        for expected, got in zip(reference, fast):
            assert np.array_equal(expected, got)
