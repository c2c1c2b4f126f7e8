"""The [[platen]] list: rigid rectangles moved at a prescribed velocity, pressing on the body
through the interface's penalty contact with friction (fragdem.platens).

Each platen has a name (its history.csv columns are ``platen_<name>_force_x``,
``platen_<name>_force_y`` and ``platen_<name>_travel``), its rectangle at t = 0, a velocity
(vx, vy) times a time history (the histories of [[boundary.condition]]: constant, ramp or
table) and optionally its own friction coefficient. Whether a platen overlaps the body at
t = 0 depends on the mesh, so that is checked when the model is built (fragdem.platens).
"""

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
