"""Physical quantities in a deck: a number (already in SI units) or a string with units.

``Quantity("Pa", gt=0)`` is a pydantic type: it accepts ``3.5e9`` or ``"3500 MPa"`` and
validates to the float ``3.5e9`` (SI). Angles validate to radians, so ``"30 deg"`` becomes
0.5236 and a bare ``30`` means 30 rad. Strings are read with pint; the unit registry is
built on first use because building it takes about half a second.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import cache
from typing import Annotated, Any, Union

import annotated_types
from pydantic import BeforeValidator, GetJsonSchemaHandler
from pydantic_core import CoreSchema

from fragdem.deck.base import value_error

# SI unit -> (what it measures, an example a user might write).
UNITS: dict[str, tuple[str, str]] = {
    "Pa": ("a stress", "3500 MPa"),
    "Pa/m": ("a stiffness per unit area", "1e10 Pa/m"),
    "Pa*m^2": ("a stress times an area", "0.3125 MPa*m^2"),
    "J/m^2": ("an energy per unit area", "100 J/m^2"),
    "m": ("a length", "0.25 m"),
    "m^2": ("an area", "0.625 m^2"),
    "rad": ("an angle", "30 deg"),
    "kg/m^3": ("a density", "2000 kg/m^3"),
    "m/s": ("a velocity", "0.1 m/s"),
    "m/s^2": ("an acceleration", "9.81 m/s^2"),
    "s": ("a time", "0.12 s"),
    "1/s": ("a rate", "1e-3 1/s"),
    "N/m": ("a force per unit thickness", "2 MN/m"),
    "N/m/s": ("a force rate per unit thickness", "2 GN/m/s"),
}

_NUMBER = r"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|(?i:nan|inf|infinity))"
_UNIT = r"[^\W\d]+(?:(?:\^|\*\*)[+-]?\d{1,2})?"
_QUANTITY_TEXT = re.compile(rf"{_NUMBER}\s*(?:(?:1?\s*/\s*)?{_UNIT}(?:\s*[*/]?\s*{_UNIT})*)?")
"""What a quantity string may be: a number (nan and inf are refused later, as not finite), then a unit made of unit names with small integer
powers (m^2, m**2), multiplied or divided ("0.3125 MPa*m^2", "1e-3 1/s", "2 g/cm^3")."""

# annotated-types bound -> JSON Schema keyword.
_BOUND_KEYWORDS = {"gt": "exclusiveMinimum", "ge": "minimum", "lt": "exclusiveMaximum", "le": "maximum"}


@cache
def unit_registry():
    """The pint UnitRegistry shared by all decks (created on first use)."""
    import pint

    return pint.UnitRegistry()


def unit_note(unit: str) -> str:
    """One sentence telling a user how to write a value in ``unit``."""
    name, example = UNITS[unit]
    if unit == "rad":
        return f'Unit: rad (a bare number is in radians); for degrees write e.g. "{example}".'
    return f'Unit: {unit} (a bare number is in {unit}), or a string with units, e.g. "{example}".'


def parse_quantity(value: Any, unit: str) -> float:
    """Return ``value`` converted to ``unit`` (an SI unit from ``UNITS``) as a finite float.

    Numbers are taken as already being in ``unit``. Booleans are rejected (true is not 1 Pa).
    Raises a pydantic error whose message names the expected and the given units.
    """
    name, example = UNITS[unit]
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise value_error(
            f'expected {name}: a number in {unit} or a string with units such as "{example}"'
        )
    magnitude = _magnitude_of_text(value, unit) if isinstance(value, str) else float(value)
    if not math.isfinite(magnitude):
        raise value_error("must be a finite number")
    return magnitude


def _magnitude_of_text(text: str, unit: str) -> float:
    name, example = UNITS[unit]
    stripped = text.strip()
    try:
        return float(stripped)  # a number in a string ("3.5e9") is in SI, like a bare number
    except ValueError:
        pass
    if "," in stripped:
        # pint would read "3,5 MPa" as 35 MPa.
        raise value_error("use a decimal point, not a comma")
    if not _QUANTITY_TEXT.fullmatch(stripped):
        # pint evaluates arithmetic ("9**9**9**9 Pa" would not end, "10**400 Pa" overflows)
        raise value_error(
            f'cannot read "{text}" as {name}: write a number and a unit, e.g. "{example}" (no arithmetic)'
        )
    import pint

    try:
        quantity = unit_registry().Quantity(stripped)
    except Exception as error:  # pint raises many kinds of error for malformed text
        detail = f" ({error})" if str(error) else ""
        raise value_error(
            f'cannot read "{text}" as {name}{detail}; write a number and a unit, e.g. "{example}"'
        ) from None
    try:
        return float(quantity.to(unit).magnitude)
    except (pint.DimensionalityError, pint.OffsetUnitCalculusError):
        given = f"{quantity.units:~}" or "dimensionless"
        raise value_error(
            f'"{text}" is in {given} ({quantity.dimensionality}), but {name} in {unit} is expected, '
            f'e.g. "{example}"'
        ) from None


@dataclass(frozen=True)
class QuantityInfo:
    """Marks a field as a quantity in ``unit`` and writes its JSON Schema.

    ``bounds`` are (keyword, SI value) pairs such as ("gt", 0.0); they apply to the SI value.
    """

    unit: str
    bounds: tuple[tuple[str, float], ...] = ()

    def __get_pydantic_json_schema__(self, core_schema: CoreSchema, handler: GetJsonSchemaHandler):
        schema = handler(core_schema)
        name, example = UNITS[self.unit]
        for branch in schema["anyOf"]:
            if branch == {"type": "number"}:
                branch["description"] = f"{name} in {self.unit}"
                branch.update({_BOUND_KEYWORDS[key]: value for key, value in self.bounds})
            elif branch == {"type": "string"}:
                branch["description"] = f'{name} with units, e.g. "{example}"'
        schema["x-unit"] = self.unit
        return schema


def Quantity(unit: str, **bounds: float) -> Any:
    """A float field in ``unit`` (a key of ``UNITS``) that also accepts unit strings.

    ``bounds`` (gt, ge, lt, le) are checked on the SI value, e.g. ``Quantity("Pa", gt=0)``.
    """
    constraints = [getattr(annotated_types, key.capitalize())(value) for key, value in bounds.items()]
    return Annotated[
        float,
        *constraints,
        BeforeValidator(lambda value: parse_quantity(value, unit), json_schema_input_type=Union[float, str]),
        QuantityInfo(unit, tuple(bounds.items())),
    ]
