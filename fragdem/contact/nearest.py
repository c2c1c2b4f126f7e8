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

import math

import numpy as np
from numba import njit, prange

from fragdem.kernels.options import JIT_FLAGS, PARALLEL_JIT_FLAGS
from fragdem.kernels.options import unsigned as _u
from fragdem.kernels.enumerations import GEO_AX, GEO_AY, GEO_LENGTH, GEO_NX, GEO_NY, N_GEO, N_OWN
from fragdem.contact.nearest_terms import (add_depth_gradient, add_facing_gradient, add_normal_gradient,
                                           carried_anchor, emit, face_ends, face_geometry, face_geometry_of, group_run,
                                           nearest_point,
                                           own_faces, own_facing_length)

from fragdem.contact.springs import capped_spring, smoothstep
from fragdem.contact.plan import candidate_bit, inside_entries


ROWS_PER_TASK = 128
"""Boundary nodes (rows) per task of the parallel pass: consecutive rows, which lie near one
another, so a task works on data that stays in cache. Lane j (one per thread) does tasks
j, j + T, j + 2T, ...: contacts cluster in space, and the split nodes, numbered last, all lie
where the body breaks, so equal blocks of rows per thread would load one of them."""

@njit(**JIT_FLAGS)
def _contact_rows(lane, n_lanes, x, geo, faces, face_body, boundary_nodes, node_face_range, node_face_ids, face_length,
                  candidate_range, face_ids, group_end, group_start, group_stop, entry_corner, entry_mask, kn, ks, cf, friction,
                  limit_sq, most, most_own,
                  slot_face, slot_spring, lane_force, per_quantum, row_contacts, row_bad, contact_stored,
                  contact_dissipated):
    """The contacts of the boundary rows in tasks lane, lane + n_lanes, ... of ROWS_PER_TASK
    rows (see ``face_contact``). Adds the force contributions to lane_force (n, 2) int64
    (zeroed by the caller where they can land) in quanta (1 / per_quantum newtons, ``emit``). Row k writes its
    contacts' number, stored energy and slip dissipation to row_contacts[k],
    contact_stored[k], contact_dissipated[k], the number of contributions left out as not
    finite or too large to row_bad[k], and its new shear history to slot_face[k],
    slot_spring[k]."""
    n_rows = boundary_nodes.shape[0]
    reach_sq = 4.0 * limit_sq              # faces up to 2 depth_limit away may carry weight
    n_slots = slot_face.shape[1]
    n_words = entry_mask.shape[1]
    sink = (lane_force, per_quantum)
    # per candidate face: squared distance to its nearest point (inf: not near), that point's
    # parameter xi and offset q = c - x_i; and, for the faces of a contact's blend, the weight,
    # its slope, the face's outward normal N and the facing length with its gradient dl/dN
    cand_d2 = np.empty(max(most, 1))
    cand_xi = np.empty(max(most, 1))
    cand_xs = np.empty(max(most, 1))
    cand_qx = np.empty(max(most, 1))
    cand_qy = np.empty(max(most, 1))
    cand_w = np.empty(max(most, 1))
    cand_dw = np.empty(max(most, 1))
    cand_l = np.empty(max(most, 1))
    cand_gx = np.empty(max(most, 1))
    cand_gy = np.empty(max(most, 1))
    cand_nx = np.empty(max(most, 1))
    cand_ny = np.empty(max(most, 1))
    # bodies near the node (by their row-local candidate group, ``group_run``), their nearest
    # candidate, and the bits of their candidates near the node (fragdem.contact.plan)
    body_group = np.empty(max(most, 1), np.int64)
    near_bits = np.empty((max(most, 1), entry_mask.shape[1]), np.uint64)
    blend = np.empty(max(most, 1), np.int64)
    body_best = np.empty(max(most, 1), np.int64)
    body_d2 = np.empty(max(most, 1))
    c_group = np.empty(n_slots, np.int64)           # the node's contacts (one per entered body)
    c_cand = np.empty(n_slots, np.int64)
    c_d2 = np.empty(n_slots)
    c_anchor = np.empty(n_slots)
    c_last = np.empty(n_slots)              # the spring's stretch after the last step
    new_anchor = np.empty(n_slots)          # the slots to write once the row is done
    new_stretch_of = np.empty(n_slots)
    own = np.empty((max(most_own, 1), N_OWN))      # the row's own faces (``own_faces``)
    own_ends = np.empty((max(most_own, 1), 2), np.int64)
    n_tasks = (n_rows + ROWS_PER_TASK - 1) // ROWS_PER_TASK
    for task in range(lane, n_tasks, n_lanes):
        first = task * ROWS_PER_TASK
        for k in range(first, min(n_rows, first + ROWS_PER_TASK)):
            bad = 0
            i = boundary_nodes[k]
            start = candidate_range[k, 0]
            stop = candidate_range[k, 1]
            n_bodies = 0
            # the bodies near the node, group by group (fragdem.contact.plan: each body's
            # candidates are contiguous): nearest candidate (ties to the lower face id) and bits
            first = start
            g = 0
            while first < stop:
                end = group_end[start + g]
                best = -1
                best_d2 = np.inf
                best_face = 0
                bits = np.uint64(0)     # word 0 of the near bits, in a register (the others are rare)
                if n_words > 1:
                    for w in range(1, n_words):
                        near_bits[n_bodies, w] = 0
                for p in range(first, end):
                    q = p - start
                    cand_d2[q] = np.inf
                    f = face_ids[p]         # never one of the node's own (``build_candidates``)
                    d2, cand_xi[q], cand_xs[q], cand_qx[q], cand_qy[q] = nearest_point(geo, x, f, i)
                    if not d2 < reach_sq:           # also refuses NaN
                        continue
                    cand_d2[q] = d2
                    # without branches: which face is nearer is a coin toss for the predictor
                    nearer = (d2 < best_d2) | ((d2 == best_d2) & (f < best_face))
                    best = q if nearer else best
                    best_d2 = d2 if nearer else best_d2
                    best_face = f if nearer else best_face
                    word, bit = candidate_bit(q)
                    if word == 0:
                        bits |= bit
                    else:
                        near_bits[n_bodies, word] |= bit
                near_bits[n_bodies, 0] = bits
                if best >= 0:
                    body_group[n_bodies] = g
                    body_best[n_bodies] = best
                    body_d2[n_bodies] = best_d2
                    n_bodies += 1
                first = end
                g += 1
            # the bodies the node has entered, the shallowest n_slots of them
            n_contacts = 0
            for j in range(n_bodies):
                d2 = body_d2[j]
                if not (0.0 < d2 < limit_sq):
                    continue
                # inside B: in one of B's elements at the ends of its faces near the node (not only
                # the nearest face's: where B's own crack faces meet, split copies of a vertex lie
                # side by side, and the nearest copy's elements need not hold the node)
                group = start + body_group[j]
                if not inside_entries(x, entry_corner, entry_mask, group_start[group], group_stop[group],
                                      near_bits[j], i):
                    continue
                if n_contacts < n_slots:
                    c = n_contacts
                    n_contacts += 1
                else:
                    c = 0
                    for m in range(1, n_slots):
                        if c_d2[m] > c_d2[c]:
                            c = m
                    if not d2 < c_d2[c]:
                        continue
                c_group[c] = body_group[j]
                c_cand[c] = body_best[j]
                c_d2[c] = d2
            n_own = 0
            if n_contacts > 0:
                n_own = own_faces(geo, faces, node_face_range, node_face_ids, face_length, k, own, own_ends)
            # anchors of all contacts are read before any slot is rewritten
            for c in range(n_contacts):
                f = face_ids[start + c_cand[c]]
                c_anchor[c], c_last[c] = carried_anchor(x, geo, faces, face_body, f, i, cand_xs[c_cand[c]], slot_face,
                                                        slot_spring, k)
            for c in range(n_contacts):
                q1 = c_cand[c]
                f1 = face_ids[start + q1]
                d2 = cand_d2[q1]
                xi1 = cand_xi[q1]
                xs1 = cand_xs[q1]
                p1 = math.sqrt(d2)
                nx = cand_qx[q1] / p1
                ny = cand_qy[q1] / p1
                # tributary length, averaged over the near faces of the body
                weight = 0.0
                length = 0.0
                n_blend = 0                     # the faces of the blend (w > 0), for the gradient below
                first, end = group_run(group_end, start, c_group[c])
                for p in range(first, end):
                    q = p - start
                    if not cand_d2[q] < 4.0 * d2:
                        continue
                    f = face_ids[p]
                    w = 1.0
                    dw = 0.0
                    if f != f1:
                        w, dw = smoothstep(2.0 * p1 / math.sqrt(cand_d2[q]) - 1.0)
                    cand_w[q] = w
                    cand_dw[q] = dw
                    if w == 0.0:
                        continue
                    cand_nx[q] = geo[_u(f), GEO_NX]
                    cand_ny[q] = geo[_u(f), GEO_NY]
                    cand_l[q], cand_gx[q], cand_gy[q] = own_facing_length(own, n_own, cand_nx[q], cand_ny[q])
                    blend[n_blend] = q
                    n_blend += 1
                    weight += w
                    length += w * cand_l[q]
                length /= weight
                # shear spring to the anchor on the nearest face
                a, b = face_ends(faces, f1)
                face_len = geo[_u(f1), GEO_LENGTH]
                tx = -geo[_u(f1), GEO_NY]          # the unit tangent (-N_y, N_x)
                ty = geo[_u(f1), GEO_NX]
                anchor = c_anchor[c]
                tau = 0.0
                stretch = 0.0
                contact_dissipated[k, c] = 0.0
                if ks > 0.0:
                    stretch = (xs1 - anchor) * face_len
                    tau, new_stretch, slipping = capped_spring(stretch, ks, cf + friction * kn * p1)
                    if slipping:
                        # the work of the spring force by the trapezoid rule, as central differences
                        # count it, less the change of its energy: (k_s / 2)(s_last + s_new) slip l.
                        # (|tau_new| slip l, booked before, lagged the cap by half a step and lost
                        # ~3% of the frictional work where the pressure on sliding contacts fell)
                        contact_dissipated[k, c] = 0.5 * ks * (c_last[c] + new_stretch) * (stretch - new_stretch) * length
                        anchor = xs1 - new_stretch / face_len
                    stretch = new_stretch
                # normal spring: -dU/dx = -k p l dp/dx
                bad = add_depth_gradient(faces, f1, i, xi1, nx, ny, kn * p1 * length, sink, bad)
                # shear spring: s = (x_i - x_a) . t - xi_0 L, -dU/dx = tau l ds/dx with ds/dx_i = t,
                # ds/dx_b = g N / L - xi_0 t, ds/dx_a = -(1 - xi_0) t - g N / L (g N the offset
                # of the node from the face's line, N = (t_y, -t_x))
                if tau != 0.0:
                    gap = (x[_u(i), 0] - geo[_u(f1), GEO_AX]) * ty - (x[_u(i), 1] - geo[_u(f1), GEO_AY]) * tx
                    c_t = tau * length
                    c_n = c_t * gap / face_len
                    bad = emit(sink, bad, i, c_t * tx, c_t * ty)
                    bad = emit(sink, bad, b, -c_t * anchor * tx + c_n * ty,
                                  -c_t * anchor * ty - c_n * tx)
                    bad = emit(sink, bad, a, -c_t * (1.0 - anchor) * tx - c_n * ty,
                                  -c_t * (1.0 - anchor) * ty + c_n * tx)
                energy_scale = 0.5 * kn * d2 + 0.5 * ks * stretch * stretch     # U = energy_scale * l
                # U's dependence on l: -energy_scale / W sum_f (w_f dl_f/dx + (l_f - l) dw_f/dx)
                for m in range(n_blend):
                    q = blend[m]
                    f = face_ids[start + q]
                    w = cand_w[q]
                    dw = cand_dw[q]
                    lf = cand_l[q]
                    gx = cand_gx[q]
                    gy = cand_gy[q]
                    fnx = cand_nx[q]
                    fny = cand_ny[q]
                    scale = energy_scale * w / weight
                    bad = add_facing_gradient(own, own_ends, n_own, fnx, fny, scale, sink, bad)
                    bad = add_normal_gradient(geo, faces, f, fnx, fny, scale * gx, scale * gy, sink, bad)
                    if dw != 0.0:
                        pf = math.sqrt(cand_d2[q])
                        xif = cand_xi[q]
                        fnx = cand_qx[q] / pf          # the direction of f's nearest point, for dp_f/dx
                        fny = cand_qy[q] / pf
                        # w_f = S(2 p1 / p_f - 1): dw = S' 2 (dp1 / p_f - p1 dp_f / p_f^2)
                        coef = energy_scale * (lf - length) / weight * dw * 2.0
                        bad = add_depth_gradient(faces, f1, i, xi1, nx, ny, coef / pf, sink, bad)
                        bad = add_depth_gradient(faces, f, i, xif, fnx, fny, -coef * p1 / (pf * pf), sink, bad)
                contact_stored[k, c] = energy_scale * length
                new_anchor[c] = anchor
                new_stretch_of[c] = stretch
            row_contacts[k] = n_contacts
            row_bad[k] = bad
            for c in range(n_slots):
                slot_face[k, c] = -1            # separation resets the shear history
                slot_spring[k, c, 0] = 0.0
                slot_spring[k, c, 1] = 0.0
            for c in range(n_contacts):
                slot_face[k, c] = face_ids[start + c_cand[c]]
                slot_spring[k, c, 0] = new_anchor[c]
                slot_spring[k, c, 1] = new_stretch_of[c]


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
    interleaved ROWS_PER_TASK-row tasks. Reactions scatter to nodes that several contacts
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
        _contact_rows(np.int64(lane), n_lanes, x, geo, faces, face_body, boundary_nodes, node_face_range,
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
