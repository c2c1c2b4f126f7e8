"""Strength heterogeneity: a per-element factor on sigma_T and sigma_c drawn from a Weibull
distribution (``[fracture.heterogeneity]``, docs/model.md "Strength heterogeneity").

Element e's factor is

    f_e = lambda_e (-ln u_e)^(1/m),   lambda_e = s_e / Gamma(1 + 1/m),

u_e uniform on (0, 1) and m the Weibull modulus, so f_e is Weibull-distributed with modulus m
and mean s_e. Without a reference area s_e = 1: every element's mean strength is the deck's
sigma_T(A) and sigma_c(A). With a reference area A_0, s_e = (A_0 / A_e)^(1/m) (A_e the
element's reference area): Weibull's weakest-link scaling, under which a body of area A has
survival probability exp(-(A / A_0)(sigma / sigma_0)^m), so an element of area A_0 has mean
factor 1 and halving the element size raises the mean strength of an element by 2^(1/m), while
the strength of a region made of many elements stays that of the region's area. The factor
multiplies the fragment's size-law strengths (fragdem.kernels.criteria), which stay the
paper's sigma_T(A) and sigma_c(A) of the fragment's area.

u_e is counter-based: a SplitMix64 hash of (seed, HETEROGENEITY_STREAM, e), not a sequence
drawn in order, so each element's factor depends on its number and the seed alone: the same
for any thread count, any order of evaluation and any subset of elements.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fragdem.kernels.criteria import splitmix64
from fragdem.kernels.options import JIT_FLAGS

HETEROGENEITY_STREAM = 0x57E1B011
"""Mixed into the seed so the factors are not correlated with the other draws made from the
run's seed (the sign of the shear planes hashes (seed, element, step))."""

UNIT_BITS = 53
"""Bits of a draw used for u: u = (k + 1/2) 2^-53, k the hash's top 53 bits, strictly inside
(0, 1), so -ln u is finite and positive."""


@njit(**JIT_FLAGS)
def unit_draws(seed, n):
    """(n,) float64 u_e = (k_e + 1/2) 2^-53 in (0, 1), k_e the top 53 bits of
    SplitMix64(SplitMix64(seed ^ HETEROGENEITY_STREAM) ^ e), e = 0 .. n - 1."""
    u = np.empty(n)
    base = splitmix64(np.uint64(seed) ^ np.uint64(HETEROGENEITY_STREAM))
    scale = 2.0 ** -UNIT_BITS
    for e in range(n):
        k = splitmix64(base ^ np.uint64(e)) >> np.uint64(64 - UNIT_BITS)
        u[e] = (float(k) + 0.5) * scale
    return u


def weibull_scale(modulus: float, area: np.ndarray, reference_area: float | None) -> np.ndarray:
    """(m,) lambda_e = s_e / Gamma(1 + 1/m): the Weibull scale giving each element its mean s_e
    (1, or (A_0 / A_e)^(1/m) with a reference area A_0)."""
    area = np.asarray(area, dtype=np.float64)
    mean = np.ones_like(area) if reference_area is None else (reference_area / area) ** (1.0 / modulus)
    return mean / math.gamma(1.0 + 1.0 / modulus)


def weibull_factors(seed: int, modulus: float, area: np.ndarray, reference_area: float | None = None) -> np.ndarray:
    """(m,) float64 strength factors f_e of the elements of reference areas ``area`` [m^2]
    (module docstring). ``seed`` a non-negative integer below 2^63."""
    if not modulus > 0.0:
        raise ValueError(f"Weibull modulus must be > 0, not {modulus}")
    area = np.asarray(area, dtype=np.float64)
    u = unit_draws(np.uint64(seed), area.shape[0])
    return weibull_scale(modulus, area, reference_area) * (-np.log(u)) ** (1.0 / modulus)
