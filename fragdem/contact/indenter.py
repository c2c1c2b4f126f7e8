"""Penalty contact of layer boundary nodes with a rigid rectangular indenter (paper eqs 12-14).

A boundary node inside the indenter rectangle is pushed out through the nearest side.
With penetration p >= 0 and the node's tributary length l (unit thickness):

    sigma_n = k_n p                       normal traction [Pa], zero in separation (eq 14)
    tau     = -k_s (u - u_0)              shear spring to the stick point u_0 (eq 13 summed
                                          over a sticking period), u along the side
    |tau|  <= c_f + mu_f sigma_n          Coulomb-adhesion cap (eq 13)
    force on the node = l (sigma_n n + tau t)

The indenter has no distributed nodes, so this single node-to-edge pass uses the full k_n:
a flat face pressed on the indenter closes by sigma_n / k_n. The tributary length is the
one of body-to-body contact (``fragdem.contact.pairs.contact_length``, over the node's
outer-surface faces), blended between the two nearest sides near a corner of the indenter
as there, and the forces are the exact gradient of the stored normal energy: a node that
had slipped into the indenter beside its corner, where its faces did not face the side it
was pushed through, otherwise met the bottom face at full depth when the nearest side
switched (+67 J in one step in the brittle indentation). The shear history is one slot per
node (a rigid indenter is the only partner): (stick point u_0 along the side, in the
indenter's frame; side), reset when the node separates; when it is pushed out through another side (round a corner)
its stretch carries over to that side, so the spring keeps its energy (a reset discarded
it, and the crushed zone under the indenter lost energy from the balance that way). Being position-based, the shear spring conserves energy
exactly while sticking, and its slip dissipation is the work the capped force does (an
increment by the lagged velocity, used before, drifted).
"""

import numpy as np
from numba import njit

from fragdem.contact.pairs import BLEND_FROM, blend_tributary, capped_spring, contact_length, contact_length_gradient
from fragdem.kernels.options import JIT_FLAGS


@njit(**JIT_FLAGS)
def indenter_contact(x, contact_nodes, node_face_ptr, node_face_ids, faces, face_length, box,
                     normal_stiffness, shear_stiffness, friction, adhesion, shear_traction, contact_force):
    """Contact forces of the rigid indenter on the candidate boundary nodes.

    x: (n, 2) float64 positions [m] at t_n
    contact_nodes: (k,) int64 candidate (boundary) node ids; node_face_ptr (k + 1,),
    node_face_ids: int64 CSR of each node's boundary faces; faces (F, 2) int64; face_length
    (F,) float64 reference lengths [m] (zero for crack faces: only the outer surface counts
    in a node's tributary length, fragdem.contact.pairs.contact_length)
    box: (4,) float64 indenter rectangle (xmin, xmax, ymin, ymax) at t_n [m]
    shear_traction: (k, 3) float64 in/out shear history: stick point u_0 [m] along the side
        (in the indenter's frame), the side (0 bottom, 1 top, 2 left, 3 right; -1 none) and the
        spring's stretch after the step [m] (for the slip dissipation, as in body contact)
    contact_force: (n, 2) float64, ACCUMULATED (+=) at the touching nodes [N/m]; the caller
        zeroes it once per step
    Returns (fx, fy, stored_energy, friction_dissipation): total force of the indenter on the
    layer [N/m], elastic energy stored in the contact springs [J/m] and the frictional
    dissipation of this step [J/m].
    """
    fx_total = 0.0
    fy_total = 0.0
    stored = 0.0
    dissipated = 0.0
    xmin, xmax, ymin, ymax = box[0], box[1], box[2], box[3]
    depth = np.empty(4)
    side_nx = np.array([0.0, 0.0, -1.0, 1.0])      # bottom, top, left, right: outward normals
    side_ny = np.array([-1.0, 1.0, 0.0, 0.0])
    for k in range(contact_nodes.shape[0]):
        i = contact_nodes[k]
        px = x[i, 0]
        py = x[i, 1]
        if not (xmin < px < xmax and ymin < py < ymax):
            shear_traction[k, 0] = 0.0
            shear_traction[k, 1] = -1.0
            shear_traction[k, 2] = 0.0
            continue
        depth[0] = py - ymin
        depth[1] = ymax - py
        depth[2] = px - xmin
        depth[3] = xmax - px
        # the nearest side (ties to the lower index) and the runner-up
        first = 0
        for q in range(1, 4):
            if depth[q] < depth[first]:
                first = q
        second = 1 if first == 0 else 0
        for q in range(4):
            if q != first and depth[q] < depth[second]:
                second = q
        p = depth[first]
        p2 = depth[second]
        nx = side_nx[first]
        ny = side_ny[first]
        tx, ty = -ny, nx
        length, energy_length = contact_length(x, faces, node_face_ptr, node_face_ids, face_length, k, i, p, nx, ny)
        w2 = 0.0
        blend_force = 0.0
        if p2 > 0.0 and p > BLEND_FROM * p2:
            # near a corner: blend with the other side as body-to-body contact does at a vertex
            length2, energy_length2 = contact_length(x, faces, node_face_ptr, node_face_ids, face_length, k, i, p,
                                                     side_nx[second], side_ny[second])
            length, energy_length, _, w2, blend_force, _, _ = blend_tributary(
                p, p2, length, energy_length, length2, energy_length2, normal_stiffness, 1.0, 1.0)
        sigma_n = normal_stiffness * p
        # shear spring from the node to its stick point (anchor) on the side, as a coordinate
        # along the side's tangent in the indenter's frame (it moves vertically only)
        along = px * tx + (py - ymin) * ty
        last = int(shear_traction[k, 1])
        if last != first:
            if last >= 0:
                # pushed out through another side now (round a corner of the indenter): the
                # stretch on the last side, at the current position, carries over, so the spring
                # keeps its energy (the sides' tangents (-n_y, n_x) run the same way round)
                along_last = px * -side_ny[last] + (py - ymin) * side_nx[last]
                shear_traction[k, 0] = along - (along_last - shear_traction[k, 0])
            else:
                shear_traction[k, 0] = along        # a new contact starts unstretched
                shear_traction[k, 2] = 0.0
            shear_traction[k, 1] = first
        tau = 0.0
        if shear_stiffness > 0.0:
            stretch = along - shear_traction[k, 0]
            tau, new_stretch, slipping = capped_spring(stretch, shear_stiffness, adhesion + friction * sigma_n)
            if slipping:
                # trapezoid-rule work less the change of the spring's energy (fragdem.contact.nearest)
                dissipated += 0.5 * shear_stiffness * (shear_traction[k, 2] + new_stretch) * (stretch - new_stretch) * length
                shear_traction[k, 0] = along - new_stretch
            shear_traction[k, 2] = new_stretch
        # normal force k l p n with -(U_2 - U_1) dw2/dx near a corner (dp/dx = -n for a side)
        fx = length * (sigma_n * nx + tau * tx) + blend_force * (nx - side_nx[second] * p / p2)
        fy = length * (sigma_n * ny + tau * ty) + blend_force * (ny - side_ny[second] * p / p2)
        contact_force[i, 0] += fx
        contact_force[i, 1] += fy
        fx_total += fx
        fy_total += fy
        # the tributary length's own dependence on the node's faces (pairs of forces on the
        # layer, which cancel in the indenter's reaction)
        contact_length_gradient(x, faces, node_face_ptr, node_face_ids, face_length, k, i, p, nx, ny,
                                normal_stiffness * (1.0 - w2), contact_force)
        if w2 > 0.0:
            contact_length_gradient(x, faces, node_face_ptr, node_face_ids, face_length, k, i, p,
                                    side_nx[second], side_ny[second], normal_stiffness * w2, contact_force)
        stored += 0.5 * energy_length * normal_stiffness * p * p
        if shear_stiffness > 0.0:
            stored += 0.5 * length * tau * tau / shear_stiffness
    return fx_total, fy_total, stored, dissipated
