"""The [geometry] section: a layer on a rigid base, a rectangular block, or a disc."""

from typing import Literal, Optional

from pydantic import BaseModel, Field, model_validator

from fragdem.deck.base import SECTION_CONFIG, raise_problems
from fragdem.deck.units import Quantity

KIND_KEYS = {"layer": ("length", "thickness"), "block": ("width", "height"), "disc": ("diameter",)}
"""The dimension keys each kind reads."""


class GeometrySection(BaseModel):
    """The body: a layer on a rigid base, occupying 0 <= x <= length, 0 <= y <= thickness; a
    block (a lab specimen) occupying 0 <= x <= width, 0 <= y <= height; or a disc (the Brazilian
    test) of the given diameter, centred at (D/2, D/2)."""

    model_config = SECTION_CONFIG

    kind: Literal["layer", "block", "disc"] = Field(
        "layer",
        description='"layer" (bonded to a rigid base, indented at mid-span; needs length and thickness), '
        '"block" (a rectangular specimen of any size, meshed like the layer, held only by its [boundary] '
        'conditions; needs width and height; groups "base", "top", "left", "right") '
        'or "disc" (a Brazilian disc, squeezed along its vertical diameter between two jaws on arcs of width '
        'indenter.width at its top and bottom, bonded or cushioned; needs diameter and mesh.kind = '
        '"unstructured"; group "boundary").',
    )
    length: Optional[Quantity("m", gt=0)] = Field(
        None, description="Layer length along x; required for a generated mesh of a layer."
    )
    thickness: Optional[Quantity("m", gt=0)] = Field(
        None, description="Layer thickness along y; required for a generated mesh of a layer."
    )
    width: Optional[Quantity("m", gt=0)] = Field(
        None, description='Block width along x; required for a generated mesh of a block (kind = "block").'
    )
    height: Optional[Quantity("m", gt=0)] = Field(
        None, description='Block height along y; required for a generated mesh of a block (kind = "block").'
    )
    diameter: Optional[Quantity("m", gt=0)] = Field(
        None, description='Disc diameter D; required when kind = "disc" (the disc fills 0 <= x, y <= D).'
    )

    @model_validator(mode="after")
    def _keys_of_the_kind(self) -> "GeometrySection":
        problems = []
        if self.kind == "disc" and self.diameter is None:
            problems.append(("diameter", 'required when kind = "disc", e.g. "0.1 m"'))
        mine = KIND_KEYS[self.kind]
        for kind, keys in KIND_KEYS.items():
            for key in keys:
                if key in mine or getattr(self, key) is None:
                    continue
                if self.kind == "disc":
                    reason = 'does not apply to a disc (kind = "disc"): remove it; the disc is set by diameter'
                else:
                    reason = (f'only read when kind = "{kind}" (kind is "{self.kind}"): remove it, or set '
                              f'kind = "{kind}"')
                problems.append((key, reason))
        raise_problems(problems)
        return self

    def extent(self) -> tuple[Optional[float], Optional[float]]:
        """(x, y) size of a layer or block [m] (None where not given)."""
        if self.kind == "block":
            return self.width, self.height
        return self.length, self.thickness
