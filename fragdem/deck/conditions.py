"""The [boundary] section: the shorthand supports (``base``, ``sides``) and the list of
conditions on mesh groups, ``[[boundary.condition]]``.

A condition names a group (a mesh group such as "top", or a box) and says, per direction,
what holds there: each of ``x``, ``y``, ``normal`` and ``tangential`` (the outward normal and
the tangent counter-clockwise around the body, in the reference configuration) may be
"fixed", "free", a prescribed ``velocity`` or a ``traction``, and ``normal`` a ``pressure``
(positive pushing in), which may be a follower load (``follower = true``: along the current
normal, on the current length). A constraint along the normal or the tangent is a rotated
(skew) constraint at each node, along the node's normal (fragdem.conditions_normals). Each
load or velocity has a time history.
``initial_traction`` applies the traction of the initial stress ([initial.stress]) with a
history (to hold the in-situ stress on a cut boundary, or to release it). ``absorbing = true`` puts Lysmer-Kuhlemeyer dashpots on the group's edges. Which groups exist
and whether two conditions fight over a degree of freedom depend on the mesh, so they are
checked when the model is built (fragdem.conditions).
"""

from typing import Annotated, Any, Literal, Optional, Union

from pydantic import BaseModel, BeforeValidator, Field, field_validator, model_serializer, model_validator
from pydantic_core import PydanticCustomError

from fragdem.deck.base import SECTION_CONFIG, raise_problems, value_error
from fragdem.deck.units import Quantity, parse_quantity

MAX_TABLE_POINTS = 10_000
"""A time history holds at most this many points (the step scans them)."""


def _constant_is_none(value: Any) -> Any:
    if value == "constant":
        return None
    if isinstance(value, str):
        raise value_error('must be "constant" or a table: { ramp = "1 ms" } or { table = [[0, 0], ["1 ms", 1]] }')
    return value


class History(BaseModel):
    """How a load or velocity varies in time: value(t) = value x factor(t). Omit it (or write
    "constant") for factor 1 at all times."""

    model_config = SECTION_CONFIG

    ramp: Optional[Quantity("s", gt=0)] = Field(
        None, description="Linear ramp: the factor rises from 0 at t = 0 to 1 at t = ramp, then stays 1.")
    table: Optional[list[tuple[float, float]]] = Field(
        None, min_length=2, max_length=MAX_TABLE_POINTS, json_schema_extra={"minItems": 2},
        description="Pairs [time, factor], times (s, or strings with units) >= 0 and strictly increasing; "
        "the factor is linear between them, the first factor before the first time and the last after the "
        "last.")

    @field_validator("table", mode="before", json_schema_input_type=list[tuple[Union[float, str], float]])
    @classmethod
    def _times_to_si(cls, points: Any) -> Any:
        if not isinstance(points, list):
            return points
        converted = []
        for index, point in enumerate(points):
            if not isinstance(point, (list, tuple)) or len(point) != 2:
                raise value_error(f"point {index + 1} must be a pair [time, factor]")
            try:
                time = parse_quantity(point[0], "s")
            except PydanticCustomError as error:
                raise value_error(f"point {index + 1}: {error.message()}") from None
            factor = point[1]
            if isinstance(factor, bool) or not isinstance(factor, (int, float)):
                raise value_error(f"point {index + 1}: the factor must be a number")
            converted.append((time, float(factor)))
        return converted

    @model_validator(mode="after")
    def _one_kind(self) -> "History":
        problems = []
        if (self.ramp is None) == (self.table is None):
            problems.append(("ramp", 'give exactly one of ramp (e.g. "1 ms") and table (e.g. [[0, 0], ["1 ms", 1]]), '
                             'or write history = "constant"'))
        if self.table is not None:
            times = [t for t, _ in self.table]
            if times[0] < 0:
                problems.append(("table", "times must be >= 0"))
            if any(later <= earlier for earlier, later in zip(times, times[1:])):
                problems.append(("table", "times must be strictly increasing"))
        raise_problems(problems)
        return self

    def points(self) -> tuple[tuple[float, float], ...]:
        """The history as (time, factor) points (a ramp: (0, 0), (ramp, 1))."""
        if self.ramp is not None:
            return ((0.0, 0.0), (self.ramp, 1.0))
        return tuple(self.table)


HistoryField = Annotated[
    Optional[History],
    BeforeValidator(_constant_is_none, json_schema_input_type=Union[Literal["constant"], History]),
]



def _constant_or_table(value: Any) -> Any:
    if isinstance(value, str) and value != "constant":
        raise value_error('must be "constant" or a table: { table = [[0, 1], ["5 ms", 0]] } or { ramp = "1 ms" }')
    return value


InitialTractionField = Annotated[
    Optional[Union[Literal["constant"], History]],
    BeforeValidator(_constant_or_table, json_schema_input_type=Union[Literal["constant"], History]),
]
"""An initial traction's history: "constant" (given, factor 1) or a History; None when not given."""

DIRECTION_WORDS = ("fixed", "free")


def _word_to_table(value: Any) -> Any:
    if isinstance(value, str) and value in DIRECTION_WORDS:
        return {value: True}
    if not isinstance(value, dict):
        raise value_error('must be "fixed", "free" or a table such as { velocity = "-0.1 m/s" }, '
                          '{ traction = "1 MPa" } or { pressure = "1 MPa" }')
    return value


class Prescription(BaseModel):
    """What one direction of a condition prescribes: "fixed" (zero velocity), "free" (nothing),
    or one of velocity, traction and pressure, with a history; a pressure may follow the
    deformed boundary."""

    model_config = SECTION_CONFIG

    fixed: bool = Field(False, description='Zero velocity (written "fixed").')
    free: bool = Field(False, description='Nothing prescribed (written "free"), the default of every direction.')
    velocity: Optional[Quantity("m/s")] = Field(
        None, description="Prescribed velocity of every node of the group in this direction; along normal or "
        "tangential it is the component along the node's normal (the length-weighted mean of its group edges' "
        "outward normals, reference configuration) or the tangent counter-clockwise from it, positive outwards.")
    traction: Optional[Quantity("Pa")] = Field(
        None, description="Traction (force per unit boundary length and thickness) on the group's edges in this "
        "direction; a normal traction is positive pulling outwards.")
    pressure: Optional[Quantity("Pa")] = Field(
        None, description="Pressure on the group's edges, positive pushing into the body (normal only): "
        "the traction -pressure n.")
    follower: bool = Field(
        False, description="With a pressure only: a follower load, along the current (deformed) normal of each "
        "edge and on its current length (each end node takes pressure x the edge vector turned clockwise / 2); "
        "false (default): a dead load on the reference normal and length.")
    history: HistoryField = Field(None, description='Time history of the value; default "constant".')

    @field_validator("follower", mode="before")
    @classmethod
    def _follower_is_a_flag(cls, value: Any) -> Any:
        if not isinstance(value, bool):
            raise value_error("must be true (along the current normal) or false (the reference normal, the "
                              "default), without quotes")
        return value

    @model_validator(mode="after")
    def _exactly_one(self) -> "Prescription":
        given = [key for key in ("fixed", "free", "velocity", "traction", "pressure")
                 if getattr(self, key) not in (None, False)]
        problems = []
        if len(given) != 1:
            problems.append(("velocity", "give exactly one of velocity, traction and pressure (or write \"fixed\" "
                             f"or \"free\"), not {' and '.join(given) if given else 'none'}"))
        elif given[0] in ("fixed", "free") and self.history is not None:
            problems.append(("history", f'"{given[0]}" has no history: remove it'))
        if self.follower and self.pressure is None:
            problems.append(("follower", "true only with a pressure (a follower pressure acts on the current normal): "
                             "write { pressure = \"1 MPa\", follower = true }, or remove follower"))
        raise_problems(problems)
        return self

    @property
    def kind(self) -> str:
        """fixed, free, velocity, traction or pressure."""
        return next(key for key in ("fixed", "free", "velocity", "traction", "pressure")
                    if getattr(self, key) not in (None, False))

    @property
    def value(self) -> float:
        """The velocity [m/s], traction or pressure [Pa] (0 for fixed and free)."""
        return 0.0 if self.kind in DIRECTION_WORDS else float(getattr(self, self.kind))

    @model_serializer(mode="wrap")
    def _as_written(self, handler):
        # "fixed" and "free" go back out as the words they were written as, the others without
        # the two word flags (false)
        if self.kind in DIRECTION_WORDS:
            return self.kind
        return {key: value for key, value in handler(self).items()
                if key not in DIRECTION_WORDS and (key != "follower" or value)}


PrescriptionField = Annotated[
    Optional[Prescription],
    BeforeValidator(_word_to_table, json_schema_input_type=Union[Literal["fixed", "free"], Prescription]),
]


def _name_to_table(value: Any) -> Any:
    if isinstance(value, str) and value:
        return {"name": value}
    if not isinstance(value, dict):
        raise value_error('must be a group name, e.g. "top", or a box: { box = [x0, x1, y0, y1] }')
    return value


class Group(BaseModel):
    """The nodes a condition acts on: a mesh group by name (a string), or the outer-boundary
    nodes inside a box."""

    model_config = SECTION_CONFIG

    name: Optional[str] = Field(None, min_length=1, description="A mesh group (written as a plain string).")
    box: Optional[list[Quantity("m")]] = Field(
        None, min_length=4, max_length=4, json_schema_extra={"minItems": 4, "maxItems": 4},
        description="[x0, x1, y0, y1]: the nodes of the outer boundary with x0 <= x <= x1 and y0 <= y <= y1 "
        "(to 1e-9 of the mesh's bounding-box diagonal).")

    @model_validator(mode="after")
    def _one_kind(self) -> "Group":
        problems = []
        if (self.name is None) == (self.box is None):
            problems.append(("box", 'give a group name (group = "top") or a box (group = { box = [x0, x1, y0, y1] })'))
        elif self.box is not None and (self.box[0] > self.box[1] or self.box[2] > self.box[3]):
            problems.append(("box", "must be [x0, x1, y0, y1] with x0 <= x1 and y0 <= y1"))
        raise_problems(problems)
        return self

    def describe(self) -> str:
        if self.name is not None:
            return f'"{self.name}"'
        return "box [" + ", ".join(f"{value:g}" for value in self.box) + "] m"

    @model_serializer(mode="wrap")
    def _as_written(self, handler):
        return self.name if self.name is not None else handler(self)


class Condition(BaseModel):
    """One condition on one group: per direction, what is prescribed, and optionally absorbing
    dashpots. Directions not given are free."""

    model_config = SECTION_CONFIG

    group: Annotated[Group, BeforeValidator(_name_to_table, json_schema_input_type=Union[str, Group])] = Field(
        description='The group: a mesh group by name ("base", "top", "left", "right" of a layer, block or '
        'plate, "hole" of a plate, "boundary" of a disc, the physical lines of a Gmsh file) or { box = [x0, x1, y0, y1] }.')
    x: PrescriptionField = Field(
        None, description='x direction: "fixed", "free", { velocity }, { traction }; omitted: free.')
    y: PrescriptionField = Field(
        None, description='y direction: "fixed", "free", { velocity }, { traction }; omitted: free.')
    normal: PrescriptionField = Field(
        None, description='Outward normal (reference configuration): "fixed" (a roller: each node\'s velocity '
        'along its normal held at zero, sliding free), { velocity } (along the node normal, positive outwards), '
        '{ traction } or { pressure } (on each edge\'s normal; follower = true for the current one); omitted: free.')
    tangential: PrescriptionField = Field(
        None, description='Tangent, counter-clockwise around the body (the body on its left), in the reference '
        'configuration: "fixed", { velocity } (each node\'s component along the tangent of its normal), '
        '{ traction } (on each edge); omitted: free.')
    initial_traction: InitialTractionField = Field(
        None, description='The traction sigma0 n of the initial stress (initial.stress) on the group\'s edges, '
        'sigma0 at each end node (a linear traction along an edge, whose consistent nodal loads hold a linear '
        'stress field in equilibrium to round-off), n the outward normal in the reference configuration, times a '
        'history: "constant" holds the in-situ stress there; { table = [[0, 1], ["5 ms", 0]] } releases it (an '
        'excavation). Adds to the other loads; on a constrained dof it goes into the reaction.')
    absorbing: bool = Field(
        False, description="Viscous dashpots of Lysmer & Kuhlemeyer on the group's edges: normal rho c_p v_n, "
        "tangential rho c_s v_t per unit length (c_p, c_s the plane-strain wave speeds of the material), each "
        "node taking half of each of its edges; they act on free degrees of freedom and their dissipation is "
        "absorbed_energy in history.csv.")

    @model_validator(mode="after")
    def _directions(self) -> "Condition":
        problems = []
        for key in ("x", "y", "normal", "tangential"):
            spec = getattr(self, key)
            if spec is None:
                continue
            if key != "normal" and spec.kind == "pressure":
                problems.append((key, "a pressure acts along the normal: write normal = { pressure = ... }, or a "
                                 "traction here"))
            if self.absorbing and spec.kind in ("fixed", "velocity"):
                problems.append(("absorbing", f"dashpots act on free degrees of freedom, and {key} is "
                                 f"{'fixed' if spec.kind == 'fixed' else 'a prescribed velocity'} here: remove one"))
        if (not self.absorbing and self.initial_traction is None
                and all(getattr(self, key) is None for key in ("x", "y", "normal", "tangential"))):
            problems.append(("x", "the condition prescribes nothing: give x, y, normal, tangential, "
                             "initial_traction or absorbing = true"))
        raise_problems(problems)
        return self

    def initial_traction_history(self) -> Optional[History]:
        """The history of the initial traction (None: constant); read when it is given."""
        return None if self.initial_traction == "constant" else self.initial_traction

    def directions(self) -> list[tuple[str, Prescription]]:
        """(direction, prescription) of the directions given, in the order x, y, normal, tangential."""
        return [(key, getattr(self, key)) for key in ("x", "y", "normal", "tangential")
                if getattr(self, key) is not None]


class BoundarySection(BaseModel):
    """Supports of the body, and conditions on its groups."""

    model_config = SECTION_CONFIG

    base: Literal["bonded", "roller", "free", "cushioned"] = Field(
        "bonded",
        description='Base y = 0 of a layer or block: "bonded" (fixed), "roller" (v_y = 0) or "free" (a layer '
        'defaults to "bonded", a block or plate to "free"). On a disc, the '
        'lower jaw: the arc mirroring the indenter\'s at the bottom (|x - D/2| <= indenter.width/2) is '
        '"bonded" (fixed), on a "roller" (v_y = 0) or "cushioned" (disc only: a fixed jaw pressing through a '
        'cushion of indenter.cushion_stiffness, see indenter.contact); "free" (no lower jaw) only without an '
        'indenter. Shorthand for conditions on the group "base".',
    )
    sides: Literal["free", "roller", "fixed"] = Field(
        "roller",
        description='Sides x = 0 and x = length of a layer or block: "free", "roller" (v_x = 0) or "fixed" (a '
        'layer defaults to "roller", a block or plate to "free"). A disc has no sides: omit the key. Shorthand for '
        'conditions on the groups "left" and "right".',
    )
    condition: list[Condition] = Field(
        default_factory=list, max_length=1000,
        description="Conditions on groups ([[boundary.condition]] tables), applied with the shorthand supports "
        "above; a degree of freedom may take one constraint (two agreeing ones are one), while loads and "
        "dashpots add up.")


BLOCK_SUPPORT_DEFAULTS = {"base": "free", "sides": "free"}
"""A block (a lab specimen) or a plate is held only by what the deck says: its shorthand
supports default to free."""


def block_support_defaults(data: Any) -> Any:
    """Deck data with a block's or a plate's unset shorthand supports set to free
    (BLOCK_SUPPORT_DEFAULTS), so that the resolved deck states them."""
    if not isinstance(data, dict) or not isinstance(data.get("geometry"), dict):
        return data
    if data["geometry"].get("kind") not in ("block", "plate"):
        return data
    boundary = data.get("boundary", {})
    if not isinstance(boundary, dict):
        return data
    return {**data, "boundary": {**BLOCK_SUPPORT_DEFAULTS, **boundary}}
