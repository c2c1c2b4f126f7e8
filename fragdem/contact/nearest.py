"""Narrow phase of contact between bodies: node to nearest boundary point (paper eqs 12-14).

Every boundary node i is tested against its candidate faces (from ``fragdem.contact.grid``),
grouped by the body (fragment) each face bounds. For a body B that node i has entered
(i lies inside an element of B), the penetration is the distance to B's boundary,

    p = min_f |c_f - x_i|,   c_f the point of face f = (a, b) nearest to x_i
                             (c_f = (1 - xi) x_a + xi x_b, xi the projection clipped to [0, 1])

over B's faces near i (not the node's own), and the contact normal n = (c - x_i) / p points
from the node to its nearest boundary point, the way out of B: the face's outward normal in
its span, the direction to the vertex beyond it. The distance to a boundary is continuous
everywhere, so this needs no case for face ends, corners or reflex vertices; it only kinks
where the nearest face switches (the bisector of a corner), and the energy below is
continuous there too.

Energy of the contact (one pass of the two-pass scheme, hence half stiffnesses):

    U = (k_n / 2) (p^2 / 2) l + (k_s / 2) (s^2 / 2) l

    l   = sum_f w_f l_f / sum_f w_f                     tributary length [m]
    l_f = sum_g (L_g / 2) max(0, -n_g . N_f)            the node's faces g facing B's face f
    w_f = S(2 p / p_f - 1)                              S the smoothstep, 1 for the nearest
                                                        face, 0 for faces twice as far

over B's faces f near the node, p_f the distance to f's nearest point and N_f its outward
normal (the face's own, not the direction to its nearest point: along a straight run of
faces the next face's end vertex lies within 2 p of a node above it, and the direction to
it, tilted, lowered l and pushed sideways on flat faces pressed together).

L_g are the reference lengths of the node's own faces g and n_g their current outward
normals, so two flat faces pressed together count fully (l = L per interior node), the leg
of a corner that turns away from B counts nothing, and a crack face running into the body
from a split node (perpendicular to the surface) counts nothing: the copies of a pressed
node that splits share the parent's length. l_f is taken against each near face's own
normal and averaged with weights that vanish before a face stops being near, so l, unlike
the nearest face's normal, does not jump where the nearest face switches.

The shear spring (eq 13 summed over a sticking period) joins the node to an anchor on the
nearest face, kept as the parameter xi_0 along it: s = (x_i - x_a) . t - xi_0 L, t the
face's tangent and L its length, capped at |k_s s| <= c_f / 2 + mu_f k_n p / 2 (on slip the
anchor follows the node). Slots: slot_face (B, S) and slot_spring (B, S, 2) hold the face,
the anchor and the stretch after the step of each of the node's contacts (one per body, up
to S bodies: a node where fragments meet feels each of them). When the nearest face of a
body switches, the stretch is carried over to the new face (``carried_anchor``), so the
spring keeps its energy; a contact with a body not touched in the last step starts
unstretched. A separated node has its slots cleared (separation resets history; the spring
has no energy left there, its cap mu_f k_n p / 2 having gone to zero with the depth). Face
ids change when the face list is rebuilt: translate the slots with
``fragdem.contact.carry.carry_histories``.

Forces are the exact gradient of U in every position (node, B's face ends, the node's own
faces' ends), so while sticking the contact conserves energy. Slip dissipates the work of
the spring force over the step, as the central-difference update counts it (the trapezoid
rule), less the change of the spring's energy: (k_s / 2)(s_last + s_new)(s_pred - s_new) l
with s_last the stretch after the last step, s_pred before slip and s_new after it.

Why half stiffness: both bodies' boundary nodes are tested, so two flat faces pressed
together are held by two springs in parallel, each of (k_n / 2) l per node: the interface
closes by sigma_n / k_n, as eq 14 requires, and slides at |tau| = c_f + mu_f sigma_n.

Why ``depth_limit`` (the caller passes a quarter of the smallest face length): a genuine
penetration stays a small fraction of an element (sigma_n / k_n, e.g. 10 MPa / 1e10 Pa/m =
1 mm against 50 mm elements); a node deeper than that is a false pairing (with a far part
of the body, after a node was pushed through a sliver), and pushing it "out" would tear the
body apart. The candidate cutoff must be at least 2 depth_limit + skin (faces up to twice
the depth carry weight).

The node has entered B if it lies inside one of B's elements at the ends of B's faces near
it (within 2 depth_limit; not only the nearest face's: where B's own crack faces meet, split
copies of a vertex lie side by side, and a node 1 mm inside an element at one copy was
nearest to the other copy, whose elements do not hold it: it went in unresisted and met the
full depth at once, +125 J, when the nearest copy changed). The elements to test are laid
out once per candidate build (``fragdem.contact.plan``): per body, the distinct elements at
the ends of its candidate faces (less those beyond the Verlet skin, which cannot hold the
node before the next build) with a mask of the candidates they belong to, tested in one
flat loop against the candidates near the node this step.

Remaining discontinuities of U: a node reaching depth_limit; more bodies entered at once
than slots (the deepest is dropped); a node inside B but in no element at the ends of B's
faces near it (only for penetrations near an element's size); and topology changes
(a crack inserted beside a pressed node; the solver books the change as insertion energy).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from fragdem.kernels.options import JIT_FLAGS, PARALLEL_JIT_FLAGS
from fragdem.kernels.enumerations import N_GEO
from fragdem.contact.nearest_rows import contact_rows
from fragdem.contact.nearest_terms import face_geometry, face_geometry_of


@njit(inline="always", **JIT_FLAGS)
def _add_lanes(lane_force, n_lanes, node, quantum, contact_force):
    """Add node's fixed-point sums over the lanes to contact_force, in newtons per metre."""
    sum_x = lane_force[0, node, 0]
    sum_y = lane_force[0, node, 1]
    for lane in range(1, n_lanes):
        sum_x += lane_force[lane, node, 0]
        sum_y += lane_force[lane, node, 1]
    contact_force[node, 0] += sum_x * quantum
    contact_force[node, 1] += sum_y * quantum


@njit(**PARALLEL_JIT_FLAGS)
def face_contact(x, faces, face_body, boundary_nodes, node_face_range, node_face_ids, face_length, candidate_range,
                 face_ids, group_end, group_start, group_stop, entry_corner, entry_mask, normal_stiffness, shear_stiffness,
                 friction, adhesion, depth_limit, slot_face, slot_spring, contact_force, lane_force, quantum,
                 faces_used, nodes_used):
    """Contact forces between bodies, one node-to-boundary pass per boundary node.

    x: (n, 2) float64 positions [m] at t_n (the springs are position-based: no velocities);
    faces: (F, 2) int64 node ids a -> b (body on the left); face_body (F,) int64 the body each
    face bounds; boundary_nodes (B,) int64; node_face_range (B, 2), node_face_ids int64: row k's
    faces are node_face_ids[node_face_range[k, 0]:node_face_range[k, 1]] (ranges, not CSR
    offsets, so one row's list can be replaced without moving the others);
    face_length (F,) float64 reference lengths [m];
    candidate_range (B, 2) int64 each row's candidates in face_ids (``build_candidates``, cutoff >= 2
        depth_limit + skin), then their entered-body plan (``fragdem.contact.plan.build_entry_plan``,
        built with them: it holds the elements' corners, so it is rebuilt whenever the
        triangles change): face_ids (the candidates grouped by body), group_end, group_start,
        group_stop, entry_corner, entry_mask
    normal_stiffness k_n, shear_stiffness k_s [Pa/m], friction mu_f [-], adhesion c_f [Pa]: the
        interface values; each pass uses half of k_n, k_s and c_f
    depth_limit [m]
    slot_face (B, S) int64, slot_spring (B, S, 2) float64: in/out shear history, per slot the
        face and (anchor xi_0, stretch after the step [m]) of the spring
    contact_force (n, 2) float64, ACCUMULATED (+=); the caller zeroes it once per step.
    lane_force (T, n, 2) int64 scratch (``contact_lanes``): one fixed-point force sum per lane;
    quantum [N/m] the fixed-point unit (``fragdem.contact.nearest_terms.force_quantum``).
    faces_used, nodes_used (int64): empty for a call over every row (the step); for a call
        over some rows (the energy of the rows near a crack insertion), the faces those rows
        read (their own faces, candidates and the faces of their shear history) and the nodes
        they can push (their nodes and those faces' ends): only those faces' table rows are
        filled and only those nodes' sums zeroed and added, so the call costs what the rows do.

    Returns (stored_energy [J/m], dissipated [J/m]) after this step.

    The faces' spans, lengths and normals at x are tabled once per call (``face_geometry``);
    the candidate lists never hold a node's own faces (``build_candidates``), so the distance
    loop does not test for them.

    The boundary nodes' contacts are worked out in parallel, T lanes (one per thread) of
    interleaved ROWS_PER_TASK-row tasks (``fragdem.contact.nearest_rows``). Reactions scatter to nodes that several contacts
    share, so each lane adds its force contributions into its own sums, in whole quanta; the
    lanes' integer sums are then added node by node. Integer addition does not depend on its
    order, so the forces are the same to the bit for any T and thread count (``fragdem.contact.nearest_terms.force_quantum``);
    the energies are added row by row in row order. A contribution that is not finite or
    beyond QUANTA_LIMIT quanta (``nearest_terms``) (a blow-up: contacts are capped at depth_limit) is left out and
    the force on the node whose contact made it set to NaN, so the run's finiteness check
    stops it.
    """
    if lane_force.shape[0] < 1 or lane_force.shape[1] != contact_force.shape[0]:
        raise ValueError("face_contact: lane_force must be (T >= 1, n, 2) for n = contact_force.shape[0]")
    kn = 0.5 * normal_stiffness
    ks = 0.5 * shear_stiffness
    cf = 0.5 * adhesion
    n_rows = boundary_nodes.shape[0]
    if n_rows == 0:
        return 0.0, 0.0
    n_slots = slot_face.shape[1]
    limit_sq = depth_limit * depth_limit
    most = 0                        # the longest row's candidates and own faces (scratch sizes)
    most_own = 0
    for k in range(n_rows):
        most = max(most, candidate_range[k, 1] - candidate_range[k, 0])
        most_own = max(most_own, node_face_range[k, 1] - node_face_range[k, 0])
    most = np.int64(most)
    most_own = np.int64(most_own)
    row_contacts = np.zeros(n_rows, np.int64)
    row_bad = np.zeros(n_rows, np.int64)
    contact_stored = np.zeros((n_rows, n_slots))
    contact_dissipated = np.zeros((n_rows, n_slots))
    per_quantum = 1.0 / quantum
    n_lanes = np.int64(lane_force.shape[0])
    geo = np.empty((faces.shape[0], N_GEO))
    every = faces_used.shape[0] == 0
    if every:
        face_geometry(x, faces, geo)
        for lane in prange(n_lanes):
            lane_force[lane, :, :] = 0
    else:
        face_geometry_of(x, faces, faces_used, geo)
        for lane in range(n_lanes):
            for q in range(nodes_used.shape[0]):
                lane_force[lane, nodes_used[q], 0] = 0
                lane_force[lane, nodes_used[q], 1] = 0
    for lane in prange(n_lanes):
        contact_rows(np.int64(lane), n_lanes, x, geo, faces, face_body, boundary_nodes, node_face_range,
                      node_face_ids, face_length, candidate_range, face_ids, group_end, group_start, group_stop, entry_corner, entry_mask,
                      kn, ks,
                      cf, friction, limit_sq, most, most_own, slot_face, slot_spring, lane_force[lane], per_quantum,
                      row_contacts, row_bad, contact_stored, contact_dissipated)
    if every:
        for node in prange(contact_force.shape[0]):
            _add_lanes(lane_force, n_lanes, node, quantum, contact_force)
    else:
        for q in range(nodes_used.shape[0]):
            _add_lanes(lane_force, n_lanes, nodes_used[q], quantum, contact_force)
    stored = 0.0
    dissipated = 0.0
    for k in range(n_rows):
        if row_bad[k] > 0:
            contact_force[boundary_nodes[k], 0] = np.nan
            contact_force[boundary_nodes[k], 1] = np.nan
        for c in range(row_contacts[k]):
            if contact_dissipated[k, c] != 0.0:
                dissipated += contact_dissipated[k, c]
            stored += contact_stored[k, c]
    return stored, dissipated


def contact_lanes(n_nodes: int, threads: int) -> np.ndarray:
    """Scratch fixed-point force sums of ``face_contact`` for ``threads`` lanes and n_nodes
    nodes: (threads, n_nodes, 2) int64 (no initial values needed; the kernel zeroes them).
    Keeping them between steps saves mapping fresh pages on every call."""
    return np.empty((max(1, int(threads)), int(n_nodes), 2), np.int64)
