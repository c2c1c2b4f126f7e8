"""Size-dependent strength sigma(A) of a fragment (paper sections 4.1 and 7).

A is the area [m^2] of the fragment (connected body) that holds an element, measured in the
reference configuration; d = sqrt(4 A / pi) is the equivalent size [m]. Laws:

- constant:      sigma = value
- inverse-area:  sigma = k / A for A <= A_lim, k / A_lim above (the paper's law with its cap)
- power:         sigma = max(floor, sigma_ref (A_ref / A)^m)
- table:         piecewise-linear in A or in d, constant beyond the end points

Evaluated with numpy on the (few) fragment areas after each batch of crack insertions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CONSTANT, INVERSE_AREA, POWER, TABLE = "constant", "inverse-area", "power", "table"


@dataclass(frozen=True)
class StrengthLaw:
    """One strength law; ``law(areas)`` gives the strengths [Pa] of fragments of ``areas``."""

    kind: str
    value: float = 0.0            # constant [Pa]
    coefficient: float = 0.0      # inverse-area k [Pa m^2]
    area_limit: float = 0.0       # inverse-area A_lim [m^2]
    reference: float = 0.0        # power sigma_ref [Pa]
    reference_area: float = 0.0   # power A_ref [m^2]
    exponent: float = 0.0         # power m
    floor: float = 0.0            # power floor [Pa]
    table_variable: str = "area"  # table abscissa: "area" [m^2] or "size" [m]
    table_x: tuple[float, ...] = ()
    table_y: tuple[float, ...] = ()

    def __call__(self, areas: np.ndarray) -> np.ndarray:
        areas = np.asarray(areas, dtype=np.float64)
        if self.kind == CONSTANT:
            return np.full(areas.shape, self.value)
        if self.kind == INVERSE_AREA:
            return self.coefficient / np.minimum(areas, self.area_limit)
        if self.kind == POWER:
            return np.maximum(self.floor, self.reference * (self.reference_area / areas) ** self.exponent)
        if self.kind == TABLE:
            x = areas if self.table_variable == "area" else np.sqrt(4.0 * areas / np.pi)
            return np.interp(x, self.table_x, self.table_y)
        raise ValueError(f"unknown strength law {self.kind!r}")

    def describe(self) -> str:
        if self.kind == CONSTANT:
            return f"constant {self.value / 1e6:g} MPa"
        if self.kind == INVERSE_AREA:
            return (f"inverse-area {self.coefficient / 1e6:g} MPa m^2 / A up to A = {self.area_limit:g} m^2 "
                    f"({self.coefficient / self.area_limit / 1e6:g} MPa above)")
        if self.kind == POWER:
            return (f"power {self.reference / 1e6:g} MPa (A_ref / A)^{self.exponent:g} with A_ref = "
                    f"{self.reference_area:g} m^2, floor {self.floor / 1e6:g} MPa")
        return f"table in {self.table_variable} with {len(self.table_x)} points"
