"""The [[platen]] list: rigid rectangles moved at a prescribed velocity, pressing on the body
through the interface's penalty contact with friction (fragdem.platens).

Each platen has a name (its history.csv columns are ``platen_<name>_force_x``,
``platen_<name>_force_y`` and ``platen_<name>_travel``), its rectangle at t = 0, a velocity
(vx, vy) times a time history (the histories of [[boundary.condition]]: constant, ramp or
table) and optionally its own friction coefficient. A platen with a ``servo`` table is
force-controlled instead: its velocity along the servo's direction follows a target force
(a force times a history, or a force rate) through the servo of fragdem.platens. Whether a
platen overlaps the body at t = 0 depends on the mesh, so that is checked when the model is
built (fragdem.platens).
"""

import math
import re
from typing import Optional

from pydantic import BaseModel, Field, field_validator, model_validator

from fragdem.deck.base import SECTION_CONFIG, raise_problems, value_error
from fragdem.deck.conditions import HistoryField
from fragdem.deck.units import Quantity

PLATEN_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
"""A platen's name: a letter, then letters, digits and underscores (it becomes column names)."""

MAX_PLATENS = 100
"""A deck may list at most this many platens."""


DEFAULT_GAIN_FACTOR = 0.5
"""The servo's default alpha = g k_n L dt (fragdem.platens): the force error halves each step
against a rigid body, well inside the stable range 0 < alpha < 2."""


class PlatenServo(BaseModel):
    """Force control of a platen: its velocity along ``direction`` is set every step by a servo on
    the error between the target force and the platen's measured force on the model."""

    model_config = SECTION_CONFIG

    direction: list[float] = Field(
        min_length=2, max_length=2, json_schema_extra={"minItems": 2, "maxItems": 2},
        description="[dx, dy]: the direction in which the platen pushes (need not be a unit vector, not zero); "
        "the measured force is the platen's force on the model along it, positive when pressing, and the "
        "travel is measured along it.")
    force: Optional[Quantity("N/m")] = Field(
        None, description="Target force along the direction at history factor 1 [N/m, per metre of thickness]; "
        "target(t) = force x factor(t). Give this or force_rate.")
    force_rate: Optional[Quantity("N/m/s", gt=0)] = Field(
        None, description="Target force rate [N/m/s]: target(t) = force_rate x t, from 0 at t = 0. Give this "
        "or force.")
    history: HistoryField = Field(
        None, description='Time history of the target force (with force only); default "constant".')
    max_speed: Quantity("m/s", gt=0) = Field(
        description="Cap on the platen's speed [m/s]: the servo never moves it faster. Required: choose it "
        "above the speed the target needs (its rate over the specimen's stiffness), and low enough that the "
        "platen does not hit the body faster than a loading should.")
    gain_factor: float = Field(
        DEFAULT_GAIN_FACTOR, gt=0, le=1,
        description="alpha in the servo's gain g = alpha / (k_n L dt) [m/s per N/m], with k_n the interface's "
        "normal stiffness, L the platen's face across the body and dt the time step: the fraction of the force "
        "error the platen takes out in one step against a rigid body (0 < alpha <= 1; default 0.5).")

    @model_validator(mode="after")
    def _one_target(self) -> "PlatenServo":
        problems = []
        given = [key for key in ("force", "force_rate") if getattr(self, key) is not None]
        if len(given) != 1:
            problems.append(("force", "give exactly one of force (a target, with an optional history) and "
                             f"force_rate (a target growing from 0), not {' and '.join(given) if given else 'none'}"))
        elif self.force_rate is not None and self.history is not None:
            problems.append(("history", "a force_rate has no history (the target is force_rate x t): remove "
                             "history, or give a force with it instead"))
        dx, dy = self.direction
        if not (math.isfinite(dx) and math.isfinite(dy)) or dx == 0.0 and dy == 0.0:
            problems.append(("direction", f"[{dx:g}, {dy:g}] has no direction: give the direction the platen "
                             "pushes in, e.g. [0, -1] for a platen pressing down"))
        raise_problems(problems)
        return self


class Platen(BaseModel):
    """A rigid rectangle moving at a prescribed velocity, in penalty contact with the body."""

    model_config = SECTION_CONFIG

    name: str = Field(
        description="Name of the platen (a letter, then letters, digits or underscores): its history.csv columns "
        "are platen_<name>_force_x, platen_<name>_force_y and platen_<name>_travel.")
    box: list[Quantity("m")] = Field(
        min_length=4, max_length=4, json_schema_extra={"minItems": 4, "maxItems": 4},
        description="[x0, x1, y0, y1]: the rectangle x0 < x < x1, y0 < y < y1 at t = 0 [m]. It may touch the "
        "body's surface but not overlap it.")
    velocity: list[Quantity("m/s")] = Field(
        [0.0, 0.0], min_length=2, max_length=2, json_schema_extra={"minItems": 2, "maxItems": 2},
        description="[vx, vy]: the platen's velocity at history factor 1 [m/s]; default [0, 0], a fixed platen.")
    history: HistoryField = Field(
        None, description='Time history of the velocity (velocity(t) = velocity x factor(t)); default "constant".')
    friction: Optional[float] = Field(
        None, ge=0, description="Coulomb coefficient mu_f between the platen and the body; default "
        "interface.friction. The stiffnesses and the adhesion are the interface's.")
    servo: Optional[PlatenServo] = Field(
        None, description="Force control (a table): the platen's velocity is set by a servo on a target force "
        "instead of by velocity and history, which it then must not have. Default: none, velocity control.")

    @field_validator("name")
    @classmethod
    def _column_name(cls, name: str) -> str:
        if not PLATEN_NAME.fullmatch(name):
            raise value_error(f'"{name}" cannot name history.csv columns: use a letter, then letters, digits or '
                              'underscores, e.g. "upper"')
        return name

    @model_validator(mode="after")
    def _rectangle(self) -> "Platen":
        x0, x1, y0, y1 = self.box
        if not (x0 < x1 and y0 < y1):
            raise_problems([("box", f"[{x0:g}, {x1:g}, {y0:g}, {y1:g}] m has no area: write [x0, x1, y0, y1] with "
                             "x0 < x1 and y0 < y1")])
        if self.servo is not None:
            problems = []
            if any(self.velocity):
                vx, vy = self.velocity
                problems.append(("velocity", f"[{vx:g}, {vy:g}] m/s on a servo platen (its servo sets the velocity): "
                                 "remove velocity, or remove servo for a velocity-controlled platen"))
            if self.history is not None:
                problems.append(("history", "a servo platen's history is the target force's: move it into "
                                 "servo.history"))
            raise_problems(problems)
        return self


def platen_problems(platens: list[Platen]) -> list[tuple[str, str]]:
    """Names used twice (each names columns of history.csv)."""
    problems, seen = [], {}
    for index, platen in enumerate(platens):
        if platen.name in seen:
            problems.append((f"platen[{index}].name", f'"{platen.name}" is also the name of platen[{seen[platen.name]}] '
                             "(each names columns of history.csv): give every platen its own name"))
        else:
            seen[platen.name] = index
    if len(platens) > MAX_PLATENS:
        problems.append(("platen", f"{len(platens)} platens: at most {MAX_PLATENS}"))
    return problems
