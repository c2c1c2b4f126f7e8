"""The geometric terms of the body-contact narrow phase (fragdem.contact.nearest), and its
fixed-point force sums.

- ``face_geometry``: the per-call face table (columns GEO_* of fragdem.kernels.enumerations);
- ``nearest_point``: a node's nearest point on a face;
- ``own_faces``, ``own_facing_length``, ``facing_length``: a node's tributary length, its own
  faces counted by how squarely they face a normal, and the gradients of the energy through
  them (``add_facing_gradient``, ``add_normal_gradient``, ``add_depth_gradient``);
- ``carried_anchor``: the shear spring's anchor carried over when the nearest face changes;
- ``emit``, ``force_quantum``: each force contribution added to a lane's integer sums in
  whole quanta, so the sums do not depend on their order (and the forces not on the thread
  count).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from fragdem.kernels.enumerations import (GEO_AX, GEO_AY, GEO_DD, GEO_DX, GEO_DY, GEO_LENGTH, GEO_NX, GEO_NY,
                                          N_GEO, N_OWN, OWN_LENGTH, OWN_NX, OWN_NY, OWN_REFERENCE, OWN_UX, OWN_UY)
from fragdem.kernels.options import JIT_FLAGS, PARALLEL_JIT_FLAGS
from fragdem.kernels.options import unsigned as _u


QUANTUM_BITS = 48
"""The force quantum is 2^-48 of the reference force (``force_quantum``): 3.6e-15 of it."""

QUANTA_LIMIT = 2.0 ** 56
"""Largest contribution accepted, in quanta: 2^8 = 256 reference forces (a contribution is at
most a few: contacts are capped at depth_limit, the shear force at the cap). 128 of that size
on one node still do not overflow the int64 sum (a node receives a few dozen)."""


def force_quantum(normal_stiffness: float, depth_limit: float, adhesion: float, longest_face: float) -> float:
    """The fixed-point unit [N/m] of the contact force sums: the power of two at or above
    2^-QUANTUM_BITS F_ref, F_ref = (k_n depth_limit + c_f) L_max the normal force of a contact
    at the depth limit, or the adhesion, over the longest face (depth and tributary length are
    capped by these, the shear force by the normal force and the adhesion).

    Why fixed point: threads add their contributions into their own sums, one per lane;
    integer sums do not depend on the order of the additions, so the forces are the same to
    the bit for any thread count and any sharing out of the rows, without a serial pass over
    a buffer of the contributions. Rounding each contribution to the quantum moves a force by
    at most half a quantum per contribution (~1e-13 of F_ref for the few dozen a node gets),
    far below what the physics resolves (deterministic force accumulation in some molecular
    dynamics codes rests on the same idea)."""
    reference = (normal_stiffness * depth_limit + adhesion) * longest_face
    if not (math.isfinite(reference) and reference >= 0.0):
        raise ValueError(f"contact force scale (k_n depth_limit + c_f) L_max = {reference} must be finite and >= 0")
    if reference == 0.0:
        return 1.0          # no contact forces to add up
    return 2.0 ** (math.ceil(math.log2(reference)) - QUANTUM_BITS)



@njit(inline="always", **JIT_FLAGS)
def face_ends(faces, f):
    """The end nodes (a, b) of face f as unsigned indices (``fragdem.kernels.options.unsigned``)."""
    return _u(faces[_u(f), 0]), _u(faces[_u(f), 1])


# The per-step face table (``face_geometry``, columns GEO_*): the start a, the span d = b - a,
# |d|^2, the length |d| and the outward normal N = (d_y, -d_x) / |d| (the unit tangent is
# (-N_y, N_x), to the bit).


@njit(inline="always", **JIT_FLAGS)
def _face_row(x, faces, f, geo):
    """Face f's row of the face table at positions x (``face_geometry``)."""
    a, b = face_ends(faces, f)
    dx = x[b, 0] - x[a, 0]
    dy = x[b, 1] - x[a, 1]
    dd = dx * dx + dy * dy
    length = math.sqrt(dd)
    geo[f, GEO_AX] = x[a, 0]
    geo[f, GEO_AY] = x[a, 1]
    geo[f, GEO_DX] = dx
    geo[f, GEO_DY] = dy
    geo[f, GEO_DD] = dd
    geo[f, GEO_LENGTH] = length
    geo[f, GEO_NX] = dy / length
    geo[f, GEO_NY] = -dx / length


@njit(**PARALLEL_JIT_FLAGS)
def face_geometry(x, faces, geo):
    """Fill geo (F, N_GEO) with every face's row of the face table at positions x (GEO_*);
    N is NaN for a face of zero length. Why a table: each face is a candidate of several
    boundary nodes and in the blends of several contacts; one 64-byte row per face, read in
    place of the face's two ends and their positions, shortens the chain of dependent loads
    of the distance loop, and the square roots and divisions are done once per face and
    step."""
    for f in prange(faces.shape[0]):
        _face_row(x, faces, f, geo)


@njit(**JIT_FLAGS)
def face_geometry_of(x, faces, faces_used, geo):
    """``face_geometry`` for the faces ``faces_used`` alone (the other rows are not written)."""
    for q in range(faces_used.shape[0]):
        _face_row(x, faces, faces_used[q], geo)


@njit(inline="always", **JIT_FLAGS)
def nearest_point(geo, x, f, i):
    """(d2, xi, xs, qx, qy) of node i against face f = (a, b), from f's row of the face table
    (``face_geometry``): the squared distance to the nearest point c of the segment, its
    parameter xi (clipped to [0, 1]), the unclipped projection xs and q = c - x_i. d2 is inf
    for a degenerate face."""
    r = _u(f)
    dd = geo[r, GEO_DD]
    if not dd > 0.0:
        return np.inf, 0.0, 0.0, 0.0, 0.0
    ax = geo[r, GEO_AX]
    ay = geo[r, GEO_AY]
    dx = geo[r, GEO_DX]
    dy = geo[r, GEO_DY]
    n = _u(i)
    xs = ((x[n, 0] - ax) * dx + (x[n, 1] - ay) * dy) / dd
    xi = min(1.0, max(0.0, xs))
    qx = ax + xi * dx - x[n, 0]
    qy = ay + xi * dy - x[n, 1]
    return qx * qx + qy * qy, xi, xs, qx, qy


@njit(inline="always", **JIT_FLAGS)
def emit(sink, bad, node, fx, fy):
    """Add the force contribution (fx, fy) on ``node`` to the lane's fixed-point sums; return
    ``bad``, plus one if the contribution is not finite or beyond QUANTA_LIMIT quanta (it is
    then left out: the caller marks the node's force as non-finite). ``sink`` = (lane_force
    (n, 2) int64, 1 / quantum [m/N]): each component is rounded to a whole number of quanta
    (``force_quantum``), so that the sums do not depend on the order of the additions."""
    lane_force, per_quantum = sink
    ux = fx * per_quantum
    uy = fy * per_quantum
    if not (abs(ux) < QUANTA_LIMIT and abs(uy) < QUANTA_LIMIT):     # also refuses NaN
        return bad + 1
    lane_force[_u(node), 0] += math.floor(ux + 0.5)
    lane_force[_u(node), 1] += math.floor(uy + 0.5)
    return bad


# The per-row table of the node's own faces (``own_faces``) has the columns OWN_*.


@njit(inline="always", **JIT_FLAGS)
def own_faces(geo, faces, node_face_range, node_face_ids, face_length, k, own, own_ends):
    """Fill own[m] (current length, reference length L_g, outward normal n_g, unit tangent u) and
    own_ends[m] (the ends) of boundary row k's faces g, m = 0, 1, ...; return their number.
    The lengths and normals come from the face table (``face_geometry``); a row's contacts
    face each of the body's near faces with the same own faces, so the table is read once
    per row."""
    m = 0
    for q in range(node_face_range[k, 0], node_face_range[k, 1]):
        g = node_face_ids[q]
        g0 = faces[_u(g), 0]
        g1 = faces[_u(g), 1]
        length = geo[_u(g), GEO_LENGTH]
        own[m, OWN_LENGTH] = length
        own[m, OWN_REFERENCE] = face_length[_u(g)]
        if length > 0.0:
            nx = geo[_u(g), GEO_NX]
            ny = geo[_u(g), GEO_NY]
            own[m, OWN_NX] = nx
            own[m, OWN_NY] = ny
            own[m, OWN_UX] = -ny
            own[m, OWN_UY] = nx
        own_ends[m, 0] = g0
        own_ends[m, 1] = g1
        m += 1
    return m


@njit(inline="always", **JIT_FLAGS)
def own_facing_length(own, n_own, nx, ny):
    """l_f = sum_g (L_g / 2) max(0, -n_g . n) [m] over the node's faces g (L_g the reference
    length, n_g the current outward normal; the row's table ``own_faces``) against a surface
    of outward normal n, and G = dl/dn (2,)."""
    total = 0.0
    gx = 0.0
    gy = 0.0
    for m in range(n_own):
        if not own[m, OWN_LENGTH] > 0.0:
            continue
        ngx = own[m, OWN_NX]
        ngy = own[m, OWN_NY]
        facing = -(ngx * nx + ngy * ny)
        if facing > 0.0:
            half = 0.5 * own[m, OWN_REFERENCE]
            total += half * facing
            gx -= half * ngx
            gy -= half * ngy
    return total, gx, gy


@njit(inline="always", **JIT_FLAGS)
def add_facing_gradient(own, own_ends, n_own, nx, ny, scale, sink, bad):
    """Emit -scale * dl_f/dx at fixed n through the node's own faces g = (x_0, x_1) (the row's
    table ``own_faces``), whose normals turn with their ends: the facing c_g = -n_g . n =
    -m . u with u the face's unit tangent and m = (-n_y, n_x), so dc_g/dx_1 = -(m - (m . u) u)
    / |g| = -dc_g/dx_0."""
    for m in range(n_own):
        length = own[m, OWN_LENGTH]
        if not length > 0.0:
            continue
        ux = own[m, OWN_UX]
        uy = own[m, OWN_UY]
        facing = -(uy * nx - ux * ny)
        if not facing > 0.0:
            continue
        mu_ = -ny * ux + nx * uy
        c = scale * 0.5 * own[m, OWN_REFERENCE] / length
        fx = -c * (-ny - mu_ * ux)
        fy = -c * (nx - mu_ * uy)
        bad = emit(sink, bad, own_ends[m, 1], -fx, -fy)
        bad = emit(sink, bad, own_ends[m, 0], fx, fy)
    return bad


@njit(**JIT_FLAGS)
def facing_length(x, faces, node_face_range, node_face_ids, face_length, k, nx, ny):
    """``own_facing_length`` of boundary row k (its faces node_face_ids[node_face_range[k, 0]:node_face_range[k, 1]])
    against a surface of outward normal n: (l_f [m], dl/dn_x, dl/dn_y)."""
    n_faces = node_face_range[k, 1] - node_face_range[k, 0]
    own = np.empty((max(n_faces, 1), N_OWN))
    own_ends = np.empty((max(n_faces, 1), 2), np.int64)
    geo = np.empty((faces.shape[0], N_GEO))
    face_geometry(x, faces, geo)
    n_own = own_faces(geo, faces, node_face_range, node_face_ids, face_length, k, own, own_ends)
    return own_facing_length(own, n_own, nx, ny)


@njit(inline="always", **JIT_FLAGS)
def add_normal_gradient(geo, faces, f, nx, ny, gx, gy, sink, bad):
    """Emit -G . dN/dx for the outward normal N of face f = (a, b) (G = dU/dN): N turns with
    the face, dN = -t (N . d(x_b - x_a)) / L, so dU = -(G . d)(N . d(x_b - x_a)) / L^2
    (d = x_b - x_a and L^2 from f's row of the face table, ``face_geometry``)."""
    a, b = face_ends(faces, f)
    r = _u(f)
    gd = (gx * geo[r, GEO_DX] + gy * geo[r, GEO_DY]) / geo[r, GEO_DD]
    bad = emit(sink, bad, b, gd * nx, gd * ny)
    return emit(sink, bad, a, -(gd * nx), -(gd * ny))


@njit(inline="always", **JIT_FLAGS)
def add_depth_gradient(faces, f, i, xi, nx, ny, scale, sink, bad):
    """Emit -scale * dp/dx for the distance p from node i to its nearest point on face f
    (parameter xi, normal n): dp/dx_i = -n, dp/dx_a = (1 - xi) n, dp/dx_b = xi n."""
    a, b = face_ends(faces, f)
    bad = emit(sink, bad, i, scale * nx, scale * ny)
    bad = emit(sink, bad, a, -(scale * (1.0 - xi) * nx), -(scale * (1.0 - xi) * ny))
    return emit(sink, bad, b, -(scale * xi * nx), -(scale * xi * ny))


@njit(inline="always", **JIT_FLAGS)
def carried_anchor(x, geo, faces, face_body, f, i, xs, slot_face, slot_spring, k):
    """(anchor, last stretch) of the shear spring of node i (boundary row k) on face f: the
    stick point as the parameter xi_0 along f (xs: the node's unclipped projection on f), and
    the spring's stretch after the last step [m] (0 for a new contact).

    The slot of f's body holds the face and anchor of the last contact with that body. On the
    same face the anchor is taken as it is. On another face g of the body (the nearest face
    switched, e.g. the node slid round a corner) the spring's stretch s = (xs_g - xi_0) L_g,
    evaluated on g at the current positions, is carried over as the stretch on f, so the
    spring's energy does not change at the switch (the faces of a body run the same way round
    it, so s keeps its sense). Resetting the spring there instead discarded its energy,
    tau^2 / (2 k_s) l per switch: in the crushed zone of the brittle indentation ~9% of the
    frictional work went missing from the balance that way (it scaled as 1 / k_s). With no
    slot for the body the contact is new and starts unstretched (xi_0 = xs)."""
    body = face_body[f]
    for s in range(slot_face.shape[1]):
        g = slot_face[k, s]
        if g == f:
            return slot_spring[k, s, 0], slot_spring[k, s, 1]
        if 0 <= g < faces.shape[0] and face_body[g] == body:
            stretch = (nearest_point(geo, x, g, i)[2] - slot_spring[k, s, 0]) * geo[_u(g), GEO_LENGTH]
            return xs - stretch / geo[_u(f), GEO_LENGTH], slot_spring[k, s, 1]
    return xs, 0.0


@njit(inline="always", **JIT_FLAGS)
def group_run(group_end, start, g):
    """(first, end) of the candidates of group g of the row whose candidates start at
    ``start`` (``fragdem.contact.plan``: groups are contiguous, each ending at group_end)."""
    return (start if g == 0 else group_end[start + g - 1]), group_end[start + g]
