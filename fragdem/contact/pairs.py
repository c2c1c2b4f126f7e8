"""Narrow phase of contact between bodies: two-pass node-to-face penalty (paper eqs 12-14).

Every boundary node i is tested against its candidate faces (from ``fragdem.contact.grid``).
For a face f = (a, b) of length L with unit tangent t = (x_b - x_a) / L and outward normal
n = (t_y, -t_x) (triangles are CCW, the body lies on the left of a -> b):

    xi = (x_i - x_a) . t / L        projection parameter, active if 0 <= xi <= 1 (within
                                    PROJECTION_TOLERANCE; clipped to [0, 1])
    g  = (x_i - x_a) . n            gap [m], active if -depth_limit < g < 0 (penetration)

A node touches a face only if it lies inside the target body, in an element at one of the
face's ends: behind the line and within the span is not enough near an acute corner, and
such phantom contacts made the contact energy jump (tests/verification/test_fragment_energy.py).
Beyond the end of a face, inside a reflex corner of the target (behind the neighbouring
face too), the nearest boundary point is the shared vertex: g is minus the distance to it
and n points from the node to it, which is continuous with the face value at the end.
The node keeps the shallowest such contact per touched body (face_body), for up to S bodies
at once (S = slot_face.shape[1]; a node where fragments meet feels each of them). Then, for
each contact

    sigma_n = (k_n / 2) (-g)                                 normal traction [Pa]; 0 if g >= 0
    s       = (xi - xi_0) L                                  stretch of the shear spring [m] (xi unclipped)
    tau     = -(k_s / 2) s,  |tau| <= c_f / 2 + mu_f sigma_n (Coulomb-adhesion; on slip the
              anchor xi_0 follows the node so that |tau| = cap)
    F_i     = l_i (sigma_n n + tau t)    on node i [N/m], l_i its ``contact_length``
    reactions on the face nodes: normal part with weights (1 - xi, xi), shear part with the
    anchor's (1 - xi_0, xi_0), each the gradient of its spring energy

Why half stiffness: both bodies' boundary nodes are tested (every node against the faces of
the other body), so two flat faces pressed together are held by two springs in parallel,
each of (k_n / 2) l per node: the interface closes by sigma_n / k_n, as eq 14 requires,
and slides at |tau| = c_f + mu_f sigma_n (the caps add up too). On a single pass (a node
pressing on a face whose own nodes see nothing, e.g. a corner on a flat) the stiffness is
k_n / 2.

Why ``depth_limit`` (the caller passes a quarter of the smallest face length): a genuine
penetration stays a small fraction of an element (sigma_n / k_n, e.g. 10 MPa / 1e10 Pa/m =
1 mm against 50 mm elements); a node deeper than a quarter of a face length behind a face is
much more likely a false pairing, e.g. with the far side of a thin sliver, or with the other
leg of an acute corner of the same body (a node one face length h up the other leg of a
corner of angle alpha is h sin(alpha) deep, so corners down to 15 deg are safe), and pushing
it "out" through that face would tear the body apart.

Shear history (eq 13 is incremental): the shear spring joins the node to an anchor (stick
point) on the face, kept per boundary node in slot_face / slot_anchor (B, S) as the face id
and the anchor's parameter xi_0 along it. Eq 13's increments d tau = -k_s d(slip) summed over
a sticking period equal -k_s times the node's displacement from its anchor, so storing the
anchor gives the same law and, being position-based, conserves energy exactly while
sticking (an increment-by-velocity update does not, once the node's projection moves). If
the new contact face shares a node with the last one (the node slid across a vertex), the
anchor's position is carried over and projected on the new face; otherwise the contact
starts unstretched. After the step the slots hold this step's contacts, and a separated
node has all its slots cleared (separation resets history).
Face ids change when the face list is rebuilt: translate the slots with
``fragdem.contact.faces.remap_shear_history``.

Tributary length: l_i (``contact_length``) counts the node's faces by how squarely they face
the touched surface and by the part of their half that is in contact (the penetration falls
along a face that rises away from the surface), so two flat faces count fully, a crack face
running into the body from a split node counts almost nothing (the copies of a split node
share the parent's length) and a corner poking into a face is a wedge whose length grows
with its depth. Where the node sits in a corner of the target and the shallowest of two faces
meeting there switches, l is blended between the two by depth, so it does not jump.

Known limitations (tests/unit/test_contact_pairs.py, tests/verification):
- separated and coincident faces (g >= 0, e.g. a crack just inserted) carry no force;
- the contact set still changes discontinuously in places: a crack inserted beside a node
  pressed into the surface gives it a much nearer face (the solver books that change as
  insertion energy), the choice among the bodies a node touches (S slots), a node reaching
  depth_limit, and at a reflex vertex the band contact (tributary length against its face's
  normal) meeting the wedge's vertex contact (blended across the wedge) at the band's edge,
  where the two lengths differ. A brittle run with hundreds of fragments therefore gains a
  little energy now and then where fragments meet (~5% of the work over the Fig. 3 case).

Projection tolerance band: a face's contact extends PROJECTION_TOLERANCE beyond its ends.
There the nearest point of the face is its end vertex, so depth and normal are taken to it,
and the contact fades out (``span_taper``, a smoothstep of the overshoot) towards the band's
edge: into the runner-up face at the same vertex, or to nothing at a convex end. At a
reflex vertex with the node beyond the neighbour's span too it does not fade, since the
wedge's vertex contact continues it beyond the band at the same depth and normal. The fade
is part of U, and its gradient part of the forces (``_add_taper_gradient``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fragdem.kernels.options import JIT_FLAGS


PROJECTION_TOLERANCE = 1e-3
"""A node may project this fraction of a face length beyond its ends and still touch it:
coincident nodes at the ends of a contact (a crack or a block edge) otherwise drop in and out
of the pass that tests them against the other body as round-off moves them by ~1e-9 L.
Kept at round-off scale: beyond the end the depth to the face's line differs from the
distance to the vertex that the next face or corner measures, so a wide band made the
contact energy jump where the node left it."""

# inline="always" on helpers that take arrays: a real call would incref/decref every array.
@njit(inline="always", **JIT_FLAGS)
def _left_of(x, p, q, i):
    """Node i lies on the left of (or on) the directed line p -> q (inside a CCW element)."""
    return ((x[q, 0] - x[p, 0]) * (x[i, 1] - x[p, 1]) - (x[q, 1] - x[p, 1]) * (x[i, 0] - x[p, 0])) >= 0.0


@njit(inline="always", **JIT_FLAGS)
def _inside_elements_at(x, triangles, node_elem_ptr, node_elem_id, vertex, i):
    """Node i lies inside (or on) one of the elements that hold node ``vertex``."""
    for q in range(node_elem_ptr[vertex], node_elem_ptr[vertex + 1]):
        e = node_elem_id[q]
        t0 = triangles[e, 0]
        t1 = triangles[e, 1]
        t2 = triangles[e, 2]
        if t0 == i or t1 == i or t2 == i:
            continue
        if _left_of(x, t0, t1, i) and _left_of(x, t1, t2, i) and _left_of(x, t2, t0, i):
            return True
    return False

@njit(inline="always", **JIT_FLAGS)
def _shares_node(faces, f, g):
    return (faces[f, 0] == faces[g, 0] or faces[f, 0] == faces[g, 1]
            or faces[f, 1] == faces[g, 0] or faces[f, 1] == faces[g, 1])


CARRY_ANCHOR_COS = 0.97
"""A shear anchor is carried from one face to the next across their shared vertex only if
their directions differ by less than about 14 deg (cosine above this)."""


@njit(inline="always", **JIT_FLAGS)
def _nearly_collinear(x, faces, f, g):
    """Faces f and g point the same way within CARRY_ANCHOR_COS (current positions)."""
    fx = x[faces[f, 1], 0] - x[faces[f, 0], 0]
    fy = x[faces[f, 1], 1] - x[faces[f, 0], 1]
    gx = x[faces[g, 1], 0] - x[faces[g, 0], 0]
    gy = x[faces[g, 1], 1] - x[faces[g, 0], 1]
    norms = math.sqrt((fx * fx + fy * fy) * (gx * gx + gy * gy))
    return norms > 0.0 and fx * gx + fy * gy > CARRY_ANCHOR_COS * norms


@njit(inline="always", **JIT_FLAGS)
def _previous_anchor(x, faces, f, xi, slot_face, slot_anchor, k):
    """Anchor (stick point) of boundary node k on face f, as a parameter along f.

    The slot holds the anchor of the last contact: on the same face it is taken as it is; on
    a face sharing a node with it and nearly in line with it (the node slid across a vertex of
    a flat-ish surface, CARRY_ANCHOR_COS) the anchor's position is carried over and projected
    on f; otherwise the contact is new and the anchor is the node's own projection xi (no
    shear). Across a sharp corner the stretch along the old face says nothing about the one
    along the new: projecting it made the shear spring jump, and the jump counted as slip."""
    n_slots = slot_face.shape[1]
    for s in range(n_slots):
        if slot_face[k, s] == f:
            return slot_anchor[k, s]
    a = faces[f, 0]
    b = faces[f, 1]
    dx = x[b, 0] - x[a, 0]
    dy = x[b, 1] - x[a, 1]
    length_sq = dx * dx + dy * dy
    for s in range(n_slots):
        g = slot_face[k, s]
        if 0 <= g < faces.shape[0] and _shares_node(faces, f, g) and _nearly_collinear(x, faces, f, g):
            eta = slot_anchor[k, s]
            px = (1.0 - eta) * x[faces[g, 0], 0] + eta * x[faces[g, 1], 0]
            py = (1.0 - eta) * x[faces[g, 0], 1] + eta * x[faces[g, 1], 1]
            return ((px - x[a, 0]) * dx + (py - x[a, 1]) * dy) / length_sq
    return xi


@njit(inline="always", **JIT_FLAGS)
def facing_length(x, faces, node_face_ptr, node_face_ids, face_length, k, nx, ny):
    """Tributary length [m] of boundary node k against a surface of outward normal (nx, ny):
    sum over the node's faces g of L_g / 2 max(0, -n_g . n), L_g the reference length and n_g
    the current outward normal. Faces turned away from the surface (the other leg of a
    corner) do not count."""
    total = 0.0
    for p in range(node_face_ptr[k], node_face_ptr[k + 1]):
        g = node_face_ids[p]
        dx = x[faces[g, 1], 0] - x[faces[g, 0], 0]
        dy = x[faces[g, 1], 1] - x[faces[g, 0], 1]
        length = math.sqrt(dx * dx + dy * dy)
        if length > 0.0:
            facing = -(dy * nx - dx * ny) / length
            if facing > 0.0:
                total += 0.5 * face_length[g] * facing
    return total


BLEND_FROM = 0.5
"""Depth ratio (shallowest / runner-up, two faces meeting at a vertex of the target) above
which the tributary length is blended between the two faces: from none at this ratio to half
each at 1, where the shallowest face switches, along a smoothstep (``blend_ramp``)."""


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


@njit(**JIT_FLAGS)
def face_contact(x, v, faces, triangles, node_elem_ptr, node_elem_id, face_prev, face_next, face_body,
                 boundary_nodes, node_face_ptr, node_face_ids, face_length, ptr, face_ids,
                 normal_stiffness, shear_stiffness, friction, adhesion, depth_limit, dt,
                 slot_face, slot_anchor, contact_force):
    """Contact forces between bodies, one node-to-face pass per boundary node (serial).

    x: (n, 2) float64 positions [m] at t_n; v: (n, 2) float64 velocities [m/s] at t_n - dt/2
    faces: (F, 2) int64 node ids a -> b; triangles (m, 3) int64 current corner node ids and
        node_elem_ptr (n + 1,), node_elem_id int64 the node -> element incidence (to test that
        a node is inside the target); face_prev, face_next: (F,) int64 the face ending at a
        and the face starting at b on the same boundary loop (-1 if none); face_body: (F,) int64
        the body (fragment) each face bounds: a node takes at most one contact per body, and as
        many bodies at once as it has slots (a node where fragments meet feels each of them,
        so the contact energy does not jump as the shallowest one changes); boundary_nodes: (B,)
    node_face_ptr (B + 1,), node_face_ids: int64 CSR of each boundary node's faces
        (fragdem.contact.faces.node_face_incidence); face_length: (F,) float64 reference
        face lengths [m]. The node's tributary length l_i is its ``facing_length``.
    ptr: (B + 1,) int64, face_ids: (>= ptr[B],) int64 candidates from ``build_candidates``
    normal_stiffness k_n, shear_stiffness k_s [Pa/m]; friction mu_f [-]; adhesion c_f [Pa]:
        the interface values; each pass uses half of k_n, k_s and c_f (module docstring)
    depth_limit: [m] deepest penetration taken as contact; dt: [s] time step
    slot_face: (B, S) int64 in/out face id of the shear history (-1 = empty)
    slot_anchor: (B, S) float64 in/out anchor (stick point) of the shear spring, as the
        parameter xi_0 along the slot's face (may leave [0, 1] after sliding over a vertex)
    contact_force: (n, 2) float64, ACCUMULATED (+=) at every contacting node i and at the
        nodes a, b of its face [N/m]; never overwritten, never zeroed here: the caller zeroes
        it once per step before the first contact kernel.

    Returns (stored_energy [J/m], dissipated [J/m]): the elastic energy of all contact springs
    after this step, sum l_i ((k_n/2) g^2 / 2 + tau^2 / (2 k_s/2)), and the frictional work of
    this step, sum l_i |tau| |plastic slip|.

    Serial on purpose: the reactions scatter to face nodes shared by several contacts, and a
    fixed loop order makes the sums bitwise reproducible.
    """
    kn = 0.5 * normal_stiffness
    ks = 0.5 * shear_stiffness
    cf = 0.5 * adhesion
    n_slots = slot_face.shape[1]
    stored = 0.0
    dissipated = 0.0
    # scratch for the contacts of one node (one per touched body), allocated once
    c_face = np.empty(n_slots, np.int64)
    c_body = np.empty(n_slots, np.int64)
    c_depth = np.empty(n_slots)
    c_xi = np.empty(n_slots)
    c_xs = np.empty(n_slots)   # unclipped projection, for the shear spring
    c_corner = np.zeros(n_slots, np.bool_)    # contact with a reflex vertex, not a face
    c_lnx = np.empty(n_slots)    # normal the tributary length is taken against
    c_lny = np.empty(n_slots)
    c2_lnx = np.empty(n_slots)
    c2_lny = np.empty(n_slots)
    c_mnx = np.empty(n_slots)    # ... and the second normal it is blended with at a vertex
    c_mny = np.empty(n_slots)
    c_across = np.zeros(n_slots)
    c2_mnx = np.empty(n_slots)
    c2_mny = np.empty(n_slots)
    c2_across = np.zeros(n_slots)
    c_nx = np.empty(n_slots)
    c_ny = np.empty(n_slots)
    c_anchor = np.empty(n_slots)
    # the runner-up face of the same body: when it shares a vertex with the shallowest one the
    # tributary length is blended between the two (see _apply_contact), so it does not jump
    # when the node crosses the bisector of a corner of the target and the shallowest switches
    c2_face = np.empty(n_slots, np.int64)
    c2_depth = np.empty(n_slots)
    c2_nx = np.empty(n_slots)
    c2_ny = np.empty(n_slots)
    c2_xi = np.empty(n_slots)
    c2_taper = np.empty(n_slots)   # span_taper of the runner-up (1 for a wedge vertex contact)
    c2_xs = np.empty(n_slots)
    c2_fades = np.zeros(n_slots, np.bool_)
    c_taper = np.empty(n_slots)
    c_fades = np.zeros(n_slots, np.bool_)  # a band contact that fades out (span_taper) towards the edge
    c2_corner = np.zeros(n_slots, np.bool_)
    for k in range(boundary_nodes.shape[0]):
        i = boundary_nodes[k]
        for c in range(n_slots):
            c_face[c] = -1
            c_depth[c] = np.inf
            c_body[c] = -1
            c2_face[c] = -1
            c2_depth[c] = np.inf
        for p in range(ptr[k], ptr[k + 1]):
            f = face_ids[p]
            a = faces[f, 0]
            b = faces[f, 1]
            if a == i or b == i:
                continue
            dx = x[b, 0] - x[a, 0]
            dy = x[b, 1] - x[a, 1]
            rx = x[i, 0] - x[a, 0]
            ry = x[i, 1] - x[a, 1]
            # g L and xi L^2 first: most candidates are rejected before any sqrt or division.
            # The "not (...)" forms make NaNs fail every test, i.e. count as no contact.
            cross = rx * dy - ry * dx           # = g L, g = (x_i - x_a) . n, n = (t_y, -t_x)
            if not cross < 0.0:
                continue
            dot = rx * dx + ry * dy             # = xi L^2
            length_sq = dx * dx + dy * dy
            length = math.sqrt(length_sq)
            if -PROJECTION_TOLERANCE * length_sq <= dot <= (1.0 + PROJECTION_TOLERANCE) * length_sq:
                # behind the face's line and within its span is not enough near an acute corner
                # of the target: the node must lie inside the target, in an element at one of
                # the face's ends (a node just behind a face lies in one, even below a vertex)
                if not (_inside_elements_at(x, triangles, node_elem_ptr, node_elem_id, a, i)
                        or _inside_elements_at(x, triangles, node_elem_ptr, node_elem_id, b, i)):
                    continue
                depth = -cross / length
                # the normal reaction uses the clipped projection (weights in [0, 1]); the
                # shear stretch the unclipped one, which is continuous when the node passes
                # a vertex and its contact moves to the next face (clipping made the stretch
                # jump there, and the jump was counted as frictional slip)
                xs = dot / length_sq
                xi = min(1.0, max(0.0, xs))
                nx = dy / length
                ny = -dx / length
                lnx = nx
                lny = ny
                mnx = nx
                mny = ny
                across = 0.0
                corner = False
                taper = span_taper(xs)[0]
                fades = False
                if xs != xi:
                    # in the tolerance band beyond an end the nearest point of the face is its
                    # end vertex: depth and normal are taken to it, which is continuous with the
                    # line value at the end and with a vertex contact beyond the band, and is
                    # deeper than the next face's line near a convex vertex, so that face takes
                    # over smoothly (the line depth, shallower, made the energy jump at the edge)
                    vertex = b if xs > 1.0 else a
                    vx = x[vertex, 0] - x[i, 0]
                    vy = x[vertex, 1] - x[i, 1]
                    depth = math.sqrt(vx * vx + vy * vy)
                    if not depth > 0.0:
                        continue
                    nx = vx / depth
                    ny = vy / depth
                    corner = True
                    # it fades out towards the edge of the band, unless the vertex is reflex and
                    # the node lies beyond the neighbour's span too: there the wedge's vertex
                    # contact takes over beyond the band, at the same depth and normal
                    neighbour = face_next[f] if xs > 1.0 else face_prev[f]
                    fades = True
                    if neighbour >= 0:
                        gx = x[faces[neighbour, 1], 0] - x[faces[neighbour, 0], 0]
                        gy = x[faces[neighbour, 1], 1] - x[faces[neighbour, 0], 1]
                        fades = not _in_reflex_wedge(x, i, vertex, dx, dy, gx, gy, xs > 1.0)
                    if not fades:
                        taper = 1.0
            else:
                # beyond an end: in the wedge of a reflex vertex of the target beyond both faces'
                # spans (tested below), inside the target, the nearest boundary point is the
                # vertex; its distance is continuous with |g| at the end of either face. (The
                # node may lie in front of the neighbour's line there, when the vertex turns by
                # more than 90 deg; it was refused for that and went 1 mm deep unresisted.)
                vertex = b if dot > 0.0 else a
                neighbour = face_next[f] if dot > 0.0 else face_prev[f]
                if neighbour < 0 or faces[neighbour, 0] == i or faces[neighbour, 1] == i:
                    continue
                na = faces[neighbour, 0]
                nb = faces[neighbour, 1]
                # only at a reflex vertex and beyond the neighbour's span too (_in_reflex_wedge)
                gx = x[nb, 0] - x[na, 0]
                gy = x[nb, 1] - x[na, 1]
                if not _in_reflex_wedge(x, i, vertex, dx, dy, gx, gy, dot > 0.0):
                    continue
                if not _inside_elements_at(x, triangles, node_elem_ptr, node_elem_id, vertex, i):
                    continue
                vx = x[vertex, 0] - x[i, 0]
                vy = x[vertex, 1] - x[i, 1]
                depth = math.sqrt(vx * vx + vy * vy)
                if not depth > 0.0:
                    continue
                xi = 1.0 if dot > 0.0 else 0.0
                xs = xi
                nx = vx / depth
                ny = vy / depth
                # the tributary length is blended between the two faces' normals by where the
                # node lies across the wedge (all of the first face's at its edge of the wedge,
                # all of the second's at the other), not taken against n: n swings round the
                # vertex as the node moves past it (1 rad over a distance p), and the part of a
                # face in contact (2p / r) follows the normal so steeply that its gradient made
                # contacts at corners blow up. The blend weight's own gradient is part of the
                # forces (_add_across_gradient), with the turning of both faces' normals
                glen = math.sqrt(gx * gx + gy * gy)
                rvx = x[i, 0] - x[vertex, 0]
                rvy = x[i, 1] - x[vertex, 1]
                if dot > 0.0:           # f ends at the vertex, the neighbour starts there
                    lnx, lny = dy / length, -dx / length
                    mnx, mny = gy / glen, -gx / glen
                    beyond_in = (rvx * dx + rvy * dy) / length
                    before_out = -(rvx * gx + rvy * gy) / glen
                else:                   # the neighbour ends at the vertex, f starts there
                    lnx, lny = gy / glen, -gx / glen
                    mnx, mny = dy / length, -dx / length
                    beyond_in = (rvx * gx + rvy * gy) / glen
                    before_out = -(rvx * dx + rvy * dy) / length
                total = max(beyond_in, 0.0) + max(before_out, 0.0)
                across = max(beyond_in, 0.0) / total if total > 0.0 else 0.5
                corner = True
                taper = 1.0
                fades = False
            if not depth < depth_limit:
                continue
            body = face_body[f]
            # keep the shallowest contact per body, for up to n_slots bodies
            slot = -1
            for c in range(n_slots):
                if c_body[c] == body:
                    slot = c
                    break
            if slot < 0:
                deepest = 0
                for c in range(n_slots):
                    if c_face[c] < 0:
                        deepest = c
                        break
                    if c_depth[c] > c_depth[deepest]:
                        deepest = c
                slot = deepest
                if c_face[slot] >= 0 and not depth < c_depth[slot]:
                    continue            # all slots hold other bodies' shallower contacts
                c_face[slot] = -1       # the slot changes body: forget what it held
                c_depth[slot] = np.inf
                c2_face[slot] = -1
                c2_depth[slot] = np.inf
            if c_face[slot] < 0 or depth < c_depth[slot] or (depth == c_depth[slot] and f < c_face[slot]):
                if c_face[slot] >= 0:
                    c2_face[slot] = c_face[slot]
                    c2_depth[slot] = c_depth[slot]
                    c2_nx[slot] = c_nx[slot]
                    c2_ny[slot] = c_ny[slot]
                    c2_xi[slot] = c_xi[slot]
                    c2_taper[slot] = c_taper[slot]
                    c2_fades[slot] = c_fades[slot]
                    c2_xs[slot] = c_xs[slot]
                    c2_corner[slot] = c_corner[slot]
                    c2_lnx[slot] = c_lnx[slot]
                    c2_lny[slot] = c_lny[slot]
                    c2_mnx[slot] = c_mnx[slot]
                    c2_mny[slot] = c_mny[slot]
                    c2_across[slot] = c_across[slot]
                c_face[slot] = f
                c_depth[slot] = depth
                c_xi[slot] = xi
                c_xs[slot] = xs
                c_taper[slot] = taper
                c_fades[slot] = fades
                c_corner[slot] = corner
                c_lnx[slot] = lnx
                c_lny[slot] = lny
                c_mnx[slot] = mnx
                c_mny[slot] = mny
                c_across[slot] = across
                c_nx[slot] = nx
                c_ny[slot] = ny
                c_body[slot] = body
            elif depth < c2_depth[slot] or (depth == c2_depth[slot] and f < c2_face[slot]):
                c2_face[slot] = f
                c2_depth[slot] = depth
                c2_nx[slot] = nx
                c2_ny[slot] = ny
                c2_xi[slot] = xi
                c2_taper[slot] = taper
                c2_fades[slot] = fades
                c2_xs[slot] = xs
                c2_corner[slot] = corner
                c2_lnx[slot] = lnx
                c2_lny[slot] = lny
                c2_mnx[slot] = mnx
                c2_mny[slot] = mny
                c2_across[slot] = across
        # anchors of all contacts are read before any slot is rewritten
        touching = False
        for c in range(n_slots):
            if c_face[c] >= 0:
                touching = True
                c_anchor[c] = _previous_anchor(x, faces, c_face[c], c_xs[c], slot_face, slot_anchor, k)
        for c in range(n_slots):
            slot_face[k, c] = -1            # separation resets the shear history
            slot_anchor[k, c] = 0.0
        if not touching:
            continue
        for c in range(n_slots):
            if c_face[c] < 0:
                continue
            # tributary length, blended with the runner-up face at a shared vertex (weight
            # w2 = ramp(d1 / d2): a half where the two depths are equal and the shallowest
            # switches, none below d1 / d2 = BLEND_FROM), so l does not jump at the switch
            p1 = c_depth[c]
            length, energy_length = _tributary(x, faces, node_face_ptr, node_face_ids, face_length, k, i, p1,
                                               c_lnx[c], c_lny[c], c_mnx[c], c_mny[c], c_across[c])
            second = c2_face[c]
            a1 = 1.0            # weights of the two contacts' tributary lengths
            a2 = 0.0
            blend_force = 0.0
            # a face contact fades out over the projection tolerance at the ends of its span,
            # where it stops being a candidate (span_taper): into the runner-up at a shared
            # vertex if there is one, to nothing otherwise, so l does not jump there
            t1 = c_taper[c]
            if (second >= 0 and second != c_face[c] and c2_depth[c] > 0.0
                    and (p1 > BLEND_FROM * c2_depth[c] or t1 < 1.0) and _shares_node(faces, c_face[c], second)):
                p2 = c2_depth[c]
                t2 = c2_taper[c]
                length2, energy_length2 = _tributary(x, faces, node_face_ptr, node_face_ids, face_length, k, i,
                                                     p1, c2_lnx[c], c2_lny[c], c2_mnx[c], c2_mny[c], c2_across[c])
                length, energy_length, a1, a2, blend_force, du_dt1, du_dt2 = blend_tributary(
                    p1, p2, length, energy_length, length2, energy_length2, kn, t1, t2)
                # the fades move with the nodes
                if c_fades[c]:
                    _add_taper_gradient(x, faces, i, c_face[c], c_xs[c], du_dt1, contact_force)
                if c2_fades[c]:
                    _add_taper_gradient(x, faces, i, second, c2_xs[c], du_dt2, contact_force)
            elif t1 < 1.0:
                _add_taper_gradient(x, faces, i, c_face[c], c_xs[c], 0.5 * kn * p1 * p1 * energy_length,
                                    contact_force)
                a1 = t1
                length *= t1
                energy_length *= t1
            e_stored, e_dissipated, anchor = _apply_contact(
                x, faces, k, i, c_face[c], p1, c_xi[c], c_xs[c], c_nx[c], c_ny[c], c_anchor[c],
                length, energy_length, kn, ks, cf, friction, contact_force)
            # the rest of the gradient of U: the tributary length moves with the node's own
            # faces and with the touched surface's normal (contact_length_gradient)
            gx, gy = contact_length_gradient(x, faces, node_face_ptr, node_face_ids, face_length, k, i, p1,
                                             c_lnx[c], c_lny[c], kn * a1 * (1.0 - c_across[c]), contact_force)
            if c_corner[c] and c_xs[c] == c_xi[c]:     # a wedge vertex contact
                gmx, gmy = contact_length_gradient(x, faces, node_face_ptr, node_face_ids, face_length, k, i, p1,
                                                   c_mnx[c], c_mny[c], kn * a1 * c_across[c], contact_force)
                face_l, face_m = _wedge_faces(face_prev, face_next, c_face[c], c_xi[c])
                _add_normal_gradient(x, faces, i, face_l, 0.0, c_lnx[c], c_lny[c], gx, gy, contact_force)
                _add_normal_gradient(x, faces, i, face_m, 0.0, c_mnx[c], c_mny[c], gmx, gmy, contact_force)
                _add_across_gradient(x, faces, node_face_ptr, node_face_ids, face_length, k, i, face_l, face_m,
                                     p1, c_lnx[c], c_lny[c], c_mnx[c], c_mny[c], kn * a1, contact_force)
            else:       # l is taken against the face's normal (also in the tolerance band)
                _add_normal_gradient(x, faces, i, c_face[c], c_xi[c], c_lnx[c], c_lny[c], gx, gy, contact_force)
            if a2 > 0.0:
                gx, gy = contact_length_gradient(x, faces, node_face_ptr, node_face_ids, face_length, k, i, p1,
                                                 c2_lnx[c], c2_lny[c], kn * a2 * (1.0 - c2_across[c]), contact_force)
                if c2_corner[c] and c2_xs[c] == c2_xi[c]:
                    gmx, gmy = contact_length_gradient(x, faces, node_face_ptr, node_face_ids, face_length, k, i,
                                                       p1, c2_mnx[c], c2_mny[c], kn * a2 * c2_across[c],
                                                       contact_force)
                    face_l, face_m = _wedge_faces(face_prev, face_next, second, c2_xi[c])
                    _add_normal_gradient(x, faces, i, face_l, 0.0, c2_lnx[c], c2_lny[c], gx, gy, contact_force)
                    _add_normal_gradient(x, faces, i, face_m, 0.0, c2_mnx[c], c2_mny[c], gmx, gmy, contact_force)
                    _add_across_gradient(x, faces, node_face_ptr, node_face_ids, face_length, k, i, face_l, face_m,
                                         p1, c2_lnx[c], c2_lny[c], c2_mnx[c], c2_mny[c], kn * a2, contact_force)
                else:
                    _add_normal_gradient(x, faces, i, second, c2_xi[c], c2_lnx[c], c2_lny[c], gx, gy, contact_force)
            if blend_force != 0.0:
                # the ramp's d(p1 / p2)/dx = dp1/dx / p2 - p1 dp2/dx / p2^2, with dp/dx_i = -n and
                # (1 - xi) n, xi n at the face's ends a, b (the vertex for a corner contact)
                _add_depth_gradient(faces, i, c_face[c], c_xi[c], c_nx[c], c_ny[c], -blend_force, contact_force)
                _add_depth_gradient(faces, i, second, c2_xi[c], c2_nx[c], c2_ny[c], blend_force * p1 / c2_depth[c],
                                    contact_force)
            stored += e_stored
            dissipated += e_dissipated
            slot_face[k, c] = c_face[c]
            slot_anchor[k, c] = anchor
    return stored, dissipated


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
def span_taper(xs):
    """(t, dt/dxs): t = 1 within a face's span (0 <= xs <= 1), falling smoothly to 0 at the
    edge of the tolerance band beyond its ends (xs = -PROJECTION_TOLERANCE or
    1 + PROJECTION_TOLERANCE)."""
    if 0.0 <= xs <= 1.0:
        return 1.0, 0.0
    overshoot = xs - 1.0 if xs > 1.0 else -xs
    step, slope = smoothstep(overshoot / PROJECTION_TOLERANCE)
    sign = -1.0 if xs > 1.0 else 1.0
    return 1.0 - step, sign * slope / PROJECTION_TOLERANCE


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
def _tributary(x, faces, node_face_ptr, node_face_ids, face_length, k, i, depth, nx, ny, mx, my, across):
    """``contact_length`` against normal n, blended with normal m by ``across`` (a vertex
    contact: (1 - across) l(n) + across l(m)); against n alone when across = 0."""
    length, energy = contact_length(x, faces, node_face_ptr, node_face_ids, face_length, k, i, depth, nx, ny)
    if across > 0.0:
        length2, energy2 = contact_length(x, faces, node_face_ptr, node_face_ids, face_length, k, i, depth, mx, my)
        length = (1.0 - across) * length + across * length2
        energy = (1.0 - across) * energy + across * energy2
    return length, energy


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


@njit(inline="always", **JIT_FLAGS)
def _add_normal_gradient(x, faces, i, f, xi, nx, ny, gx, gy, contact_force):
    """contact_force -= G . dn/dx for the normal n of face f (node i's contact): it turns with
    the face's ends, dn = t (-n . d(x_b - x_a)) / L. (At a reflex vertex the tributary length
    is blended across the wedge between the two faces' normals, and it is called for each.)"""
    a = faces[f, 0]
    b = faces[f, 1]
    length = math.sqrt((x[b, 0] - x[a, 0]) ** 2 + (x[b, 1] - x[a, 1]) ** 2)
    gt = (gx * -ny + gy * nx) / length          # G . t / L, t = (-n_y, n_x)
    contact_force[b, 0] += gt * nx
    contact_force[b, 1] += gt * ny
    contact_force[a, 0] -= gt * nx
    contact_force[a, 1] -= gt * ny


@njit(inline="always", **JIT_FLAGS)
def _in_reflex_wedge(x, i, vertex, dx, dy, gx, gy, ends_here):
    """Whether node i lies in the wedge of a reflex vertex: face f (direction (dx, dy)) and its
    neighbour g ((gx, gy)) meet at ``vertex`` (f ends there if ``ends_here``, else starts), the
    boundary turns right there (cross(first, second) < 0), and i lies beyond g's span too.
    Only there is the nearest boundary point the vertex: where the two faces are in line the
    neighbour's own span covers the node (the distance to the vertex, with its normal pointing
    at it, differed from the distance to the line and the contact energy jumped at the
    switch), and elsewhere the nearest point lies on the neighbour (a vertex contact there
    jumped in with a depth and normal unlike it)."""
    turn = dx * gy - dy * gx if ends_here else gx * dy - gy * dx
    if not turn < 0.0:
        return False
    along = (x[i, 0] - x[vertex, 0]) * gx + (x[i, 1] - x[vertex, 1]) * gy
    return along < 0.0 if ends_here else along > 0.0


@njit(inline="always", **JIT_FLAGS)
def _wedge_faces(face_prev, face_next, f, xi):
    """(face of normal l, face of normal m) of a wedge vertex contact at the end xi (0 or 1) of
    face f: the face that ends at the vertex and the one that starts there."""
    if xi >= 1.0:
        return f, face_next[f]
    return face_prev[f], f


@njit(inline="always", **JIT_FLAGS)
def _add_across_gradient(x, faces, node_face_ptr, node_face_ids, face_length, k, i, face_l, face_m, p, lnx, lny,
                         mnx, mny, scale, contact_force):
    """contact_force -= dU/d(across) d(across)/dx for a wedge vertex contact of node i (row k)
    at the vertex v where face_l ends and face_m starts, U = scale (p^2 / 2)
    ((1 - across) le(l) + across le(m)), l and m those faces' normals.

    across = u / (u + w), u = r . t_l how far the node lies beyond the end of face_l, w = -r . t_m
    how far before the start of face_m, r = x_i - x_v, t = (-n_y, n_x); d(across) =
    (w du - u dw) / (u + w)^2 with du = t_l . (dx_i - dx_v) + (r . l) l . (dx_v - dx_a) / L_l
    (t_l turns with face_l = (a, v)) and dw likewise with face_m = (v, b). Without this term the
    force in the wedge was off by up to half, and it created energy as nodes moved across a
    reflex corner of a crushed packing."""
    vertex = faces[face_l, 1]
    rx = x[i, 0] - x[vertex, 0]
    ry = x[i, 1] - x[vertex, 1]
    tlx, tly = -lny, lnx
    tmx, tmy = -mny, mnx
    u = rx * tlx + ry * tly
    w = -(rx * tmx + ry * tmy)
    if not (u > 0.0 and w > 0.0):
        return              # on an edge of the wedge across is 0 or 1 and flat (max(., 0) in its definition)
    le_l = contact_length(x, faces, node_face_ptr, node_face_ids, face_length, k, i, p, lnx, lny)[1]
    le_m = contact_length(x, faces, node_face_ptr, node_face_ids, face_length, k, i, p, mnx, mny)[1]
    du = scale * 0.5 * p * p * (le_m - le_l) / ((u + w) * (u + w))
    cu = du * w             # dU/du
    cw = -du * u            # dU/dw
    # node i and the vertex through r
    gx = cu * tlx - cw * tmx
    gy = cu * tly - cw * tmy
    contact_force[i, 0] -= gx
    contact_force[i, 1] -= gy
    contact_force[vertex, 0] += gx
    contact_force[vertex, 1] += gy
    # face_l's far end a and the vertex through t_l: du = (r . l) l . (dx_v - dx_a) / L_l
    a = faces[face_l, 0]
    length_l = math.sqrt((x[vertex, 0] - x[a, 0]) ** 2 + (x[vertex, 1] - x[a, 1]) ** 2)
    ql = cu * (rx * lnx + ry * lny) / length_l
    contact_force[vertex, 0] -= ql * lnx
    contact_force[vertex, 1] -= ql * lny
    contact_force[a, 0] += ql * lnx
    contact_force[a, 1] += ql * lny
    # face_m's far end b and the vertex through t_m: dw = -(r . m) m . (dx_b - dx_v) / L_m
    b = faces[face_m, 1]
    length_m = math.sqrt((x[b, 0] - x[vertex, 0]) ** 2 + (x[b, 1] - x[vertex, 1]) ** 2)
    qm = -cw * (rx * mnx + ry * mny) / length_m
    contact_force[b, 0] -= qm * mnx
    contact_force[b, 1] -= qm * mny
    contact_force[vertex, 0] += qm * mnx
    contact_force[vertex, 1] += qm * mny


@njit(inline="always", **JIT_FLAGS)
def _add_taper_gradient(x, faces, i, f, xs, scale, contact_force):
    """contact_force -= scale * d(span_taper)/dx for node i's projection xs on face f = (a, b)
    (nonzero only in the tolerance band beyond an end): xs = r.d / d.d with r = x_i - x_a and
    d = x_b - x_a, so dxs/dx_i = d / d.d, dxs/dx_b = (r - 2 xs d) / d.d, dxs/dx_a = -(both)."""
    slope = span_taper(xs)[1]
    if slope == 0.0:
        return
    a = faces[f, 0]
    b = faces[f, 1]
    dx = x[b, 0] - x[a, 0]
    dy = x[b, 1] - x[a, 1]
    rx = x[i, 0] - x[a, 0]
    ry = x[i, 1] - x[a, 1]
    dd = dx * dx + dy * dy
    c = scale * slope / dd
    ix = c * dx
    iy = c * dy
    bx = c * (rx - 2.0 * xs * dx)
    by = c * (ry - 2.0 * xs * dy)
    contact_force[i, 0] -= ix
    contact_force[i, 1] -= iy
    contact_force[b, 0] -= bx
    contact_force[b, 1] -= by
    contact_force[a, 0] += ix + bx
    contact_force[a, 1] += iy + by


@njit(inline="always", **JIT_FLAGS)
def _add_depth_gradient(faces, i, f, xi, nx, ny, scale, contact_force):
    """contact_force += scale * dp/dx for the depth p of node i behind face f (projection xi,
    normal n): -n on node i, (1 - xi) n and xi n on the face's ends."""
    contact_force[i, 0] -= scale * nx
    contact_force[i, 1] -= scale * ny
    a = faces[f, 0]
    b = faces[f, 1]
    contact_force[a, 0] += scale * (1.0 - xi) * nx
    contact_force[a, 1] += scale * (1.0 - xi) * ny
    contact_force[b, 0] += scale * xi * nx
    contact_force[b, 1] += scale * xi * ny


@njit(inline="always", **JIT_FLAGS)
def _apply_contact(x, faces, k, i, best, best_depth, xi, xs, best_nx, best_ny, anchor, length, energy_length,
                   kn, ks, cf, friction, contact_force):
    """Forces of one node-to-face contact of node i (boundary row k) on face ``best`` at
    depth ``best_depth`` [m], projection ``xi`` (clipped to [0, 1]; ``xs`` unclipped), surface normal (best_nx, best_ny), shear
    anchor ``anchor`` and tributary lengths (``contact_length``: ``length`` for the forces,
    ``energy_length`` for the normal spring's potential); adds the forces to contact_force and
    returns (stored energy, dissipation, new anchor) [J/m]."""
    stored = 0.0
    dissipated = 0.0
    a = faces[best, 0]
    b = faces[best, 1]
    # outward normal of the touched surface, and the tangent of the shear spring
    nx = best_nx
    ny = best_ny
    tx = -ny
    ty = nx
    sigma_n = kn * best_depth
    # elastic tangential spring between the node and its anchor (stick point) on the face:
    # s = (xi - xi_0) L; a position-based spring conserves energy exactly while sticking
    face_len = math.sqrt((x[b, 0] - x[a, 0]) ** 2 + (x[b, 1] - x[a, 1]) ** 2)
    tau = 0.0
    if ks > 0.0:
        stretch = (xs - anchor) * face_len
        tau, new_stretch, slipping = capped_spring(stretch, ks, cf + friction * sigma_n)
        if slipping:
            dissipated += abs(tau) * abs(stretch - new_stretch) * length
            anchor = xs - new_stretch / face_len
    # normal reaction with the node's projection xi, tangential with the anchor's: each
    # is the gradient of its spring energy with respect to the face nodes
    normal_x = length * sigma_n * nx
    normal_y = length * sigma_n * ny
    shear_x = length * tau * tx
    shear_y = length * tau * ty
    contact_force[i, 0] += normal_x + shear_x
    contact_force[i, 1] += normal_y + shear_y
    contact_force[a, 0] -= (1.0 - xi) * normal_x + (1.0 - anchor) * shear_x
    contact_force[a, 1] -= (1.0 - xi) * normal_y + (1.0 - anchor) * shear_y
    contact_force[b, 0] -= xi * normal_x + anchor * shear_x
    contact_force[b, 1] -= xi * normal_y + anchor * shear_y
    stored += 0.5 * energy_length * kn * best_depth * best_depth
    if ks > 0.0:
        stored += 0.5 * length * tau * tau / ks
    return stored, dissipated, anchor


def empty_shear_history(n_boundary: int, n_slots: int = 4):
    """Fresh (slot_face (B, S) int64 = -1, slot_anchor (B, S) float64 = 0) arrays."""
    return np.full((n_boundary, n_slots), -1, np.int64), np.zeros((n_boundary, n_slots))
