"""Shared pieces of node-to-surface penalty contact (paper eqs 12-14).

- ``capped_spring``: the incremental shear law of eq 13 as a spring to a stick point with a
  Coulomb-adhesion cap;
- ``smoothstep`` / ``blend_ramp`` / ``blend_tributary``: smooth weights (zero slope at both
  ends, so forces built from them do not jump);
- ``contact_length`` / ``contact_length_gradient``: the tributary length of a node pressed
  into the rigid indenter (fragdem.contact.indenter), where the part of a face in contact
  (2 p / r of it, r its rise off the flat side) makes a corner of the layer poking into the
  indenter a wedge whose force grows as p^2. Body-to-body contact counts a node's faces by
  their facing alone (fragdem.contact.nearest.facing_length): there the touched surface's
  normal swings round vertices, and the rise term made the length follow it too steeply.
- ``empty_shear_history``: the per-node slot arrays of body contact.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fragdem.kernels.options import JIT_FLAGS


BLEND_FROM = 0.5
"""Depth ratio (shallowest / runner-up, two faces meeting at a vertex of the target) above
which the tributary length is blended between the two faces: from none at this ratio to half
each at 1, where the shallowest face switches, along a smoothstep (``blend_ramp``)."""


# inline="always" on helpers that take arrays: a real call would incref/decref every array.
@njit(inline="always", **JIT_FLAGS)
def contact_length(x, faces, node_face_ptr, node_face_ids, face_length, k, i, depth, nx, ny):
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
    for q in range(node_face_ptr[k], node_face_ptr[k + 1]):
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
def capped_spring(stretch, stiffness, cap):
    """Shear spring to a stick point with a Coulomb-adhesion cap (eq 13): returns (tau,
    new_stretch, slipping). tau = -stiffness * stretch while |tau| <= cap; beyond, |tau| = cap
    and the stick point follows the node until the stretch is new_stretch = -tau / stiffness,
    the slip |stretch - new_stretch| dissipating cap per unit of it and of tributary length."""
    tau = -stiffness * stretch
    if abs(tau) <= cap:
        return tau, stretch, False
    tau = cap if tau > 0.0 else -cap
    return tau, -tau / stiffness, True


@njit(inline="always", **JIT_FLAGS)
def smoothstep(u):
    """(S, dS/du) of S = 3u^2 - 2u^3 on [0, 1] (0 below, 1 above): a ramp with zero slope at both
    ends, so weights built from it have continuous forces (a kink in the potential is a jump in
    the force, which central differences integrate with an error at every crossing)."""
    if u <= 0.0:
        return 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0
    return u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u)


@njit(inline="always", **JIT_FLAGS)
def blend_ramp(p1, p2):
    """(r, dr/d(p1/p2)) of the depth part of the blend weight, r = S((p1/p2 - BLEND_FROM) /
    (1 - BLEND_FROM)) / 2: none below BLEND_FROM, a half where the depths are equal."""
    step, slope = smoothstep((p1 / p2 - BLEND_FROM) / (1.0 - BLEND_FROM))
    return 0.5 * step, 0.5 * slope / (1.0 - BLEND_FROM)


@njit(inline="always", **JIT_FLAGS)
def blend_tributary(p1, p2, length1, energy_length1, length2, energy_length2, stiffness, span1, span2):
    """Tributary length blended between the shallowest contact (depth p1, presence span1) and
    the runner-up at the same corner (p2 >= p1, presence span2):

        l = a1 l_1 + a2 l_2,   a1 = span1 (1 - span2 r),   a2 = span2 ((1 - span1) + span1 r)

    with r = ``blend_ramp``(p1, p2) (a half where the depths are equal and the shallowest
    switches, none below BLEND_FROM). The presences (1 inside the spans, ``span_taper``) fade a
    contact out where it stops being a candidate, over the projection tolerance beyond the
    ends of its face: the shallowest into the runner-up (where both are at the same vertex, at
    the same depth), the runner-up into nothing; with both present this is the plain blend
    (1 - r, r). Without the fades the contact energy jumped by up to ~6 J there, back and forth,
    as a node sat on the edge of a span.

    U = (k p1^2 / 2) (a1 le_1 + a2 le_2). Returns (l, l_energy, a1, a2, blend_force, dU/dspan1,
    dU/dspan2): the force along p1 is k l p1; r moving with both depths adds -blend_force
    (dp1/dx - (p1 / p2) dp2/dx), and the caller adds dU/dspan dspan/dx (``_add_taper_gradient``)."""
    r, dr = blend_ramp(p1, p2)
    a1 = span1 * (1.0 - span2 * r)
    a2 = span2 * ((1.0 - span1) + span1 * r)
    half_k = 0.5 * stiffness * p1 * p1
    blend_force = half_k * (energy_length2 - energy_length1) * span1 * span2 * dr / p2
    du_dspan1 = half_k * ((1.0 - span2 * r) * energy_length1 + span2 * (r - 1.0) * energy_length2)
    du_dspan2 = half_k * (-span1 * r * energy_length1 + ((1.0 - span1) + span1 * r) * energy_length2)
    return (a1 * length1 + a2 * length2, a1 * energy_length1 + a2 * energy_length2, a1, a2, blend_force,
            du_dspan1, du_dspan2)


@njit(inline="always", **JIT_FLAGS)
def contact_length_gradient(x, faces, node_face_ptr, node_face_ids, face_length, k, i, depth, nx, ny, scale,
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
    for q in range(node_face_ptr[k], node_face_ptr[k + 1]):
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


def empty_shear_history(n_boundary: int, n_slots: int = 4):
    """Fresh shear history: (slot_face (B, S) int64 = -1, slot_spring (B, S, 2) float64 = 0),
    per slot the face and the spring's (anchor xi_0, stretch [m]); fragdem.contact.nearest."""
    return np.full((n_boundary, n_slots), -1, np.int64), np.zeros((n_boundary, n_slots, 2))
