"""Perzyna viscoplasticity with a Mohr-Coulomb yield function (paper eqs 2-6, 15-19).

Stresses and strains are tensor components (xx, yy, zz, xy), tension positive; the inner
product is A:B = Axx Bxx + Ayy Byy + Azz Bzz + 2 Axy Bxy, and a "gradient" G of a scalar f
is written so that df = G:dsigma (G_xy is half the derivative by the shear component).

Yield function (eq 5), exact Mohr-Coulomb, with p = I1/3, sbar = sqrt(J2) and the Lode
angle theta = asin(-3 sqrt(3) J3 / (2 sbar^3)) / 3 in [-30, 30] deg:

    F = p sin(phi) + sbar (cos(theta) - sin(theta) sin(phi) / sqrt(3)) - c cos(phi)

and the optional tension cut-off (Rankine) F_T = sigma_max - sigma_T, sigma_max the largest
of the in-plane principal stresses and sigma_zz.

Flow direction. The exact surface has edges at theta = +-30 deg and an apex, where its
normal is not unique (any direction in the cone of the adjacent normals is admissible). The
flow direction N is the gradient of a rounded surface that equals the exact one away from
those places, so F itself stays exact (F = 0 on the Mohr-Coulomb surface to round-off) and N
is finite and continuous everywhere:
  - edges: K(theta) = A - B sin(3 theta) for |theta| > ROUNDING_LODE_ANGLE (Abbo & Sloan 1995),
    matching K and dK/dtheta at the rounding angle;
  - apex: for q = sbar K(theta) < q0 = APEX_ROUNDING F0 the deviatoric part of N is scaled
    by q / q0 (the slope of q0/2 + q^2/(2 q0), which joins q with value and slope at q0), so N
    tends to the pure volumetric sin(phi)/3 I at the apex;
  - cut-off: sigma_max is rounded by hyperbolas of radius CUTOFF_ROUNDING F0 between the
    in-plane principal stresses and between s_1 and sigma_zz.
Away from these zones N = dF/dsigma exactly (associative flow).

Rate (eqs 2-4, with the Koiter sum over the active surfaces):

    d(eps_vp)/dt = gamma [<Phi(F)> N + <Phi(F_T)> N_T],
    Phi = (F/F0)^n  (power)  or  exp(M F/F0) - 1  (exponential),  F0 = c0 cos(phi0)

F0 is the peak value (it normalises the overstress; with softening c may go to zero).

Softening: c, phi and a factor on the tensile strength (the cut-off here, and sigma_T(A) of
the fragmentation criterion) are piecewise linear in the effective viscoplastic strain
eps_eff = sum sqrt(2/3 d(eps_vp):d(eps_vp)), evaluated at the start of each step.
"""

import math

import numpy as np
from numba import njit

from fragdem.kernels.enumerations import (FLOW_POWER, VH_DISSIPATION, VH_EFFECTIVE, VH_TENSILE_FACTOR,
                                          VP_COHESION, VP_COMPRESSIVE_ONLY, VP_COS_PHI, VP_CUTOFF, VP_EXPONENT,
                                          VP_F0, VP_FLOW, VP_FLUIDITY, VP_OMEGA, VP_SIN_PHI, W_JAC, W_RHS,
                                          W_SYSTEM)
from fragdem.kernels.options import JIT_FLAGS

ROUNDING_LODE_ANGLE = math.radians(29.0)
"""Lode angle beyond which the flow direction follows the rounded edge (Abbo & Sloan use 25-30 deg)."""
APEX_ROUNDING = 0.05
"""q0 / F0 of the apex rounding of the flow direction."""
CUTOFF_ROUNDING = 0.05
"""Radius / F0 of the hyperbolic rounding of sigma_max in the cut-off's flow direction."""
JACOBIAN_STEP = 1e-7
"""Relative stress step of the forward differences that give H = d(rate)/d(sigma) (eq 19)."""
# Helpers that take arrays are inlined: a real call inside the parallel element loop would
# incref/decref each array it is passed, atomically, on counters shared by the threads.
SQRT3 = math.sqrt(3.0)


@njit(inline="always", **JIT_FLAGS)
def interpolate(points, values, x):
    """Piecewise-linear values(x) through (points, values), constant beyond the ends."""
    k = points.shape[0]
    if k == 1 or x <= points[0]:
        return values[0]
    if x >= points[k - 1]:
        return values[k - 1]
    j = 1
    while points[j] < x:
        j += 1
    t = (x - points[j - 1]) / (points[j] - points[j - 1])
    return values[j - 1] + t * (values[j] - values[j - 1])


@njit(inline="always", **JIT_FLAGS)
def softened(eff, params, soft_strain, soft_cohesion, soft_friction, soft_tensile):
    """(sin phi, cos phi, c, cut-off sigma_T, tensile factor) at effective vp strain eff; the
    peak values (no interpolation, no trigonometry) before any flow."""
    if eff == 0.0:
        return params[VP_SIN_PHI], params[VP_COS_PHI], params[VP_COHESION], params[VP_CUTOFF], 1.0
    phi = interpolate(soft_strain, soft_friction, eff)
    factor = interpolate(soft_strain, soft_tensile, eff)
    return (math.sin(phi), math.cos(phi), interpolate(soft_strain, soft_cohesion, eff), params[VP_CUTOFF] * factor,
            factor)


@njit(**JIT_FLAGS)
def mohr_coulomb(sxx, syy, szz, sxy, sin_phi, cos_phi, cohesion, apex):
    """(F, N_xx, N_yy, N_zz, N_xy): the exact Mohr-Coulomb F (eq 5) [Pa] and the rounded flow
    direction N (module docstring); apex = q0 [Pa].

    F is evaluated in principal stresses, F = (s1 - s3)/2 + (s1 + s3)/2 sin(phi) - c cos(phi)
    with s1 >= s2 >= s3 the in-plane pair and sigma_zz sorted (identical to eq 5, and free of the
    asin of the Lode angle, which loses half the digits near the edges). Where
    |theta| <= ROUNDING_LODE_ANGLE, tan(theta) = (2 s2 - s1 - s3) / (sqrt(3) (s1 - s3)), the
    direction is the exact gradient (1 + sin phi)/2 e1 e1 - (1 - sin phi)/2 e3 e3; beyond, the
    Abbo-Sloan edge rounding in invariants.
    """
    centre = 0.5 * (sxx + syy)
    half = 0.5 * (sxx - syy)
    rho = math.sqrt(half * half + sxy * sxy)
    major = centre + rho
    minor = centre - rho
    s1 = max(major, szz)
    s3 = min(minor, szz)
    s2 = centre + centre + szz - s1 - s3
    p = (sxx + syy + szz) / 3.0
    value = 0.5 * (s1 - s3) + 0.5 * (s1 + s3) * sin_phi - cohesion * cos_phi
    volumetric = sin_phi / 3.0
    spread = s1 - s3
    if spread <= 1e-14 * (abs(p) + cohesion + apex):
        return value, volumetric, volumetric, volumetric, 0.0
    theta = math.atan((2.0 * s2 - s1 - s3) / (SQRT3 * spread))
    # q = sbar K(theta) = (s1 - s3)/2 + ((s1 + s3)/2 - p) sin(phi); below q0 the apex rounding
    # scales the deviatoric part of N by dq_rounded/dq = q / q0
    q = 0.5 * spread + (0.5 * (s1 + s3) - p) * sin_phi
    weight = 1.0 if q >= apex else q / apex
    if abs(theta) <= ROUNDING_LODE_ANGLE:
        a1 = 0.5 * (1.0 + sin_phi)
        a3 = -0.5 * (1.0 - sin_phi)
        nxx = 0.0
        nyy = 0.0
        nzz = 0.0
        nxy = 0.0
        # e e of the in-plane principal directions: major (1/2 + h/2rho, 1/2 - h/2rho, xy/2rho)
        cos2 = half / rho if rho > 0.0 else 1.0
        sin2 = sxy / rho if rho > 0.0 else 0.0
        if s1 == szz:
            nzz += a1
        else:
            nxx += a1 * 0.5 * (1.0 + cos2)
            nyy += a1 * 0.5 * (1.0 - cos2)
            nxy += a1 * 0.5 * sin2
        if s3 == szz and s1 != szz:
            nzz += a3
        else:
            nxx += a3 * 0.5 * (1.0 - cos2)
            nyy += a3 * 0.5 * (1.0 + cos2)
            nxy -= a3 * 0.5 * sin2
        return (value, volumetric + weight * (nxx - volumetric), volumetric + weight * (nyy - volumetric),
                volumetric + weight * (nzz - volumetric), weight * nxy)
    dxx = sxx - p
    dyy = syy - p
    dzz = szz - p
    j2 = 0.5 * (dxx * dxx + dyy * dyy + dzz * dzz) + sxy * sxy
    sbar = math.sqrt(j2)
    sin3 = math.sin(3.0 * theta)
    sign = 1.0 if theta > 0.0 else -1.0
    tt = ROUNDING_LODE_ANGLE
    a = math.cos(tt) / 3.0 * (3.0 + math.tan(tt) * math.tan(3.0 * tt)
                              + sign * (math.tan(3.0 * tt) - 3.0 * math.tan(tt)) * sin_phi / SQRT3)
    b = (sign * math.sin(tt) + sin_phi * math.cos(tt) / SQRT3) / (3.0 * math.cos(3.0 * tt))
    c2 = a + 2.0 * b * sin3
    c3 = 1.5 * SQRT3 * b / j2
    # dq/dsigma = c2 d(sbar)/dsigma + c3 dJ3/dsigma; d(sbar)/dsigma = s / (2 sbar), dJ3/dsigma = s.s - 2/3 J2 I
    g = weight * c2 / (2.0 * sbar)
    h = weight * c3
    two_thirds_j2 = 2.0 / 3.0 * j2
    return (value,
            volumetric + g * dxx + h * (dxx * dxx + sxy * sxy - two_thirds_j2),
            volumetric + g * dyy + h * (dyy * dyy + sxy * sxy - two_thirds_j2),
            volumetric + g * dzz + h * (dzz * dzz - two_thirds_j2),
            g * sxy + h * sxy * (dxx + dyy))


@njit(**JIT_FLAGS)
def tension_cutoff(sxx, syy, szz, sxy, strength, radius):
    """(F_T, N_xx, N_yy, N_zz, N_xy): Rankine F_T = sigma_max - sigma_T [Pa] (exact) and the
    rounded flow direction (module docstring); radius [Pa] of the rounding."""
    centre = 0.5 * (sxx + syy)
    half = 0.5 * (sxx - syy)
    rho = math.sqrt(half * half + sxy * sxy)
    value = max(centre + rho, szz) - strength
    rho_r = math.sqrt(rho * rho + radius * radius)
    gap = 0.5 * (centre + rho_r - szz)
    w = 0.5 + 0.5 * gap / math.sqrt(gap * gap + radius * radius)
    return (value, w * (0.5 + 0.5 * half / rho_r), w * (0.5 - 0.5 * half / rho_r), 1.0 - w,
            w * 0.5 * sxy / rho_r)


@njit(**JIT_FLAGS)
def overstress(value, f0, flow, exponent):
    """<Phi(F)> (eqs 3-4), dimensionless."""
    if value <= 0.0:
        return 0.0
    if flow == FLOW_POWER:
        return (value / f0) ** exponent
    return math.exp(exponent * value / f0) - 1.0


@njit(inline="always", **JIT_FLAGS)
def flow_rate(sxx, syy, szz, sxy, params, sin_phi, cos_phi, cohesion, cutoff):
    """(r_xx, r_yy, r_zz, r_xy): the viscoplastic strain rate gamma [<Phi(F)> N + <Phi(F_T)> N_T] [1/s].

    params: (N_VP,) vector; cutoff: current sigma_T of the cut-off [Pa] (inf for none).
    With VP_COMPRESSIVE_ONLY set (scheme brittle-viscoplastic) there is no flow unless both
    in-plane principal stresses are compressive.
    """
    f0 = params[VP_F0]
    # F <= p sin(phi) + sbar max K - c cos(phi), max K = sqrt(1 + sin^2(phi)/3): most points are
    # inside by this bound and need no Lode angle
    p = (sxx + syy + szz) / 3.0
    j2 = (((sxx - syy) ** 2 + (syy - szz) ** 2 + (szz - sxx) ** 2) / 6.0 + sxy * sxy)
    bound = p * sin_phi + math.sqrt(j2 * (1.0 + sin_phi * sin_phi / 3.0)) - cohesion * cos_phi
    if bound < 0.0 and (cutoff == np.inf or max(0.5 * (sxx + syy) + math.sqrt(0.25 * (sxx - syy) ** 2 + sxy * sxy),
                                                szz) < cutoff):
        return 0.0, 0.0, 0.0, 0.0
    gamma = params[VP_FLUIDITY]
    flow = int(params[VP_FLOW])
    exponent = params[VP_EXPONENT]
    value, nxx, nyy, nzz, nxy = mohr_coulomb(sxx, syy, szz, sxy, sin_phi, cos_phi, cohesion, APEX_ROUNDING * f0)
    scale = gamma * overstress(value, f0, flow, exponent)
    rxx = scale * nxx
    ryy = scale * nyy
    rzz = scale * nzz
    rxy = scale * nxy
    if cutoff < np.inf:
        value_t, nxx, nyy, nzz, nxy = tension_cutoff(sxx, syy, szz, sxy, cutoff, CUTOFF_ROUNDING * f0)
        scale_t = gamma * overstress(value_t, f0, flow, exponent)
        rxx += scale_t * nxx
        ryy += scale_t * nyy
        rzz += scale_t * nzz
        rxy += scale_t * nxy
    if params[VP_COMPRESSIVE_ONLY] > 0.0:
        s_max = 0.5 * (sxx + syy) + math.sqrt(0.25 * (sxx - syy) ** 2 + sxy * sxy)
        if s_max >= 0.0:
            return 0.0, 0.0, 0.0, 0.0
    return rxx, ryy, rzz, rxy


@njit(**JIT_FLAGS)
def elastic_stress(exx, eyy, exy, vxx, vyy, vzz, vxy, lam, mu):
    """(sxx, syy, szz, sxy) = D (eps - eps_vp) for the plane-strain total strain (exx, eyy, 0, exy)
    and the viscoplastic strain (vxx, vyy, vzz, vxy)."""
    ezz = -vzz
    axx = exx - vxx
    ayy = eyy - vyy
    trace = axx + ayy + ezz
    return (lam * trace + 2.0 * mu * axx, lam * trace + 2.0 * mu * ayy, lam * trace + 2.0 * mu * ezz,
            2.0 * mu * (exy - vxy))


@njit(inline="always", **JIT_FLAGS)
def solve4(work, e):
    """Solve the 4x4 system work[e, W_SYSTEM:] x = work[e, W_RHS:] in place (the right-hand
    side becomes x): Gaussian elimination with partial pivoting."""
    for col in range(4):
        pivot = col
        for row in range(col + 1, 4):
            if abs(work[e, W_SYSTEM + 4 * row + col]) > abs(work[e, W_SYSTEM + 4 * pivot + col]):
                pivot = row
        if pivot != col:
            for k in range(4):
                held = work[e, W_SYSTEM + 4 * col + k]
                work[e, W_SYSTEM + 4 * col + k] = work[e, W_SYSTEM + 4 * pivot + k]
                work[e, W_SYSTEM + 4 * pivot + k] = held
            held = work[e, W_RHS + col]
            work[e, W_RHS + col] = work[e, W_RHS + pivot]
            work[e, W_RHS + pivot] = held
        for row in range(col + 1, 4):
            factor = work[e, W_SYSTEM + 4 * row + col] / work[e, W_SYSTEM + 4 * col + col]
            for k in range(col, 4):
                work[e, W_SYSTEM + 4 * row + k] -= factor * work[e, W_SYSTEM + 4 * col + k]
            work[e, W_RHS + row] -= factor * work[e, W_RHS + col]
    for col in range(3, -1, -1):
        for k in range(col + 1, 4):
            work[e, W_RHS + col] -= work[e, W_SYSTEM + 4 * col + k] * work[e, W_RHS + k]
        work[e, W_RHS + col] /= work[e, W_SYSTEM + 4 * col + col]


@njit(inline="always", **JIT_FLAGS)
def implicit_correction(e, exx, eyy, exy, previous, vp, rate, eff, lam, mu, dt, params,
                        soft_strain, soft_cohesion, soft_friction, soft_tensile, work):
    """The Omega dt H dsigma part of eq 19 (4 components), for Omega > 0 (eqs 17-19).

    (D^-1 + Omega dt H) dsigma = d(eps) - dt rate_{n-1}, with H = d(rate)/d(sigma) at
    sigma_{n-1} by forward differences of the closed-form rate from the stored rate at
    sigma_{n-1} (relative step JACOBIAN_STEP: H is used only in the linearisation of eq 17,
    where its O(step) error is far below the O(dt) of the scheme); work: (m, N_WORK) scratch,
    row e used.
    """
    omega = params[VP_OMEGA]
    sin_phi, cos_phi, cohesion, cutoff, _ = softened(eff, params, soft_strain, soft_cohesion, soft_friction,
                                                     soft_tensile)
    bxx, byy, bzz, bxy = elastic_stress(previous[e, 0], previous[e, 1], previous[e, 2],
                                        vp[e, 0], vp[e, 1], vp[e, 2], vp[e, 3], lam, mu)
    step = JACOBIAN_STEP * (abs(bxx) + abs(byy) + abs(bzz) + abs(bxy) + params[VP_F0])
    for j in range(4):
        plus = flow_rate(bxx + (step if j == 0 else 0.0), byy + (step if j == 1 else 0.0),
                         bzz + (step if j == 2 else 0.0), bxy + (step if j == 3 else 0.0),
                         params, sin_phi, cos_phi, cohesion, cutoff)
        for i in range(4):
            work[e, W_JAC + 4 * i + j] = (plus[i] - rate[e, i]) / step
    # D^-1 in tensor components: eps = sigma / (2 mu) - lam / (2 mu (3 lam + 2 mu)) tr(sigma) I
    compliance = lam / (2.0 * mu * (3.0 * lam + 2.0 * mu))
    for i in range(4):
        for j in range(4):
            entry = omega * dt * work[e, W_JAC + 4 * i + j]
            if i < 3 and j < 3:
                entry -= compliance
            if i == j:
                entry += 0.5 / mu
            work[e, W_SYSTEM + 4 * i + j] = entry
    work[e, W_RHS + 0] = exx - previous[e, 0] - dt * rate[e, 0]
    work[e, W_RHS + 1] = eyy - previous[e, 1] - dt * rate[e, 1]
    work[e, W_RHS + 2] = -dt * rate[e, 2]
    work[e, W_RHS + 3] = exy - previous[e, 2] - dt * rate[e, 3]
    solve4(work, e)   # the right-hand side is now dsigma
    # Omega dt H dsigma, row by row
    r0 = 0.0
    r1 = 0.0
    r2 = 0.0
    r3 = 0.0
    for j in range(4):
        ds = work[e, W_RHS + j]
        r0 += work[e, W_JAC + j] * ds
        r1 += work[e, W_JAC + 4 + j] * ds
        r2 += work[e, W_JAC + 8 + j] * ds
        r3 += work[e, W_JAC + 12 + j] * ds
    scale = omega * dt
    return scale * r0, scale * r1, scale * r2, scale * r3


@njit(**JIT_FLAGS, inline="always")
def perzyna_update(e, exx, eyy, exy, previous, vp, rate, history, lam, mu, dt, params,
                   soft_strain, soft_cohesion, soft_friction, soft_tensile, work):
    """Advance material point e from t_{n-1} to t_n; return its stress (xx, yy, zz, xy) at t_n.

    exx, eyy, exy: total (rotated-frame) strain at t_n; row e of: previous (m, 3) in/out, the
    strain at t_{n-1}; vp (m, 4) in/out viscoplastic strain; rate (m, 4) in/out, the rate at
    sigma_{n-1}; history (m, N_VH) in/out, the VH_* columns (effective vp strain, dissipation
    density [J/m^3], tensile-strength factor); work (m, N_WORK) scratch for Omega > 0. (Rows
    are indexed, not sliced: a slice in a parallel loop costs an atomic reference count.)

    Eq 15 linearised as in eqs 17-19: d(eps_vp) = dt rate_{n-1} + Omega dt H dsigma (the
    second term only for Omega > 0 and a point that flows). The stress is then
    D (eps_n - eps_vp,n), which equals sigma_{n-1} + dsigma of eq 17. The dissipation is the
    drop of the stored energy as eps_vp moves at fixed eps_n,
    d(eps_vp) : (sigma_trial + sigma_n) / 2 with sigma_trial = D (eps_n - eps_vp,n-1), so that
    strain energy plus dissipation balance the stress work exactly.
    """
    dxx = dt * rate[e, 0]
    dyy = dt * rate[e, 1]
    dzz = dt * rate[e, 2]
    dxy = dt * rate[e, 3]
    flowing = rate[e, 0] != 0.0 or rate[e, 1] != 0.0 or rate[e, 2] != 0.0 or rate[e, 3] != 0.0
    if params[VP_OMEGA] > 0.0 and flowing:
        extra = implicit_correction(e, exx, eyy, exy, previous, vp, rate, history[e, VH_EFFECTIVE], lam, mu, dt, params,
                                    soft_strain, soft_cohesion, soft_friction, soft_tensile, work)
        dxx += extra[0]
        dyy += extra[1]
        dzz += extra[2]
        dxy += extra[3]
    vxx = vp[e, 0]
    vyy = vp[e, 1]
    vzz = vp[e, 2]
    vxy = vp[e, 3]
    txx, tyy, tzz, txy = elastic_stress(exx, eyy, exy, vxx, vyy, vzz, vxy, lam, mu)
    vxx += dxx
    vyy += dyy
    vzz += dzz
    vxy += dxy
    vp[e, 0] = vxx
    vp[e, 1] = vyy
    vp[e, 2] = vzz
    vp[e, 3] = vxy
    sxx, syy, szz, sxy = elastic_stress(exx, eyy, exy, vxx, vyy, vzz, vxy, lam, mu)
    history[e, VH_DISSIPATION] += 0.5 * ((txx + sxx) * dxx + (tyy + syy) * dyy + (tzz + szz) * dzz + 2.0 * (txy + sxy) * dxy)
    history[e, VH_EFFECTIVE] += math.sqrt(2.0 / 3.0 * (dxx * dxx + dyy * dyy + dzz * dzz + 2.0 * dxy * dxy))
    previous[e, 0] = exx
    previous[e, 1] = eyy
    previous[e, 2] = exy
    # the rate for the next step, at sigma_n with the parameters softened to eps_eff,n
    sin_phi, cos_phi, cohesion, cutoff, factor = softened(history[e, VH_EFFECTIVE], params, soft_strain, soft_cohesion,
                                                          soft_friction, soft_tensile)
    rate[e, 0], rate[e, 1], rate[e, 2], rate[e, 3] = flow_rate(sxx, syy, szz, sxy, params, sin_phi, cos_phi,
                                                               cohesion, cutoff)
    history[e, VH_TENSILE_FACTOR] = factor
    return sxx, syy, szz, sxy


@njit(**JIT_FLAGS)
def yield_values(stress, vp_history, params, soft_strain, soft_cohesion, soft_friction, soft_tensile, out):
    """Mohr-Coulomb F (eq 5) [Pa] of every element into out (m,), with its softened c and phi.

    stress: (m, 4) (xx, yy, zz, xy) [Pa] in any frame (F depends on invariants only).
    """
    for e in range(stress.shape[0]):
        sin_phi, cos_phi, cohesion, _, _ = softened(vp_history[e, VH_EFFECTIVE], params, soft_strain, soft_cohesion,
                                                    soft_friction, soft_tensile)
        out[e] = mohr_coulomb(stress[e, 0], stress[e, 1], stress[e, 2], stress[e, 3], sin_phi, cos_phi, cohesion,
                              APEX_ROUNDING * params[VP_F0])[0]
