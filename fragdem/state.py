"""Mutable simulation state: struct of arrays, plus a small vector of running scalars.

Node arrays have a fixed capacity (``Model.node_capacity``: 3m for fragmenting schemes, so
node splitting never reallocates) and only the first ``n_nodes`` rows are active.
Shapes: cap node capacity, m elements. SI units, per metre of thickness. The contact lists
live with fragdem.contact.lists.ContactLists, the crack state with the fracture Topology.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fragdem.conditions import initial_velocities
from fragdem.kernels.enumerations import (DRIVEN, INDENTER_SPEED, N_LEDGER, N_PLATEN, N_SCALARS, N_VH, N_WORK,
                                          VH_TENSILE_FACTOR)
from fragdem.platens import initial_platen_state


def _initial_vp_history(m: int) -> np.ndarray:
    history = np.zeros((m, N_VH))
    history[:, VH_TENSILE_FACTOR] = 1.0
    return history


@dataclass
class State:
    n_nodes: int
    x: np.ndarray               # (cap, 2) positions at t_n (after a step: t_{n+1}) [m]
    v: np.ndarray               # (cap, 2) velocities at t_{n-1/2} [m/s]
    reference_x: np.ndarray     # (cap, 2) reference positions (copied on splitting) [m]
    mass: np.ndarray            # (cap,) lumped masses [kg/m]
    dof_kind: np.ndarray        # (cap, 2) int8 FREE / FIXED / DRIVEN / PRESCRIBED
    stress: np.ndarray          # (m, 4) (xx, yy, zz, xy) at the last force evaluation [Pa]
    elem_force: np.ndarray      # (m, 3, 2) element corner forces [N/m]
    node_force: np.ndarray      # (cap, 2) internal nodal forces [N/m]
    contact_force: np.ndarray   # (cap, 2) contact forces [N/m]
    reaction: np.ndarray        # (cap, 2) constraint reactions [N/m]
    elem_damping: np.ndarray    # (m,) stiffness-damping dissipation [J/m]
    damping_stress: np.ndarray  # (m, 5) last step's rotation (cos, sin) and damping stress S_d (xx, yy, xy)
    node_damping: np.ndarray    # (cap,) mass-damping dissipation [J/m]
    scalars: np.ndarray         # (N_SCALARS,) running scalars (fragdem.kernels.enumerations: TIME, ...)
    ledger: np.ndarray          # (N_LEDGER,) energy terms of the boundary conditions (LOAD_WORK, ...)
    # viscoplastic schemes (fragdem.kernels.elements.viscoplastic_element_forces); rotated frame
    strain: np.ndarray          # (m, 3) total strain (xx, yy, xy) at the last force evaluation
    vp_strain: np.ndarray       # (m, 4) viscoplastic strain (xx, yy, zz, xy)
    vp_rate: np.ndarray         # (m, 4) its rate at the last stress [1/s]
    vp_work: np.ndarray         # (m, N_WORK) scratch of the Omega > 0 update (0 rows without flow)
    vp_history: np.ndarray      # (m, N_VH) effective vp strain, vp dissipation [J/m^3], sigma_T factor (VH_*)
    # node -> (element, corner) incidence: node i's pairs are node_elem_id / node_elem_corner
    # [node_elem_range[i, 0]:node_elem_range[i, 1]] (ascending element), the first
    # node_elem_used entries in use (crack insertion appends the split nodes' new lists)
    node_elem_range: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    node_elem_id: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    node_elem_corner: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    node_elem_used: int = 0
    step: int = 0
    # (P, N_PLATEN) each platen's displacement, velocity, force and work (PL_* columns, fragdem.platens)
    platen_state: np.ndarray = field(default_factory=lambda: np.zeros((0, N_PLATEN)))

    @classmethod
    def initial(cls, model) -> "State":
        """In the reference configuration, at rest or with the deck's initial velocity on the free
        dofs; nodes tied to the indenter move with it, and prescribed dofs at their velocity at
        t = 0."""
        n, m, cap = model.n_nodes, model.n_elements, model.node_capacity

        def nodal(values, dtype=np.float64):
            array = np.zeros((cap,) + values.shape[1:], dtype=dtype)
            array[:n] = values
            return array

        v = np.zeros((n, 2)) if model.initial_velocity is None else model.initial_velocity.copy()
        scalars = np.zeros(N_SCALARS)
        if model.indenter is not None:
            scalars[INDENTER_SPEED] = model.indenter.speed
            v[:, 1] = np.where(model.dof_kind[:, 1] == DRIVEN, -model.indenter.speed, 0.0)
        initial_velocities(model.conditions, v)
        return cls(
            n_nodes=n, x=nodal(model.reference_nodes), v=nodal(v), reference_x=nodal(model.reference_nodes),
            mass=nodal(model.mass), dof_kind=nodal(model.dof_kind, np.int8),
            stress=np.zeros((m, 4)), elem_force=np.zeros((m, 3, 2)), node_force=np.zeros((cap, 2)),
            contact_force=np.zeros((cap, 2)), reaction=np.zeros((cap, 2)), elem_damping=np.zeros(m),
            damping_stress=np.zeros((m, 5)),
            node_damping=np.zeros(cap), scalars=scalars, ledger=np.zeros(N_LEDGER), strain=np.zeros((m, 3)),
            vp_strain=np.zeros((m, 4)),
            vp_rate=np.zeros((m, 4)), vp_history=_initial_vp_history(m),
            vp_work=np.zeros((m if model.flows else 0, N_WORK)), platen_state=initial_platen_state(model.platens))
