"""Pieces shared by the node-to-surface penalty contacts (paper eqs 12-14): the rigid
indenter (fragdem.contact.indenter) and contact between bodies (fragdem.contact.nearest).

- ``capped_spring``: the incremental shear law of eq 13 as a spring to a stick point with a
  Coulomb-adhesion cap;
- ``smoothstep``: a smooth ramp (zero slope at both ends, so forces built from it do not jump);
- ``empty_shear_history``: the per-node slot arrays of body contact.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from fragdem.kernels.enumerations import SHEAR_SLOTS
from fragdem.kernels.options import JIT_FLAGS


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


def empty_shear_history(n_boundary: int, n_slots: int = SHEAR_SLOTS):
    """Fresh shear history: (slot_face (B, S) int64 = -1, slot_spring (B, S, 2) float64 = 0),
    per slot the face and the spring's (anchor xi_0, stretch [m]); fragdem.contact.nearest."""
    return np.full((n_boundary, n_slots), -1, np.int64), np.zeros((n_boundary, n_slots, 2))
