"""Fragmentation criteria per element (paper section 3, eqs 7-11). Tension positive.

The paper writes its criteria with compression positive. The mapping, done here and only
here: paper sigma_1 (largest compression) = -s_min, paper sigma_3 = -s_max, where
s_max >= s_min are the in-plane principal stresses (tension positive).

- tensile (eq 10): s_max >= sigma_T(A); overstress ratio s_max / sigma_T. The crack plane is
  parallel to the most compressive principal direction (eq 11), i.e. normal to s_max.
- shear (eq 7): sigma_1 >= sigma_c + sigma_3 K_p, K_p = tan^2(pi/4 + phi/2); written as the
  ratio (sigma_1 - K_p sigma_3) / sigma_c >= 1. The plane is at the most compressive
  principal direction +- (pi/4 - phi/2) (eq 9); the sign is drawn from a counter-based hash
  of (seed, element, step), so it is reproducible whatever the thread count.

When both hold, the mode with the larger ratio wins (ties go to tension). Angles are in
radians from the +x axis, folded into [0, pi).

Scheme brittle-viscoplastic (paper 3.1, points 1-2): elements fragment only where an in-plane
principal stress is tensile (s_max > 0; both criteria are evaluated there, since a state
with one tensile and one compressive principal stress is "brittle" in the paper's sense
and may fail in either mode); where both are compressive the material flows
viscoplastically instead. sigma_T is multiplied by the softening factor of the element's
effective viscoplastic strain (1 before any flow): the post-peak tensile strength.
"""

import numpy as np
from numba import njit, prange

from fragdem.kernels.enumerations import FAIL_SHEAR, FAIL_TENSILE, NO_FAILURE
from fragdem.kernels.options import JIT_FLAGS, PARALLEL_JIT_FLAGS

_MASK64 = (1 << 64) - 1


@njit(**JIT_FLAGS)
def splitmix64(value):
    """SplitMix64 finaliser of a uint64 (Steele, Lea & Flood 2014): a well-mixed hash."""
    z = np.uint64(value) + np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(**JIT_FLAGS)
def random_sign(seed, element, step):
    """+1 or -1 from the hash of (seed, element, step)."""
    h = splitmix64(splitmix64(splitmix64(np.uint64(seed)) ^ np.uint64(element)) ^ np.uint64(step))
    return 1.0 if (h >> np.uint64(63)) == np.uint64(0) else -1.0


@njit(**PARALLEL_JIT_FLAGS)
def evaluate_criteria(stress, fragment, tensile_strength, tensile_factor, compressive_strength, strength_factor,
                      crack_after, time, kp, shear_offset, use_tension, use_shear, tensile_states_only, seed, step,
                      mode, ratio, plane_angle):
    """Evaluate the active criteria for every crackable element.

    stress: (m, 4) float64 (xx, yy, zz, xy) [Pa]; fragment (m,) int64 each element's fragment
    label; tensile_strength, compressive_strength: float64 sigma_T(A), sigma_c(A) of each
    fragment label [Pa] (per fragment: a body that loses a part changes one value, not one per
    element); tensile_factor: (m,) float64
    softening factor on sigma_T; strength_factor: (m,) float64 each element's factor on sigma_T
    and sigma_c (``fragdem.fracture.heterogeneity``; ones for uniform strengths, which leave
    the ratios unchanged to the bit: x * 1.0 == x); crack_after: (m,) float64
    the earliest time [s] the element may crack (inf once it has no uncracked interior edge;
    later than now just after it or a neighbour cracked); time: [s] of the stress;
    kp: tan^2(pi/4 + phi/2); shear_offset: pi/4 - phi/2 [rad]; use_tension, use_shear: bool;
    tensile_states_only: bool, only elements with s_max > 0 may fail (brittle-viscoplastic);
    seed, step: int.
    mode: (m,) int8 out (NO_FAILURE / FAIL_TENSILE / FAIL_SHEAR); ratio: (m,) float64 out,
    overstress ratio (>= 1 when failing); plane_angle: (m,) float64 out [rad].
    Returns the number of failing elements.
    """
    m = stress.shape[0]
    failing = 0
    for e in prange(m):
        mode[e] = NO_FAILURE
        ratio[e] = 0.0
        if not time >= crack_after[e]:
            continue
        sxx = stress[e, 0]
        syy = stress[e, 1]
        sxy = stress[e, 3]
        centre = 0.5 * (sxx + syy)
        radius = np.sqrt(0.25 * (sxx - syy) ** 2 + sxy * sxy)
        s_max = centre + radius
        s_min = centre - radius
        if tensile_states_only and not s_max > 0.0:
            continue
        body = fragment[e]
        factor = strength_factor[e]
        tension_ratio = s_max / (tensile_strength[body] * tensile_factor[e] * factor) if use_tension else 0.0
        # paper sigma_1 = -s_min, sigma_3 = -s_max
        shear_ratio = (-s_min + kp * s_max) / (compressive_strength[body] * factor) if use_shear else 0.0
        if tension_ratio < 1.0 and shear_ratio < 1.0:
            continue
        # direction of the most compressive principal stress (s_min)
        compressive_direction = 0.5 * np.arctan2(2.0 * sxy, sxx - syy) + 0.5 * np.pi
        if tension_ratio >= shear_ratio:
            mode[e] = FAIL_TENSILE
            ratio[e] = tension_ratio
            angle = compressive_direction
        else:
            mode[e] = FAIL_SHEAR
            ratio[e] = shear_ratio
            angle = compressive_direction + random_sign(seed, e, step) * shear_offset
        plane_angle[e] = angle - np.pi * np.floor(angle / np.pi)
        failing += 1
    return failing
