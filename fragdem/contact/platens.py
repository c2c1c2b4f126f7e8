"""Rigid platens in the step: each one is the rigid indenter's contact (fragdem.contact.indenter)
with its own rectangle, friction coefficient and shear history, moved at its prescribed
velocity, its work booked by the leapfrog-consistent rule.

Per step n, with D_n a platen's displacement at t_n and V_{n-1/2} its velocity over the last
step (``State.platen_state``, PL_* columns):
  1. ``platen_contacts`` at x_n, the rectangle at t = 0 moved by D_n: the forces on the body's
     nodes, F_n (the platen's force on the model), the stored energy and the slip dissipation;
  2. ``advance_platens`` after the node update: V_{n+1/2} = velocity x factor(t_n + dt/2) for a
     velocity-controlled platen, or for a servo platen (PLATEN_SERVO) the servo's
     V_{n+1/2} = d clip(g (T(t_{n+1}) - F_n . d), -v_max, v_max) (``servo_speed``),
     W += dt/2 F_n . (V_{n-1/2} + V_{n+1/2}) (as the indenter's and the conditions' work),
     D_{n+1} = D_n + dt V_{n+1/2}.
The work rule does not depend on how V_{n+1/2} was chosen: the platen's velocity is constant
over each step either way, so the leapfrog balance closes the same for both controls.
The platens are taken in deck order, serially, so the sums do not depend on the thread count;
without platens the loops do nothing.
"""

from numba import njit

from fragdem.contact.indenter import indenter_contact
from fragdem.kernels.conditions import history_factor
from fragdem.kernels.enumerations import (PL_DX, PL_DY, PL_FX, PL_FY, PL_POWER_PLUS, PL_VX, PL_VY, PL_WORK,
                                          PLATEN_SERVO, SERVO_DX, SERVO_DY, SERVO_FORCE, SERVO_GAIN,
                                          SERVO_MAX_SPEED, SERVO_RATE)
from fragdem.kernels.options import JIT_FLAGS


@njit(inline="always", **JIT_FLAGS)
def platen_contacts(x, contact, law, loading, platen_state, contact_force, box):
    """Add every platen's contact forces at positions x to contact_force; write each platen's
    force on the model into platen_state[:, PL_FX / PL_FY]; return (stored energy [J/m],
    frictional dissipation of the step [J/m]). ``box`` (4,) is scratch; the shear histories
    ``contact.platen_shear`` are advanced in place."""
    stored = 0.0
    dissipated = 0.0
    for p in range(loading.platen_box.shape[0]):
        box[0] = loading.platen_box[p, 0] + platen_state[p, PL_DX]
        box[1] = loading.platen_box[p, 1] + platen_state[p, PL_DX]
        box[2] = loading.platen_box[p, 2] + platen_state[p, PL_DY]
        box[3] = loading.platen_box[p, 3] + platen_state[p, PL_DY]
        fx, fy, stored_p, dissipated_p = indenter_contact(
            x, contact.boundary_nodes, contact.node_face_range, contact.node_face_ids, contact.faces,
            contact.indenter_face_length, box, law.normal_stiffness, law.shear_stiffness,
            loading.platen_friction[p], law.adhesion, contact.platen_shear[:, p, :], contact_force)
        platen_state[p, PL_FX] = fx
        platen_state[p, PL_FY] = fy
        stored += stored_p
        dissipated += dissipated_p
    return stored, dissipated


@njit(inline="always", **JIT_FLAGS)
def servo_speed(loading, p, fx, fy, t):
    """Servo platen p's speed along its direction d over the step that ends at ``t``: the
    error between its target T(t) = force x factor(t) + rate x t and its measured force on the
    model F . d (F = (fx, fy) at the step's start) times the gain g, capped at +-max_speed
    (fragdem.platens derives g)."""
    servo = loading.platen_servo[p]
    target = servo[SERVO_FORCE] * history_factor(loading.platen_history_ptr, loading.platen_history_time,
                                                 loading.platen_history_factor, p, t) + servo[SERVO_RATE] * t
    speed = servo[SERVO_GAIN] * (target - (fx * servo[SERVO_DX] + fy * servo[SERVO_DY]))
    cap = servo[SERVO_MAX_SPEED]
    if speed > cap:
        return cap
    if speed < -cap:
        return -cap
    return speed


@njit(inline="always", **JIT_FLAGS)
def advance_platens(loading, platen_state, t_n, dt):
    """Each platen's velocity over the step, its work and its displacement at t_{n+1} (module
    docstring), from the forces of this step's ``platen_contacts``."""
    for p in range(loading.platen_box.shape[0]):
        fx = platen_state[p, PL_FX]
        fy = platen_state[p, PL_FY]
        if loading.platen_control[p] == PLATEN_SERVO:
            speed = servo_speed(loading, p, fx, fy, t_n + dt)
            vx = speed * loading.platen_servo[p, SERVO_DX]
            vy = speed * loading.platen_servo[p, SERVO_DY]
        else:
            factor = history_factor(loading.platen_history_ptr, loading.platen_history_time,
                                    loading.platen_history_factor, p, t_n + 0.5 * dt)
            vx = loading.platen_velocity[p, 0] * factor
            vy = loading.platen_velocity[p, 1] * factor
        power_plus = fx * vx + fy * vy
        platen_state[p, PL_WORK] += 0.5 * dt * (fx * platen_state[p, PL_VX] + fy * platen_state[p, PL_VY] + power_plus)
        platen_state[p, PL_POWER_PLUS] = power_plus
        platen_state[p, PL_VX] = vx
        platen_state[p, PL_VY] = vy
        platen_state[p, PL_DX] += vx * dt
        platen_state[p, PL_DY] += vy * dt
