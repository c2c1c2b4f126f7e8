"""Penalty contact of layer boundary nodes with a rigid rectangular indenter (paper eqs 12-14).

A boundary node inside the indenter rectangle is pushed out through the nearest side.
With penetration p >= 0 and the node's tributary length l (unit thickness):

    sigma_n = k_n p                       normal traction [Pa], zero in separation (eq 14)
    tau     = tau_old - k_s ds            incremental shear, ds = tangential slip this step
    |tau|  <= c_f + mu_f sigma_n          Coulomb-adhesion cap (eq 13)
    force on the node = l (sigma_n n + tau t)

The indenter has no distributed nodes, so this single node-to-edge pass uses the full k_n:
a flat face pressed on the indenter closes by sigma_n / k_n. The shear history is one slot
per node (a rigid indenter is the only partner) and is reset when the node separates.
"""

import numpy as np
from numba import njit

from fragdem.contact.pairs import facing_length
from fragdem.kernels.options import JIT_FLAGS


@njit(**JIT_FLAGS)
def indenter_contact(x, v, contact_nodes, node_face_ptr, node_face_ids, faces, face_length, box,
                     indenter_vx, indenter_vy,
                     normal_stiffness, shear_stiffness, friction, adhesion, dt,
                     shear_traction, contact_force):
    """Contact forces of the rigid indenter on the candidate boundary nodes.

    x, v: (n, 2) float64 positions [m] at t_n and velocities [m/s] at t_n - dt/2
    contact_nodes: (k,) int64 candidate (boundary) node ids; node_face_ptr (k + 1,),
    node_face_ids: int64 CSR of each node's boundary faces; faces (F, 2) int64; face_length
    (F,) float64 reference lengths [m]: a node's tributary length is the part of its faces
    that faces the indenter side it touches (fragdem.contact.pairs.facing_length)
    box: (4,) float64 indenter rectangle (xmin, xmax, ymin, ymax) at t_n [m]
    indenter_vx, indenter_vy: indenter velocity [m/s]
    shear_traction: (k,) float64 in/out shear traction history tau [Pa]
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
    for k in range(contact_nodes.shape[0]):
        i = contact_nodes[k]
        px = x[i, 0]
        py = x[i, 1]
        if not (xmin < px < xmax and ymin < py < ymax):
            shear_traction[k] = 0.0
            continue
        # nearest side gives the outward normal n and penetration p
        p = py - ymin
        nx, ny = 0.0, -1.0
        if ymax - py < p:
            p = ymax - py
            nx, ny = 0.0, 1.0
        if px - xmin < p:
            p = px - xmin
            nx, ny = -1.0, 0.0
        if xmax - px < p:
            p = xmax - px
            nx, ny = 1.0, 0.0
        tx, ty = -ny, nx
        # the node's faces seen from the indenter side: their outward normals oppose n
        length = facing_length(x, faces, node_face_ptr, node_face_ids, face_length, k, nx, ny)
        sigma_n = normal_stiffness * p
        slip = ((v[i, 0] - indenter_vx) * tx + (v[i, 1] - indenter_vy) * ty) * dt
        tau_old = shear_traction[k]
        tau = tau_old - shear_stiffness * slip
        cap = adhesion + friction * sigma_n
        if abs(tau) > cap:
            tau_new = cap if tau > 0.0 else -cap
            # plastic part of the slip dissipates |tau| |ds_p|
            elastic_slip = (tau_old - tau_new) / shear_stiffness if shear_stiffness > 0.0 else 0.0
            dissipated += cap * abs(slip - elastic_slip) * length
            tau = tau_new
        shear_traction[k] = tau
        fx = length * (sigma_n * nx + tau * tx)
        fy = length * (sigma_n * ny + tau * ty)
        contact_force[i, 0] += fx
        contact_force[i, 1] += fy
        fx_total += fx
        fy_total += fy
        stored += 0.5 * length * sigma_n * p
        if shear_stiffness > 0.0:
            stored += 0.5 * length * tau * tau / shear_stiffness
    return fx_total, fy_total, stored, dissipated
