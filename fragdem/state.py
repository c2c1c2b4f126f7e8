"""Mutable simulation state: struct of arrays, plus a small vector of running scalars.

Shapes: n nodes, m elements, k contact candidate nodes. Units SI, per metre of thickness.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fragdem.kernels.enumerations import DRIVEN

# Slots of State.scalars (named so kernels and writers agree; PyMPDATA-style enumeration)
TIME = 0                # simulated time t_n [s]
TRAVEL = 1              # indenter travel at t_n [m]
EXTERNAL_WORK = 2       # work done on the layer by the indenter up to t_{n+1/2} [J/m]
FRICTION_ENERGY = 3     # frictional dissipation [J/m]
INDENTER_FX = 4         # force of the indenter on the layer at the last step [N/m]
INDENTER_FY = 5
CONTACT_ENERGY = 6      # energy stored in contact springs at the last step [J/m]
POWER_PLUS = 7          # last step's indenter power with v_{n+1/2}: W(t_n) = W - dt/2 POWER_PLUS
INDENTER_SPEED = 8      # indenter speed during the last step [m/s]
N_SCALARS = 9


@dataclass
class State:
    x: np.ndarray               # (n, 2) positions at t_n (after a step: t_{n+1}) [m]
    v: np.ndarray               # (n, 2) velocities at t_{n-1/2} [m/s]
    stress: np.ndarray          # (m, 4) (xx, yy, zz, xy) at the last force evaluation [Pa]
    elem_force: np.ndarray      # (m, 3, 2) element corner forces [N/m]
    node_force: np.ndarray      # (n, 2) internal nodal forces [N/m]
    contact_force: np.ndarray   # (n, 2) contact forces [N/m]
    reaction: np.ndarray        # (n, 2) constraint reactions [N/m]
    elem_damping: np.ndarray    # (m,) stiffness-damping dissipation [J/m]
    node_damping: np.ndarray    # (n,) mass-damping dissipation [J/m]
    shear_traction: np.ndarray  # (k,) contact shear history [Pa]
    scalars: np.ndarray         # (N_SCALARS,) running scalars, see the slot names above
    step: int = 0

    @classmethod
    def initial(cls, model) -> "State":
        """At rest in the reference configuration; nodes tied to the indenter move with it."""
        n, m = model.n_nodes, model.n_elements
        v = np.zeros((n, 2))
        scalars = np.zeros(N_SCALARS)
        if model.indenter is not None:
            scalars[INDENTER_SPEED] = model.indenter.speed
            v[:, 1] = np.where(model.dof_kind[:, 1] == DRIVEN, -model.indenter.speed, 0.0)
        return cls(
            x=np.ascontiguousarray(model.reference_nodes, dtype=np.float64).copy(), v=v,
            stress=np.zeros((m, 4)), elem_force=np.zeros((m, 3, 2)), node_force=np.zeros((n, 2)),
            contact_force=np.zeros((n, 2)), reaction=np.zeros((n, 2)), elem_damping=np.zeros(m),
            node_damping=np.zeros(n), shear_traction=np.zeros(model.contact_nodes.shape[0]),
            scalars=scalars)
