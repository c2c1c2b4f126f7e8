"""Unit tests of contact between bodies: broad phase (fragdem.contact.grid), narrow phase
(fragdem.contact.nearest) and face helpers (fragdem.contact.faces).

References: the paper's fragment interaction (eqs 12-14: penalty normal stiffness k_n,
incremental shear stiffness k_s with a Coulomb-adhesion cap), brute-force searches for the
broad phase, and docs/contracts.md "Contact between bodies".
"""

from __future__ import annotations


import numba
import numpy as np
import pytest

from fragdem.contact.faces import (boundary_nodes_and_tributary, face_lengths,
                                   faces_from_local_edges, node_face_incidence, remap_shear_history)
from fragdem.contact.candidates import CandidateList
from fragdem.contact.grid import brute_force_candidates, build_candidates
from fragdem.contact.nearest import contact_lanes
from fragdem.contact.nearest_terms import facing_length as facing_length_ranges
from fragdem.contact.nearest_terms import force_quantum
from fragdem.contact.lists import EVERY
from fragdem.contact.nearest import face_contact as face_contact_lanes
from fragdem.contact.springs import empty_shear_history
from fragdem.contact.plan import ENTRY_MARGIN, build_entry_plan, inside_entries
from fragdem.mesh import layer_mesh
from fragdem.mesh import node_element_incidence

KN, KS = 1.0e10, 4.0e9          # Pa/m
MU, CF = 0.5, 2.0e5             # -, Pa


# --- mesh builders ---------------------------------------------------------------------------

def block(x0, y0, length, height, nx, ny):
    """Structured block of right triangles (CCW): nodes (N, 2), triangles (m, 3) int64."""
    xs = x0 + length * np.arange(nx + 1) / nx
    ys = y0 + height * np.arange(ny + 1) / ny
    gx, gy = np.meshgrid(xs, ys)
    nodes = np.column_stack([gx.ravel(), gy.ravel()])
    tris = []
    for j in range(ny):
        for i in range(nx):
            p = j * (nx + 1) + i
            q = p + nx + 1
            tris += [[p, p + 1, q + 1], [p, q + 1, q]]
    return nodes, np.array(tris, dtype=np.int64)


def merge(*parts):
    """Concatenate (nodes, triangles) parts into one mesh; returns nodes, triangles, offsets."""
    nodes, tris, offsets, n = [], [], [], 0
    for p, t in parts:
        nodes.append(p)
        tris.append(t + n)
        offsets.append(n)
        n += p.shape[0]
    return np.vstack(nodes), np.vstack(tris), offsets


def boundary_faces(triangles):
    """Boundary edges as faces a -> b (body on the left) with their element: (F, 2), (F,)."""
    m = triangles.shape[0]
    directed = np.stack([triangles, np.roll(triangles, -1, axis=1)], axis=2).reshape(-1, 2)
    element = np.repeat(np.arange(m, dtype=np.int64), 3)
    lo = directed.min(axis=1)
    hi = directed.max(axis=1)
    key = lo * (directed.max() + 1) + hi
    _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    keep = counts[inverse] == 1
    return directed[keep], element[keep]


def shattered(mesh_nodes, triangles, expand=0.0):
    """Every element its own body (all edges cracked); each element scaled about its centroid
    by (1 + expand) so neighbours overlap. Returns x, triangles, faces, face_element."""
    m = triangles.shape[0]
    corners = mesh_nodes[triangles]                       # (m, 3, 2)
    centroid = corners.mean(axis=1, keepdims=True)
    x = (centroid + (1.0 + expand) * (corners - centroid)).reshape(-1, 2)
    tri = np.arange(3 * m, dtype=np.int64).reshape(m, 3)
    face_element = np.repeat(np.arange(m, dtype=np.int64), 3)
    faces = faces_from_local_edges(tri, face_element, np.tile(np.arange(3), m))
    return x, tri, faces, face_element


def contact_nodes(faces, reference_length, n_nodes):
    """Boundary nodes and their node -> faces CSR, as face_contact takes them:
    (boundary_nodes (B,), node_face_ptr (B + 1,), node_face_ids (2F,))."""
    nodes, _ = boundary_nodes_and_tributary(faces, reference_length, n_nodes)
    return (nodes,) + node_face_incidence(faces, nodes)


def ranges(ptr):
    """(B, 2) [start, stop) of each row of CSR offsets ``ptr``: the kernels take row ranges."""
    ptr = np.asarray(ptr, dtype=np.int64)
    return np.stack([ptr[:-1], ptr[1:]], axis=1)


def facing_length(x, faces, node_face_ptr, node_face_ids, *rest):
    """``facing_length`` with the row's faces given as CSR offsets."""
    return facing_length_ranges(x, faces, ranges(node_face_ptr), node_face_ids, *rest)


def face_contact(*args, lanes=None, min_words=1):
    """``face_contact`` with what the solver adds, taking the element data (``elements``)
    after the faces: the entered-body plan of the candidates (``build_entry_plan``, with
    ``min_words`` mask words), one fixed-point lane per thread (or ``lanes``) and the quantum
    from k_n, the depth limit and the longest face."""
    return face_contact_plan(*args, plan=plan_of(*args, min_words=min_words), lanes=lanes)


def plan_of(*args, min_words=1, lanes=None, entry_reach=np.inf, at=None):
    """The entered-body plan of the wrapper's ``face_contact`` arguments (built at their
    positions, or at ``at``; every element listed unless ``entry_reach`` is given)."""
    x, faces, triangles, node_elem_ptr, node_elem_id, face_body, nodes, _, _, _, ptr, ids = args[:12]
    return build_entry_plan(x if at is None else at, faces, face_body, triangles, node_elem_ptr, node_elem_id, nodes,
                            ptr, ids, entry_reach, lanes or numba.get_num_threads(), min_words)


def face_contact_plan(*args, plan, lanes=None, quantum=None):
    """``face_contact`` on the arguments of the wrapper above with a given plan (and quantum)."""
    lane_force = contact_lanes(args[-1].shape[0], lanes or numba.get_num_threads())
    quantum = quantum_of(*args) if quantum is None else quantum
    face_body, nodes, nf_ptr, nf_ids, lengths, ptr = args[5:11]
    return face_contact_lanes(*args[:2], face_body, nodes, ranges(nf_ptr), nf_ids, lengths, ranges(ptr), *plan,
                              *args[12:], lane_force, quantum, EVERY, EVERY)


def quantum_of(*args):
    """The force quantum [N/m] the solver would pass with these ``face_contact`` arguments."""
    lengths, normal_stiffness, adhesion, depth_limit = args[9], args[12], args[15], args[16]
    longest = float(np.max(lengths)) if len(lengths) else 1.0
    return force_quantum(normal_stiffness, depth_limit, adhesion, longest)


def elements(triangles, n_nodes):
    """Element data face_contact takes to test that a node is inside the target: the current
    triangles (m, 3) and the node -> elements incidence as the kernels take it (each node's
    range of node_elem_id, node_elem_id)."""
    node_elem_ptr, node_elem_id, _ = node_element_incidence(triangles, n_nodes)
    return triangles, ranges(node_elem_ptr), node_elem_id


def shear_traction(x, faces, boundary_nodes, slot_face, slot_spring, k, shear_stiffness):
    """Shear traction tau [Pa] of boundary node k's contact (slot 0) from its anchor, as
    nearest.py defines it: tau = -(k_s / 2) (xi - xi_0) L on the slot's face (elastic state)."""
    a, b = faces[slot_face[k, 0]]
    d = x[b] - x[a]
    length = np.hypot(d[0], d[1])
    xi = np.dot(x[boundary_nodes[k]] - x[a], d) / (length * length)
    return -0.5 * shear_stiffness * (xi - slot_spring[k, 0, 0]) * length


def pair_set(ptr, face_ids, boundary_nodes):
    return {(int(boundary_nodes[k]), int(f)) for k in range(len(ptr) - 1)
            for f in face_ids[ptr[k]:ptr[k + 1]]}


def assert_same_as_brute_force(x, faces, face_element, triangles, cutoff):
    nodes = np.unique(faces)
    ptr, _, _ = build_candidates(x, faces, face_element, triangles, nodes, cutoff, 0)
    ptr, ids, overflow = build_candidates(x, faces, face_element, triangles, nodes, cutoff, int(ptr[-1]))
    assert not overflow
    ref_ptr, ref_ids = brute_force_candidates(x, faces, face_element, triangles, nodes, cutoff)
    assert pair_set(ptr, ids, nodes) == pair_set(ref_ptr, ref_ids, nodes)
    # same order too: sorted by face id per node
    np.testing.assert_array_equal(ptr, ref_ptr)
    np.testing.assert_array_equal(ids[:ptr[-1]], ref_ids)
    return ptr[-1]


# --- broad phase -------------------------------------------------------------------------------

def random_soup(rng, n_triangles, width, size):
    """Random small CCW triangles (each one body with 3 faces) plus a jittered shared-node strip."""
    centres = rng.uniform(0.0, width, size=(n_triangles, 1, 2))
    angles = rng.uniform(0, 2 * np.pi, size=(n_triangles, 1)) + np.array([0.0, 2.1, 4.2])
    radii = size * rng.uniform(0.3, 0.8, size=(n_triangles, 3))
    iso = (centres + radii[..., None] * np.stack([np.cos(angles), np.sin(angles)], axis=2)).reshape(-1, 2)
    iso_tri = np.arange(3 * n_triangles, dtype=np.int64).reshape(-1, 3)
    strip_nodes, strip_tri = block(0.0, -2 * size, width, size, int(width / size), 1)
    strip_nodes = strip_nodes + rng.normal(0.0, 0.1 * size, strip_nodes.shape)
    x, tri, _ = merge((iso, iso_tri), (strip_nodes, strip_tri))
    faces, face_element = boundary_faces(tri)
    return x, tri, faces, face_element


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("cutoff_factor", [0.0, 0.05, 0.3, 1.0, 2.5])
def test_broad_phase_matches_brute_force_on_segment_soup(seed, cutoff_factor):
    """Reference: brute force (every node against every face) gives the same candidate lists."""
    rng = np.random.default_rng(seed)
    size = 0.1
    x, tri, faces, face_element = random_soup(rng, 300, 2.0, size)
    n = assert_same_as_brute_force(x, faces, face_element, tri, cutoff_factor * size)
    if cutoff_factor >= 0.3:
        assert n > 0


@pytest.mark.parametrize("gap", [0.0, 1e-4, 0.01, 0.04])
@pytest.mark.parametrize("cutoff", [0.005, 0.02, 0.05, 0.2])
def test_broad_phase_matches_brute_force_on_opening_crack(gap, cutoff):
    """Reference: brute force; two blocks facing each other across a crack of width
    `gap` (0 = coincident faces), different node spacings."""
    lower = block(0.0, -0.3, 1.0, 0.3, 13, 3)
    upper = block(0.0, gap, 1.0, 0.3, 17, 4)
    x, tri, _ = merge(lower, upper)
    faces, face_element = boundary_faces(tri)
    n = assert_same_as_brute_force(x, faces, face_element, tri, cutoff)
    assert n > 0 or cutoff < gap


@pytest.mark.parametrize("cutoff", [0.0, 0.01, 0.05, 0.3])
def test_broad_phase_matches_brute_force_on_shattered_mesh(cutoff):
    """Reference: brute force, on a mesh with every edge cracked and the crack faces coincident (zero gap)."""
    mesh = layer_mesh(1.0, 0.4, 0.1, "crossed")
    x, tri, faces, face_element = shattered(mesh.nodes, mesh.triangles, expand=0.01)
    assert_same_as_brute_force(x, faces, face_element, tri, cutoff)


def test_overflow_flag_and_capacity_doubling():
    """Reference: jax-md partition.py (fixed capacity + overflow flag); contracts.md (rebuild bigger)."""
    mesh = layer_mesh(1.0, 0.4, 0.1, "crossed")
    x, tri, faces, face_element = shattered(mesh.nodes, mesh.triangles, expand=0.01)
    nodes = np.unique(faces)
    cutoff = 0.05
    ptr, _, overflow = build_candidates(x, faces, face_element, tri, nodes, cutoff, 10**6)
    needed = int(ptr[-1])
    ptr_small, _, overflow = build_candidates(x, faces, face_element, tri, nodes, cutoff, needed - 1)
    assert overflow and ptr_small[-1] == needed
    ptr2, ids2, overflow = build_candidates(x, faces, face_element, tri, nodes, cutoff, 2 * (needed - 1))
    assert not overflow
    ref_ptr, ref_ids = brute_force_candidates(x, faces, face_element, tri, nodes, cutoff)
    np.testing.assert_array_equal(ids2[:ptr2[-1]], ref_ids)

    clist = CandidateList(cutoff, capacity=3)
    clist.build(x, faces, face_element, tri, nodes)
    assert clist.n_overflows == 1 and clist.capacity >= needed
    assert clist.capacity == 3 * 2 ** int(np.ceil(np.log2(needed / 3)))
    np.testing.assert_array_equal(clist.face_ids[:clist.n_candidates], ref_ids)


def test_verlet_rebuild_rule_triggers_at_half_skin():
    """Reference: the Verlet list rule (rebuild when a node moved more than skin/2)."""
    x, tri = block(0.0, 0.0, 1.0, 0.2, 10, 2)
    faces, face_element = boundary_faces(tri)
    nodes = np.unique(faces)
    skin = 0.02
    clist = CandidateList(cutoff=0.05 + skin)
    assert clist.needs_rebuild(x, skin)
    clist.build(x, faces, face_element, tri, nodes)
    assert not clist.needs_rebuild(x, skin)
    y = x.copy()
    y[nodes[3]] += [0.49 * skin * 0.6, 0.49 * skin * 0.8]
    assert not clist.needs_rebuild(y, skin)
    y[nodes[3]] = x[nodes[3]] + [0.51 * skin * 0.6, 0.51 * skin * 0.8]
    assert clist.needs_rebuild(y, skin)
    y[nodes[3]] = np.nan
    assert clist.needs_rebuild(y, skin)
    clist.invalidate()
    assert clist.needs_rebuild(x, skin)


def test_stale_verlet_list_gives_the_same_contact_forces():
    """Reference: Verlet skin argument (grid.py docstring): with cutoff = depth_limit + skin and
    no node moved more than skin/2, the narrow phase on the old list equals a fresh build."""
    mesh = layer_mesh(1.0, 0.4, 0.1, "crossed")
    x0, tri, faces, face_element = shattered(mesh.nodes, mesh.triangles, expand=0.0)
    lengths = face_lengths(x0, faces)
    nodes, nf_ptr, nf_ids = contact_nodes(faces, lengths, x0.shape[0])
    depth, skin = 0.5 * lengths.min(), 0.3 * lengths.min()
    clist = CandidateList(depth + skin)
    clist.build(x0, faces, face_element, tri, nodes)
    rng = np.random.default_rng(5)
    step = rng.normal(size=x0.shape)
    step *= 0.49 * skin / np.linalg.norm(step, axis=1).max()
    x = x0 + step
    assert not clist.needs_rebuild(x, skin)
    fresh = CandidateList(depth + skin)
    fresh.build(x, faces, face_element, tri, nodes)
    results = []
    for c in (clist, fresh):
        force = np.zeros_like(x)
        slots = empty_shear_history(len(nodes))
        energy = face_contact(x, faces, *elements(tri, x.shape[0]), np.zeros(len(faces), np.int64), nodes, nf_ptr,
                              nf_ids, lengths, c.ptr, c.face_ids, KN, KS, MU, CF, depth, *slots, force)
        results.append((force, energy, slots))
    assert results[0][1][0] > 0.0
    np.testing.assert_array_equal(results[0][0], results[1][0])
    assert results[0][1] == results[1][1]
    np.testing.assert_array_equal(results[0][2][0], results[1][2][0])


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="compares 1 thread with several: needs 2 threads")
def test_broad_phase_independent_of_thread_count():
    """Reference: bitwise identical results for any thread count (each node's candidate row is
    built by one thread, in face order): 1 thread against all of numba's threads."""
    mesh = layer_mesh(2.0, 0.5, 0.05, "crossed")
    x, tri, faces, face_element = shattered(mesh.nodes, mesh.triangles, expand=0.01)
    nodes = np.unique(faces)
    before = numba.get_num_threads()
    out = []
    try:
        for threads in (1, numba.config.NUMBA_NUM_THREADS):
            numba.set_num_threads(threads)
            ptr, ids, _ = build_candidates(x, faces, face_element, tri, nodes, 0.03, 20 * len(nodes))
            out.append((ptr, ids[:ptr[-1]]))
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(out[0][0], out[1][0])
    np.testing.assert_array_equal(out[0][1], out[1][1])


def test_broad_phase_output_grows_linearly():
    """Reference: the O(N) broad phase (uniform cell grid): on a shattered layer refined ten
    times in faces, with the cutoff a fixed fraction of the mesh size, the candidates per
    boundary node are the same (within 10%; measured 4%, the layer's outer edges weigh less on
    the finer mesh), so the lists grow in proportion to the faces, and
    no list overflows. Its CPU time is printed by bench/bench_broad_phase_scaling.py (a time
    ratio asserted here failed when the machine was loaded)."""
    per_node = []
    for h in (0.1, 0.1 / np.sqrt(10.0)):
        mesh = layer_mesh(4.0, 1.0, h, "crossed")
        x, tri, faces, face_element = shattered(mesh.nodes, mesh.triangles, expand=0.01)
        nodes = np.unique(faces)
        ptr, ids, overflow = build_candidates(x, faces, face_element, tri, nodes, 0.3 * h, 20 * len(nodes))
        assert not overflow
        assert np.all(ids[:ptr[-1]] >= 0) and np.all(ids[:ptr[-1]] < len(faces))
        per_node.append(ptr[-1] / len(nodes))
    print(f"candidates per boundary node: {per_node}")
    assert per_node[0] > 1.0
    assert per_node[1] == pytest.approx(per_node[0], rel=0.1)


# --- narrow phase: analytical closure and shear ------------------------------------------------

class Interface:
    """Two stacked rows of faces: the top faces of a lower block [0, L] x [-H, 0] and the bottom
    faces of an upper block [shift, shift + L_u] x [0, H] (L_u = L unless upper_length is
    given), nodes coincident at y = 0 (a closed crack). Only these two rows are contact faces
    (``use_faces`` sets others), so each row's tributary lengths sum to its length."""

    def __init__(self, n_lower, n_upper, shift=0.0, length=1.0, height=0.25, ny=2, upper_length=None):
        upper_length = length if upper_length is None else upper_length
        lower = block(0.0, -height, length, height, n_lower, ny)
        upper = block(shift, 0.0, upper_length, height, n_upper, ny)
        self.x0, self.tri, (_, off) = merge(lower, upper)
        self.upper = np.arange(off, self.x0.shape[0])
        self.length = length
        self.overlap = min(length, shift + upper_length) - max(0.0, shift)
        faces, face_element = boundary_faces(self.tri)
        on_interface = np.all(self.x0[faces][:, :, 1] == 0.0, axis=1)
        self.use_faces(faces[on_interface], face_element[on_interface])
        lengths = face_lengths(self.x0, self.faces)
        self.depth_limit = 0.5 * lengths.min()
        self.skin = 0.25 * lengths.min()
        self.x = self.x0.copy()
        self.v = np.zeros_like(self.x0)
        self.ks = KS
        self.clist = None

    def use_faces(self, faces, face_element):
        """Take these faces as the contact faces: boundary nodes, node -> faces CSR, reference
        lengths and a fresh shear history."""
        self.faces, self.face_element = faces, face_element
        self.face_length = face_lengths(self.x0, faces)
        self.nodes, self.nf_ptr, self.nf_ids = contact_nodes(faces, self.face_length, self.x0.shape[0])
        self.slot_face, self.slot_spring = empty_shear_history(len(self.nodes))
        self.clist = None

    def tau(self, k):
        """Shear traction [Pa] of boundary node k's contact, from its anchor."""
        return shear_traction(self.x, self.faces, self.nodes, self.slot_face, self.slot_spring, k, self.ks)

    def press(self, d):
        """Move the upper block down by d (penetration d > 0)."""
        self.x[self.upper] = self.x0[self.upper] - [0.0, d]

    def step(self, dt=1e-6):
        """One contact evaluation on a Verlet list (rebuilt by the skin/2 rule); returns
        (force on the upper block (2,) [N/m], stored, dissipated)."""
        if self.clist is None:
            self.clist = CandidateList(self.depth_limit + self.skin)
        if self.clist.needs_rebuild(self.x, self.skin):
            self.clist.build(self.x, self.faces, self.face_element, self.tri, self.nodes)
        ptr, ids = self.clist.ptr, self.clist.face_ids
        force = np.zeros_like(self.x)
        stored, dissipated = face_contact(self.x, self.faces, *elements(self.tri, self.x.shape[0]),
                                          np.zeros(len(self.faces), np.int64), self.nodes, self.nf_ptr,
                                          self.nf_ids, self.face_length, ptr, ids, KN, self.ks, MU, CF,
                                          self.depth_limit, self.slot_face, self.slot_spring, force)
        self.force = force
        return force[self.upper].sum(axis=0), stored, dissipated


def test_closure_of_aligned_faces_is_sigma_over_kn():
    """Reference: paper eq 14: two faces pressed together see k_n, so the
    force per unit length at closure d is k_n d (both passes), stored energy k_n d^2 L / 2."""
    c = Interface(10, 10)
    d = 1e-4
    c.press(d)
    (fx, fy), stored, dissipated = c.step()
    np.testing.assert_allclose(fy, KN * d * c.length, rtol=1e-12)
    assert abs(fx) <= 1e-12 * fy
    np.testing.assert_allclose(stored, 0.5 * KN * d * d * c.length, rtol=1e-12)
    assert dissipated == 0.0
    # action = reaction: the lower block gets the opposite force
    np.testing.assert_allclose(c.force.sum(axis=0), 0.0, atol=1e-9 * fy)


def test_closure_of_non_matching_faces():
    """Reference: the interface law holds whatever the meshes on either side: offset meshes with
    different node spacing still close by sigma_n / k_n, to the tributary-length approximation
    (2 %), over the overlap length."""
    d = 1e-4
    for n_lower, n_upper, shift in [(10, 13, 0.0), (37, 50, 0.0), (37, 50, 0.1234), (50, 37, 0.2071)]:
        c = Interface(n_lower, n_upper, shift=shift)
        c.press(d)
        (fx, fy), stored, _ = c.step()
        overlap = c.length - shift
        np.testing.assert_allclose(fy, KN * d * overlap, rtol=0.02)
        np.testing.assert_allclose(stored, 0.5 * KN * d * d * overlap, rtol=0.02)
        assert abs(fx) < 1e-9 * fy
        if shift == 0.0:    # uniform penetration over the whole face: the tributary sum is exact
            np.testing.assert_allclose(fy, KN * d * overlap, rtol=1e-12)


def test_block_corners_count_only_their_facing_leg():
    """Reference: nearest.py docstring (tributary length, ``facing_length``): with every boundary
    face of both blocks a contact face, a narrower upper block (its corners inside the lower
    block's top surface, not flush with its sides) pressed by d gives exactly k_n d times the
    overlap: each upper corner node counts only its leg on the interface (its side face is
    perpendicular to the touched face), and the side faces, farther than twice the depth from
    every pressed node, carry no weight."""
    c = Interface(10, 10, shift=0.15, upper_length=0.7)
    c.use_faces(*boundary_faces(c.tri))
    d = 1e-4
    c.press(d)
    (fx, fy), stored, _ = c.step()
    np.testing.assert_allclose(fy, KN * d * 0.7, rtol=1e-12)
    np.testing.assert_allclose(stored, 0.5 * KN * d * d * 0.7, rtol=1e-12)
    assert abs(fx) <= 1e-12 * fy


def test_separation_has_zero_stiffness():
    """Reference: paper eq 14 (zero stiffness in separation); coincident crack faces g = 0 carry nothing."""
    c = Interface(10, 13)
    for d in (0.0, -1e-4):
        c.press(d)
        (fx, fy), stored, _ = c.step()
        assert fx == 0.0 and fy == 0.0 and stored == 0.0
        assert np.all(c.slot_face == -1)


def test_shear_loading_cap_dissipation_unloading_and_reset():
    """Reference: paper eqs 12-13: incremental shear, slope k_s (both
    passes), Coulomb-adhesion cap c_f + mu_f sigma_n, dissipation cap * plastic slip * length
    (the trapezoid-rule work less the stored energy, nearest.py docstring), elastic unloading,
    history reset on separation.

    The shear spring is position-based (anchor), so the upper block slides rigidly by ds per
    step. It is shorter than the lower one and its ends sit mid-face (lower nodes every 1/8,
    upper nodes at odd multiples of 1/32), so no node enters or leaves the contact while it
    slides: both passes count exactly the overlap L = 0.75 and sigma_n is held. Dyadic
    coordinates keep the slip exact in floating point."""
    c = Interface(8, 12, shift=5.0 / 32.0, upper_length=0.75)
    d = 1e-4
    sigma_n = KN * d
    cap = CF + MU * sigma_n
    dt = 1e-6
    ds = 2.0 ** -20                 # slip per step [m]
    L = c.overlap

    def slide(s):
        c.x[c.upper] = c.x0[c.upper] + [s, -d]

    slide(0.0)                      # first contact: unstretched
    (fx, fy), stored, dissipated = c.step(dt)
    assert fx == 0.0 and dissipated == 0.0
    np.testing.assert_allclose(fy, sigma_n * L, rtol=1e-12)
    elastic_steps = int(cap / (KS * ds))
    total_dissipated = 0.0
    for n in range(1, elastic_steps + 1):
        slide(n * ds)
        (fx, fy), stored, dissipated = c.step(dt)
        np.testing.assert_allclose(fx, -KS * n * ds * L, rtol=1e-12)
        np.testing.assert_allclose(fy, sigma_n * L, rtol=1e-12)
        assert dissipated == 0.0
    extra = 20
    for n in range(elastic_steps + 1, elastic_steps + extra + 1):
        slide(n * ds)
        (fx, fy), stored, dissipated = c.step(dt)
        total_dissipated += dissipated
        np.testing.assert_allclose(fx, -cap * L, rtol=1e-12)
    slip = (elastic_steps + extra) * ds
    # the work of the shear force by the trapezoid rule (as central differences count it),
    # less the energy left in the springs, cap^2 / (2 k_s) L: cap (slip - cap / k_s) L but for
    # the step where sliding starts, whose work the rule takes with the force's mean
    traction = np.minimum(KS * ds * np.arange(elastic_steps + extra + 1), cap) * L
    work = float(np.sum(0.5 * (traction[1:] + traction[:-1]) * ds))
    np.testing.assert_allclose(total_dissipated, work - 0.5 * cap * cap / KS * L, rtol=1e-10)
    assert abs(total_dissipated / (cap * (slip - cap / KS) * L) - 1.0) < 1e-3
    # stored = normal + shear springs of both passes: L (k_n d^2 / 2 + cap^2 / (2 k_s))
    np.testing.assert_allclose(stored, L * (0.5 * KN * d * d + 0.5 * cap * cap / KS), rtol=1e-12)

    # unloading reverses elastically with slope k_s
    for m in range(1, 6):
        slide((elastic_steps + extra - m) * ds)
        (fx, fy), _, dissipated = c.step(dt)
        np.testing.assert_allclose(fx, (-cap + KS * m * ds) * L, rtol=1e-12)
        assert dissipated == 0.0

    # separation resets history; re-contact starts from tau = 0
    c.press(-d)
    (fx, fy), stored, _ = c.step(dt)
    assert fx == 0.0 and fy == 0.0 and stored == 0.0
    assert np.all(c.slot_face == -1) and np.all(c.slot_spring == 0.0)
    slide(0.0)
    (fx, fy), _, _ = c.step(dt)
    assert fx == 0.0
    slide(-ds)
    (fx, fy), _, _ = c.step(dt)
    np.testing.assert_allclose(fx, KS * ds * L, rtol=1e-12)


def test_shear_history_carried_across_vertices_when_sliding():
    """Reference: contracts.md (persistent per-pair shear history): a node sliding from one face to
    the next (sharing a vertex) keeps its anchor's position, so tau keeps rising with slope
    k_s / 2 per pass (tau read from the anchor: -(k_s / 2) (xi - xi_0) L)."""
    c = Interface(20, 20, length=2.0)
    c.ks = 1.0e6                     # soft in shear so the slip stays elastic over several faces
    d = 1e-3
    c.press(d)
    dt = 1e-6
    ds = 0.013                       # large steps so nodes cross several faces (spacing 0.1)
    upper = set(c.upper.tolist())
    lower_top = [k for k, i in enumerate(c.nodes) if i not in upper and c.x0[i, 1] == 0.0
                 and 0.8 < c.x0[i, 0] < 1.2]
    faces_seen = {k: set() for k in lower_top}
    for n in range(0, 21):
        c.x[c.upper] = c.x0[c.upper] + [n * ds, -d]
        c.step(dt)
        for k in lower_top:
            faces_seen[k].add(int(c.slot_face[k, 0]))
            # lower node against the upper block's bottom face (t = +x): slip -ds per step
            np.testing.assert_allclose(c.tau(k), 0.5 * c.ks * n * ds, rtol=1e-12, atol=0.0)
    assert all(len(s) >= 3 for s in faces_seen.values())


def test_contact_adds_to_contact_force():
    """Reference: contracts.md / nearest.py docstring: face_contact accumulates into contact_force."""
    c = Interface(10, 13)
    c.press(1e-4)
    c.step()
    once = c.force.copy()
    ptr, ids, _ = build_candidates(c.x, c.faces, c.face_element, c.tri, c.nodes,
                                   c.depth_limit + c.skin, 64 * len(c.nodes))
    force = np.full_like(c.x, 3.0)
    slots = empty_shear_history(len(c.nodes))
    face_contact(c.x, c.faces, *elements(c.tri, c.x.shape[0]), np.zeros(len(c.faces), np.int64), c.nodes, c.nf_ptr,
                 c.nf_ids, c.face_length, ptr, ids, KN, KS, MU, CF, c.depth_limit, *slots, force)
    np.testing.assert_allclose(force - 3.0, once, rtol=1e-12, atol=1e-9)


def test_narrow_phase_is_deterministic():
    """Reference: reproducible runs: same inputs -> bitwise same outputs."""
    mesh = layer_mesh(1.0, 0.4, 0.05, "crossed")
    x, tri, faces, face_element = shattered(mesh.nodes, mesh.triangles, expand=0.02)
    lengths = face_lengths(x, faces)
    nodes, nf_ptr, nf_ids = contact_nodes(faces, lengths, x.shape[0])
    v = 100.0 * np.random.default_rng(3).normal(size=x.shape)
    depth = 0.5 * lengths.min()
    dt = 1e-5
    out = []
    for _ in range(2):
        ptr, ids, _ = build_candidates(x, faces, face_element, tri, nodes, 1.5 * depth, 32 * len(nodes))
        slots = empty_shear_history(len(nodes))
        force = np.zeros_like(x)
        # the shear spring is position-based: the nodes move by v dt between the calls
        results = [face_contact(x + j * dt * v, faces, *elements(tri, x.shape[0]), np.zeros(len(faces), np.int64),
                                nodes, nf_ptr, nf_ids, lengths, ptr, ids, KN, KS, MU, CF, depth, *slots, force)
                   for j in range(3)]
        out.append((ptr, ids[:ptr[-1]], force, slots, results))
    a, b = out
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(a[2], b[2])
    np.testing.assert_array_equal(a[3][0], b[3][0])
    np.testing.assert_array_equal(a[3][1], b[3][1])
    assert a[4] == b[4]
    assert a[4][0][0] > 0.0 and a[4][2][1] > 0.0     # contacts active, friction slipping
    np.testing.assert_allclose(a[2].sum(axis=0), 0.0, atol=1e-9 * np.abs(a[2]).max())



def pressed_patch(seed=0):
    """A shattered patch whose neighbours overlap (every element its own body, grown by 0.2%
    about its centroid, nodes jittered by 30 um), as ``face_contact`` arguments up to the
    shear history: most nodes are in contact."""
    mesh = layer_mesh(0.4, 0.4, 0.1, "crossed")
    x, tri, faces, face_element = shattered(mesh.nodes, mesh.triangles, expand=2e-3)
    x = x + np.random.default_rng(seed).normal(scale=3e-5, size=x.shape)
    n = x.shape[0]
    nodes = np.arange(n, dtype=np.int64)
    nf_ptr, nf_ids = node_face_incidence(faces, nodes)
    ptr, ids = brute_force_candidates(x, faces, face_element, tri, nodes, 0.08)
    return (x, faces, *elements(tri, n), face_element, nodes, nf_ptr, nf_ids, face_lengths(x, faces), ptr, ids,
            KN, KS, MU, CF, 0.025)


def test_narrow_phase_same_to_the_bit_for_any_number_of_lanes():
    """Reference: bitwise identical results for any thread count, and
    nearest.py ``force_quantum``: each lane sums its force contributions in whole quanta, and
    integer sums do not depend on how the rows are shared out. 1, 2, 3 and 7 lanes, on 1 and
    on all threads, give the same forces, energies and shear histories (on a one-thread
    machine, the lanes alone are compared)."""
    args = pressed_patch()
    before = numba.get_num_threads()
    out = []
    try:
        for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
            numba.set_num_threads(threads)
            for lanes in (1, 2, 3, 7):
                slots = empty_shear_history(len(args[6]))
                force = np.zeros_like(args[0])
                energy = face_contact(*args, *slots, force, lanes=lanes)
                out.append((force, slots, energy))
    finally:
        numba.set_num_threads(before)
    assert out[0][2][0] > 10.0 and np.count_nonzero(out[0][0]) > 0.8 * out[0][0].size
    for force, slots, energy in out[1:]:
        np.testing.assert_array_equal(force, out[0][0])
        np.testing.assert_array_equal(slots[0], out[0][1][0])
        np.testing.assert_array_equal(slots[1], out[0][1][1])
        assert energy == out[0][2]


def test_contribution_beyond_the_fixed_point_range_is_marked_not_dropped():
    """Reference: nearest.py ``face_contact``: a contribution that is not finite or beyond
    QUANTA_LIMIT quanta cannot be summed in fixed point; it is left out and the force on the
    node whose contact made it is set to NaN, so that the run's finiteness check stops the run
    instead of the node losing its contact force unnoticed. A quantum of 1e-300 N/m puts every
    non-zero contribution beyond the range: the nodes in contact get NaN, all but the few whose
    contacts have no tributary length (their own faces turn away: zero force), and no others."""
    args = pressed_patch()
    x, nodes = args[0], args[6]
    slots = empty_shear_history(len(nodes))
    force = np.zeros_like(x)
    face_contact(*args, *slots, force)
    assert np.isfinite(force).all()
    pressed = slots[0][:, 0] >= 0
    assert pressed.sum() > 0.5 * len(nodes)
    slots = empty_shear_history(len(nodes))
    force = np.zeros_like(x)
    face_contact_plan(*args, *slots, force, plan=plan_of(*args), lanes=2, quantum=1e-300)
    marked = np.isnan(force).any(axis=1)
    assert not marked[nodes[~pressed]].any()
    assert marked[nodes[pressed]].sum() > 0.95 * pressed.sum()



def pieces_patch(seed=0, pieces=4):
    """A patch cut into pieces x pieces bodies of many elements each (every piece its own
    nodes), each grown by 0.3% about its centroid and jittered by 30 um, so that the pieces
    overlap along their cuts and nodes lie inside elements of fans of several elements: as
    ``face_contact`` arguments up to the shear history."""
    mesh = layer_mesh(0.6, 0.6, 0.025, "crossed")
    centroid = mesh.nodes[mesh.triangles].mean(axis=1)
    piece = (np.minimum((centroid[:, 0] / 0.6 * pieces).astype(int), pieces - 1) * pieces
             + np.minimum((centroid[:, 1] / 0.6 * pieces).astype(int), pieces - 1))
    xs, tris, n = [], [], 0
    for b in range(pieces * pieces):
        tri = mesh.triangles[piece == b]
        used, local = np.unique(tri, return_inverse=True)
        body_x = mesh.nodes[used]
        middle = body_x.mean(axis=0)
        xs.append(middle + 1.003 * (body_x - middle))
        tris.append(local.reshape(-1, 3) + n)
        n += used.size
    x = np.vstack(xs) + np.random.default_rng(seed).normal(scale=3e-5, size=(n, 2))
    tri = np.vstack(tris).astype(np.int64)
    faces, face_element = boundary_faces(tri)
    nodes, nf_ptr, nf_ids = contact_nodes(faces, face_lengths(x, faces), n)
    ptr, ids = brute_force_candidates(x, faces, face_element, tri, nodes, 0.03)
    body = np.repeat(np.arange(pieces * pieces), [np.count_nonzero(piece == b) for b in range(pieces * pieces)])
    return (x, faces, *elements(tri, n), body[face_element].astype(np.int64), nodes, nf_ptr, nf_ids,
            face_lengths(x, faces), ptr, ids, KN, KS, MU, CF, 0.006)


@numba.njit
def _plan_inside(x, plan, start, group, near, i):
    group_faces, group_end, group_start, group_stop, entry_corner, entry_mask = plan
    return inside_entries(x, entry_corner, entry_mask, group_start[start + group], group_stop[start + group], near, i)


def fan_by_fan_inside(x, faces, triangles, node_elem_ptr, node_elem_id, i, near_faces):
    """Brute-force entered-body test: node i inside (or on) an element that holds an end of
    one of ``near_faces``, other than i's own elements (the same cross products, >= 0)."""
    for f in near_faces:
        for v in faces[f]:
            for e in node_elem_id[node_elem_ptr[v, 0]:node_elem_ptr[v, 1]]:
                t = triangles[e]
                if i in t:
                    continue
                a, b, c = x[t]
                p = x[i]
                if (((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])) >= 0.0
                        and ((c[0] - b[0]) * (p[1] - b[1]) - (c[1] - b[1]) * (p[0] - b[0])) >= 0.0
                        and ((a[0] - c[0]) * (p[1] - c[1]) - (a[1] - c[1]) * (p[0] - c[0])) >= 0.0):
                    return True
    return False


@pytest.mark.parametrize("words", [1, 2])
def test_entry_plan_decides_as_the_fan_by_fan_test(words):
    """Reference: fragdem/contact/plan.py docstring: per row, the plan groups the candidates
    by body (groups in order of first candidate, candidate order within a group) and, per
    group, lists the distinct elements at the ends of the body's candidate faces (less the
    node's own) with a mask of the candidates they belong to, so ORing the bits of the
    candidates near the node and testing the listed elements decides exactly as testing the
    fans at each near face's ends one by one. Checked against brute force for every row and
    body of a patch of overlapping many-element pieces, with random sets of near candidates
    (one and two mask words), and the plan is the same for 1, 2 and 5 lanes."""
    args = pieces_patch()
    x, faces, triangles, node_elem_ptr, node_elem_id, face_body, nodes = args[:7]
    ptr, ids = args[10], args[11]
    plan = plan_of(*args, min_words=words)
    group_faces, group_end, group_start, group_stop, entry_corner, entry_mask = plan
    assert entry_mask.shape[1] == words
    rng = np.random.default_rng(1)
    tested = inside = shared = 0
    groups = []                                 # (k, g, first, end) of every group
    for k, i in enumerate(nodes):
        cands = ids[ptr[k]:ptr[k + 1]]
        bodies = list(dict.fromkeys(face_body[cands]))          # groups in order of first candidate
        grouped = np.concatenate([cands[face_body[cands] == body] for body in bodies]) if len(cands) else cands
        np.testing.assert_array_equal(group_faces[ptr[k]:ptr[k + 1]], grouped)
        first = ptr[k]
        for g, body in enumerate(bodies):
            end = group_end[ptr[k] + g]
            assert end - first == np.count_nonzero(face_body[cands] == body)
            groups.append((k, g, first, end))
            members = np.arange(first, end) - ptr[k]            # row-local grouped positions
            run = slice(group_start[ptr[k] + g], group_stop[ptr[k] + g])
            listed = entry_corner[run]
            assert len({tuple(t) for t in listed}) == len(listed)         # each element once
            shared += sum(1 for m in entry_mask[run, 0] if bin(int(m)).count("1") > 1)
            for subset in (members, members[rng.random(members.size) < 0.5], members[:1]):
                near = np.zeros(words, np.uint64)
                for q in subset:
                    near[q // 64] |= np.uint64(1) << np.uint64(q % 64)
                expected = fan_by_fan_inside(x, faces, triangles, node_elem_ptr, node_elem_id, i,
                                             group_faces[ptr[k] + subset])
                assert _plan_inside(x, plan, ptr[k], g, near, i) == expected, (k, g, subset)
                tested += 1
                inside += expected
            first = end
        assert first == ptr[k + 1]
    assert tested > 2000 and 0.1 * tested < inside < 0.9 * tested
    assert shared > 1000            # elements at the ends of several candidates are listed once
    for lanes in (1, 5):
        other = plan_of(*args, min_words=words, lanes=lanes)
        np.testing.assert_array_equal(other[0], group_faces)
        for k, g, first, end in groups:
            q = ptr[k] + g
            assert other[1][q] == group_end[q]
            np.testing.assert_array_equal(other[4][other[2][q]:other[3][q]], entry_corner[group_start[q]:group_stop[q]])
            np.testing.assert_array_equal(other[5][other[2][q]:other[3][q]], entry_mask[group_start[q]:group_stop[q]])


def assert_same_contact(result, reference):
    """Two narrow-phase results (force, (slot_face, slot_spring), (stored, dissipated)) are
    the same to the bit."""
    np.testing.assert_array_equal(result[0], reference[0])
    np.testing.assert_array_equal(result[1][0], reference[1][0])
    np.testing.assert_array_equal(result[1][1], reference[1][1])
    assert result[2] == reference[2]


def test_narrow_phase_same_to_the_bit_with_two_mask_words():
    """Reference: fragdem/contact/plan.py (the masks take as many 64-bit words as the longest
    row needs): two words where one suffices give the same forces, energies and shear
    histories to the bit, so rows of more than 64 candidates take the same path."""
    args = pieces_patch(seed=2)
    out = []
    for words in (1, 2):
        slots = empty_shear_history(len(args[6]))
        force = np.zeros_like(args[0])
        energy = face_contact(*args, *slots, force, min_words=words)
        out.append((force, slots, energy))
    assert out[0][2][0] > 1.0 and np.count_nonzero(out[0][1][0][:, 0] >= 0) > 100
    assert_same_contact(out[1], out[0])


def listed_entries(plan, ptr):
    """The number of elements a plan lists, over every row's groups."""
    group_end, group_start, group_stop = plan[1], plan[2], plan[3]
    total = 0
    for k in range(len(ptr) - 1):
        g, first = 0, ptr[k]
        while first < ptr[k + 1]:
            total += group_stop[ptr[k] + g] - group_start[ptr[k] + g]
            first = group_end[ptr[k] + g]
            g += 1
    return int(total)


def test_plan_without_far_elements_decides_the_same_until_half_a_skin_moved():
    """Reference: fragdem/contact/plan.py (ENTRY_MARGIN): a point and a triangle that each move
    by at most skin / 2 come at most skin closer, so leaving out of the plan the elements
    farther than the skin from the row's node at the build cannot change an entered-body
    decision until some node has moved more than skin / 2 (when the solver rebuilds). With
    every node of overlapping pieces moved by up to 0.49 skin after the build, the narrow
    phase on that plan gives the same forces, energies and shear histories to the bit as on
    a plan of every element built at the new positions, while listing fewer than half the
    elements (about an eighth: the patch's candidates reach three skins)."""
    skin = 0.01                 # the patch's candidates reach 0.03 >= 2 * 0.006 + skin
    args = list(pieces_patch(seed=3))
    x0 = args[0]
    step = np.random.default_rng(7).normal(size=x0.shape)
    step *= 0.49 * skin / np.linalg.norm(step, axis=1).max()
    args[0] = x0 + step
    pruned = plan_of(*args, entry_reach=(1.0 + ENTRY_MARGIN) * skin, at=x0)
    full = plan_of(*args)
    listed = [listed_entries(plan, args[10]) for plan in (pruned, full)]
    out = []
    for plan in (pruned, full):
        slots = empty_shear_history(len(args[6]))
        force = np.zeros_like(x0)
        energy = face_contact_plan(*args, *slots, force, plan=plan)
        out.append((force, slots, energy))
    assert out[1][2][0] > 1.0 and np.count_nonzero(out[1][1][0][:, 0] >= 0) > 100
    assert_same_contact(out[0], out[1])
    assert listed[0] < 0.5 * listed[1], listed


def test_rebuild_rule_watches_every_node_when_the_plan_leaves_out_far_elements():
    """Reference: fragdem/contact/grid.py (CandidateList with a skin): the plan's elements have
    interior corners, so an interior node moving more than skin / 2 asks for a rebuild too."""
    x, tri = block(0.0, 0.0, 1.0, 0.4, 10, 4)
    faces, face_element = boundary_faces(tri)
    nodes = np.unique(faces)
    interior = np.setdiff1d(np.arange(x.shape[0]), nodes)
    assert interior.size > 0
    skin = 0.02
    node_elem_ptr, node_elem_id = elements(tri, x.shape[0])[1:]
    for watched_all, clist in ((False, CandidateList(0.05 + skin)), (True, CandidateList(0.05 + skin, skin=skin))):
        clist.build(x, faces, face_element, tri, nodes, np.zeros(len(faces), np.int64), node_elem_ptr, node_elem_id)
        y = x.copy()
        y[interior[0]] += [0.0, 0.51 * skin]
        assert clist.needs_rebuild(y, skin) == watched_all
        y[interior[0]] = x[interior[0]] + [0.0, 0.49 * skin]
        assert not clist.needs_rebuild(y, skin)


# --- face helpers ------------------------------------------------------------------------------

def test_boundary_nodes_and_tributary_sum_to_perimeter():
    """Reference: contracts.md (tributary length = half the summed reference lengths of the faces)."""
    x, tri = block(0.0, 0.0, 2.0, 0.5, 8, 2)
    faces, _ = boundary_faces(tri)
    lengths = face_lengths(x, faces)
    nodes, trib = boundary_nodes_and_tributary(faces, lengths, x.shape[0])
    np.testing.assert_array_equal(nodes, np.unique(faces))
    np.testing.assert_allclose(trib.sum(), 2 * (2.0 + 0.5), rtol=1e-14)
    corner = np.nonzero(nodes == 0)[0][0]
    np.testing.assert_allclose(trib[corner], 0.5 * (0.25 + 0.25), rtol=1e-14)


def test_remap_shear_history_follows_face_keys():
    """Reference: nearest.py docstring (history keyed by face id; ids change when faces are rebuilt)."""
    old_nodes = np.array([2, 5, 7])
    old_keys = np.array([10, 20, 30, 40])
    slot_face = np.array([[1, -1], [3, 0], [2, -1]])
    slot_tau = np.array([[1.0, 0.0], [2.0, 3.0], [4.0, 0.0]])
    new_nodes = np.array([2, 6, 7, 9])
    new_keys = np.array([40, 15, 20, 10, 33])      # key 30 (old face 2) is gone
    f, t = remap_shear_history(old_nodes, old_keys, slot_face, slot_tau, new_nodes, new_keys)
    np.testing.assert_array_equal(f, [[2, -1], [-1, -1], [-1, -1], [-1, -1]])
    np.testing.assert_array_equal(t, [[1.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]])


def test_node_face_incidence_lists_each_nodes_faces():
    """Reference: faces.py docstring (CSR boundary node -> its faces, rows in boundary_nodes
    order, face ids ascending): checked against a direct search, on a block boundary, a fully
    cracked mesh and a bow-tie node shared by two bodies (4 faces)."""
    x, tri = block(0.0, 0.0, 2.0, 0.5, 8, 2)
    block_faces, _ = boundary_faces(tri)
    mesh = layer_mesh(1.0, 0.4, 0.1, "crossed")
    _, _, shattered_faces, _ = shattered(mesh.nodes, mesh.triangles)
    bow_tie = np.array([[0, 1], [1, 2], [2, 0], [0, 3], [3, 4], [4, 0]], dtype=np.int64)
    for faces in (block_faces, shattered_faces, bow_tie):
        nodes = np.unique(faces)
        ptr, ids = node_face_incidence(faces, nodes)
        assert ptr.dtype == np.int64 and ids.dtype == np.int64
        assert ptr.shape == (len(nodes) + 1,) and ptr[0] == 0 and ptr[-1] == 2 * len(faces)
        for k, i in enumerate(nodes):
            expected = np.nonzero((faces == i).any(axis=1))[0]
            np.testing.assert_array_equal(ids[ptr[k]:ptr[k + 1]], expected)
    ptr, ids = node_face_incidence(bow_tie, np.unique(bow_tie))
    np.testing.assert_array_equal(ids[ptr[0]:ptr[1]], [0, 2, 3, 5])


def test_facing_length_counts_only_the_faces_that_face_the_surface():
    """Reference: nearest.py ``facing_length`` docstring: l = sum_g L_g / 2 max(0, -n_g . n) with
    reference lengths L_g. A node with a flat face (outward normal -y) and a perpendicular
    crack face (outward normal -x), pressed on a flat (outward normal +y), counts half the flat
    face only; face_contact then gives it exactly (k_n / 2) d L_flat / 2."""
    # node 0 at the origin; flat face 0 -> 1 along +x (body above), crack face 2 -> 0 down the
    # y axis (body at x > 0); the target: a lower body's top face 4 -> 3 at y = d, so node 0
    # is d deep. Each body is one element (CCW): the pressed one (0, 1, 2), whose edges are
    # the two faces, and the target (4, 3, 5) below its top face, 5 an inner node
    d = 1e-4
    x = np.array([[0.0, 0.0], [0.2, 0.0], [0.0, 0.3], [-0.25, d], [0.25, d], [0.0, -0.25]])
    triangles = np.array([[0, 1, 2], [4, 3, 5]], dtype=np.int64)
    faces = np.array([[0, 1], [2, 0], [4, 3]], dtype=np.int64)
    reference = np.array([0.2, 0.3, 0.5])
    nodes = np.array([0, 1, 2], dtype=np.int64)       # the pressed body's boundary nodes
    ptr, ids = node_face_incidence(faces[:2], nodes)
    np.testing.assert_array_equal(ptr, [0, 2, 3, 4])
    np.testing.assert_array_equal(ids, [0, 1, 0, 1])
    assert facing_length(x, faces, ptr, ids, reference, 0, 0.0, 1.0)[0] == 0.5 * 0.2
    # the reference length counts, not the current one
    stretched = x.copy()
    stretched[1, 0] = 0.21
    assert facing_length(stretched, faces, ptr, ids, reference, 0, 0.0, 1.0)[0] == 0.5 * 0.2
    # weighting by -n_g . n: a surface tilted towards the crack face sees both, away only the flat
    theta = 0.3
    np.testing.assert_allclose(
        facing_length(x, faces, ptr, ids, reference, 0, np.sin(theta), np.cos(theta))[0],
        0.5 * 0.2 * np.cos(theta) + 0.5 * 0.3 * np.sin(theta), rtol=1e-15)
    np.testing.assert_allclose(
        facing_length(x, faces, ptr, ids, reference, 0, -np.sin(theta), np.cos(theta))[0],
        0.5 * 0.2 * np.cos(theta), rtol=1e-15)
    # a surface facing the other way (normal -y) sees no face of the node
    assert facing_length(x, faces, ptr, ids, reference, 0, 0.0, -1.0)[0] == 0.0

    # through face_contact: node 0 against face 2 (its only candidate; nodes 1, 2 have none)
    force = np.zeros_like(x)
    slots = empty_shear_history(len(nodes))
    stored, dissipated = face_contact(x, faces, *elements(triangles, x.shape[0]), np.zeros(len(faces), np.int64),
                                      nodes, ptr, ids, reference, np.array([0, 1, 1, 1]), np.array([2]), KN, KS,
                                      MU, CF, 0.01, *slots, force)
    np.testing.assert_allclose(force[0], [0.0, 0.5 * KN * d * 0.5 * 0.2], rtol=1e-12)
    np.testing.assert_allclose(force.sum(axis=0), 0.0, atol=1e-12 * force[0, 1])
    np.testing.assert_allclose(stored, 0.5 * 0.5 * KN * d * d * 0.5 * 0.2, rtol=1e-12)
    assert dissipated == 0.0


def test_node_outside_an_acute_corner_feels_no_phantom_contact():
    """Reference: nearest.py ``face_contact`` (a node touches a body only once inside one of its
    elements): the contact potential vanishes outside the target body.

    The target is one element (0, 1, 2) with a 20 deg corner at the origin: bottom face 0 -> 1
    (outward normal -y) and upper leg 2 -> 0 (outward normal n_leg). A sliver (3, 4, 5) rests
    on the leg near the corner, outside the target at gap h: face 3 -> 4 along the leg, top
    face 4 -> 5 horizontal (outward normal +y). Node 4 lies in the bottom face's strip, behind
    its line and less than depth_limit deep, with a face turned squarely to it; so does the
    target's corner node 0 under the sliver's top face. Both lie outside the other body, so
    nothing may touch: without the inside test both were pushed, through the other body.
    Pressed into the leg by d instead, the sliver feels the leg alone: nodes 3 and 4 each
    (k_n / 2) d l along n_leg, l = half the 0.2 m face 3 -> 4, plus for node 3 the small part
    of its other face still in contact as that face rises off the leg (node 4's turns away)."""
    alpha = np.radians(20.0)
    t = np.array([np.cos(alpha), np.sin(alpha)])            # along the leg, out of the corner
    n_leg = np.array([-np.sin(alpha), np.cos(alpha)])       # the leg's outward normal
    target = np.array([[0.0, 0.0], [1.0, 0.0], t])
    triangles = np.array([[0, 1, 2], [3, 4, 5]], dtype=np.int64)
    faces = np.array([[0, 1], [1, 2], [2, 0], [3, 4], [4, 5], [5, 3]], dtype=np.int64)
    face_body = np.array([0, 0, 0, 1, 1, 1], dtype=np.int64)
    nodes = np.arange(6, dtype=np.int64)
    # every node is a candidate of every face of the other body
    face_ids = np.array([3, 4, 5] * 3 + [0, 1, 2] * 3, dtype=np.int64)
    ptr = np.arange(0, 19, 3, dtype=np.int64)

    def place(h):
        """Target and sliver: face 3 -> 4 from 0.05 to 0.25 up the leg at distance h outside it
        (h < 0: pressed in), node 5 0.4 m left of node 4."""
        lower = 0.05 * t + h * n_leg
        upper = 0.25 * t + h * n_leg
        return np.vstack([target, lower, upper, upper - [0.4, 0.0]])

    x0 = place(0.0)
    reference = face_lengths(x0, faces)
    depth_limit = 0.5 * reference.min()         # 0.1 m, half the sliver's face on the leg
    nf_ptr, nf_ids = node_face_incidence(faces, nodes)

    def contact(x):
        force = np.zeros_like(x)
        slots = empty_shear_history(len(nodes))
        stored, dissipated = face_contact(x, faces, *elements(triangles, x.shape[0]), face_body, nodes, nf_ptr,
                                          nf_ids, reference, ptr, face_ids, KN, KS, MU, CF, depth_limit, *slots,
                                          force)
        return force, stored, dissipated, slots[0]

    for h in (1e-6, 1e-4, 1e-3, 0.01):
        x = place(h)
        # node 4 is a phantom candidate of the bottom face 0 -> 1 (in its strip, behind it,
        # shallow, one of its faces squarely facing it) but outside the target (in front of the leg)
        assert 0.0 < x[4, 0] < 1.0 and 0.0 < x[4, 1] < depth_limit
        assert facing_length(x, faces, nf_ptr, nf_ids, reference, 4, 0.0, -1.0)[0] > 0.0
        assert np.dot(x[4] - x[0], n_leg) > 0.0
        # and node 0 one of the sliver's top face 4 -> 5, outside the sliver
        assert x[5, 0] < x[0, 0] < x[4, 0] and 0.0 < x[4, 1] - x[0, 1] < depth_limit
        force, stored, dissipated, slot_face = contact(x)
        assert np.all(force == 0.0), (h, force)
        assert stored == 0.0 and dissipated == 0.0
        assert np.all(slot_face == -1)

    # control: pressed into the leg by d, the sliver touches the leg (face 2) only
    d = 1e-4
    x = place(-d)
    force, stored, dissipated, slot_face = contact(x)
    np.testing.assert_array_equal(slot_face[:, 0], [-1, -1, -1, 2, 2, -1])

    def facing_part(a, b):
        """Tributary of node 3's face a -> b (face 5) that faces the leg: its half times facing."""
        tangent = (x[b] - x[a]) / np.linalg.norm(x[b] - x[a])
        facing = -np.dot([tangent[1], -tangent[0]], n_leg)
        assert facing > 0.0
        return 0.5 * reference[5] * facing

    # node 3: all of its half of face 3 -> 4 and the facing part of its face 5 -> 3 (it rises
    # off the leg but still faces it); node 4's other face (4 -> 5) turns away
    lengths = {3: 0.1 + facing_part(5, 3), 4: 0.1}
    # per node, the gradient of the tributary length adds pairs of forces of relative size
    # d / L (the turning of the faces); they cancel in the sums below
    for i in (3, 4):
        np.testing.assert_allclose(force[i], 0.5 * KN * d * lengths[i] * n_leg, rtol=1e-3, atol=1e-9 * KN * d)
    np.testing.assert_allclose(force[3:].sum(axis=0), 0.5 * KN * d * (lengths[3] + lengths[4]) * n_leg, rtol=1e-9)
    np.testing.assert_allclose(force.sum(axis=0), 0.0, atol=1e-9 * KN * d)
    np.testing.assert_allclose(stored, 0.5 * 0.5 * KN * d * d * (lengths[3] + lengths[4]), rtol=1e-9)
    assert dissipated == 0.0


def minus_energy_gradient(energy, x0, h=1e-9):
    """-dU/dx [N/m] by central differences of ``energy(x)`` [J/m] at every coordinate of x0."""
    numeric = np.zeros_like(x0)
    for i in range(x0.shape[0]):
        for d in range(2):
            xp = x0.copy()
            xm = x0.copy()
            xp[i, d] += h
            xm[i, d] -= h
            numeric[i, d] = -(energy(xp) - energy(xm)) / (2 * h)
    return numeric


@pytest.mark.parametrize("shear", [False, True])
@pytest.mark.parametrize("kind, seed", [("crossed", 0), ("crossed", 1), ("right", 2)])
def test_contact_forces_are_the_gradient_of_the_contact_energy(kind, seed, shear):
    """Reference: nearest.py ``face_contact``, the forces are -dU/dx of the stored energy U it
    reports, checked by central differences on a shattered patch: every element its own body,
    grown by 0.2% about its centroid so that neighbours overlap by ~0.1 mm, and nodes jittered
    by 30 um. Every kind of contact occurs (flat faces, corners poking into faces, nodes in
    corners of the target where the tributary length is averaged over the near faces, reflex
    vertices). With ``shear`` the shear springs are stretched (anchors moved by ~2e-6 of a
    face, below the cap: sticking springs are conservative too). A force that is not the
    gradient of U creates or destroys energy as fragments move (the brittle indentation gained
    hundreds of joules that way)."""
    mesh = layer_mesh(0.4, 0.4, 0.1, kind)
    x0, tri, faces, face_element = shattered(mesh.nodes, mesh.triangles, expand=2e-3)
    rng = np.random.default_rng(seed)
    x0 = x0 + rng.normal(scale=3e-5, size=x0.shape)
    n = x0.shape[0]
    nodes = np.arange(n, dtype=np.int64)
    reference = face_lengths(x0, faces)
    nf_ptr, nf_ids = node_face_incidence(faces, nodes)
    ptr, ids = brute_force_candidates(x0, faces, face_element, tri, nodes, 0.08)
    ks, mu = (KS, MU) if shear else (0.0, 0.0)
    history = empty_shear_history(n)
    face_contact(x0, faces, *elements(tri, n), face_element, nodes, nf_ptr, nf_ids, reference, ptr, ids, KN, ks,
                 mu, 0.0, 0.025, *history, np.zeros_like(x0))
    if shear:
        touching = history[0] >= 0
        assert touching.sum() > 0.8 * n
        history[1][:, :, 0] += np.where(touching, rng.normal(scale=2e-6, size=touching.shape), 0.0)

    def contact(x):
        force = np.zeros_like(x)
        slots = (history[0].copy(), history[1].copy())
        stored, dissipated = face_contact(x, faces, *elements(tri, n), face_element, nodes, nf_ptr, nf_ids,
                                          reference, ptr, ids, KN, ks, mu, 0.0, 0.025, *slots, force)
        assert dissipated < 1e-12 * stored  # the springs stick (but a few at a depth of nanometres)
        return stored, force

    stored, force = contact(x0)
    assert stored > 10.0 and np.count_nonzero(np.abs(force).sum(axis=1)) > 0.8 * n
    numeric = minus_energy_gradient(lambda x: contact(x)[0], x0)
    scale = np.abs(force).max()
    # central differences of U ~ 100 J at h = 1e-9 m resolve the force to ~1e-7 of its scale
    np.testing.assert_allclose(force, numeric, atol=1e-6 * scale)


def test_indenter_forces_are_the_gradient_of_its_contact_energy():
    """Reference: indenter.py ``indenter_contact``: frictionless, the forces on the layer are
    -dU/dx of the stored energy U it reports, by central differences. A shattered patch (every
    element its own body, nodes jittered by 30 um) is pressed 0.2 mm into a rigid rectangle
    whose corner sits over the patch, so that nodes touch its bottom and its side and some lie
    where the nearest side switches (the blended tributary length acts there)."""
    from fragdem.contact.indenter import indenter_contact

    mesh = layer_mesh(0.4, 0.4, 0.1, "crossed")
    x0, tri, faces, face_element = shattered(mesh.nodes, mesh.triangles)
    rng = np.random.default_rng(3)
    x0 = x0 + rng.normal(scale=3e-5, size=x0.shape)
    n = x0.shape[0]
    nodes = np.arange(n, dtype=np.int64)
    reference = face_lengths(x0, faces)
    nf_ptr, nf_ids = node_face_incidence(faces, nodes)
    # indenter over the right half, its bottom and its left side 0.2 mm into the patch, so the
    # nodes on the top surface at x = 0.2 m lie as deep behind both
    box = np.array([0.2 - 2e-4, 1.0, 0.4 - 2e-4, 0.9])

    def contact(x):
        force = np.zeros_like(x)
        history = np.zeros((n, 3))
        history[:, 1] = -1.0
        _, fy, stored, _ = indenter_contact(x, nodes, ranges(nf_ptr), nf_ids, faces, reference, box, KN, 0.0, 0.0, 0.0,
                                            history, force)
        return stored, force, fy

    stored, force, fy = contact(x0)
    assert stored > 1.0 and np.count_nonzero(np.abs(force).sum(axis=1)) > 8
    numeric = minus_energy_gradient(lambda x: contact(x)[0], x0)
    np.testing.assert_allclose(force, numeric, atol=1e-6 * np.abs(force).max())
    # the indenter's reaction is minus the sum of the forces on the layer
    assert fy == pytest.approx(force[:, 1].sum(), rel=1e-12)


@pytest.mark.parametrize("apex_y", [1.2, 0.8])
def test_contact_energy_is_continuous_round_a_vertex_of_the_target(apex_y):
    """Reference: nearest.py docstring (the distance to a boundary is continuous, and so is the
    averaged tributary length): a node pressed 1 mm into a target just below a vertex of its
    surface is moved across the vertex. The vertex is convex and obtuse (apex_y = 1.2) or
    reflex (0.8: there the nearest point is the vertex itself over a wedge). Along the path
    the contact energy U has no jump (the largest change between samples 10 um apart stays
    within a few times the smooth part's), and near the vertex the forces are -dU/dx by
    central differences. (The face-by-face formulation used before jumped there by ~10% as
    the contact switched faces.)"""
    target = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, apex_y], [0.0, 1.0]])
    triangles = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4], [5, 6, 7]], dtype=np.int64)
    faces = np.array([[0, 1], [1, 2], [2, 3], [3, 4], [4, 0], [5, 6], [6, 7], [7, 5]], dtype=np.int64)
    face_body = np.array([0] * 5 + [1] * 3, dtype=np.int64)
    nodes = np.array([5], dtype=np.int64)           # the probe's tip against the target's faces
    ids = np.arange(5, dtype=np.int64)
    ptr = np.array([0, 5], dtype=np.int64)
    depth = 1e-3

    def place(s):
        """The probe's lowest node 1 mm below the vertex, shifted by s along the surface."""
        tip = np.array([1.0 + s, apex_y - depth])
        return np.vstack([target, tip, tip + [0.04, 0.1], tip + [-0.04, 0.1]])

    x0 = place(0.0)
    reference = face_lengths(x0, faces)
    nf_ptr, nf_ids = node_face_incidence(faces, np.arange(8, dtype=np.int64))
    nf_ptr = nf_ptr[5:7]                            # the tip's row (CSR offsets stay valid)

    def contact(x):
        force = np.zeros_like(x)
        stored, _ = face_contact(x, faces, *elements(triangles, 8), face_body, nodes, nf_ptr, nf_ids, reference,
                                 ptr, ids, KN, 0.0, 0.0, 0.0, 0.02, *empty_shear_history(1), force)
        return stored, force

    shifts = np.linspace(-0.003, 0.003, 601)
    energies = np.array([contact(place(s))[0] for s in shifts])
    assert energies.min() > 0.0
    jumps = np.abs(np.diff(energies))
    smooth = np.median(jumps)
    assert jumps.max() < 10.0 * smooth + 1e-9 * energies.max(), (jumps.max(), smooth)
    # inside the bands beyond the two faces' ends at the vertex (overshoot up to 1e-3 L)
    band = 1e-3 * np.linalg.norm(target[3] - target[2])
    for s in (0.3 * band, 0.7 * band, -0.3 * band, -0.7 * band):
        x = place(s + (0.0 if apex_y > 1.0 else 0.0))
        stored, force = contact(x)
        numeric = minus_energy_gradient(lambda y: contact(y)[0], x, h=1e-10)
        np.testing.assert_allclose(force, numeric, atol=1e-5 * np.abs(force).max())


def test_rows_near_takes_every_row_within_the_radius_and_none_beyond_the_cell_reach():
    """Reference: ``fragdem.contact.faces.rows_near`` docstring, against brute force: exactly
    the points within the radius of a center are taken, their ids returned (ids in any order
    of the points)."""
    from fragdem.contact.faces import rows_near

    rng = np.random.default_rng(7)
    x = rng.uniform(-3.0, 5.0, size=(4000, 2))
    ids = rng.permutation(4000).astype(np.int64)          # point k is row ids[k]
    for n_centers, radius in ((1, 0.3), (5, 0.2), (40, 0.05), (3, 2.0)):
        centers = rng.uniform(-1.0, 3.0, size=(n_centers, 2))
        distance = np.linalg.norm(x[:, None, :] - centers[None, :, :], axis=2).min(axis=1)
        taken = rows_near(x, ids, centers, radius)
        assert np.all(np.diff(taken) > 0)
        np.testing.assert_array_equal(taken, np.sort(ids[distance <= radius]))
    assert rows_near(x, ids, np.zeros((0, 2)), 0.1).size == 0


def test_a_subset_of_rows_gets_the_contacts_of_the_full_call():
    """Reference: ``fragdem.contact.nearest.face_contact`` docstring (row ranges): the narrow
    phase on a subset of the boundary rows (their ranges into the whole lists) gives those
    rows the energy and the new shear histories of the full call (its rows are independent).
    Overlapping pieces, after a first step that sets the histories, rows dealt at random into
    three subsets."""
    args = pieces_patch()
    x, faces, _, _, _, face_body, nodes, nf_ptr, nf_ids, lengths, ptr, _ = args[:12]
    interface = args[12:]
    plan = plan_of(*args)
    lanes = contact_lanes(x.shape[0], 1)
    quantum = quantum_of(*args)

    def call(rows, slot_face, slot_spring):
        """The rows' energy, with every face and node and with only those the rows use (as
        ``ContactLists.energy`` lists them): the same to the bit."""
        face_range, candidate_range = ranges(nf_ptr)[rows], ranges(ptr)[rows]
        args = (x, faces, face_body, nodes[rows], face_range, nf_ids, lengths, candidate_range, *plan, *interface)
        used = np.unique(np.concatenate([nf_ids[np.concatenate([np.arange(a, b) for a, b in face_range] + [[]]).astype(int)],
                                         plan[0][np.concatenate([np.arange(a, b) for a, b in candidate_range]
                                                                + [[]]).astype(int)],
                                         slot_face[slot_face >= 0]]))
        touched = np.unique(np.concatenate([nodes[rows], faces[used].ravel()]))
        local_face, local_spring = slot_face.copy(), slot_spring.copy()
        force, local_force = np.zeros_like(x), np.zeros_like(x)
        whole = face_contact_lanes(*args, slot_face, slot_spring, force, lanes, quantum, EVERY, EVERY)[0]
        local = face_contact_lanes(*args, local_face, local_spring, local_force, lanes, quantum, used, touched)[0]
        assert local == whole
        np.testing.assert_array_equal(local_force, force)
        np.testing.assert_array_equal(local_face, slot_face)
        return whole

    every = np.arange(nodes.size, dtype=np.int64)
    slot_face, slot_spring = empty_shear_history(nodes.size)
    call(every, slot_face, slot_spring)
    full_face, full_spring = slot_face.copy(), slot_spring.copy()
    total = call(every, full_face, full_spring)
    deal = np.random.default_rng(3).integers(0, 3, nodes.size)
    parts = 0.0
    for subset in range(3):
        rows = np.flatnonzero(deal == subset).astype(np.int64)
        part_face, part_spring = slot_face[rows].copy(), slot_spring[rows].copy()
        parts += call(rows, part_face, part_spring)
        np.testing.assert_array_equal(part_face, full_face[rows])
        np.testing.assert_array_equal(part_spring, full_spring[rows])
    assert (full_face[:, 0] >= 0).sum() > 0.3 * nodes.size
    assert parts == pytest.approx(total, rel=1e-13, abs=0.0)
