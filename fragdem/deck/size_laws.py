"""Size-dependent strength laws sigma(A) (paper sections 4.1 and 7), chosen by ``law``.

A is the area of the fragment (connected body) holding the element, in m^2; for the
``table`` law with ``variable = "size"`` the abscissa is the equivalent size
d = sqrt(4 A / pi), in m.
"""

from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, Field, ValidationInfo, field_validator, model_validator
from pydantic_core import PydanticCustomError

from fragdem.deck.base import SECTION_CONFIG, raise_problems, value_error
from fragdem.deck.units import Quantity, parse_quantity


class ConstantStrength(BaseModel):
    """Strength independent of fragment size: sigma = value."""

    model_config = SECTION_CONFIG

    law: Literal["constant"] = Field(description='Size law selector: "constant".')
    value: Quantity("Pa", gt=0) = Field(description="The strength sigma.")


class InverseAreaStrength(BaseModel):
    """The paper's law with a cap: sigma = k / A for A <= A_lim, and k / A_lim above.

    Example (paper Fig. 3): coefficient = "0.3125 MPa*m^2", area_limit = "0.625 m^2".
    """

    model_config = SECTION_CONFIG

    law: Literal["inverse-area"] = Field(description='Size law selector: "inverse-area".')
    coefficient: Quantity("Pa*m^2", gt=0) = Field(description="The coefficient k of sigma = k / A.")
    area_limit: Quantity("m^2", gt=0) = Field(
        description="Fragment area A_lim above which the strength stays at k / A_lim."
    )


class PowerStrength(BaseModel):
    """Power law: sigma = max(floor, reference * (reference_area / A) ** exponent)."""

    model_config = SECTION_CONFIG

    law: Literal["power"] = Field(description='Size law selector: "power".')
    reference: Quantity("Pa", gt=0) = Field(description="Strength at the reference area.")
    reference_area: Quantity("m^2", gt=0) = Field(description="The reference area A_ref.")
    exponent: float = Field(ge=0, description="The exponent m (dimensionless, >= 0; 0 is size independent).")
    floor: Quantity("Pa", ge=0) = Field(0.0, description="Lower bound of the strength.")


class TableStrength(BaseModel):
    """Tabulated strength: linear interpolation between points, constant beyond the ends."""

    model_config = SECTION_CONFIG

    law: Literal["table"] = Field(description='Size law selector: "table".')
    variable: Literal["area", "size"] = Field(
        description='Abscissa of the points: "area" (fragment area A, m^2) or "size" '
        "(equivalent size d = sqrt(4 A / pi), m)."
    )
    points: list[tuple[float, float]] = Field(
        min_length=2,
        json_schema_extra={"minItems": 2},  # the input schema below would otherwise drop it
        description="Pairs [x, sigma] with x strictly increasing (x in m^2 or m, >= 0; sigma in Pa, > 0). "
        'Numbers are SI; strings with units are accepted, e.g. ["0.1 m^2", "3 MPa"].',
    )

    @field_validator(
        "points", mode="before", json_schema_input_type=list[tuple[Union[float, str], Union[float, str]]]
    )
    @classmethod
    def _points_to_si(cls, points: Any, info: ValidationInfo) -> Any:
        """Convert each [x, sigma] pair to SI floats (the unit of x depends on ``variable``)."""
        if not isinstance(points, list):
            return points  # reported as "must be an array"
        x_unit = {"area": "m^2", "size": "m"}.get(info.data.get("variable"))
        converted = []
        for index, point in enumerate(points):
            if not isinstance(point, (list, tuple)) or len(point) != 2:
                raise value_error(f"point {index + 1} must be a pair [x, sigma]")
            if x_unit is None:  # `variable` is invalid and reported; its unit is unknown
                converted.append(tuple(point))
                continue
            try:
                converted.append((parse_quantity(point[0], x_unit), parse_quantity(point[1], "Pa")))
            except PydanticCustomError as error:
                raise value_error(f"point {index + 1}: {error.message()}") from None
        return converted

    @model_validator(mode="after")
    def _check_points(self) -> "TableStrength":
        problems = []
        abscissae = [x for x, _ in self.points]
        if any(x < 0 for x in abscissae):
            problems.append(("points", f"every {self.variable} x must be >= 0"))
        if any(later <= earlier for earlier, later in zip(abscissae, abscissae[1:])):
            problems.append(("points", f"the {self.variable} values x must be strictly increasing"))
        if any(sigma <= 0 for _, sigma in self.points):
            problems.append(("points", "every strength sigma must be > 0"))
        raise_problems(problems)
        return self


SizeLaw = Annotated[
    Union[ConstantStrength, InverseAreaStrength, PowerStrength, TableStrength],
    Field(discriminator="law"),
]
