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
one of body-to-body contact (``contact_length``, over the node's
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

import math

import numpy as np
from numba import njit

from fragdem.contact.springs import capped_spring, smoothstep
from fragdem.kernels.options import JIT_FLAGS


BLEND_FROM = 0.5
"""Depth ratio (shallowest / runner-up, two faces meeting at a vertex of the target) above
which the tributary length is blended between the two faces: from none at this ratio to half
each at 1, where the shallowest face switches, along a smoothstep (``blend_ramp``)."""


# inline="always" on helpers that take arrays: a real call would incref/decref every array.
@njit(inline="always", **JIT_FLAGS)
def contact_length(x, faces, node_face_range, node_face_ids, face_length, k, i, depth, nx, ny):
    """Tributary length of boundary node k (node id i) pressed ``depth`` [m] into a surface
    of outward normal (nx, ny): returns (l, l_energy) [m] with

        l        = sum_g (L_g / 2) c_g w_g(p),      c_g = max(0, -n_g . n)   (facing)
        w_g(p)   = min(1, 2 p / r_g),               r_g = (x_j - x_i) . n    (rise of the far end j)
        l_energy = sum_g (L_g / 2) c_g Phi_g(p) / (p^2 / 2),   Phi_g(p) = int_0^p q w_g(q) dq

    over the node's faces g = (i, j), L_g their reference lengths. Why w: along face g the
    penetration falls linearly from p at i to p - r_g at j, so the part of g's half that is in
    contact is min(1, 2 p / r_g) of it (all of it if the face lies along the surface or dips
    further in, r_g <= 2 p). Hence
    - a face lying on the surface counts fully (two flat faces: l = L / 2 per face);
    - a crack face running into the body from a split node counts ~2 p / r of its half (a few
      1e-3), so when a pressed node splits its copies share the parent's length;
    - a corner poking into a face is a wedge: l grows with p, the force goes as p^2, never zero.
    The contact force is k l p along n, the gradient in p of the potential k (p^2 / 2) l_energy
    (Phi_g(p) = 2 p^3 / (3 r) for p <= r / 2, r^2 / 12 + (p^2 - r^2 / 4) / 2 above), so the
    stored energy reported is the one the force field conserves."""
    total = 0.0
    energy = 0.0
    p = depth
    for q in range(node_face_range[k, 0], node_face_range[k, 1]):
        g = node_face_ids[q]
        j = faces[g, 1] if faces[g, 0] == i else faces[g, 0]
        dx = x[faces[g, 1], 0] - x[faces[g, 0], 0]
        dy = x[faces[g, 1], 1] - x[faces[g, 0], 1]
        length = math.sqrt(dx * dx + dy * dy)
        if not length > 0.0:
            continue
        facing = -(dy * nx - dx * ny) / length
        if not facing > 0.0:
            continue
        half = 0.5 * face_length[g] * facing
        rise = (x[j, 0] - x[i, 0]) * nx + (x[j, 1] - x[i, 1]) * ny
        if rise <= 2.0 * p:
            total += half
            if rise > 0.0:
                energy += half * (rise * rise / 12.0 + 0.5 * (p * p - 0.25 * rise * rise))
            else:
                energy += half * 0.5 * p * p
        else:
            total += half * 2.0 * p / rise
            energy += half * 2.0 * p * p * p / (3.0 * rise)
    if p > 0.0:
        energy /= 0.5 * p * p
    else:
        energy = total
    return total, energy


@njit(inline="always", **JIT_FLAGS)
def blend_ramp(p1, p2):
    """(r, dr/d(p1/p2)) of the depth part of the blend weight, r = S((p1/p2 - BLEND_FROM) /
    (1 - BLEND_FROM)) / 2: none below BLEND_FROM, a half where the depths are equal."""
    step, slope = smoothstep((p1 / p2 - BLEND_FROM) / (1.0 - BLEND_FROM))
    return 0.5 * step, 0.5 * slope / (1.0 - BLEND_FROM)


@njit(inline="always", **JIT_FLAGS)
def blend_tributary(p1, p2, length1, energy_length1, length2, energy_length2, stiffness):
    """Tributary length blended between the nearest side of the indenter (depth p1) and the
    runner-up at the same corner (p2 >= p1):

        l = (1 - r) l_1 + r l_2

    with r = ``blend_ramp``(p1, p2) (a half where the depths are equal and the nearest side
    switches, none below BLEND_FROM). U = (k p1^2 / 2) ((1 - r) le_1 + r le_2). Returns (l,
    l_energy, r, blend_force): the force along p1 is k l p1, and r moving with both depths
    adds -blend_force (dp1/dx - (p1 / p2) dp2/dx)."""
    r, dr = blend_ramp(p1, p2)
    a1 = 1.0 - r
    half_k = 0.5 * stiffness * p1 * p1
    blend_force = half_k * (energy_length2 - energy_length1) * dr / p2
    return a1 * length1 + r * length2, a1 * energy_length1 + r * energy_length2, r, blend_force


@njit(inline="always", **JIT_FLAGS)
def contact_length_gradient(x, faces, node_face_range, node_face_ids, face_length, k, i, depth, nx, ny, scale,
                            contact_force):
    """The parts of -dU/dx that ``contact_length`` hides, U = scale sum_g (L_g / 2) c_g Phi_g(p)
    (scale = the pass stiffness times the blend weights): at fixed depth p and normal n, U moves with the
    node's own faces through c_g = -n_g . n (their direction) and r_g = (x_j - x_i) . n
    (their far end), with dPhi/dr = 0 (r <= 0), -r / 12 (r <= 2 p), -2 p^3 / (3 r^2) above.
    Adds those forces to contact_force and returns (G_x, G_y) = dU/dn, for
    ``_add_normal_gradient`` to pass on to the nodes that set n."""
    p = depth
    gx = 0.0
    gy = 0.0
    for q in range(node_face_range[k, 0], node_face_range[k, 1]):
        g = node_face_ids[q]
        g0 = faces[g, 0]
        g1 = faces[g, 1]
        j = g1 if g0 == i else g0
        dx = x[g1, 0] - x[g0, 0]
        dy = x[g1, 1] - x[g0, 1]
        length = math.sqrt(dx * dx + dy * dy)
        if not length > 0.0:
            continue
        ux = dx / length
        uy = dy / length
        ngx = uy                       # the face's outward normal (t_y, -t_x)
        ngy = -ux
        facing = -(ngx * nx + ngy * ny)
        if not facing > 0.0:
            continue
        half = 0.5 * face_length[g]
        rx = x[j, 0] - x[i, 0]
        ry = x[j, 1] - x[i, 1]
        rise = rx * nx + ry * ny
        if rise <= 0.0:
            phi = 0.5 * p * p
            dphi = 0.0
        elif rise <= 2.0 * p:
            phi = 0.5 * p * p - rise * rise / 24.0
            dphi = -rise / 12.0
        else:
            phi = 2.0 * p * p * p / (3.0 * rise)
            dphi = -2.0 * p * p * p / (3.0 * rise * rise)
        # c_g = -m . u with m = (-n_y, n_x): dc/dx_g1 = -(m - (m . u) u) / length = -dc/dx_g0
        mu_ = -ny * ux + nx * uy
        dcx = -(-ny - mu_ * ux) / length
        dcy = -(nx - mu_ * uy) / length
        a = scale * half * phi
        contact_force[g1, 0] -= a * dcx
        contact_force[g1, 1] -= a * dcy
        contact_force[g0, 0] += a * dcx
        contact_force[g0, 1] += a * dcy
        # r_g: dr/dx_j = n, dr/dx_i = -n
        b = scale * half * facing * dphi
        contact_force[j, 0] -= b * nx
        contact_force[j, 1] -= b * ny
        contact_force[i, 0] += b * nx
        contact_force[i, 1] += b * ny
        # dU/dn = sum (-n_g Phi + c_g dPhi/dr (x_j - x_i))
        gx += scale * half * (-ngx * phi + facing * dphi * rx)
        gy += scale * half * (-ngy * phi + facing * dphi * ry)
    return gx, gy



@njit(**JIT_FLAGS)
def indenter_contact(x, contact_nodes, node_face_range, node_face_ids, faces, face_length, box,
                     normal_stiffness, shear_stiffness, friction, adhesion, shear_traction, contact_force):
    """Contact forces of the rigid indenter on the candidate boundary nodes.

    x: (n, 2) float64 positions [m] at t_n
    contact_nodes: (k,) int64 candidate (boundary) node ids; node_face_range (k, 2),
    node_face_ids: int64, node k's boundary faces node_face_ids[node_face_range[k, 0]:node_face_range[k, 1]]; faces (F, 2) int64; face_length
    (F,) float64 reference lengths [m] (zero for crack faces: only the outer surface counts
    in a node's tributary length, contact_length)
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
        length, energy_length = contact_length(x, faces, node_face_range, node_face_ids, face_length, k, i, p, nx, ny)
        w2 = 0.0
        blend_force = 0.0
        if p2 > 0.0 and p > BLEND_FROM * p2:
            # near a corner: blend with the other side as body-to-body contact does at a vertex
            length2, energy_length2 = contact_length(x, faces, node_face_range, node_face_ids, face_length, k, i, p,
                                                     side_nx[second], side_ny[second])
            length, energy_length, w2, blend_force = blend_tributary(
                p, p2, length, energy_length, length2, energy_length2, normal_stiffness)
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
        contact_length_gradient(x, faces, node_face_range, node_face_ids, face_length, k, i, p, nx, ny,
                                normal_stiffness * (1.0 - w2), contact_force)
        if w2 > 0.0:
            contact_length_gradient(x, faces, node_face_range, node_face_ids, face_length, k, i, p,
                                    side_nx[second], side_ny[second], normal_stiffness * w2, contact_force)
        stored += 0.5 * energy_length * normal_stiffness * p * p
        if shear_stiffness > 0.0:
            stored += 0.5 * length * tau * tau / shear_stiffness
    return fx_total, fy_total, stored, dissipated
