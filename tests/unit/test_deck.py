"""Unit tests of fragdem.deck: quantities, defaults, size laws, cross-key checks, overrides,
the resolved deck and the JSON Schema."""

import math
import subprocess
import sys
import textwrap

import pydantic
import pytest
import tomli_w
from pydantic import TypeAdapter
from pydantic_core import PydanticCustomError

import fragdem
from fragdem.deck import Deck, DeckError, deck_json_schema, load_deck, resolved_deck_dict, unused_keys
from fragdem.deck.size_laws import SizeLaw
from fragdem.deck.units import Quantity, parse_quantity
from tests.conftest import DISC_DECK

# Only the required keys: everything else takes its default.
MINIMAL_DECK = """\
[geometry]
length = "12 m"
thickness = "2 m"
[mesh]
size = "0.25 m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "3500 MPa"
poissons_ratio = 0.35
[solver]
end_time = "0.12 s"
"""


def write(tmp_path, text, name="deck.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def load_text(tmp_path, text, overrides=()):
    return load_deck(write(tmp_path, text), overrides)


def deck_errors(tmp_path, text, overrides=()) -> list[str]:
    with pytest.raises(DeckError) as caught:
        load_text(tmp_path, text, overrides)
    return caught.value.errors


# --- quantities ------------------------------------------------------------------------

@pytest.mark.parametrize(
    ("value", "unit", "si"),
    [
        (3.5e9, "Pa", 3.5e9),
        (7, "Pa", 7.0),
        ("3500 MPa", "Pa", 3.5e9),
        ("3.5 GPa", "Pa", 3.5e9),
        ("3.5e9", "Pa", 3.5e9),
        ("0.3125 MPa*m^2", "Pa*m^2", 312500.0),
        ("1e10 Pa/m", "Pa/m", 1e10),
        ("10 GPa/m", "Pa/m", 1e10),
        ("1e-3 1/s", "1/s", 1e-3),
        ("2000 kg/m^3", "kg/m^3", 2000.0),
        ("2 g/cm^3", "kg/m^3", 2000.0),
        ("250 mm", "m", 0.25),
        ("0.625 m^2", "m^2", 0.625),
        ("0.1 m/s", "m/s", 0.1),
        ("9.81 m/s^2", "m/s^2", 9.81),
        ("120 ms", "s", 0.12),
        ("30 deg", "rad", math.radians(30)),
        ("0.5 rad", "rad", 0.5),
        (0.5, "rad", 0.5),
    ],
)
def test_quantities_convert_to_si(value, unit, si):
    assert parse_quantity(value, unit) == pytest.approx(si, rel=1e-12)


@pytest.mark.parametrize(("value", "fragments"), [
    ("3 m", ['"3 m" is in m', "a stress in Pa is expected"]),
    ("3 MPa MPa", ["is in MPa ** 2", "a stress in Pa"]),
    ("3500 mpa", ['cannot read "3500 mpa"', "'mpa' is not defined"]),
    ("", ['cannot read ""']),
    ("3,5 GPa", ["decimal point, not a comma"]),
    (True, ["expected a stress"]),
    (False, ["expected a stress"]),
    ([3], ["expected a stress"]),
    (float("inf"), ["finite"]),
    ("nan Pa", ["finite"]),
])
def test_bad_quantities_name_the_expected_unit(value, fragments):
    with pytest.raises(PydanticCustomError) as caught:
        parse_quantity(value, "Pa")
    for fragment in fragments:
        assert fragment in caught.value.message()


def test_quantity_type_checks_bounds_on_the_si_value_and_documents_them():
    adapter = TypeAdapter(Quantity("Pa", gt=0))
    assert adapter.validate_python("1 kPa") == 1000.0
    with pytest.raises(pydantic.ValidationError, match="greater than 0"):
        adapter.validate_python("-1 kPa")
    schema = adapter.json_schema()
    number, string = schema["anyOf"]
    assert number["type"] == "number" and number["exclusiveMinimum"] == 0
    assert string["type"] == "string" and "3500 MPa" in string["description"]
    assert schema["x-unit"] == "Pa"


def test_importing_the_deck_package_stays_light():
    heavy = "{'numba', 'meshio', 'pyvista', 'pint'}"
    code = f"import sys, fragdem.deck; print(sorted({heavy} & set(sys.modules)))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"


# --- defaults and the contract ----------------------------------------------------------

def test_defaults_follow_the_contract(tmp_path):
    deck = load_text(tmp_path, MINIMAL_DECK)
    assert (deck.meta.title, deck.meta.seed, deck.meta.fragdem_version) == ("", 0, fragdem.__version__)
    assert deck.geometry.kind == "layer"
    assert (deck.mesh.kind, deck.mesh.file) == ("crossed", None)
    assert deck.mesh.min_angle == pytest.approx(math.radians(30))
    assert (deck.material.cohesion, deck.material.friction_angle, deck.material.viscoplastic) == (None,) * 3
    assert deck.fracture.scheme == "elastic"
    assert deck.fracture.tensile_strength is None and deck.fracture.compressive_strength is None
    assert deck.interface.model_dump() == {
        "normal_stiffness": 1e10, "shear_stiffness": 1e10, "friction": 0.577, "adhesion": 0.0}
    assert deck.indenter is None
    assert (deck.boundary.base, deck.boundary.sides) == ("bonded", "roller")
    assert deck.damping.model_dump() == {"mass_proportional": 0.0, "stiffness_proportional": 0.0}
    assert deck.solver.model_dump() == {
        "end_time": 0.12, "time_step": "auto", "safety": 0.8, "eta": 1.0, "gravity": 0.0, "gravity_tilt": 0.0,
        "energy_tolerance": 0.05}
    assert (deck.output.frames, deck.output.history_points) == (20, 1000)


def test_quantities_are_si_floats(tmp_path):
    deck = load_text(tmp_path, MINIMAL_DECK + '[indenter]\nwidth = "240 cm"\nvelocity = "100 mm/s"\n')
    assert deck.material.youngs_modulus == 3.5e9 and type(deck.material.youngs_modulus) is float
    assert (deck.geometry.length, deck.indenter.width, deck.indenter.velocity) == (12.0, 2.4, 0.1)
    assert (deck.indenter.height, deck.indenter.position) == (0.5, None)
    assert (deck.indenter.contact, deck.indenter.stop_displacement) == ("frictional", None)


def test_deck_is_frozen(tmp_path):
    deck = load_text(tmp_path, MINIMAL_DECK)
    with pytest.raises(pydantic.ValidationError):
        deck.material.density = 1.0


def test_schema_comment_and_byte_order_mark_are_accepted(tmp_path):
    path = tmp_path / "deck.toml"
    path.write_bytes(("\ufeff#:schema ../schemas/deck.schema.json\n" + MINIMAL_DECK).encode("utf-8"))
    assert load_deck(path).mesh.size == 0.25


@pytest.mark.parametrize("scheme", ["brittle-viscoplastic", "viscoplastic"])
def test_viscoplastic_schemes_need_their_parameters(tmp_path, scheme):
    errors = deck_errors(tmp_path, MINIMAL_DECK + f'[fracture]\nscheme = "{scheme}"\n')
    assert any(e.startswith("material.viscoplastic: required") for e in errors)
    assert any(e.startswith("material.cohesion: a positive cohesion is required") for e in errors)
    assert any(e.startswith("material.friction_angle: required") for e in errors)


VISCOPLASTIC_DECK = MINIMAL_DECK.replace("[solver]", textwrap.dedent("""\
    cohesion = "1.5 MPa"
    friction_angle = "30 deg"
    [material.viscoplastic]
    fluidity = "1e-3 1/s"
    flow_function = "power"
    [fracture]
    scheme = "viscoplastic"
    [solver]"""))


def test_softening_tables_are_checked(tmp_path):
    """Softening points start at strain 0 with the peak values, one value per point."""
    deck = load_text(tmp_path, VISCOPLASTIC_DECK.replace("[fracture]", textwrap.dedent("""\
        [material.softening]
        strain = [0, 0.01, 0.05]
        cohesion = ["1.5 MPa", "1 MPa", "0.2 MPa"]
        tensile_strength_factor = [1, 0.5, 0.1]
        [fracture]""")))
    assert deck.material.softening.cohesion == [1.5e6, 1e6, 0.2e6]
    errors = deck_errors(tmp_path, VISCOPLASTIC_DECK.replace("[fracture]", textwrap.dedent("""\
        [material.softening]
        strain = [0.001, 0.01]
        cohesion = ["1 MPa", "0.5 MPa"]
        friction_angle = ["30 deg", "20 deg", "10 deg"]
        tensile_strength_factor = [0.9, 0.5]
        [fracture]""")))
    assert any(e.startswith("material.softening.strain") and "must start at 0" in e for e in errors)
    assert any(e.startswith("material.softening.friction_angle") and "3 values for 2 strain points" in e
               for e in errors)
    assert any(e.startswith("material.softening.tensile_strength_factor") and "must start at 1" in e
               for e in errors)
    errors = deck_errors(tmp_path, VISCOPLASTIC_DECK.replace("[fracture]", textwrap.dedent("""\
        [material.softening]
        strain = [0, 0.01]
        cohesion = ["1 MPa", "0.5 MPa"]
        [fracture]""")))
    assert errors == ['material.softening.cohesion = ["1 MPa", "0.5 MPa"]: must start at the peak '
                      'material.cohesion (1.5e+06 Pa), not 1e+06']


def test_brittle_scheme_needs_its_strengths(tmp_path):
    errors = deck_errors(tmp_path, MINIMAL_DECK + '[fracture]\nscheme = "brittle"\n')
    assert any(e.startswith("fracture.tensile_strength") and "required" in e for e in errors)
    assert any(e.startswith("material.friction_angle") and "required" in e for e in errors)
    assert any(e.startswith("fracture.compressive_strength") and "eq 8" in e for e in errors)


def test_unused_keys_are_noted(tmp_path):
    deck = load_text(tmp_path, MINIMAL_DECK.replace("[solver]", textwrap.dedent("""\
        cohesion = "1.5 MPa"
        friction_angle = "30 deg"
        [material.viscoplastic]
        fluidity = "1e-3 1/s"
        flow_function = "power"
        [fracture]
        scheme = "elastic"
        tensile_strength = { law = "constant", value = "1 MPa" }
        [solver]""")))
    assert deck.material.viscoplastic.exponent == 1.0 and deck.material.viscoplastic.omega == 0.0
    assert unused_keys(deck) == [
        "fracture.tensile_strength is not used by scheme 'elastic'",
        "material.cohesion is not used by scheme 'elastic'",
        "material.friction_angle is not used by scheme 'elastic'",
        "material.viscoplastic is not used by scheme 'elastic'",
    ]
    assert unused_keys(load_text(tmp_path, MINIMAL_DECK)) == []


# --- size laws --------------------------------------------------------------------------

SIZE_LAW = TypeAdapter(SizeLaw)


@pytest.mark.parametrize(("law", "expected"), [
    ({"law": "constant", "value": "2 MPa"}, {"value": 2e6}),
    ({"law": "inverse-area", "coefficient": "0.3125 MPa*m^2", "area_limit": "0.625 m^2"},
     {"coefficient": 312500.0, "area_limit": 0.625}),
    ({"law": "power", "reference": "3 MPa", "reference_area": "1 m^2", "exponent": 0.5},
     {"reference": 3e6, "reference_area": 1.0, "exponent": 0.5, "floor": 0.0}),
    ({"law": "table", "variable": "area", "points": [["0.1 m^2", "3 MPa"], [1, 1e6]]},
     {"variable": "area", "points": [(0.1, 3e6), (1.0, 1e6)]}),
    ({"law": "table", "variable": "size", "points": [["10 cm", 3e6], ["1 m", "1 MPa"]]},
     {"variable": "size", "points": [(0.1, 3e6), (1.0, 1e6)]}),
])
def test_size_laws(law, expected):
    parsed = SIZE_LAW.validate_python(law).model_dump()
    assert parsed == {"law": law["law"], **expected}


@pytest.mark.parametrize(("law", "fragment"), [
    ({"law": "table", "variable": "area", "points": [[1, 2e6], [0.5, 1e6]]}, "strictly increasing"),
    ({"law": "table", "variable": "area", "points": [[1, 2e6]]}, "at least 2"),
    ({"law": "table", "variable": "size", "points": [[1, 2e6], [2, "1 m"]]}, "point 2"),
    ({"law": "table", "variable": "area", "points": [[0.1, 2e6], [1, 0]]}, "sigma must be > 0"),
    ({"law": "power", "reference": "3 MPa", "reference_area": "1 m^2", "exponent": -1},
     "greater than or equal"),
    ({"law": "inverse-area", "coefficient": "1 MPa", "area_limit": 1},
     "a stress times an area in Pa*m^2 is expected"),
])
def test_bad_size_laws(law, fragment):
    with pytest.raises(pydantic.ValidationError) as caught:
        SIZE_LAW.validate_python(law)
    assert fragment in str(caught.value)


def test_size_law_errors_point_at_the_key(tmp_path):
    text = MINIMAL_DECK + textwrap.dedent("""\
        [fracture]
        tensile_strength = { law = "inverse-area", coefficient = "1 MPa*m^2", area_limt = "1 m^2" }
        compressive_strength = { value = "3 MPa" }
        """)
    assert deck_errors(tmp_path, text) == [
        "fracture.tensile_strength.area_limit: required key is missing",
        "fracture.tensile_strength.area_limt = \"1 m^2\": unknown key; did you mean 'area_limit'?",
        'fracture.compressive_strength.law: required key is missing '
        '(one of "constant", "inverse-area", "power", "table")',
    ]


# --- cross-key checks -------------------------------------------------------------------

def test_every_problem_is_reported(tmp_path):
    text = MINIMAL_DECK.replace("0.35", "0.5").replace('"2000 kg/m^3"', '"-1 kg/m^3"')
    text += "[output]\nframes = 0\nhistory_point = 5\n"
    assert deck_errors(tmp_path, text) == [
        'material.density = "-1 kg/m^3": must be greater than 0 kg/m^3',
        "material.poissons_ratio = 0.5: must be less than 0.5",
        "output.frames = 0: must be at least 1",
        "output.history_point = 5: unknown key; did you mean 'history_points'?",
    ]


def test_generated_mesh_needs_geometry_and_a_size(tmp_path):
    text = MINIMAL_DECK.replace('length = "12 m"\n', "").replace('size = "0.25 m"', 'kind = "right"')
    assert deck_errors(tmp_path, text) == ['mesh.size: required for a generated mesh (kind = "right")']
    assert deck_errors(tmp_path, MINIMAL_DECK.replace('length = "12 m"\n', "")) == [
        'geometry.length: required for a generated mesh (mesh.kind = "crossed")']


@pytest.mark.parametrize(("indenter", "message"), [
    ('width = "12 m"', 'indenter.width = "12 m": must be smaller than geometry.length (12 m)'),
    ('width = "2 m"\nposition = "0.5 m"',
     'indenter.position = "0.5 m": puts the indenter over x = -0.5 to 1.5 m, outside the layer '
     "(0 to 12 m); keep it within [1, 11] m"),
])
def test_indenter_must_fit_on_the_layer(tmp_path, indenter, message):
    text = MINIMAL_DECK + f'[indenter]\nvelocity = "0.1 m/s"\n{indenter}\n'
    assert deck_errors(tmp_path, text) == [message]


def test_indenter_may_touch_the_layer_ends(tmp_path):
    deck = load_text(tmp_path, MINIMAL_DECK + '[indenter]\nvelocity = 0.1\nwidth = 2\nposition = 11\n')
    assert deck.indenter.position == 11.0


def test_mesh_file_is_resolved_from_the_deck_folder(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "layer.msh").write_text("not read by the deck layer")
    (tmp_path / "decks").mkdir()
    text = MINIMAL_DECK.replace('size = "0.25 m"', 'kind = "file"\nfile = "../meshes/layer.msh"')
    deck = load_deck(write(tmp_path / "decks", text))
    assert deck.mesh.file == (tmp_path / "meshes" / "layer.msh").resolve()
    assert deck.mesh.file.is_absolute()


def test_mesh_file_problems(tmp_path):
    missing = MINIMAL_DECK.replace('size = "0.25 m"', 'kind = "file"\nfile = "gone.msh"')
    assert deck_errors(tmp_path, missing) == [
        f'mesh.file = "gone.msh": mesh file not found: {(tmp_path / "gone.msh").resolve()}']
    assert deck_errors(tmp_path, MINIMAL_DECK.replace('size = "0.25 m"', 'kind = "file"')) == [
        'mesh.file: required when kind = "file"']
    (tmp_path / "m.msh").write_text("")
    stray = MINIMAL_DECK.replace('size = "0.25 m"', 'size = "0.25 m"\nfile = "m.msh"')
    assert deck_errors(tmp_path, stray) == [
        'mesh.file = "m.msh": only read when kind = "file" (kind is "crossed")']


@pytest.mark.parametrize(("time_step", "expected"), [('"auto"', "auto"), ('"2 us"', 2e-6), ("1e-6", 1e-6)])
def test_time_step(tmp_path, time_step, expected):
    deck = load_text(tmp_path, MINIMAL_DECK + f"time_step = {time_step}\n")
    assert deck.solver.time_step == (expected if expected == "auto" else pytest.approx(expected))


def test_bad_time_step(tmp_path):
    assert deck_errors(tmp_path, MINIMAL_DECK + 'time_step = "-1 s"\n') == [
        'solver.time_step = "-1 s": must be "auto" or a positive time, e.g. "1e-6 s"']


# --- overrides --------------------------------------------------------------------------

def test_overrides(tmp_path):
    deck = load_text(tmp_path, MINIMAL_DECK, [
        "solver.end_time=0.5",                 # a TOML float
        "material.youngs_modulus=30 GPa",      # not TOML: a plain string, read as a quantity
        'meta.title="a = b"',                  # a TOML string containing '='
        "output.frames = 7",                   # spaces around '='
        "indenter.width=1", "indenter.velocity=0.1 m/s",   # a new section
        'fracture.tensile_strength={ law = "constant", value = "1 MPa" }',
    ])
    assert deck.solver.end_time == 0.5
    assert deck.material.youngs_modulus == 3e10
    assert deck.meta.title == "a = b"
    assert deck.output.frames == 7
    assert (deck.indenter.width, deck.indenter.velocity) == (1.0, 0.1)
    assert deck.fracture.tensile_strength.value == 1e6


@pytest.mark.parametrize(("override", "message"), [
    ("solver.end_time", '--set "solver.end_time": expected dotted.key=value'),
    ("=3", '--set "=3": expected dotted.key=value'),
    ("solver..end_time=3", '--set "solver..end_time=3": expected dotted.key=value'),
    ("solver.end_time.unit=s", '--set "solver.end_time.unit=s": solver.end_time is a value, not a table'),
])
def test_bad_overrides(tmp_path, override, message):
    errors = deck_errors(tmp_path, MINIMAL_DECK, [override])
    assert len(errors) == 1 and errors[0].startswith(message)


def test_overridden_values_are_validated(tmp_path):
    assert deck_errors(tmp_path, MINIMAL_DECK, ["solver.end_time=-1 s", "solver.endtime=1"]) == [
        'solver.end_time = "-1 s": must be greater than 0 s',
        "solver.endtime = 1: unknown key; did you mean 'end_time'?",
    ]


# --- disc -------------------------------------------------------------------------------



def test_disc_deck(tmp_path):
    deck = load_text(tmp_path, DISC_DECK)
    assert (deck.geometry.kind, deck.geometry.diameter, deck.geometry.length) == ("disc", 1.0, None)
    assert (deck.indenter.width, deck.indenter.contact, deck.boundary.base) == (0.1, "bonded", "bonded")


@pytest.mark.parametrize(("old", "new", "messages"), [
    ('diameter = "1 m"', 'length = "1 m"\nthickness = "1 m"', [
        'geometry.diameter: required when kind = "disc", e.g. "0.1 m"',
        'geometry.length = "1 m": does not apply to a disc (kind = "disc"): remove it; the disc is set by diameter',
        'geometry.thickness = "1 m": does not apply to a disc (kind = "disc"): remove it; the disc is set by '
        "diameter"]),
    ('kind = "disc"\n', "", [
        'geometry.diameter = "1 m": only read when kind = "disc" (kind is "layer"): remove it, or set kind = "disc"']),
    ('kind = "unstructured"\n', "", [
        'mesh.kind: required for a disc: write kind = "unstructured" (the default, "crossed", is a grid of squares, '
        "which does not fit a circle)"]),
    ('kind = "unstructured"', 'kind = "right"', [
        'mesh.kind = "right": a disc is meshed by quality Delaunay triangulation: write kind = "unstructured" '
        '("right" is a grid of squares, which does not fit a circle)']),
    ('size = "0.05 m"', 'size = "0.3 m"', [
        'mesh.size = "0.3 m": must be at most a quarter of geometry.diameter (0.25 m), so the circle has at least '
        "12 segments"]),
    ('width = "10 cm"', 'width = "1 m"', [
        'indenter.width = "1 m": must be smaller than geometry.diameter (1 m): it is the chord of the loaded arc']),
    ('contact = "bonded"', 'contact = "frictional"\nposition = "0.5 m"', [
        'indenter.contact = "frictional": frictional platens on a disc are not supported yet (flat platens in '
        "contact need a second, fixed platen under the disc, which the time loop does not have yet); write "
        'contact = "cushioned" (the jaw presses on the loaded arc through a cushion, the ISRM loading) or '
        '"bonded" (the nodes of the loaded arc move with the jaw)',
        'indenter.position = "0.5 m": does not apply to a disc: its jaws are centred on the vertical diameter; '
        "remove it"]),
    ('[solver]', '[boundary]\nbase = "free"\nsides = "roller"\n[solver]', [
        'boundary.base = "free": a disc pushed by the indenter needs a lower jaw: write base = "bonded" (fixed '
        'arc), "roller" (v_y = 0 on the arc) or "cushioned"',
        'boundary.sides = "roller": does not apply to a disc (it has no sides): remove it']),
])
def test_disc_problems_name_the_key_the_value_and_the_fix(tmp_path, old, new, messages):
    assert DISC_DECK.count(old) == 1, old
    assert deck_errors(tmp_path, DISC_DECK.replace(old, new)) == messages


def test_disc_jaws_need_an_indenter(tmp_path):
    """The lower jaw mirrors the upper one, so a disc without an indenter has no support
    (base = "free"), or is told how to get one."""
    no_indenter = DISC_DECK.replace('[indenter]\nwidth = "10 cm"\nvelocity = "0.01 m/s"\ncontact = "bonded"\n', "")
    assert deck_errors(tmp_path, no_indenter) == [
        'boundary.base: on a disc, the default, "bonded", supports the arc mirroring the indenter\'s (the lower '
        'jaw), so it needs an [indenter], whose width sets the arcs; add one, or write base = "free"']
    assert load_text(tmp_path, no_indenter + '[boundary]\nbase = "free"\n').boundary.base == "free"


CUSHIONED_DISC = DISC_DECK.replace('contact = "bonded"', 'contact = "cushioned"\ncushion_stiffness = "1e10 Pa/m"') \
    + '[boundary]\nbase = "cushioned"\n'


def test_cushioned_disc_deck(tmp_path):
    deck = load_text(tmp_path, CUSHIONED_DISC)
    assert (deck.indenter.contact, deck.indenter.cushion_stiffness, deck.boundary.base) == (
        "cushioned", 1e10, "cushioned")
    assert unused_keys(deck) == []
    # either jaw may be cushioned alone; the other keeps its support
    for old, new in (('base = "cushioned"', 'base = "bonded"'), ('contact = "cushioned"', 'contact = "bonded"')):
        assert load_text(tmp_path, CUSHIONED_DISC.replace(old, new)).indenter.cushion_stiffness == 1e10
    assert load_deck(write(tmp_path, tomli_w.dumps(resolved_deck_dict(deck)), "r.toml")) == deck


@pytest.mark.parametrize(("old", "new", "messages"), [
    ('cushion_stiffness = "1e10 Pa/m"\n', "", [
        'indenter.cushion_stiffness: required by indenter.contact = "cushioned" and boundary.base = "cushioned": '
        'the stiffness per unit area of the cushion, e.g. "1e10 Pa/m" (a quarter of E / ((1 - nu^2) '
        "indenter.width), softer than the disc under the jaw)"]),
    ('cushion_stiffness = "1e10 Pa/m"', 'cushion_stiffness = "-2e10 Pa/m"', [
        'indenter.cushion_stiffness = "-2e10 Pa/m": must be positive (the stiffness per unit area of the cushion, '
        'the pressure per metre of squeeze), e.g. "1e10 Pa/m" (a quarter of E / ((1 - nu^2) indenter.width), '
        "softer than the disc under the jaw)"]),
    ('cushion_stiffness = "1e10 Pa/m"', "cushion_stiffness = 0", [
        "indenter.cushion_stiffness = 0: must be positive (the stiffness per unit area of the cushion, the pressure "
        'per metre of squeeze), e.g. "1e10 Pa/m" (a quarter of E / ((1 - nu^2) indenter.width), softer than the '
        "disc under the jaw)"]),
    ('cushion_stiffness = "1e10 Pa/m"', 'cushion_stiffness = "1e10 Pa"', [
        'indenter.cushion_stiffness = "1e10 Pa": "1e10 Pa" is in Pa ([mass] / [length] / [time] ** 2), but '
        'a stiffness per unit area in Pa/m is expected, e.g. "1e10 Pa/m"']),
    ('contact = "cushioned"', 'contact = "padded"', [
        'indenter.contact = "padded": must be one of "frictional", "bonded", "cushioned"']),
])
def test_cushion_problems_name_the_key_the_value_and_the_fix(tmp_path, old, new, messages):
    assert CUSHIONED_DISC.count(old) == 1, old
    assert deck_errors(tmp_path, CUSHIONED_DISC.replace(old, new)) == messages


def test_cushions_are_for_a_disc(tmp_path):
    layer = MINIMAL_DECK + ('[indenter]\nwidth = "1 m"\nvelocity = "0.1 m/s"\ncontact = "cushioned"\n'
                            'cushion_stiffness = "1e10 Pa/m"\n[boundary]\nbase = "cushioned"\n')
    assert deck_errors(tmp_path, layer) == [
        'indenter.contact = "cushioned": a cushioned jaw is for a disc (geometry.kind = "disc"): on a layer write '
        '"bonded" or "frictional"',
        'boundary.base = "cushioned": a cushioned jaw is for a disc (geometry.kind = "disc"): on a layer write '
        '"bonded", "roller" or "free"']


def test_unused_cushion_stiffness_is_noted(tmp_path):
    bonded = CUSHIONED_DISC.replace('contact = "cushioned"', 'contact = "bonded"').replace(
        'base = "cushioned"', 'base = "roller"')
    assert unused_keys(load_text(tmp_path, bonded)) == [
        "indenter.cushion_stiffness is not used: neither indenter.contact ('bonded') nor boundary.base ('roller') "
        "is 'cushioned'"]


def test_resolved_disc_deck_round_trips_without_sides(tmp_path):
    deck = load_text(tmp_path, DISC_DECK)
    resolved = resolved_deck_dict(deck)
    assert resolved["boundary"] == {"base": "bonded"}
    assert "length" not in resolved["geometry"] and resolved["geometry"]["diameter"] == 1.0
    assert load_deck(write(tmp_path, tomli_w.dumps(resolved), "r.toml")) == deck


# --- the resolved deck ------------------------------------------------------------------

FULL_DECK = """\
#:schema ../schemas/deck.schema.json
[meta]
title = "Round trip"
seed = 3
[geometry]
length = "12 m"
thickness = "2 m"
[mesh]
kind = "unstructured"
size = "25 cm"
min_angle = "28 deg"
[material]
density = "2000 kg/m^3"
youngs_modulus = "3500 MPa"
poissons_ratio = 0.35
cohesion = "1.5 MPa"
friction_angle = "30 deg"
[material.viscoplastic]
fluidity = "1e-3 1/s"
flow_function = "exponential"
exponent = 2
omega = 0.5
[fracture]
tensile_strength = { law = "inverse-area", coefficient = "0.3125 MPa*m^2", area_limit = "0.625 m^2" }
compressive_strength = { law = "table", variable = "size", points = [["1 cm", "9 MPa"], [1, 3e6]] }
[indenter]
width = "2.4 m"
position = "5 m"
velocity = "0.1 m/s"
stop_displacement = "5 cm"
[damping]
mass_proportional = "10 1/s"
[solver]
end_time = "0.12 s"
time_step = "10 us"
gravity = "9.81 m/s^2"
"""


def test_resolved_deck_round_trips(tmp_path):
    deck = load_text(tmp_path, FULL_DECK)
    resolved = resolved_deck_dict(deck)
    assert resolved["meta"] == {"title": "Round trip", "seed": 3, "fragdem_version": fragdem.__version__}
    assert resolved["material"]["friction_angle"] == pytest.approx(math.radians(30))
    assert resolved["fracture"]["compressive_strength"]["points"] == [[0.01, 9e6], [1.0, 3e6]]
    assert "position" in resolved["indenter"] and "file" not in resolved["mesh"]
    path = write(tmp_path, tomli_w.dumps(resolved), name="deck.resolved.toml")
    again = load_deck(path)
    assert again == deck
    assert resolved_deck_dict(again) == resolved


def test_resolved_deck_omits_none_and_fills_defaults(tmp_path):
    resolved = resolved_deck_dict(load_text(tmp_path, MINIMAL_DECK))
    assert "indenter" not in resolved and "cohesion" not in resolved["material"]
    assert resolved["output"] == {"frames": 20, "history_points": 1000, "checkpoint_frames": 5}
    assert resolved["meta"]["seed"] == 0
    assert load_deck(write(tmp_path, tomli_w.dumps(resolved), "r.toml")) == load_text(tmp_path, MINIMAL_DECK)


def test_resolved_mesh_file_is_absolute(tmp_path):
    (tmp_path / "layer.msh").write_text("")
    deck = load_text(tmp_path, MINIMAL_DECK.replace('size = "0.25 m"', 'kind = "file"\nfile = "layer.msh"'))
    resolved = resolved_deck_dict(deck)
    assert resolved["mesh"]["file"] == str((tmp_path / "layer.msh").resolve())
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    assert load_deck(write(elsewhere, tomli_w.dumps(resolved))) == deck


# --- JSON Schema ------------------------------------------------------------------------

def test_json_schema_documents_every_key():
    schema = deck_json_schema()
    assert schema["title"] == "fragdem deck" and "description" in schema
    assert schema["$schema"].startswith("https://json-schema.org/")
    assert set(schema["required"]) == {"mesh", "material", "solver"}
    for name, definition in schema["$defs"].items():
        assert definition["additionalProperties"] is False, name
        for key, prop in definition["properties"].items():
            assert prop.get("description"), f"{name}.{key} has no description"
    cohesion = schema["$defs"]["MaterialSection"]["properties"]["cohesion"]
    assert {"type": "null"} not in cohesion["anyOf"] and "default" not in cohesion  # TOML has no null
    assert "Unit: Pa" in cohesion["description"]
    assert "brittle-viscoplastic" in schema["$defs"]["FractureSection"]["properties"]["scheme"]["description"]
    softening = schema["$defs"]["SofteningSection"]["properties"]
    assert softening["cohesion"]["items"]["x-unit"] == "Pa" and "units" in softening["cohesion"]["description"]


def test_deck_is_exported_and_validates_plain_data():
    deck = Deck.model_validate({
        "geometry": {"length": 12, "thickness": 2}, "mesh": {"size": 0.25},
        "material": {"density": 2000, "youngs_modulus": 3.5e9, "poissons_ratio": 0.35},
        "solver": {"end_time": 0.12},
    })
    assert deck.material.youngs_modulus == 3.5e9


def test_deck_error_is_an_exception_with_messages():
    error = DeckError(["a: first", "b: second"])
    assert isinstance(error, Exception)
    assert error.errors == ["a: first", "b: second"] and str(error) == "a: first\nb: second"
