"""``Deck``: the whole input file, and the checks that span several sections.

The sections themselves are in ``fragdem.deck.sections``.
"""

import math
from typing import Optional

from pydantic import BaseModel, Field, model_validator

from fragdem.deck.base import SECTION_CONFIG, raise_problems
from fragdem.deck.conditions import BoundarySection, block_support_defaults
from fragdem.deck.geometry import GeometrySection, plate_problems
from fragdem.deck.initial import InitialSection, initial_problems
from fragdem.deck.platens import MAX_PLATENS, Platen, platen_problems
from fragdem.deck.sections import (
    DampingSection,
    FractureSection,
    IndenterSection,
    InterfaceSection,
    MaterialSection,
    MeshSection,
    MetaSection,
    OutputSection,
    SolverSection,
)


class Deck(BaseModel):
    """A fragdem input deck (TOML): a 2-D plane-strain FEM/DEM model of a fragmenting geomaterial.

    Values are SI numbers or strings with units ("3500 MPa", "30 deg").
    """

    model_config = SECTION_CONFIG | {"title": "fragdem deck"}

    meta: MetaSection = Field(default_factory=MetaSection, description="Run identification.")
    geometry: GeometrySection = Field(default_factory=GeometrySection, description="The body.")
    mesh: MeshSection = Field(description="The triangle mesh.")
    material: MaterialSection = Field(description="The material.")
    fracture: FractureSection = Field(default_factory=FractureSection, description="Fragmentation.")
    interface: InterfaceSection = Field(default_factory=InterfaceSection, description="Contact law.")
    indenter: Optional[IndenterSection] = Field(None, description="Rigid indenter; omit for none.")
    boundary: BoundarySection = Field(default_factory=BoundarySection,
                                      description="Supports and conditions on groups.")
    initial: Optional[InitialSection] = Field(None, description="The state at t = 0 (velocity, in-situ stress); "
                                              "omit to start at rest and unstressed.")
    platen: list[Platen] = Field(
        default_factory=list, max_length=MAX_PLATENS,
        description="Rigid platens ([[platen]] tables): rectangles moved at a prescribed velocity, in penalty "
        "contact with the body (the interface's stiffnesses and adhesion, friction per platen).")
    damping: DampingSection = Field(default_factory=DampingSection, description="Rayleigh damping.")
    solver: SolverSection = Field(description="Time integration.")
    output: OutputSection = Field(default_factory=OutputSection, description="Output cadence.")

    @model_validator(mode="before")
    @classmethod
    def _block_defaults(cls, data):
        return block_support_defaults(data)

    @model_validator(mode="after")
    def _check_across_sections(self) -> "Deck":
        geometry, mesh, problems = self.geometry, self.mesh, []
        if geometry.kind == "disc":
            problems += _disc_problems(self)
        elif mesh.kind != "file":
            along_x, along_y = ("width", "height") if geometry.kind in ("block", "plate") else ("length", "thickness")
            for key in (along_x, along_y):
                if getattr(geometry, key) is None:
                    problems.append(
                        (f"geometry.{key}", f'required for a generated mesh (mesh.kind = "{mesh.kind}")')
                    )
            extent_y = getattr(geometry, along_y)
            if extent_y is not None and mesh.size >= extent_y:
                problems.append(
                    ("mesh.size", f"must be smaller than geometry.{along_y} ({extent_y:g} m)")
                )
        if geometry.kind == "plate":
            problems += plate_problems(geometry, mesh)
        extent_x = geometry.extent()[0] if geometry.kind != "disc" else None
        if self.indenter is not None and extent_x is not None:
            problems += _indenter_problems(self.indenter, extent_x,
                                           "width" if geometry.kind in ("block", "plate") else "length")
        problems += _cushion_problems(self)
        problems += initial_problems(self)
        problems += platen_problems(self.platen)
        problems += _fracture_problems(self)
        raise_problems(problems)
        return self


def _fracture_problems(deck: "Deck") -> list[tuple[str, str]]:
    """What each scheme needs: fragmenting schemes sigma_T(A), phi, and sigma_c(A) or c (eq 8);
    viscoplastic schemes the flow parameters, c and phi (eq 5)."""
    scheme, material = deck.fracture.scheme, deck.material
    problems = []
    if scheme in ("brittle", "brittle-viscoplastic"):
        if deck.fracture.tensile_strength is None:
            problems.append(("fracture.tensile_strength", f'required by scheme "{scheme}", e.g. '
                             '{ law = "inverse-area", coefficient = "0.3125 MPa*m^2", area_limit = "0.625 m^2" }'))
        if material.friction_angle is None:
            problems.append(("material.friction_angle",
                             f'required by scheme "{scheme}" (shear planes, eqs 7-9), e.g. "30 deg"'))
        if deck.fracture.compressive_strength is None and material.cohesion is None:
            problems.append(("fracture.compressive_strength", f'scheme "{scheme}" needs it, or material.cohesion '
                             "to derive sigma_c = 2 c cos(phi) / (1 - sin(phi)) (eq 8)"))
    if scheme in ("viscoplastic", "brittle-viscoplastic"):
        if material.viscoplastic is None:
            problems.append(("material.viscoplastic", f'required by scheme "{scheme}", e.g. '
                             '{ fluidity = "1e-3 1/s", flow_function = "power", exponent = 1 }'))
        if material.cohesion is None or material.cohesion <= 0:
            problems.append(("material.cohesion", f'a positive cohesion is required by scheme "{scheme}" (the yield '
                             'function eq 5 and F0 = c cos(phi) of eq 4), e.g. "1.5 MPa"'))
        if material.friction_angle is None and scheme == "viscoplastic":
            problems.append(("material.friction_angle", 'required by scheme "viscoplastic" (eq 5), e.g. "30 deg"'))
    problems += _softening_problems(deck)
    return problems


def _softening_problems(deck: "Deck") -> list[tuple[str, str]]:
    """The softening tables start at the peak values given in [material]."""
    softening, material = deck.material.softening, deck.material
    if softening is None:
        return []
    problems = []
    for key, peak, unit in (("cohesion", material.cohesion, 1.0), ("friction_angle", material.friction_angle,
                                                                   math.pi / 180.0)):
        values = getattr(softening, key)
        if values is None or peak is None:
            continue
        if not math.isclose(values[0], peak, rel_tol=1e-9, abs_tol=1e-12):
            problems.append((f"material.softening.{key}", f"must start at the peak material.{key} "
                             f"({peak / unit:g}{' deg' if unit != 1.0 else ' Pa'}), not {values[0] / unit:g}"))
    return problems


DISC_MIN_ELEMENTS_ACROSS = 4
"""A disc needs mesh.size <= D / 4: at least four elements across it, 12 segments on its circle."""


def _disc_problems(deck: "Deck") -> list[tuple[str, str]]:
    """What a disc needs: an unstructured mesh finer than D/4, and jaws that make sense on it.

    The indenter is the upper jaw, bonded or cushioned on the arc |x - D/2| <= width/2 at the top;
    the base is the mirror arc at the bottom. Flat platens in contact would need a second platen
    in the time loop (not built), an off-centre jaw does not load a diameter, and a disc has no
    sides."""
    diameter, mesh, indenter, boundary = deck.geometry.diameter, deck.mesh, deck.indenter, deck.boundary
    problems = []
    if mesh.kind == "file":
        problems.append(("mesh.kind", 'a mesh file for geometry.kind = "disc" is not supported yet (built so far: '
                         '"unstructured"); use kind = "unstructured" with mesh.size'))
    elif mesh.kind != "unstructured":
        reason = ('a disc is meshed by quality Delaunay triangulation: write kind = "unstructured" ('
                  f'"{mesh.kind}" is a grid of squares, which does not fit a circle)')
        if "kind" not in mesh.model_fields_set:
            reason = f'required for a disc: write kind = "unstructured" (the default, "{mesh.kind}", is a grid ' \
                     "of squares, which does not fit a circle)"
        problems.append(("mesh.kind", reason))
    if diameter is not None and mesh.size is not None and mesh.size > diameter / DISC_MIN_ELEMENTS_ACROSS:
        problems.append(("mesh.size", f"must be at most a quarter of geometry.diameter "
                         f"({diameter / DISC_MIN_ELEMENTS_ACROSS:g} m), so the circle has at least 12 segments"))
    if indenter is not None:
        if diameter is not None and indenter.width >= diameter:
            problems.append(("indenter.width", f"must be smaller than geometry.diameter ({diameter:g} m): it is "
                             "the chord of the loaded arc"))
        if indenter.contact not in ("bonded", "cushioned"):
            why = ("flat platens in contact need a second, fixed platen under the disc, which the time loop does "
                   "not have yet")
            reason = (f'frictional platens on a disc are not supported yet ({why}); write contact = "cushioned" '
                      '(the jaw presses on the loaded arc through a cushion, the ISRM loading) or "bonded" (the '
                      "nodes of the loaded arc move with the jaw)")
            if "contact" not in indenter.model_fields_set:
                reason = (f'required for a disc: write contact = "cushioned" or "bonded" (the default, "frictional", '
                          f"is not supported yet on a disc: {why})")
            problems.append(("indenter.contact", reason))
        if indenter.position is not None:
            problems.append(("indenter.position", "does not apply to a disc: its jaws are centred on the vertical "
                             "diameter; remove it"))
        if boundary.base == "free":
            problems.append(("boundary.base", "a disc pushed by the indenter needs a lower jaw: write "
                             'base = "bonded" (fixed arc), "roller" (v_y = 0 on the arc) or "cushioned"'))
    elif boundary.base != "free":
        given = f'"{boundary.base}"' if "base" in boundary.model_fields_set else f'the default, "{boundary.base}",'
        problems.append(("boundary.base", f"on a disc, {given} supports the arc mirroring the indenter's (the "
                         'lower jaw), so it needs an [indenter], whose width sets the arcs; add one, or write '
                         'base = "free"'))
    if "sides" in boundary.model_fields_set:
        problems.append(("boundary.sides", "does not apply to a disc (it has no sides): remove it"))
    return problems


def _short_number(value: float) -> str:
    """``value`` to one significant digit as a user would write it: 9.97e9 -> "1e10"."""
    mantissa, exponent = f"{value:.0e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def cushion_stiffness_hint(deck: "Deck") -> str:
    """A cushion stiffness to suggest [Pa/m], as text: a quarter of E / ((1 - nu^2) width), the
    order of the disc's own stiffness under a load spread over the jaw width, so that the
    cushion is the softer of the two and sets the pressure profile."""
    material, width = deck.material, deck.indenter.width
    value = material.youngs_modulus / ((1.0 - material.poissons_ratio ** 2) * width) / 4.0
    return f'"{_short_number(value)} Pa/m" (a quarter of E / ((1 - nu^2) indenter.width), softer than the disc under ' \
        "the jaw)"


def _cushion_problems(deck: "Deck") -> list[tuple[str, str]]:
    """Cushioned jaws: on a disc only, with a positive indenter.cushion_stiffness (one cushion
    material serves both jaws)."""
    indenter, base = deck.indenter, deck.boundary.base
    upper = indenter is not None and indenter.contact == "cushioned"
    lower = base == "cushioned"
    problems = []
    if deck.geometry.kind != "disc":
        if upper:
            problems.append(("indenter.contact", 'a cushioned jaw is for a disc (geometry.kind = "disc"): on a layer '
                             'write "bonded" or "frictional"'))
        if lower:
            problems.append(("boundary.base", 'a cushioned jaw is for a disc (geometry.kind = "disc"): on a layer '
                             'write "bonded", "roller" or "free"'))
        return problems
    if indenter is None or not (upper or lower):
        return problems
    which = " and ".join(f'{key} = "cushioned"' for key, on in (("indenter.contact", upper), ("boundary.base", lower))
                         if on)
    stiffness = indenter.cushion_stiffness
    if stiffness is None:
        problems.append(("indenter.cushion_stiffness", f"required by {which}: the stiffness per unit area of the "
                         f"cushion, e.g. {cushion_stiffness_hint(deck)}"))
    elif stiffness <= 0:
        problems.append(("indenter.cushion_stiffness", "must be positive (the stiffness per unit area of the cushion, "
                         f"the pressure per metre of squeeze), e.g. {cushion_stiffness_hint(deck)}"))
    return problems


def _indenter_problems(indenter: IndenterSection, length: float, key: str = "length") -> list[tuple[str, str]]:
    """The indenter must fit on the layer (or block): 0 <= position -/+ width/2 <= length (m),
    ``key`` the geometry key that sets the length."""
    if indenter.width >= length:
        return [("indenter.width", f"must be smaller than geometry.{key} ({length:g} m)")]
    half = indenter.width / 2
    if indenter.position is not None and not half <= indenter.position <= length - half:
        left, right = indenter.position - half, indenter.position + half
        return [(
            "indenter.position",
            f"puts the indenter over x = {left:g} to {right:g} m, outside the layer (0 to {length:g} m); "
            f"keep it within [{half:g}, {length - half:g}] m",
        )]
    return []
