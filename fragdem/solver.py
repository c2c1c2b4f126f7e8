"""Time loop driver: owns the State, advances it with the compiled step, takes snapshots.

A snapshot at step s reports the state at t_s: positions x_s, velocities
v_s = (v_{s-1/2} + v_{s+1/2}) / 2, stress at x_s, and the energy balance

    W_ext = W_indenter + W_gravity + E_kinetic(t = 0)
    error = W_ext - (E_kinetic + E_strain + E_contact + D_damping + D_friction)

with the leapfrog kinetic energy E_kinetic = v_{s-1/2} . M v_{s+1/2} / 2, the form for which
central differences conserve the energy of a linear system exactly (it differs from
|v_s|^2 M / 2 by O((omega dt)^2), which matters for stiff contact springs near the limit).

Taking it needs step s itself (v_{s+1/2} comes out of it), so the solver copies x and v just
before that step. Numba is imported here, never by ``validate``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fragdem.kernels.elements import strain_energy
from fragdem.kernels.enumerations import DRIVEN
from fragdem.kernels.step import (IND_BONDED, IND_BOTTOM, IND_HEIGHT, IND_PRESENT, IND_SPEED, IND_STOP,
                                  IND_XMAX, IND_XMIN, N_INDENTER, advance)
from fragdem.state import (CONTACT_ENERGY, EXTERNAL_WORK, FRICTION_ENERGY, INDENTER_FX, INDENTER_FY,
                           INDENTER_SPEED, POWER_PLUS, TRAVEL, State)

ROUNDOFF_STRAIN = 1e-8
"""Energy scales below that of this uniform strain over the body are round-off: the relative
energy error is not formed below them (reference coordinates alone carry ~1e-16 strains)."""


@dataclass(frozen=True)
class Snapshot:
    """State and energy balance at t_n. Arrays are copies; energies in J per metre thickness."""

    step: int
    time: float
    x: np.ndarray                 # (n, 2) [m]
    velocity: np.ndarray          # (n, 2) [m/s]
    stress: np.ndarray            # (m, 4) [Pa]
    indenter_travel: float        # [m]
    indenter_force: float         # downward push of the indenter on the layer [N/m]
    indenter_force_x: float       # [N/m]
    kinetic_energy: float
    strain_energy: float
    contact_energy: float
    damping_energy: float
    friction_energy: float
    external_work: float
    energy_error: float           # W_ext - sum of the energies above
    relative_energy_error: float  # |error| / max(|W_ext|, sum of energies)
    finite: bool                  # every position, velocity and stress is finite


class Solver:
    """Explicit dynamics of one Model. Use ``snapshot_at(step)`` to march and sample."""

    def __init__(self, model):
        self.model = model
        self.state = State.initial(model)
        # kinetic energy given at t = 0 (nodes tied to a moving indenter start with its speed)
        self.energy_floor = 0.5 * model.youngs_modulus * ROUNDOFF_STRAIN ** 2 * float(np.sum(model.area))
        self.initial_energy = 0.5 * float(np.sum(model.mass[:, None] * self.state.v ** 2))
        self.indenter = np.zeros(N_INDENTER)
        self.driven_nodes = np.flatnonzero((model.dof_kind == DRIVEN).any(axis=1)).astype(np.int64)
        ind = model.indenter
        if ind is not None:
            self.indenter[IND_PRESENT] = 1.0
            self.indenter[IND_BONDED] = 1.0 if ind.bonded else 0.0
            self.indenter[IND_XMIN] = ind.centre_x - 0.5 * ind.width
            self.indenter[IND_XMAX] = ind.centre_x + 0.5 * ind.width
            self.indenter[IND_BOTTOM] = ind.bottom_y
            self.indenter[IND_HEIGHT] = ind.height
            self.indenter[IND_SPEED] = ind.speed
            self.indenter[IND_STOP] = ind.stop_travel

    def warm_up(self) -> None:
        """Compile (or load from cache) the step kernel without advancing."""
        self._call_advance(0)

    def _advance(self, n_steps: int) -> None:
        if n_steps > 0:
            self._call_advance(n_steps)
            self.state.step += n_steps

    def _call_advance(self, n_steps: int) -> None:
        m, s = self.model, self.state
        advance(n_steps, m.dt, s.x, s.v, m.triangles, m.grad_n, m.area, m.lam, m.mu, m.alpha, m.beta,
                m.gravity, m.mass, m.node_elem_ptr, m.node_elem_id, m.node_elem_corner, m.dof_kind,
                self.driven_nodes, m.contact_nodes, m.tributary_length, m.normal_stiffness,
                m.shear_stiffness, m.friction, m.adhesion, self.indenter, s.stress, s.elem_force,
                s.node_force, s.contact_force, s.reaction, s.elem_damping, s.node_damping,
                s.shear_traction, s.scalars)

    def snapshot_at(self, step: int) -> Snapshot:
        """March to ``step`` (>= the current step) and return the state at t_step."""
        if step < self.state.step:
            raise ValueError(f"cannot go back from step {self.state.step} to {step}")
        self._advance(step - self.state.step)
        x_n = self.state.x.copy()
        v_before = self.state.v.copy()
        self._advance(1)
        return self._snapshot(step, x_n, v_before)

    def _snapshot(self, step: int, x_n: np.ndarray, v_before: np.ndarray) -> Snapshot:
        m, s = self.model, self.state
        velocity = 0.5 * (v_before + s.v)
        sc = s.scalars
        # leapfrog kinetic energy v_{n-1/2} . M v_{n+1/2} / 2: with it the discrete energy of a
        # linear undamped system is conserved exactly, not just to O((omega dt)^2)
        kinetic = 0.5 * float(np.sum(m.mass * np.einsum("ij,ij->i", v_before, s.v)))
        strain = float(strain_energy(s.stress, m.area, m.youngs_modulus, m.poissons_ratio))
        damping = float(np.sum(s.elem_damping) + np.sum(s.node_damping))
        friction = float(sc[FRICTION_ENERGY])
        contact = float(sc[CONTACT_ENERGY])
        gravity_work = -m.gravity * float(np.sum(m.mass * (x_n[:, 1] - m.reference_nodes[:, 1])))
        indenter_work = float(sc[EXTERNAL_WORK] - 0.5 * m.dt * sc[POWER_PLUS])
        external = indenter_work + gravity_work + self.initial_energy
        held = kinetic + strain + contact + damping + friction
        error = external - held
        scale = max(abs(external), held)
        relative = abs(error) / scale if scale > self.energy_floor else 0.0
        finite = bool(np.isfinite(x_n).all() and np.isfinite(velocity).all() and np.isfinite(s.stress).all()
                      and np.isfinite(error))
        return Snapshot(
            step=step, time=step * m.dt, x=x_n, velocity=velocity, stress=s.stress.copy(),
            indenter_travel=float(sc[TRAVEL] - sc[INDENTER_SPEED] * m.dt),
            indenter_force=-float(sc[INDENTER_FY]), indenter_force_x=float(sc[INDENTER_FX]),
            kinetic_energy=kinetic, strain_energy=strain, contact_energy=contact,
            damping_energy=damping, friction_energy=friction, external_work=external,
            energy_error=error, relative_energy_error=relative, finite=finite)
