"""The [geometry] section: a layer on a rigid base, a rectangular block, a plate with a
circular hole, or a disc."""

from typing import Literal, Optional

from pydantic import BaseModel, Field, model_validator

from fragdem.deck.base import SECTION_CONFIG, raise_problems
from fragdem.deck.units import Quantity

KIND_KEYS = {"layer": ("length", "thickness"), "block": ("width", "height"), "plate": ("width", "height", "hole"),
             "disc": ("diameter",)}
"""The dimension keys each kind reads."""


class HoleSection(BaseModel):
    """The circular hole of a plate (geometry.kind = "plate"): a tunnel or a borehole in a
    plane-strain section. Its wall is the group "hole"."""

    model_config = SECTION_CONFIG

    radius: Quantity("m", gt=0) = Field(description="Radius a of the hole.")
    centre: Optional[list[Quantity("m")]] = Field(
        None, min_length=2, max_length=2, json_schema_extra={"minItems": 2, "maxItems": 2},
        description="[x, y] of the hole's centre; default the centre of the plate, [width/2, height/2].")
    size: Optional[Quantity("m", gt=0)] = Field(
        None, description="Element size at the hole's wall (at most mesh.size); default mesh.size (no grading). "
        "The wall is a polygon of max(16, round(2 pi radius / size)) sides on the circle.")
    growth: float = Field(
        0.25, gt=0, le=1,
        description="Grading away from the wall: the element size is min(mesh.size, size + growth d) at a "
        "distance d from the wall (metres of size per metre of distance); read when size < mesh.size.")




class GeometrySection(BaseModel):
    """The body: a layer on a rigid base, occupying 0 <= x <= length, 0 <= y <= thickness; a
    block (a lab specimen) occupying 0 <= x <= width, 0 <= y <= height; a plate, the same
    rectangle with a circular hole; or a disc (the Brazilian test) of the given diameter,
    centred at (D/2, D/2)."""

    model_config = SECTION_CONFIG

    kind: Literal["layer", "block", "plate", "disc"] = Field(
        "layer",
        description='"layer" (bonded to a rigid base, indented at mid-span; needs length and thickness), '
        '"block" (a rectangular specimen of any size, meshed like the layer, held only by its [boundary] '
        'conditions; needs width and height; groups "base", "top", "left", "right"), '
        '"plate" (a block with a circular hole, a tunnel or borehole; needs width, height, hole and mesh.kind = '
        '"unstructured"; groups "base", "top", "left", "right", "hole") '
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
        None, description='Block or plate width along x; required for a generated mesh of a block or a plate.'
    )
    height: Optional[Quantity("m", gt=0)] = Field(
        None, description='Block or plate height along y; required for a generated mesh of a block or a plate.'
    )
    hole: Optional[HoleSection] = Field(
        None, description='The circular hole of a plate (kind = "plate"): { radius = "1 m" } centred in the plate, '
        'or with centre, size (the element size at the wall) and growth.')
    diameter: Optional[Quantity("m", gt=0)] = Field(
        None, description='Disc diameter D; required when kind = "disc" (the disc fills 0 <= x, y <= D).'
    )

    @model_validator(mode="after")
    def _keys_of_the_kind(self) -> "GeometrySection":
        problems = []
        if self.kind == "disc" and self.diameter is None:
            problems.append(("diameter", 'required when kind = "disc", e.g. "0.1 m"'))
        if self.kind == "plate" and self.hole is None:
            problems.append(("hole", 'required when kind = "plate", e.g. hole = { radius = "1 m" } (centred in the '
                             'plate)'))
        mine = KIND_KEYS[self.kind]
        readers: dict[str, list[str]] = {}
        for kind, keys in KIND_KEYS.items():
            for key in keys:
                readers.setdefault(key, []).append(kind)
        for key, kinds in readers.items():
            if key in mine or getattr(self, key) is None:
                continue
            if self.kind == "disc":
                reason = 'does not apply to a disc (kind = "disc"): remove it; the disc is set by diameter'
            else:
                which = " or ".join(f'"{kind}"' for kind in kinds)
                reason = (f'only read when kind = {which} (kind is "{self.kind}"): remove it, or set '
                          f'kind = {which}')
            problems.append((key, reason))
        raise_problems(problems)
        return self

    def extent(self) -> tuple[Optional[float], Optional[float]]:
        """(x, y) size of a layer, block or plate [m] (None where not given)."""
        if self.kind in ("block", "plate"):
            return self.width, self.height
        return self.length, self.thickness


def plate_problems(geometry: GeometrySection, mesh) -> list[tuple[str, str]]:
    """What a plate needs beyond its keys: an unstructured mesh (Triangle fits the circle), a
    hole inside the plate with at least one element (mesh.size) between it and every side, and
    a wall element size no coarser than mesh.size."""
    problems = []
    if mesh.kind == "file":
        problems.append(("mesh.kind", 'a mesh file for geometry.kind = "plate" is not supported (fragdem meshes the '
                         'plate and its hole itself): use kind = "unstructured" with mesh.size, or give a meshed '
                         'plate as geometry.kind = "block" with the file'))
    elif mesh.kind != "unstructured":
        given = f'"{mesh.kind}"' if "kind" in mesh.model_fields_set else f'the default, "{mesh.kind}",'
        problems.append(("mesh.kind", f'a plate is meshed by quality Delaunay triangulation around its hole: write '
                         f'kind = "unstructured" ({given} is a grid of squares, which does not fit a circle)'))
    hole, width, height = geometry.hole, geometry.width, geometry.height
    if hole is None or width is None or height is None:
        return problems
    cx, cy = hole.centre if hole.centre is not None else (0.5 * width, 0.5 * height)
    if not (0.0 < cx < width and 0.0 < cy < height):
        problems.append(("geometry.hole.centre", f"[{cx:g}, {cy:g}] m lies outside the plate [0, {width:g}] x "
                         f"[0, {height:g}] m; give a centre inside it, or omit centre for the plate's centre"))
        return problems
    size = mesh.size
    ligaments = {"left side (x = 0)": cx - hole.radius, f"right side (x = {width:g} m)": width - cx - hole.radius,
                 "base (y = 0)": cy - hole.radius, f"top (y = {height:g} m)": height - cy - hole.radius}
    side, ligament = min(ligaments.items(), key=lambda item: item[1])
    if size is not None and ligament < size:
        what = ("cuts through the" if ligament < 0 else
                f"leaves {ligament:g} m, less than one element (mesh.size = {size:g} m), to the")
        problems.append(("geometry.hole.radius", f"{hole.radius:g} m about [{cx:g}, {cy:g}] m {what} {side}; "
                         "reduce the radius, move hole.centre, enlarge the plate or refine mesh.size"))
    if size is not None and hole.size is not None and hole.size > size:
        problems.append(("geometry.hole.size", f"{hole.size:g} m is coarser than mesh.size ({size:g} m): the "
                         "wall's element size grades up to mesh.size; give a size <= mesh.size, or omit it"))
    return problems
