"""Corotational constant-strain triangle (CST) kernels, plane strain, unit thickness.

For element e with reference shape-function gradients g_a = dN_a/dX (a = 0, 1, 2) and
current node positions x_a:

    F = sum_a x_a (x) g_a                         deformation gradient (2x2)
    F = R U                                       closed-form 2-D polar decomposition:
        p = F00 + F11, q = F10 - F01, cos = p/r, sin = q/r, r = sqrt(p^2 + q^2)
    eps = U - I                                   Biot strain in the rotated frame
    S = lam tr(eps) I + 2 mu eps,  S_zz = lam tr(eps)   (plane strain, eps_zz = 0)
    P = R (S + S_d)                               first Piola stress
    f_a = -A0 P g_a                               internal nodal force

P = R S is the exact derivative of W = A0/2 eps:C:eps with respect to F for an isotropic
linear C (S commutes with U), so the element is hyperelastic, objective and conserves energy.
The stored stress is R S R^T (S rotated back to the global frame), which equals the Cauchy
stress to first order in the strain; a rigid rotation leaves it at round-off.

Stiffness-proportional Rayleigh damping adds S_d = beta C : D, D = sym(R^T Fdot),
Fdot = sum_a v_a (x) g_a, the rate of deformation seen in the rotated frame, with the lagged
velocity v_{n-1/2}. Its dissipation is the work of the damping forces of step n in central
differences, A0 S_d,n : D_n((v_{n-1/2} + v_{n+1/2}) / 2) dt: half with v_{n-1/2} at step n and
half with v_{n+1/2} at step n+1, from the stored R_n and S_d,n (``damping_stress``). Counting
A0 S_d : D(v_{n-1/2}) dt instead overstates it wherever the motion rings near the highest
mesh frequency (velocity changing sign every step, as free fragments do), by up to 2x.
"""

import numpy as np
from numba import njit, prange

from fragdem.kernels.options import JIT_FLAGS, PARALLEL_JIT_FLAGS
from fragdem.kernels.viscoplastic import perzyna_update


# inline="always" on helpers that take arrays: a real call in the parallel loop would
# incref/decref every array it is passed (atomic operations on shared counters)
@njit(inline="always", **JIT_FLAGS)
def deformation(x, v, triangles, grad_n, e):
    """Element e's rotation and strain: (cos, sin, exx, eyy, exy, Fdot00, Fdot01, Fdot10, Fdot11),
    with (exx, eyy, exy) the Biot strain U - I in the rotated frame and Fdot the velocity
    gradient sum_a v_a (x) g_a in the global frame."""
    f00 = 0.0
    f01 = 0.0
    f10 = 0.0
    f11 = 0.0
    d00 = 0.0
    d01 = 0.0
    d10 = 0.0
    d11 = 0.0
    for a in range(3):
        node = triangles[e, a]
        gx = grad_n[e, a, 0]
        gy = grad_n[e, a, 1]
        f00 += x[node, 0] * gx
        f01 += x[node, 0] * gy
        f10 += x[node, 1] * gx
        f11 += x[node, 1] * gy
        d00 += v[node, 0] * gx
        d01 += v[node, 0] * gy
        d10 += v[node, 1] * gx
        d11 += v[node, 1] * gy
    p = f00 + f11
    q = f10 - f01
    r = np.sqrt(p * p + q * q)
    c = p / r
    s = q / r
    # U = R^T F (symmetric up to round-off; symmetrise the shear)
    u00 = c * f00 + s * f10
    u11 = -s * f01 + c * f11
    u_shear = 0.5 * ((c * f01 + s * f11) + (-s * f00 + c * f10))
    return c, s, u00 - 1.0, u11 - 1.0, u_shear, d00, d01, d10, d11


@njit(inline="always", **JIT_FLAGS)
def finish_element(e, c, s, sxx, syy, szz, sxy, d00, d01, d10, d11, grad_n, area0, lam, mu, beta, dt,
                   stress, elem_force, damping_energy, damping_stress):
    """Store the stress R S R^T of element e, add its stiffness damping and write its corner forces
    (module docstring); S = (sxx, syy, szz, sxy) in the rotated frame."""
    cc = c * c
    ss = s * s
    cs = c * s
    stress[e, 0] = cc * sxx - 2.0 * cs * sxy + ss * syy
    stress[e, 1] = ss * sxx + 2.0 * cs * sxy + cc * syy
    stress[e, 2] = szz
    stress[e, 3] = cs * (sxx - syy) + (cc - ss) * sxy
    if beta > 0.0:
        # second half of the last step's dissipation: its S_d on these velocities, in its frame
        cp = damping_stress[e, 0]
        sp = damping_stress[e, 1]
        pxx = cp * d00 + sp * d10
        pyy = -sp * d01 + cp * d11
        pxy = 0.5 * ((cp * d01 + sp * d11) + (-sp * d00 + cp * d10))
        last = damping_stress[e, 2] * pxx + damping_stress[e, 3] * pyy + 2.0 * damping_stress[e, 4] * pxy
        # D = sym(R^T Fdot)
        dxx = c * d00 + s * d10
        dyy = -s * d01 + c * d11
        dxy = 0.5 * ((c * d01 + s * d11) + (-s * d00 + c * d10))
        dtrace = dxx + dyy
        bxx = beta * (lam * dtrace + 2.0 * mu * dxx)
        byy = beta * (lam * dtrace + 2.0 * mu * dyy)
        bxy = beta * 2.0 * mu * dxy
        damping_energy[e] += 0.5 * dt * area0[e] * (last + bxx * dxx + byy * dyy + 2.0 * bxy * dxy)
        damping_stress[e, 0] = c
        damping_stress[e, 1] = s
        damping_stress[e, 2] = bxx
        damping_stress[e, 3] = byy
        damping_stress[e, 4] = bxy
        sxx += bxx
        syy += byy
        sxy += bxy
    # P = R S
    p00 = c * sxx - s * sxy
    p01 = c * sxy - s * syy
    p10 = s * sxx + c * sxy
    p11 = s * sxy + c * syy
    a0 = area0[e]
    for a in range(3):
        gx = grad_n[e, a, 0]
        gy = grad_n[e, a, 1]
        elem_force[e, a, 0] = -a0 * (p00 * gx + p01 * gy)
        elem_force[e, a, 1] = -a0 * (p10 * gx + p11 * gy)


@njit(**PARALLEL_JIT_FLAGS)
def element_forces(x, v, triangles, grad_n, area0, lam, mu, beta, dt, stress, elem_force, damping_energy,
                   damping_stress):
    """Internal (elastic + stiffness-damping) nodal forces of every element.

    x, v: (n, 2) float64 current positions [m] and velocities [m/s] (v at t - dt/2)
    triangles: (m, 3) int64 node ids, counter-clockwise in the reference configuration
    grad_n: (m, 3, 2) float64 reference shape-function gradients [1/m]
    area0: (m,) float64 reference areas [m^2]
    lam, mu: Lame constants [Pa]; beta: stiffness-proportional damping [s]; dt [s]
    stress: (m, 4) float64 out, (xx, yy, zz, xy) [Pa], tension positive
    elem_force: (m, 3, 2) float64 out, force on each corner node [N per m thickness]
    damping_energy: (m,) float64 in/out, accumulated stiffness-damping dissipation [J/m]
    damping_stress: (m, 5) float64 in/out, (cos, sin) of R and S_d (xx, yy, xy) of the last
        call, whose work on this call's velocities completes the last step's dissipation
    """
    for e in prange(triangles.shape[0]):
        c, s, exx, eyy, exy, d00, d01, d10, d11 = deformation(x, v, triangles, grad_n, e)
        trace = exx + eyy
        finish_element(e, c, s, lam * trace + 2.0 * mu * exx, lam * trace + 2.0 * mu * eyy, lam * trace,
                       2.0 * mu * exy, d00, d01, d10, d11, grad_n, area0, lam, mu, beta, dt, stress, elem_force,
                       damping_energy, damping_stress)


@njit(**PARALLEL_JIT_FLAGS)
def prestressed_element_forces(x, v, triangles, grad_n, area0, lam, mu, beta, dt, initial_stress, stress,
                               elem_force, damping_energy, damping_stress):
    """element_forces for elements that start with an in-situ stress: S = S0 + C : eps in the
    rotated frame, so at zero displacement the stress is S0 and a rigid rotation carries it
    along (fragdem.initial says how it enters the energy).

    The forces are the exact derivative of W = A0 (S0 : (U - I) + eps : C : eps / 2). S0 need
    not commute with U, so that derivative is P = R (S - w J) rather than R S, J the rotation
    by 90 degrees: with R = R(theta), dtheta = (R J : dF) / tr U and d(R^T) = -J R^T dtheta,
    d(S0 : U) = R S0 : dF - (S0 : J U) dtheta, so w = S0 : J U / tr U = (exy (S0yy - S0xx) +
    S0xy (exx - eyy)) / (2 + exx + eyy) (C : eps commutes with U and adds nothing). Without
    it the spin's work on the strain through S0 would be missing from the balance (1e-3 of
    the energy exchanged at strains and rotations of 1e-3).

    initial_stress: (m, 4) float64 S0 (xx, yy, zz, xy) [Pa]. Other arguments as element_forces,
    which is kept free of this array so that the step of a model without one reads nothing more.
    """
    for e in prange(triangles.shape[0]):
        c, s, exx, eyy, exy, d00, d01, d10, d11 = deformation(x, v, triangles, grad_n, e)
        trace = exx + eyy
        s0xx, s0yy, s0xy = initial_stress[e, 0], initial_stress[e, 1], initial_stress[e, 3]
        finish_element(e, c, s, s0xx + lam * trace + 2.0 * mu * exx, s0yy + lam * trace + 2.0 * mu * eyy,
                       initial_stress[e, 2] + lam * trace, s0xy + 2.0 * mu * exy, d00, d01, d10, d11, grad_n, area0,
                       lam, mu, beta, dt, stress, elem_force, damping_energy, damping_stress)
        # the skew part: P gains R (-w J) = w [[s, c], [-c, s]]
        w = (exy * (s0yy - s0xx) + s0xy * (exx - eyy)) / (2.0 + trace)
        q00, q01 = w * s, w * c
        a0 = area0[e]
        for a in range(3):
            gx = grad_n[e, a, 0]
            gy = grad_n[e, a, 1]
            elem_force[e, a, 0] -= a0 * (q00 * gx + q01 * gy)
            elem_force[e, a, 1] -= a0 * (-q01 * gx + q00 * gy)


@njit(**PARALLEL_JIT_FLAGS)
def viscoplastic_element_forces(x, v, triangles, grad_n, area0, lam, mu, beta, dt, params, soft_strain,
                                soft_cohesion, soft_friction, soft_tensile, strain, vp_strain, vp_rate,
                                vp_history, vp_work, stress, elem_force, damping_energy, damping_stress):
    """element_forces for an elastic-viscoplastic material: S = D (eps - eps_vp), with eps_vp
    advanced by fragdem.kernels.viscoplastic.perzyna_update in the rotated frame (so it is
    objective, as the strain is).

    params: (N_VP,) viscoplastic parameters; soft_*: (k,) softening tables (effective vp strain,
    c [Pa], phi [rad], tensile-strength factor); strain: (m, 3) rotated strain of the last call;
    vp_strain, vp_rate: (m, 4) rotated eps_vp and its rate at the last stress; vp_history:
    (m, N_VH) effective vp strain, dissipation density [J/m^3], tensile-strength factor;
    vp_work: (m, N_WORK) scratch of the Omega > 0 update.
    Other arguments as element_forces.
    """
    for e in prange(triangles.shape[0]):
        c, s, exx, eyy, exy, d00, d01, d10, d11 = deformation(x, v, triangles, grad_n, e)
        sxx, syy, szz, sxy = perzyna_update(e, exx, eyy, exy, strain, vp_strain, vp_rate, vp_history,
                                            lam, mu, dt, params, soft_strain, soft_cohesion, soft_friction,
                                            soft_tensile, vp_work)
        finish_element(e, c, s, sxx, syy, szz, sxy, d00, d01, d10, d11, grad_n, area0, lam, mu, beta, dt, stress,
                       elem_force, damping_energy, damping_stress)


@njit(**PARALLEL_JIT_FLAGS)
def gather_node_forces(node_elem_range, node_elem_id, node_elem_corner, elem_force, node_force):
    """Sum element corner forces into nodes, one node per iteration (no write races).

    node_elem_range: (n, 2) int64 each node's incidences [start, stop) in node_elem_id,
    node_elem_corner (int64: element id and local corner 0..2, in ascending element order)
    elem_force: (m, 3, 2) float64 [N/m]; node_force: (n, 2) float64 out [N/m]
    """
    n_nodes = node_elem_range.shape[0]
    for i in prange(n_nodes):
        fx = 0.0
        fy = 0.0
        for k in range(node_elem_range[i, 0], node_elem_range[i, 1]):
            e = node_elem_id[k]
            a = node_elem_corner[k]
            fx += elem_force[e, a, 0]
            fy += elem_force[e, a, 1]
        node_force[i, 0] = fx
        node_force[i, 1] = fy


@njit(**JIT_FLAGS)
def strain_energy(stress, area0, youngs_modulus, poissons_ratio):
    """Elastic strain energy sum_e A0 sigma:eps_e/2 [J/m], eps_e = C^-1 sigma the elastic strain
    (eps_e,zz = 0 for an elastic material; -eps_vp,zz once it has flowed).

    stress: (m, 4) float64 (xx, yy, zz, xy) [Pa]. The sum is serial so it is reproducible.
    """
    total = 0.0
    inv_e = 1.0 / youngs_modulus
    nu = poissons_ratio
    for e in range(stress.shape[0]):
        sxx = stress[e, 0]
        syy = stress[e, 1]
        szz = stress[e, 2]
        sxy = stress[e, 3]
        exx = (sxx - nu * (syy + szz)) * inv_e
        eyy = (syy - nu * (sxx + szz)) * inv_e
        ezz = (szz - nu * (sxx + syy)) * inv_e
        gxy = 2.0 * (1.0 + nu) * sxy * inv_e
        total += 0.5 * area0[e] * (sxx * exx + syy * eyy + szz * ezz + sxy * gxy)
    return total
