"""One pydantic model per TOML section of a deck.

Every quantity is a float in SI units once validated (angles in radians). Field
descriptions are the user documentation: they become the JSON Schema that TOML editors
show. Equation numbers refer to Selvadurai & Sepehr (1999).
"""

import math
from pathlib import Path
from typing import Annotated, Any, Literal, Optional, Union

from pydantic import BaseModel, BeforeValidator, Field, ValidationInfo, field_validator, model_validator
from pydantic_core import PydanticCustomError

import fragdem
from fragdem.deck.base import SECTION_CONFIG, raise_problems, value_error
from fragdem.deck.fracture_options import CohesiveSection, HeterogeneitySection
from fragdem.deck.size_laws import SizeLaw
from fragdem.deck.units import Quantity, QuantityInfo, parse_quantity

def _auto_or_positive(unit: str, what: str, example: str):
    """Annotated type: "auto", or a positive quantity in ``unit`` converted to SI (a float)."""

    def validate(value: Any) -> Any:
        if value == "auto":
            return value
        try:
            number = parse_quantity(value, unit)
        except PydanticCustomError as error:
            raise value_error(f'{error.message()}; or write "auto"') from None
        if number <= 0:
            raise value_error(f'must be "auto" or a positive {what}, e.g. "{example}"')
        return number

    return Annotated[
        Union[Literal["auto"], float],
        BeforeValidator(validate, json_schema_input_type=Union[Literal["auto"], float, str]),
        QuantityInfo(unit, (("gt", 0.0),)),
    ]


TimeStep = _auto_or_positive("s", "time", "1e-6 s")
CrackSpeed = _auto_or_positive("m/s", "speed", "500 m/s")

# A stiffness per unit area whose sign the deck checks (fragdem.deck.models), so that the error
# can suggest a value from the disc's modulus and jaw width; the schema still says > 0.
CushionStiffness = Annotated[
    float,
    BeforeValidator(lambda value: parse_quantity(value, "Pa/m"), json_schema_input_type=Union[float, str]),
    QuantityInfo("Pa/m", (("gt", 0.0),)),
]


class MetaSection(BaseModel):
    """Run identification."""

    model_config = SECTION_CONFIG

    title: str = Field("", description="Free text shown in summaries and written to the run directory.")
    seed: int = Field(
        0, ge=0, lt=2 ** 63, description="Seed of the random generator (e.g. the sign of shear fracture planes, eq 9)."
    )
    fragdem_version: str = Field(
        default_factory=lambda: fragdem.__version__,
        description="fragdem version that wrote this deck (recorded in deck.resolved.toml); "
        "informational, defaults to the running version.",
    )


class MeshSection(BaseModel):
    """Constant-strain triangles, generated over the layer or read from a file (Gmsh .msh, via meshio)."""

    model_config = SECTION_CONFIG

    kind: Literal["right", "crossed", "unstructured", "file"] = Field(
        "crossed",
        description='"right" (each square cut by one diagonal), "crossed" (each square cut by both '
        'diagonals), "unstructured" (quality Delaunay triangulation) or "file".',
    )
    size: Optional[Quantity("m", gt=0)] = Field(
        None,
        description='Target element edge length; required unless kind = "file"; smaller than the thickness.',
    )
    file: Optional[Path] = Field(
        None,
        strict=False,
        description='Mesh file, required iff kind = "file"; a relative path is taken from the folder '
        "of the deck.",
    )
    min_angle: Quantity("rad", gt=0, le=math.radians(34)) = Field(
        math.radians(30),
        description='Smallest triangle angle for kind = "unstructured", in (0, 34 deg]; default 30 deg.',
    )

    @field_validator("file")
    @classmethod
    def _resolve_file(cls, file: Path, info: ValidationInfo) -> Path:
        """Make the path absolute, relative to the deck's folder, and check the file exists."""
        deck_dir = Path((info.context or {}).get("deck_dir", "."))
        path = (deck_dir / file.expanduser()).resolve()
        if not path.is_file():
            raise value_error(f"mesh file not found: {path}")
        return path

    @model_validator(mode="after")
    def _size_or_file(self) -> "MeshSection":
        problems = []
        if self.kind == "file" and self.file is None:
            problems.append(("file", 'required when kind = "file"'))
        if self.kind != "file" and self.size is None:
            problems.append(("size", f'required for a generated mesh (kind = "{self.kind}")'))
        if self.kind != "file" and self.file is not None:
            problems.append(("file", f'only read when kind = "file" (kind is "{self.kind}")'))
        raise_problems(problems)
        return self


class ViscoplasticSection(BaseModel):
    """Perzyna viscoplasticity with a Mohr-Coulomb yield function F (eqs 2-6, 15-21)."""

    model_config = SECTION_CONFIG

    fluidity: Quantity("1/s", gt=0) = Field(description="Fluidity parameter gamma of the flow rule (eq 2).")
    flow_function: Literal["power", "exponential"] = Field(
        description='Flow function Phi (eq 4): "power" (F/F0)^N or "exponential" exp(M F/F0) - 1, '
        "with F0 = c cos(phi) (the peak values)."
    )
    exponent: float = Field(1.0, gt=0, description="N of the power law or M of the exponential law (eq 4).")
    omega: float = Field(
        0.0, ge=0, le=1,
        description="Time-integration parameter Omega (eq 15): 0 explicit, 0.5 Crank-Nicolson, 1 implicit "
        "(eqs 17-19). Below 0.5 the limit of eq 21 joins the automatic time step.",
    )
    tension_cutoff: Optional[Quantity("Pa", gt=0)] = Field(
        None,
        description="Tension cut-off sigma_T of the yield surface (Rankine, sigma_max - sigma_T), scheme "
        '"viscoplastic" only; omit for none. Softened by material.softening.tensile_strength_factor.',
    )


class SofteningSection(BaseModel):
    """Strength parameters falling with the effective viscoplastic strain
    eps_eff = integral of sqrt(2/3 d(eps_vp):d(eps_vp)): piecewise linear between the points,
    constant beyond the last (the residual values). Each list has one value per strain point; the
    first point is strain 0 with the peak values."""

    model_config = SECTION_CONFIG

    strain: list[float] = Field(
        min_length=2, json_schema_extra={"minItems": 2},
        description="Effective viscoplastic strains of the points, starting at 0 and strictly increasing.",
    )
    cohesion: Optional[list[Quantity("Pa", ge=0)]] = Field(
        None, description="Cohesion c at each point [Pa, or strings with units]; the first equals "
        "material.cohesion. Omit: c stays."
    )
    friction_angle: Optional[list[Quantity("rad", ge=0, lt=math.pi / 2)]] = Field(
        None, description="Friction angle phi at each point [rad, or strings with units, e.g. \"25 deg\"]; "
        "the first equals material.friction_angle. Omit: phi stays."
    )
    tensile_strength_factor: Optional[list[Annotated[float, Field(ge=0, le=1)]]] = Field(
        None,
        description="Factor on the tensile strength at each point, starting at 1: the post-peak tensile "
        "strength is factor x sigma_T(A) for fragmentation (scheme brittle-viscoplastic, paper 3.1) and "
        "factor x the tension cut-off. Omit: no tensile softening.",
    )

    @model_validator(mode="after")
    def _check_points(self) -> "SofteningSection":
        problems = []
        if self.strain[0] != 0.0:
            problems.append(("strain", f"must start at 0 (the peak values), not {self.strain[0]:g}"))
        if any(later <= earlier for earlier, later in zip(self.strain, self.strain[1:])):
            problems.append(("strain", "must be strictly increasing"))
        for key in ("cohesion", "friction_angle", "tensile_strength_factor"):
            values = getattr(self, key)
            if values is not None and len(values) != len(self.strain):
                problems.append((key, f"has {len(values)} values for {len(self.strain)} strain points; "
                                 "give one per point"))
        factor = self.tensile_strength_factor
        if factor is not None and factor[0] != 1.0:
            problems.append(("tensile_strength_factor", f"must start at 1 (the peak strength), not {factor[0]:g}"))
        raise_problems(problems)
        return self


class MaterialSection(BaseModel):
    """Isotropic elastic solid (eq 1), with the Mohr-Coulomb parameters of the fracture and
    viscoplastic schemes."""

    model_config = SECTION_CONFIG

    density: Quantity("kg/m^3", gt=0) = Field(description="Mass density rho.")
    youngs_modulus: Quantity("Pa", gt=0) = Field(description="Young's modulus E (eq 1).")
    poissons_ratio: float = Field(gt=-1, lt=0.5, description="Poisson's ratio nu (eq 1), -1 < nu < 0.5.")
    cohesion: Optional[Quantity("Pa", ge=0)] = Field(
        None, description="Mohr-Coulomb cohesion c (eqs 5, 7, 8)."
    )
    friction_angle: Optional[Quantity("rad", ge=0, lt=math.pi / 2)] = Field(
        None, description="Mohr-Coulomb friction angle phi (eqs 5, 7, 8), in [0, 90 deg)."
    )
    viscoplastic: Optional[ViscoplasticSection] = Field(None, description="Viscoplastic flow parameters.")
    softening: Optional[SofteningSection] = Field(
        None, description="Softening of c, phi and the tensile strength with viscoplastic strain."
    )


class FractureSection(BaseModel):
    """Fragmentation scheme (section 3.1) and size-dependent strengths (sections 4.1, 7)."""

    model_config = SECTION_CONFIG

    scheme: Literal["brittle", "brittle-viscoplastic", "elastic", "viscoplastic"] = Field(
        "elastic",
        description='"elastic" (no fragmentation); "brittle" (fragmentation in tension, eq 10, and in '
        'compression, eq 7, for all stress states; paper Fig. 3); "viscoplastic" (Perzyna flow, no '
        'fragmentation); "brittle-viscoplastic" (fragmentation where an in-plane principal stress is '
        'tensile, viscoplastic flow where both are compressive; paper 3.1 and Fig. 4).',
    )
    tensile_strength: Optional[SizeLaw] = Field(
        None, description="Tensile strength sigma_T(A) of criterion eq 10."
    )
    compressive_strength: Optional[SizeLaw] = Field(
        None,
        description="Compressive strength sigma_c(A) of criterion eq 7 (from c and phi by eq 8 if omitted).",
    )
    max_crack_speed: CrackSpeed = Field(
        "auto",
        description='Fastest a crack may run [m/s]: an element that cracked, and its neighbours, may not '
        'crack again until a crack running at this speed would have crossed it (longest edge / speed), '
        'so the stress can redistribute. "auto" is the Rayleigh wave speed, the limit of a running '
        'crack (Freund 1990).',
    )
    heterogeneity: Optional[HeterogeneitySection] = Field(
        None, description="Per-element Weibull factors on sigma_T and sigma_c. Omit: uniform strengths."
    )
    cohesive: Optional[CohesiveSection] = Field(
        None, description="Cohesive cracks with a fracture energy. Omit: the paper's scheme."
    )

    @model_validator(mode="after")
    def _heterogeneity_needs_fracture(self) -> "FractureSection":
        if self.heterogeneity is not None and self.scheme not in ("brittle", "brittle-viscoplastic"):
            raise_problems([("heterogeneity", f'varies the fracture strengths, which scheme "{self.scheme}" does '
                             'not use; set fracture.scheme = "brittle" or "brittle-viscoplastic", or remove '
                             '[fracture.heterogeneity]')])
        if self.cohesive is not None and self.scheme not in ("brittle", "brittle-viscoplastic"):
            raise_problems([("cohesive", f'binds the faces of cracks, which scheme "{self.scheme}" does not make; '
                             'set fracture.scheme = "brittle" or "brittle-viscoplastic", or remove '
                             '[fracture.cohesive]')])
        return self


class InterfaceSection(BaseModel):
    """Contact law between fragments and with the indenter (eqs 12-14)."""

    model_config = SECTION_CONFIG

    normal_stiffness: Quantity("Pa/m", gt=0) = Field(
        1e10, description="Normal stiffness k_n: sigma_n = k_n * overlap."
    )
    shear_stiffness: Quantity("Pa/m", ge=0) = Field(
        1e10, description="Shear stiffness k_s of the incremental shear traction."
    )
    friction: float = Field(
        0.577, ge=0, description="Coulomb coefficient mu_f in |tau| <= c_f + mu_f sigma_n."
    )
    adhesion: Quantity("Pa", ge=0) = Field(0.0, description="Adhesion c_f in |tau| <= c_f + mu_f sigma_n.")


class IndenterSection(BaseModel):
    """Rigid indenter pushed down at constant velocity: a rectangle on the top of a layer, or,
    on a disc, the upper jaw of the Brazilian test, bonded to the arc of the disc under it or
    pressing on it through a cushion."""

    model_config = SECTION_CONFIG

    width: Quantity("m", gt=0) = Field(
        description="Indenter width; smaller than geometry.length. On a disc, the chord of the loaded arc "
        "(the boundary nodes with |x - D/2| <= width/2), smaller than geometry.diameter: the arc's "
        "half-angle is asin(width / D)."
    )
    height: Quantity("m", gt=0) = Field(
        0.5, description="Height of the indenter polygon (drawing and contact)."
    )
    position: Optional[Quantity("m")] = Field(
        None, description="x of the indenter centre; default mid-span. Not for a disc (its jaws load the "
        "vertical diameter)."
    )
    velocity: Quantity("m/s", gt=0) = Field(description="Downward speed.")
    contact: Literal["frictional", "bonded", "cushioned"] = Field(
        "frictional",
        description='"frictional" (the interface law) or "bonded" (touching nodes tied to the indenter). '
        'A disc needs "bonded" (the nodes of the loaded arc move with the jaw, a rigid punch whose pressure is '
        'singular at the arc ends) or "cushioned" (disc only: the jaw presses on the arc through a cushion, as '
        'in the ISRM test: each arc node is held by a compression-only spring along the disc\'s radius, '
        'frictionless along the arc, of stiffness cushion_stiffness x (1 - (s/a)^2) per unit chord length, '
        's = x - D/2, a = width/2, so the pressure tapers to zero at the arc ends).',
    )
    cushion_stiffness: Optional[CushionStiffness] = Field(
        None,
        description='Stiffness per unit area k_c of the cushions [Pa/m] (the pressure per unit squeeze at the '
        'middle of the arc), required when contact or boundary.base is "cushioned"; it serves both jaws (the '
        'same cushion material top and bottom, as in the test). Softer than the disc under the jaw, e.g. a '
        'quarter of E / ((1 - nu^2) width); a cushion of modulus E_c and thickness t has k_c = E_c / t.',
    )
    stop_displacement: Optional[Quantity("m", gt=0)] = Field(
        None, description="Travel after which the indenter holds still; default: it never stops."
    )


class DampingSection(BaseModel):
    """Rayleigh damping C = alpha M + beta K (eqs 22-26)."""

    model_config = SECTION_CONFIG

    mass_proportional: Quantity("1/s", ge=0) = Field(
        0.0, description="alpha, the mass-proportional coefficient."
    )
    stiffness_proportional: Quantity("s", ge=0) = Field(
        0.0, description="beta, the stiffness-proportional coefficient."
    )


class SolverSection(BaseModel):
    """Explicit central-difference time integration (eqs 22-27)."""

    model_config = SECTION_CONFIG

    end_time: Quantity("s", gt=0) = Field(description="Simulated time at which the run ends.")
    time_step: TimeStep = Field(
        "auto",
        description='"auto" (the stable step of eqs 26, 27 and the contact limit, times safety) '
        "or a fixed time step.",
    )
    safety: float = Field(0.8, gt=0, le=1, description="Factor in (0, 1] applied to the automatic time step.")
    eta: float = Field(1.0, gt=0, description="Coefficient eta of eq 27: dt <= eta L / c_p.")
    gravity: Quantity("m/s^2", ge=0) = Field(0.0, description="Gravitational acceleration, acting in -y.")
    gravity_tilt: Quantity("rad", gt=-math.pi / 2, lt=math.pi / 2) = Field(
        0.0,
        description="Rotation of the gravity vector from -y towards +x: g = g (sin tilt, -cos tilt). "
        "A horizontal mesh with tilted gravity models a slope inclined by the tilt angle.",
    )
    energy_tolerance: float = Field(
        0.05, gt=0, description="Relative energy-balance error above which the run stops."
    )


MAX_FRAMES = 100_000
"""At most this many frames (each is a file of the run directory)."""
MAX_HISTORY_POINTS = 1_000_000
"""At most this many rows of history.csv."""


class OutputSection(BaseModel):
    """What the run writes."""

    model_config = SECTION_CONFIG

    # upper bounds: the frame and history tables are built from these counts, so they are
    # bounded before anything is allocated (fragdem.deck.errors.LIMIT_HINTS says why)
    frames: int = Field(20, ge=1, le=MAX_FRAMES,
                        description="Frames written after the initial one, evenly spaced in time.")
    history_points: int = Field(1000, ge=10, le=MAX_HISTORY_POINTS,
                                description="Rows of history.csv, evenly spaced in time.")
    checkpoint_frames: int = Field(
        5, ge=0, le=MAX_FRAMES,
        description="Write checkpoint.npz every this many frames (0: only when Ctrl-C or SIGTERM asks the run "
                    "to stop); 'fragdem run --resume RUN' continues from the last one, bit for bit.")
