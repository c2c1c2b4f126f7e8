"""Unit tests of fragdem.fracture: topology, crack insertion by node splitting, fragments.

References: docs/contracts.md "Fracture
topology"; Selvadurai & Sepehr (1999) section 3 (cracks along element edges).
"""

from __future__ import annotations

import math
import time
from types import SimpleNamespace

import numpy as np
import pytest

from fragdem.fracture.fragments import fragment_labels, fragment_properties, node_fragments
from fragdem.fracture.split import insert_cracks_into, processing_order
from fragdem.fracture.topology import (
    build_topology,
    contact_faces,
    crackable_elements,
    face_nodes,
    padded_nodes,
)
from fragdem.kernels.enumerations import CRACK_SHEAR, CRACK_TENSILE, FIXED, FREE, INTACT
from fragdem.mesh import boundary_edges, element_areas, layer_mesh

DENSITY = 2000.0


def make_body(mesh, seed=0):
    """Topology plus padded node arrays of a mesh, random velocities, base nodes FIXED."""
    rng = np.random.default_rng(seed)
    nodes, tri = mesh.nodes, mesh.triangles
    topo = build_topology(tri, nodes.shape[0])
    cap = topo.capacity
    area = element_areas(nodes, tri)
    mass = np.bincount(tri.ravel(), weights=np.repeat(DENSITY * area / 3.0, 3), minlength=nodes.shape[0])
    dof = np.full((nodes.shape[0], 2), FREE, dtype=np.int8)
    dof[mesh.groups["base"], :] = FIXED
    body = SimpleNamespace(
        mesh=mesh, topo=topo, area=area,
        x=padded_nodes(nodes.astype(np.float64), cap),
        v=padded_nodes(rng.normal(size=nodes.shape), cap),
        reference_x=padded_nodes(nodes.astype(np.float64), cap),
        mass=padded_nodes(mass, cap), dof_kind=padded_nodes(dof, cap), touched=np.zeros(tri.shape[0], bool))
    body.total_mass = mass.sum()
    body.momentum = (mass[:, None] * body.v[: nodes.shape[0]]).sum(axis=0)
    return body


def insert(body, candidates, angles, modes=None, t=1.0):
    """Run insert_cracks_into on a body; return the number of cracks inserted."""
    candidates = np.asarray(candidates, dtype=np.int64)
    if modes is None:
        modes = np.full(candidates.shape, CRACK_TENSILE, dtype=np.int8)
    cracked = insert_cracks_into(body.topo, candidates, modes, np.asarray(angles, dtype=np.float64), t,
                                 body.x, body.v, body.reference_x, body.mass, body.dof_kind,
                                 body.area, DENSITY, body.touched)
    assert not body.touched.any()           # the scratch comes back clean
    assert np.all(body.topo.edge_state[cracked] != INTACT)
    return cracked.size


def edge_angle(body, edge):
    a, b = body.topo.edges[edge]
    d = body.mesh.nodes[b] - body.mesh.nodes[a]
    return math.atan2(d[1], d[0])


def crack_edge(body, edge, mode=CRACK_TENSILE):
    """Crack one given edge: its first element as candidate, plane angle along the edge."""
    element = body.topo.edge_elements[edge, 0]
    assert insert(body, [element], [edge_angle(body, edge)], np.array([mode], np.int8)) == 1
    assert body.topo.edge_state[edge] == mode


def boundary_vertices(mesh):
    return np.unique(boundary_edges(mesh.triangles))


def check_invariants(body):
    """Conservation and topology checks that must hold after every batch of insertions."""
    topo, n = body.topo, body.topo.n_nodes
    tri = topo.triangles
    assert n <= topo.capacity
    # mass and momentum conserved to round-off
    assert body.mass[:n].sum() == pytest.approx(body.total_mass, rel=1e-14)
    scale = np.abs(body.mass[:n, None] * body.v[:n]).sum()
    np.testing.assert_allclose((body.mass[:n, None] * body.v[:n]).sum(axis=0), body.momentum,
                               rtol=0, atol=1e-13 * scale)
    # each node's mass is its own elements' lumped share
    own = np.bincount(tri.ravel(), weights=np.repeat(DENSITY * body.area / 3.0, 3), minlength=n)
    np.testing.assert_allclose(body.mass[:n], own, rtol=1e-13)
    # corners distinct, every active node used, un-splitting gives the mesh back
    assert np.all((tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2]))
    assert tri.max() < n
    assert np.all(np.bincount(tri.ravel(), minlength=n) > 0)
    np.testing.assert_array_equal(topo.node_origin[tri], body.mesh.triangles)
    np.testing.assert_array_equal(topo.vertex_of_corner, body.mesh.triangles)
    # copies sit on their parent vertex (nothing moved between insertions)
    np.testing.assert_array_equal(body.x[:n], body.mesh.nodes[topo.node_origin[:n]])
    np.testing.assert_array_equal(body.reference_x[:n], body.mesh.nodes[topo.node_origin[:n]])
    # both elements of an intact edge share its nodes
    intact = np.flatnonzero((topo.edge_elements[:, 1] >= 0) & (topo.edge_state == INTACT))
    for side in range(2):
        el = topo.edge_elements[intact, side]
        assert np.all((topo.element_edges[el] == intact[:, None]).sum(axis=1) == 1)
    for vertex_col in range(2):
        vert = topo.edges[intact, vertex_col]
        nodes_at = []
        for side in range(2):
            el = topo.edge_elements[intact, side]
            corner = np.argmax(topo.vertex_of_corner[el] == vert[:, None], axis=1)
            nodes_at.append(tri[el, corner])
        np.testing.assert_array_equal(nodes_at[0], nodes_at[1])
    # no node is shared by two fragments (node_fragments raises otherwise)
    labels, n_frag = fragment_labels(topo.element_edges, topo.edge_elements, topo.edge_state)
    node_label = node_fragments(labels, tri, n)
    assert np.all(node_label >= 0)
    return labels, n_frag


def fans_per_vertex(body):
    """Independent (pure Python) count of fans at each vertex via uncracked edges."""
    topo = body.topo
    counts = np.zeros(body.mesh.nodes.shape[0], dtype=np.int64)
    for vertex in range(counts.size):
        elems = [int(e) for e in topo.vertex_elem_id[topo.vertex_elem_ptr[vertex]:topo.vertex_elem_ptr[vertex + 1]]]
        parent = {e: e for e in elems}

        def root(e):
            while parent[e] != e:
                e = parent[e]
            return e

        for e in elems:
            for k in range(3):
                edge = topo.element_edges[e, k]
                if vertex in topo.edges[edge] and topo.edge_state[edge] == INTACT:
                    a, b = topo.edge_elements[edge]
                    if b >= 0:
                        parent[root(a)] = root(b)
        counts[vertex] = len({root(e) for e in elems})
    return counts


# --- build_topology ----------------------------------------------------------------------------


def test_build_topology_crossed_counts():
    """Euler's formula V - E + F = 1 for a simply connected mesh; perimeter edges of a 4 x 2 grid."""
    mesh = layer_mesh(2.0, 1.0, 0.5, "crossed")
    topo = build_topology(mesh.triangles, mesh.nodes.shape[0])
    n_v, n_f = mesh.nodes.shape[0], mesh.triangles.shape[0]
    assert (n_v, n_f) == (5 * 3 + 4 * 2, 32)
    assert n_v - topo.n_edges + n_f == 1
    outer = topo.edge_elements[:, 1] < 0
    assert outer.sum() == 2 * (4 + 2)
    assert 3 * n_f == 2 * topo.n_edges - outer.sum()
    # edge_elements: lower element first; both elements really hold the edge
    inner = ~outer
    assert np.all(topo.edge_elements[inner, 0] < topo.edge_elements[inner, 1])
    for side in range(2):
        el = topo.edge_elements[inner, side]
        np.testing.assert_array_equal(np.sort(topo.edges[inner], axis=1), topo.edges[inner])
        hits = (topo.element_edges[el] == np.flatnonzero(inner)[:, None]).sum(axis=1)
        assert np.all(hits == 1)
    # static CSR: element ids ascending within each vertex, corner really is that vertex
    for vertex in range(n_v):
        sl = slice(topo.vertex_elem_ptr[vertex], topo.vertex_elem_ptr[vertex + 1])
        assert np.all(np.diff(topo.vertex_elem_id[sl]) > 0)
        assert np.all(mesh.triangles[topo.vertex_elem_id[sl], topo.vertex_elem_corner[sl]] == vertex)
    assert topo.capacity == 3 * n_f and topo.n_nodes == n_v
    assert np.all(topo.edge_state == INTACT) and np.all(np.isnan(topo.edge_time))


def test_contact_faces_of_intact_mesh_are_the_boundary_edges():
    """Faces of the intact body: each outer edge once, directed with the body on its left."""
    mesh = layer_mesh(2.0, 1.0, 0.5, "crossed")
    topo = build_topology(mesh.triangles, mesh.nodes.shape[0])
    fe, fl = contact_faces(topo)
    assert fe.dtype == np.int64 and fl.dtype == np.int64
    faces = face_nodes(topo, fe, fl)
    assert {tuple(f) for f in faces} == {tuple(b) for b in boundary_edges(mesh.triangles)}
    assert np.all(np.diff(topo.element_edges[fe, fl]) > 0)   # edge order
    # outward normal (dy, -dx) points out of the layer [0, 2] x [0, 1]
    a, b = mesh.nodes[faces[:, 0]], mesh.nodes[faces[:, 1]]
    normal = np.stack([(b - a)[:, 1], -(b - a)[:, 0]], axis=1)
    mid = 0.5 * (a + b)
    assert np.all(np.einsum("ij,ij->i", normal, mid - [1.0, 0.5]) > 0)


# --- node splitting ----------------------------------------------------------------------------


def test_single_interior_crack_splits_nothing():
    """A crack with both ends interior leaves each fan connected around the other side."""
    body = make_body(layer_mesh(2.0, 1.0, 0.25, "crossed"))
    topo = body.topo
    on_boundary = np.isin(topo.edges, boundary_vertices(body.mesh)).any(axis=1)
    edge = int(np.flatnonzero(~on_boundary)[0])
    n_before = topo.n_nodes
    crack_edge(body, edge)
    assert topo.n_nodes == n_before
    assert topo.edge_time[edge] == 1.0
    fe, _ = contact_faces(topo)
    assert fe.size == (topo.edge_elements[:, 1] < 0).sum() + 2
    labels, n_frag = check_invariants(body)
    assert n_frag == 1


def test_crack_line_across_body_makes_two_fragments():
    """A vertical line of 4 edges from base to top: 5 vertices split once each, two halves."""
    body = make_body(layer_mesh(2.0, 1.0, 0.25, "crossed"), seed=3)
    topo = body.topo
    on_line = np.flatnonzero(np.all(np.abs(body.mesh.nodes[topo.edges, 0] - 1.0) < 1e-12, axis=1))
    assert on_line.size == 4
    n_vertices = topo.n_nodes
    for edge in on_line:
        crack_edge(body, int(edge), CRACK_SHEAR)
    assert topo.n_nodes == n_vertices + 5
    labels, n_frag = check_invariants(body)
    assert n_frag == 2
    props = fragment_properties(labels, n_frag, topo.triangles, body.x, body.v, body.mass, body.area)
    np.testing.assert_allclose(props["area"], [1.0, 1.0], rtol=1e-13)
    assert props["mass"].sum() == pytest.approx(body.total_mass, rel=1e-14)
    np.testing.assert_allclose((props["mass"][:, None] * props["velocity"]).sum(axis=0), body.momentum,
                               rtol=1e-12)
    assert sorted(np.round(props["centroid"][:, 0], 12)) == [0.5, 1.5]
    # new nodes copy the parent: position, reference position, velocity, dof kind
    new = np.arange(n_vertices, topo.n_nodes)
    parent = topo.node_origin[new]
    np.testing.assert_array_equal(body.x[new], body.mesh.nodes[parent])
    np.testing.assert_array_equal(body.v[new], body.v[parent])
    np.testing.assert_array_equal(body.dof_kind[new], body.dof_kind[parent])
    assert np.all(body.dof_kind[new[body.mesh.nodes[parent, 1] == 0.0]] == FIXED)
    fe, _ = contact_faces(topo)
    assert fe.size == (topo.edge_elements[:, 1] < 0).sum() + 2 * 4
    assert np.all(topo.edge_state[on_line] == CRACK_SHEAR)


def test_closed_loop_isolates_one_element():
    """Cracking the three edges of an interior element makes it a fragment of its own."""
    body = make_body(layer_mesh(2.0, 1.0, 0.25, "crossed"))
    topo = body.topo
    interior = ~np.isin(body.mesh.triangles, boundary_vertices(body.mesh)).any(axis=1)
    element = int(np.flatnonzero(interior)[0])
    n_vertices = topo.n_nodes
    for k in range(3):
        crack_edge(body, int(topo.element_edges[element, k]))
    assert topo.n_nodes == n_vertices + 3
    labels, n_frag = check_invariants(body)
    assert n_frag == 2
    assert np.sum(labels == labels[element]) == 1
    assert not crackable_elements(topo.element_edges, topo.edge_elements, topo.edge_state)[element]
    # the island's nodes are used by it alone
    island = topo.triangles[element]
    others = np.delete(topo.triangles, element, axis=0)
    assert not np.isin(island, others).any()


# --- candidate processing ----------------------------------------------------------------------


def crossed_interior_element_with_horizontal_edge(body):
    """An element whose horizontal edge (a cell side inside the layer) is an interior edge."""
    topo, nodes = body.topo, body.mesh.nodes
    for e in range(topo.n_elements):
        for k in range(3):
            edge = topo.element_edges[e, k]
            a, b = topo.edges[edge]
            if topo.edge_elements[edge, 1] >= 0 and nodes[a, 1] == nodes[b, 1]:
                return e, k
    raise AssertionError("no interior horizontal edge")


@pytest.mark.parametrize(("theta", "expected"), [(0.0, 0.0), (0.1, 0.1), (math.pi - 0.1, 0.1),
                                                 (-0.2, 0.2), (2 * math.pi + 0.05, 0.05)])
def test_horizontal_plane_picks_horizontal_edge_and_records_misfit(theta, expected):
    """The edge closest to the plane angle (mod pi) is cracked; misfit folded into [0, pi/2]."""
    body = make_body(layer_mesh(2.0, 1.0, 0.25, "crossed"))
    e, k = crossed_interior_element_with_horizontal_edge(body)
    assert insert(body, [e], [theta], t=0.5) == 1
    edge = body.topo.element_edges[e, k]
    assert body.topo.edge_state[edge] == CRACK_TENSILE
    assert body.topo.edge_misfit[edge] == pytest.approx(expected, abs=1e-12)
    assert body.topo.edge_time[edge] == 0.5
    assert np.sum(body.topo.edge_state != INTACT) == 1


def test_misfit_to_diagonal_edge():
    """Crossed elements have edges at 0 (or 90), 45 and 135 deg: 80 deg picks 45 or 90, whichever is nearer."""
    body = make_body(layer_mesh(2.0, 1.0, 0.25, "crossed"))
    e, _ = crossed_interior_element_with_horizontal_edge(body)
    angles = [edge_angle(body, body.topo.element_edges[e, k]) % math.pi for k in range(3)]
    theta = math.radians(80.0)
    misfits = [min((a - theta) % math.pi, math.pi - (a - theta) % math.pi) for a in angles]
    interior = [body.topo.edge_elements[body.topo.element_edges[e, k], 1] >= 0 for k in range(3)]
    best = min((m, k) for k, m in enumerate(misfits) if interior[k])
    assert insert(body, [e], [theta]) == 1
    edge = body.topo.element_edges[e, best[1]]
    assert body.topo.edge_state[edge] == CRACK_TENSILE
    assert body.topo.edge_misfit[edge] == pytest.approx(best[0], abs=1e-12)
    assert best[0] == pytest.approx(math.radians(35.0), abs=1e-12)


def test_touched_neighbour_is_skipped_until_next_call():
    """An element next to one cracked in this call waits for the next call (stress redistributes)."""
    body = make_body(layer_mesh(2.0, 1.0, 0.25, "crossed"))
    topo = body.topo
    e = 40
    neighbours = [int(n) for n in topo.edge_elements[topo.element_edges[e]].ravel() if n >= 0 and n != e]
    far = int(np.argmax(np.linalg.norm(body.mesh.nodes[body.mesh.triangles].mean(axis=1)
                                       - body.mesh.nodes[body.mesh.triangles[e]].mean(axis=0), axis=1)))
    candidates = [e, e, neighbours[0], far]
    assert insert(body, candidates, np.full(4, 0.3)) == 2
    cracked = np.flatnonzero(topo.edge_state != INTACT)
    holders = set(topo.edge_elements[cracked].ravel().tolist())
    assert e in holders and far in holders
    assert insert(body, [neighbours[0]], [0.3]) == 1     # next call: free again
    check_invariants(body)


def test_equal_overstress_ties_go_to_lower_element_id():
    """processing_order: descending overstress, then ascending element id (reproducible runs)."""
    order = processing_order(np.array([7, 3, 9, 5]), np.array([2.0, 2.0, 3.0, 2.0]))
    np.testing.assert_array_equal(np.array([7, 3, 9, 5])[order], [9, 3, 5, 7])
    # two neighbours with the same overstress: the lower id is cracked, the other is skipped
    body = make_body(layer_mesh(2.0, 1.0, 0.25, "crossed"))
    topo = body.topo
    edge = int(np.flatnonzero(topo.edge_elements[:, 1] >= 0)[10])
    a, b = topo.edge_elements[edge]
    elements = np.array([b, a])
    order = processing_order(elements, np.array([1.5, 1.5]))
    assert insert(body, elements[order], np.zeros(2)) == 1
    cracked = int(np.flatnonzero(topo.edge_state != INTACT)[0])
    assert a in topo.edge_elements[cracked]


def test_boundary_edges_never_cracked():
    """Outer boundary edges are free surfaces already: never picked, even when aligned with theta."""
    body = make_body(layer_mesh(2.0, 1.0, 0.25, "right"))
    topo = body.topo
    outer = np.flatnonzero(topo.edge_elements[:, 1] < 0)
    elements = topo.edge_elements[outer, 0]
    angles = np.array([edge_angle(body, e) for e in outer])
    for e, theta in zip(elements, angles):
        insert(body, [e], [theta])
    assert np.all(topo.edge_state[outer] == INTACT)
    check_invariants(body)


def test_element_without_crackable_edge_is_skipped_untouched():
    """An element with no uncracked interior edge left is skipped and does not block neighbours."""
    body = make_body(layer_mesh(2.0, 1.0, 0.5, "right"))
    topo = body.topo
    outer = topo.edge_elements[:, 1] < 0
    element = int(np.flatnonzero(outer[topo.element_edges].any(axis=1))[0])
    inner_edges = [int(edge) for edge in topo.element_edges[element] if not outer[edge]]
    for edge in inner_edges:
        crack_edge(body, edge)
    assert not crackable_elements(topo.element_edges, topo.edge_elements, topo.edge_state)[element]
    other = int(topo.edge_elements[inner_edges[0]].sum() - element)
    n_cracked = np.sum(topo.edge_state != INTACT)
    assert insert(body, [element, other], [0.0, 0.0]) == 1
    assert np.sum(topo.edge_state != INTACT) == n_cracked + 1
    check_invariants(body)


# --- fragments ---------------------------------------------------------------------------------


def test_fragment_labels_deterministic_numbering():
    """Labels 0.. in order of each fragment's lowest element id, whatever the edge order."""
    body = make_body(layer_mesh(2.0, 1.0, 0.25, "crossed"))
    topo = body.topo
    labels, n = fragment_labels(topo.element_edges, topo.edge_elements, topo.edge_state)
    assert n == 1 and np.all(labels == 0)
    # a line at x = 1.5 and an island at the far left
    for edge in np.flatnonzero(np.all(np.abs(body.mesh.nodes[topo.edges, 0] - 1.5) < 1e-12, axis=1)):
        crack_edge(body, int(edge))
    interior = ~np.isin(body.mesh.triangles, boundary_vertices(body.mesh)).any(axis=1)
    island = int(np.flatnonzero(interior)[0])
    for k in range(3):
        crack_edge(body, int(topo.element_edges[island, k]))
    labels, n = check_invariants(body)
    assert n == 3
    _, first = np.unique(labels, return_index=True)
    assert np.all(np.diff(first) > 0) and first[0] == 0
    assert np.array_equal(labels[np.sort(first)], np.arange(n))
    # same result from the same crack pattern given with the edges in another order
    perm = np.random.default_rng(1).permutation(topo.n_edges)
    inverse = np.argsort(perm)
    labels2, n2 = fragment_labels(inverse[topo.element_edges], topo.edge_elements[perm], topo.edge_state[perm])
    assert n2 == n and np.array_equal(labels2, labels)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_batches_keep_every_invariant(seed):
    """Random candidates and plane angles in random batches on an unstructured mesh."""
    body = make_body(layer_mesh(2.0, 1.0, 0.12, "unstructured"), seed=seed)
    topo = body.topo
    rng = np.random.default_rng(100 + seed)
    m = topo.n_elements
    total = 0
    for batch in range(25):
        k = int(rng.integers(1, 40))
        candidates = rng.integers(0, m, size=k)
        angles = rng.uniform(-math.pi, 2 * math.pi, size=k)
        modes = rng.integers(1, 3, size=k).astype(np.int8)
        n_before = topo.n_nodes
        inserted = insert(body, candidates, angles, modes, t=float(batch))
        assert 0 <= inserted <= k
        total += inserted
        assert topo.n_nodes >= n_before
        labels, n_frag = check_invariants(body)
        assert np.sum(topo.edge_state != INTACT) == total
    assert np.all(topo.edge_state[topo.edge_elements[:, 1] < 0] == INTACT)
    cracked = topo.edge_state != INTACT
    assert np.all((topo.edge_misfit[cracked] >= 0) & (topo.edge_misfit[cracked] <= math.pi / 2))
    assert np.all(np.isnan(topo.edge_misfit[~cracked]))
    # one node per fan at every vertex (the splitting invariant, counted independently)
    nodes_per_vertex = np.bincount(topo.node_origin[: topo.n_nodes], minlength=body.mesh.nodes.shape[0])
    np.testing.assert_array_equal(nodes_per_vertex, fans_per_vertex(body))
    props = fragment_properties(labels, n_frag, topo.triangles, body.x, body.v, body.mass, body.area)
    assert props["area"].sum() == pytest.approx(2.0, rel=1e-12)
    assert props["mass"].sum() == pytest.approx(body.total_mass, rel=1e-14)
    assert total > 100


@pytest.mark.slow
def test_batch_of_1000_cracks_on_40k_elements(capsys):
    """Throughput check (printed, not asserted): 1000 candidates on a 40 000-element mesh."""
    small = make_body(layer_mesh(2.0, 1.0, 0.5, "crossed"))
    insert(small, [0], [0.0])                       # compile outside the timing
    body = make_body(layer_mesh(20.0, 5.0, 0.1, "crossed"))
    assert body.topo.n_elements == 40_000
    rng = np.random.default_rng(7)
    candidates = rng.choice(body.topo.n_elements, size=1000, replace=False)
    angles = rng.uniform(0.0, math.pi, size=1000)
    start = time.perf_counter()
    inserted = insert(body, candidates, angles)
    elapsed = time.perf_counter() - start
    with capsys.disabled():
        print(f"\n  insert_cracks: {inserted} cracks from 1000 candidates on 40k elements "
              f"in {elapsed * 1e3:.2f} ms (+{body.topo.n_nodes - body.mesh.nodes.shape[0]} nodes)")
    check_invariants(body)


@pytest.mark.slow
def test_full_fragmentation_fills_the_node_capacity_exactly():
    """Cracking every interior edge leaves every corner its own node: n_nodes = 3m, m fragments."""
    body = make_body(layer_mesh(2.0, 1.0, 0.25, "unstructured"))
    topo = body.topo
    rng = np.random.default_rng(5)
    for _ in range(10 * topo.n_elements):
        crackable = np.flatnonzero(crackable_elements(topo.element_edges, topo.edge_elements, topo.edge_state))
        if crackable.size == 0:
            break
        assert insert(body, rng.permutation(crackable), rng.uniform(0, math.pi, crackable.size)) >= 1
    assert topo.n_nodes == topo.capacity == 3 * topo.n_elements
    labels, n_frag = check_invariants(body)
    assert n_frag == topo.n_elements
    assert contact_faces(topo)[0].size == 3 * topo.n_elements
