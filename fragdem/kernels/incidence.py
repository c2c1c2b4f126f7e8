"""Node -> element incidence by counting sort (O(m)), for rebuilds after crack insertion.

Gives exactly the CSR of ``fragdem.model.node_element_incidence`` (elements ascending within
each node), which stays numpy-only for the model build.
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
