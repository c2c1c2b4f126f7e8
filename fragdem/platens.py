"""Rigid platens of a deck's [[platen]] list, as the model holds them and the step takes them.

A platen is a rigid rectangle moved at velocity(t) = velocity x factor(t), the factor a time
history of fragdem.deck.conditions.History, pressing on the body's outer surface through the
penalty contact of the rigid indenter (fragdem.contact.indenter: the interface's normal and
shear stiffnesses and adhesion, the platen's friction coefficient), each with its own shear
history per boundary row. Its force on the model, its travel and its work are reported per
platen; its work is a term of the energy balance (fragdem.snapshot). The travel is the
displacement along the direction of the platen's velocity, (D . v) / |v| (0 for a platen
given no velocity), so a platen pressing down at vy < 0 travels a positive distance.

A servo platen (``servo`` in the deck, PLATEN_SERVO) is force-controlled: each step its
velocity along its unit direction d is V_{n+1/2} = d clip(g (T(t_{n+1}) - F_n . d), +-v_max),
T(t) = force x factor(t) + rate x t the target, F_n its force on the model at t_n. The gain:
a massless platen at D pressing through contact stiffness K (force per unit displacement)
on a body that does not move within a step has F_{n+1} = F_n + K dt g (T - F_n), so the
error e = T - F shrinks by (1 - K g dt) per step: stable for 0 < K g dt < 2, critically (no
overshoot) at 1. K is at most the contact's k_n L, with L the platen's face across the body
(the overlap, across d, of the platen and the body's extent): the contact springs of the
face's nodes in parallel, in series with the body, which only makes K smaller. So
g = alpha / (k_n L dt), alpha the gain factor (default 0.5; at most 1), keeps the servo
stable and unoscillating for any body. Against a ramp T = R t, the error settles at
R / (g K_eff), K_eff the series stiffness of the contacts and the specimen: the lag of a
Maxwell element (the servo acts as a dashpot of 1 / g in series with the contact).
The travel of a servo platen is measured along d.

The step's side is fragdem.contact.platens; the state (displacement, velocity, force and work
per platen) is ``State.platen_state``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from fragdem.kernels.enumerations import (N_PLATEN, N_SERVO, PL_DX, PL_DY, PL_FX, PL_FY, PL_VX, PL_VY,
                                          PLATEN_SERVO, PLATEN_VELOCITY, SERVO_DX, SERVO_DY, SERVO_FORCE,
                                          SERVO_GAIN, SERVO_MAX_SPEED, SERVO_RATE)

OVERLAP_TOLERANCE = 1e-6
"""A platen may overlap the body at t = 0 by at most this fraction of the smallest element edge
(a platen laid on the surface, its face at the surface's coordinate to round-off, touches it)."""


@dataclass(frozen=True)
class Platen:
    """One platen (SI units)."""

    name: str
    box: tuple[float, float, float, float]   # (xmin, xmax, ymin, ymax) at t = 0 [m]
    velocity: tuple[float, float]            # at history factor 1 [m/s]
    history: tuple[tuple[float, float], ...]  # (time [s], factor) points, piecewise linear
    friction: float                          # Coulomb coefficient mu_f
    control: int = PLATEN_VELOCITY           # PLATEN_VELOCITY, or PLATEN_SERVO (history: the target's)
    direction: tuple[float, float] = (0.0, 0.0)  # a servo's unit direction d
    target_force: float = 0.0                # a servo's force at history factor 1 [N/m]
    target_rate: float = 0.0                 # a servo's force rate [N/m/s]
    max_speed: float = 0.0                   # a servo's speed cap [m/s]
    gain_factor: float = 0.0                 # a servo's alpha
    face_length: float = 0.0                 # a servo's L: its face across the body [m]
    gain: float = 0.0                        # a servo's g = alpha / (k_n L dt) [m/s per N/m] (``with_servo_gains``)

    @property
    def servo(self) -> bool:
        return self.control == PLATEN_SERVO

    def target(self, time: float) -> float:
        """A servo's target force along d at ``time`` [N/m]."""
        return self.target_force * self.factor(time) + self.target_rate * time

    def polygon(self, displacement) -> np.ndarray:
        """(4, 2) corners, counter-clockwise, moved by ``displacement`` (dx, dy) [m]."""
        x0, x1, y0, y1 = self.box
        dx, dy = float(displacement[0]), float(displacement[1])
        return np.array([[x0 + dx, y0 + dy], [x1 + dx, y0 + dy], [x1 + dx, y1 + dy], [x0 + dx, y1 + dy]])

    def travel(self, displacement) -> float:
        """Displacement along the velocity's direction, or a servo's d [m] (0 for a platen given no
        velocity)."""
        if self.servo:
            return float(displacement[0] * self.direction[0] + displacement[1] * self.direction[1])
        speed = math.hypot(*self.velocity)
        if speed == 0.0:
            return 0.0
        ux, uy = self.velocity[0] / speed, self.velocity[1] / speed     # (0, -1) exactly for (0, -v)
        return float(displacement[0] * ux + displacement[1] * uy)

    def factor(self, time: float) -> float:
        """The history's factor at ``time`` (as fragdem.kernels.conditions.history_factor)."""
        times, factors = zip(*self.history)
        return float(np.interp(time, times, factors))


def build_platens(deck, nodes: np.ndarray, triangles: np.ndarray) -> tuple[tuple[Platen, ...], list[str]]:
    """The deck's platens and the problems with them on this mesh: a platen overlapping the
    body at t = 0 (a node inside it deeper than OVERLAP_TOLERANCE of the smallest edge)."""
    platens, errors = [], []
    if not deck.platen:
        return (), errors
    edges = np.linalg.norm(nodes[triangles] - nodes[np.roll(triangles, -1, axis=1)], axis=2)
    tolerance = OVERLAP_TOLERANCE * float(edges.min())
    for index, spec in enumerate(deck.platen):
        x0, x1, y0, y1 = (float(value) for value in spec.box)
        history = ((0.0, 1.0),) if spec.history is None else tuple(spec.history.points())
        friction = float(deck.interface.friction if spec.friction is None else spec.friction)
        platen = Platen(spec.name, (x0, x1, y0, y1), (float(spec.velocity[0]), float(spec.velocity[1])),
                        history, friction)
        if spec.servo is not None:
            platen, problem = _servo_platen(platen, spec.servo, nodes, index)
            if problem:
                errors.append(problem)
        platens.append(platen)
        depth = np.minimum(np.minimum(nodes[:, 0] - x0, x1 - nodes[:, 0]),
                           np.minimum(nodes[:, 1] - y0, y1 - nodes[:, 1]))
        deepest = int(np.argmax(depth))
        if depth[deepest] > tolerance:
            node = nodes[deepest]
            # the shift that clears the body through the nearest side of the platen
            sides = {"y0": (nodes[:, 1] - y0, "up", "y0", y0), "y1": (y1 - nodes[:, 1], "down", "y1", y1),
                     "x0": (nodes[:, 0] - x0, "right", "x0", x0), "x1": (x1 - nodes[:, 0], "left", "x1", x1)}
            inside = depth > tolerance
            key = min(sides, key=lambda k: float(np.max(sides[k][0][inside])))
            shift, direction, name, value = sides[key]
            clear = value + (1 if direction in ("up", "right") else -1) * float(np.max(shift[inside]))
            errors.append(f"platen[{index}].box = [{x0:g}, {x1:g}, {y0:g}, {y1:g}] m (platen \"{spec.name}\") "
                          f"overlaps the body at t = 0: node {deepest} at ({node[0]:g}, {node[1]:g}) m lies "
                          f"{depth[deepest]:g} m inside it; move the platen {direction} to touch the surface only, "
                          f"e.g. {name} = {clear:g} m")
    return tuple(platens), errors


def _servo_platen(platen: Platen, servo, nodes: np.ndarray, index: int) -> tuple[Platen, str | None]:
    """The platen under force control, with its face length L across the body (module docstring),
    and the problem if its face does not cover the body anywhere."""
    dx, dy = (float(value) for value in servo.direction)
    length = math.hypot(dx, dy)
    d = (dx / length, dy / length)
    across = np.array([-d[1], d[0]])
    corners = platen.polygon((0.0, 0.0)) @ across
    body = nodes @ across
    face = min(float(corners.max()), float(body.max())) - max(float(corners.min()), float(body.min()))
    history = ((0.0, 1.0),) if servo.history is None else tuple(servo.history.points())
    platen = replace(platen, control=PLATEN_SERVO, direction=d, history=history,
                     target_force=float(servo.force or 0.0), target_rate=float(servo.force_rate or 0.0),
                     max_speed=float(servo.max_speed), gain_factor=float(servo.gain_factor), face_length=face)
    if face <= 0.0:
        return platen, (f"platen[{index}].servo.direction = [{dx:g}, {dy:g}] (platen \"{platen.name}\"): the platen's "
                        "face across that direction does not cover the body, so it cannot press on it; give the "
                        "direction from the platen towards the body, e.g. [0, -1] for a platen above it")
    return platen, None


def with_servo_gains(platens, dt: float, normal_stiffness: float) -> tuple[Platen, ...]:
    """The platens with each servo's gain g = alpha / (k_n L dt) (module docstring) for step ``dt``."""
    return tuple(replace(p, gain=p.gain_factor / (normal_stiffness * p.face_length * dt)) if p.servo else p
                 for p in platens)


def platen_arrays(platens) -> dict[str, np.ndarray]:
    """The Loading bundle's platen fields (fragdem.kernels.bundles.Loading): one history per
    platen, in deck order."""
    count = len(platens)
    points = [p.history for p in platens]
    ptr = np.cumsum([0] + [len(h) for h in points]).astype(np.int64)
    return {"platen_box": np.array([p.box for p in platens], dtype=np.float64).reshape(count, 4),
            "platen_velocity": np.array([p.velocity for p in platens], dtype=np.float64).reshape(count, 2),
            "platen_friction": np.array([p.friction for p in platens], dtype=np.float64).reshape(count),
            "platen_history_ptr": ptr,
            "platen_history_time": np.array([t for h in points for t, _ in h], dtype=np.float64).reshape(-1),
            "platen_history_factor": np.array([f for h in points for _, f in h], dtype=np.float64).reshape(-1),
            "platen_control": np.array([p.control for p in platens], dtype=np.int64).reshape(count),
            "platen_servo": np.array([_servo_row(p) for p in platens], dtype=np.float64).reshape(count, N_SERVO)}


def _servo_row(platen: Platen) -> list[float]:
    """The Loading bundle's servo table row of a platen (SERVO_* columns)."""
    row = [0.0] * N_SERVO
    if platen.servo:
        row[SERVO_FORCE], row[SERVO_RATE] = platen.target_force, platen.target_rate
        row[SERVO_GAIN], row[SERVO_MAX_SPEED] = platen.gain, platen.max_speed
        row[SERVO_DX], row[SERVO_DY] = platen.direction
    return row


def initial_platen_state(platens) -> np.ndarray:
    """(P, N_PLATEN) at t = 0: at rest where the deck puts them, V_{-1/2} the velocity at t = 0
    (as the indenter starts at its speed; a servo platen's, whose velocity is zero, at rest)."""
    state = np.zeros((len(platens), N_PLATEN))
    for p, platen in enumerate(platens):
        factor = platen.factor(0.0)
        state[p, PL_VX] = platen.velocity[0] * factor
        state[p, PL_VY] = platen.velocity[1] * factor
    return state


def platen_fields(platen_state: np.ndarray, dt: float) -> dict:
    """The Snapshot's platen_force and platen_displacement at t_s, read after step s: the forces
    of step s and D_s = D_{s+1} - dt V_{s+1/2} (None without platens)."""
    if platen_state.shape[0] == 0:
        return {"platen_force": None, "platen_displacement": None}
    return {"platen_force": platen_state[:, [PL_FX, PL_FY]].copy(),
            "platen_displacement": platen_state[:, [PL_DX, PL_DY]] - dt * platen_state[:, [PL_VX, PL_VY]]}


def platen_columns(platens) -> tuple[tuple[str, str, str], ...]:
    """history.csv columns of the platens (after the others), and the work of them all."""
    columns = []
    for p in platens:
        columns += [(f"platen_{p.name}_force_x", "N/m", f"force of platen {p.name} on the model, x"),
                    (f"platen_{p.name}_force_y", "N/m", f"force of platen {p.name} on the model, y"),
                    (f"platen_{p.name}_travel", "m", f"travel of platen {p.name} along its "
                     + ("servo's direction" if p.servo else "velocity"))]
    columns.append(("platen_work", "J/m", "work of the platens on the model (part of external_work)"))
    return tuple(columns)


def platen_row(platens, snap) -> dict:
    """The platens' history.csv values of a snapshot (``platen_columns``)."""
    row = {"platen_work": snap.platen_work}
    for p, platen in enumerate(platens):
        row[f"platen_{platen.name}_force_x"] = float(snap.platen_force[p, 0])
        row[f"platen_{platen.name}_force_y"] = float(snap.platen_force[p, 1])
        row[f"platen_{platen.name}_travel"] = platen.travel(snap.platen_displacement[p])
    return row
