"""The per-row work of the narrow phase (``fragdem.contact.nearest`` describes the contact
law and ``face_contact``, which runs these rows in parallel lanes): for each boundary row, its
candidate faces' nearest points, the bodies it has entered, and the forces, energy and shear
history of its contacts."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fragdem.kernels.options import JIT_FLAGS
from fragdem.kernels.options import unsigned as _u
from fragdem.kernels.enumerations import GEO_AX, GEO_AY, GEO_LENGTH, GEO_NX, GEO_NY, N_OWN
from fragdem.contact.nearest_terms import (add_depth_gradient, add_facing_gradient, add_normal_gradient,
                                           carried_anchor, emit, face_ends, group_run, nearest_point, own_faces,
                                           own_facing_length)
from fragdem.contact.springs import capped_spring, smoothstep
from fragdem.contact.plan import candidate_bit, inside_entries


ROWS_PER_TASK = 128
"""Boundary nodes (rows) per task of the parallel pass: consecutive rows, which lie near one
another, so a task works on data that stays in cache. Lane j (one per thread) does tasks
j, j + T, j + 2T, ...: contacts cluster in space, and the split nodes, numbered last, all lie
where the body breaks, so equal blocks of rows per thread would load one of them."""

@njit(**JIT_FLAGS)
def contact_rows(lane, n_lanes, x, geo, faces, face_body, boundary_nodes, node_face_range, node_face_ids, face_length,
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
