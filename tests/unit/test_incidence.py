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


def test_relisting_the_split_nodes_gives_the_incidence_built_afresh():
    """``relist_node_elements`` after crack insertions (batches of random failing elements on
    a 0.1 m layer, the split nodes and the nodes made listed again each time) against
    ``node_element_csr`` of the triangles after them: every node's (element, corner) pairs
    in the same order, ascending element."""
    from fragdem.fracture.split import insert_cracks_into
    from fragdem.fracture.topology import build_topology, padded_nodes
    from fragdem.kernels.enumerations import CRACK_TENSILE
    from fragdem.kernels.incidence import relist_node_elements
    from fragdem.mesh import element_areas

    mesh = layer_mesh(2.0, 1.0, 0.1, "crossed")
    topo = build_topology(mesh.triangles, mesh.nodes.shape[0])
    cap, m = topo.capacity, topo.n_elements
    x = padded_nodes(mesh.nodes.astype(np.float64), cap)
    v, mass, dof = np.zeros((cap, 2)), np.ones(cap), np.zeros((cap, 2), np.int8)
    area = element_areas(mesh.nodes, mesh.triangles)
    ptr, ids, corners = node_element_csr(topo.triangles, topo.n_nodes)
    ranges = np.zeros((cap, 2), np.int64)
    ranges[: topo.n_nodes] = np.stack([ptr[:-1], ptr[1:]], axis=1)
    ids, corners = np.concatenate([ids, np.empty(8 * m, np.int64)]), np.concatenate([corners, np.empty(8 * m, np.int64)])
    used = int(ptr[-1])
    rng = np.random.default_rng(3)
    for _ in range(12):
        old_n = topo.n_nodes
        failing = rng.choice(m, 40, replace=False).astype(np.int64)
        insert_cracks_into(topo, failing, np.full(40, CRACK_TENSILE, np.int8), rng.uniform(0, np.pi, 40), 0.0, x, v,
                           x.copy(), mass, dof, area, 2500.0)
        parents = topo.node_parent[old_n:topo.n_nodes]
        nodes = np.unique(np.concatenate([np.arange(old_n, topo.n_nodes), parents[parents >= 0]]))
        used = relist_node_elements(nodes, topo.node_origin, topo.triangles, topo.vertex_elem_ptr, topo.vertex_elem_id,
                                    topo.vertex_elem_corner, ranges, ids, corners, used)
        ptr, expected_ids, expected_corners = node_element_csr(topo.triangles, topo.n_nodes)
        for i in range(topo.n_nodes):
            got = slice(ranges[i, 0], ranges[i, 1])
            np.testing.assert_array_equal(ids[got], expected_ids[ptr[i]:ptr[i + 1]])
            np.testing.assert_array_equal(corners[got], expected_corners[ptr[i]:ptr[i + 1]])
