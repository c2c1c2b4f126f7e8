"""Bad decks through the CLI: exit code 1, one clear message naming the key and the value,
never a traceback, and ``run`` creates no run directory."""

import re

import pytest
from typer.testing import CliRunner

from fragdem.cli import app
from fragdem.deck import load_deck

# Wide columns, so rich does not wrap messages (tests also collapse whitespace).
runner = CliRunner(env={"COLUMNS": "1000"})

BASE_DECK = """\
#:schema ../schemas/deck.schema.json
[meta]
title = "Elastic indentation of a layer"
seed = 1
[geometry]
kind = "layer"
length = "12 m"
thickness = "2 m"
[mesh]
kind = "crossed"
size = "0.25 m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "3500 MPa"
poissons_ratio = 0.35
[fracture]
scheme = "elastic"
[interface]
normal_stiffness = "1e10 Pa/m"
shear_stiffness = "1e10 Pa/m"
friction = 0.577
adhesion = "0 Pa"
[indenter]
width = "2.4 m"
velocity = "0.1 m/s"
contact = "frictional"
[boundary]
base = "bonded"
sides = "roller"
[solver]
end_time = "0.12 s"
time_step = "auto"
safety = 0.8
[output]
frames = 60
"""


PLATEN_A = BASE_DECK + '[[platen]]\nname = "a"\nbox = ["0 m", "12 m", "2 m", "2.5 m"]\n'
"""BASE_DECK with a platen "a" on its top surface, for the platen's own keys to follow."""


def replaced(old: str, new: str) -> str:
    """BASE_DECK with its one occurrence of ``old`` replaced by ``new``."""
    assert BASE_DECK.count(old) == 1, old
    return BASE_DECK.replace(old, new)


def without_section(name: str) -> str:
    """BASE_DECK without the [name] table."""
    return re.sub(rf"\[{name}\]\n(?:[^\[].*\n)*", "", BASE_DECK)


def plain(text: str) -> str:
    return re.sub(r"\s+", " ", text)


def assert_user_error(result, *expected: str) -> None:
    """Exit code 1 through typer.Exit (not a crash), every expected text shown, no traceback."""
    assert result.exit_code == 1, result.output
    assert isinstance(result.exception, SystemExit), repr(result.exception)
    assert "Traceback" not in result.output
    text = plain(result.output)
    for fragment in expected:
        assert fragment in text, f"{fragment!r} not in {text!r}"


SYNTAX_ERROR_LINE = BASE_DECK.splitlines().index('youngs_modulus = "3500 MPa"') + 1

BAD_DECKS = [
    pytest.param(
        replaced('youngs_modulus = "3500 MPa"', 'youngs_modulus "3500 MPa"'), [],
        ["TOML syntax error", f"line {SYNTAX_ERROR_LINE}, column 16", 'youngs_modulus "3500 MPa"'],
        id="toml-syntax",
    ),
    pytest.param(
        replaced("youngs_modulus", "youngs_modulas"), [],
        ["material.youngs_modulas", "unknown key", "did you mean 'youngs_modulus'?"],
        id="unknown-key-typo",
    ),
    pytest.param(
        replaced("[interface]", "[interfaces]"), [],
        ["interfaces: unknown section; did you mean 'interface'?"],
        id="unknown-section",
    ),
    pytest.param(
        replaced('"3500 MPa"', '"-3500 MPa"'), [],
        ['material.youngs_modulus = "-3500 MPa"', "must be greater than 0 Pa"],
        id="negative-modulus",
    ),
    pytest.param(
        replaced("poissons_ratio = 0.35", "poissons_ratio = 0.5"), [],
        ["material.poissons_ratio = 0.5", "must be less than 0.5"],
        id="poisson-ratio-half",
    ),
    pytest.param(
        without_section("material"), [],
        ["material: required section is missing"],
        id="missing-section",
    ),
    pytest.param(
        replaced('poissons_ratio = 0.35\n', ''), [],
        ["material.poissons_ratio: required key is missing"],
        id="missing-key",
    ),
    pytest.param(
        replaced('"3500 MPa"', '"3 m"'), [],
        ['material.youngs_modulus = "3 m"', "is in m", "stress in Pa is expected"],
        id="wrong-unit-dimension",
    ),
    pytest.param(
        replaced('"3500 MPa"', "true"), [],
        ["material.youngs_modulus = true", "expected a stress"],
        id="boolean-for-quantity",
    ),
    pytest.param(
        replaced('width = "2.4 m"', 'width = "14 m"'), [],
        ['indenter.width = "14 m"', "must be smaller than geometry.length (12 m)"],
        id="indenter-wider-than-layer",
    ),
    pytest.param(
        replaced('size = "0.25 m"', 'size = "2 m"'), [],
        ['mesh.size = "2 m"', "must be smaller than geometry.thickness (2 m)"],
        id="mesh-size-not-below-thickness",
    ),
    pytest.param(
        replaced('scheme = "elastic"', 'scheme = "brittle-viscoplastic"'), [],
        ['material.viscoplastic: required by scheme "brittle-viscoplastic"', 'fluidity = "1e-3 1/s"'],
        id="scheme-without-its-parameters",
    ),
    pytest.param(
        replaced('kind = "layer"', 'kind = "disc"'), [],
        ['geometry.diameter: required when kind = "disc"',
         'geometry.length = "12 m": does not apply to a disc', 'geometry.thickness = "2 m": does not apply to a disc'],
        id="disc-with-layer-keys",
    ),
    pytest.param(
        replaced('kind = "layer"\nlength = "12 m"\nthickness = "2 m"', 'kind = "disc"\ndiameter = "2 m"'), [],
        ['mesh.kind = "crossed": a disc is meshed by quality Delaunay triangulation: write kind = "unstructured"',
         'indenter.width = "2.4 m": must be smaller than geometry.diameter (2 m)',
         'indenter.contact = "frictional": frictional platens on a disc are not supported yet',
         'boundary.sides = "roller": does not apply to a disc (it has no sides): remove it'],
        id="disc-with-layer-settings",
    ),
    pytest.param(
        replaced("poissons_ratio = 0.35", "poissons_ratio = 0.35\nfriction_angle = 30"), [],
        ["material.friction_angle = 30", "less than 90 deg", "a bare number is in radians", 'write "30 deg"'],
        id="friction-angle-bare-degrees",
    ),
    pytest.param(
        replaced('end_time = "0.12 s"', 'end_time = "-0.12 s"'), [],
        ['solver.end_time = "-0.12 s"', "must be greater than 0 s"],
        id="negative-end-time",
    ),
    pytest.param(
        replaced("frames = 60", "frames = 0"), [],
        ["output.frames = 0", "must be at least 1"],
        id="zero-frames",
    ),
    pytest.param(
        replaced("frames = 60", "frames = 1000000000"), [],
        ["output.frames = 1000000000", "must be at most 100000", "each frame is a file"],
        id="huge-frames",
    ),
    pytest.param(
        replaced("frames = 60", "frames = 4294967296"), [],
        ["output.frames = 4294967296", "must be at most 100000"],
        id="frames-2-to-the-32",
    ),
    pytest.param(
        replaced("frames = 60", "frames = 60\nhistory_points = 10000000000"), [],
        ["output.history_points = 10000000000", "must be at most 1000000"],
        id="huge-history-points",
    ),
    pytest.param(
        replaced("frames = 60", "frames = 60\ncheckpoint_frames = 100000000000"), [],
        ["output.checkpoint_frames = 100000000000", "must be at most 100000"],
        id="huge-checkpoint-frames",
    ),
    pytest.param(
        replaced('"3500 MPa"', '"9**9**9**9 Pa"'), [],
        ['material.youngs_modulus = "9**9**9**9 Pa"', "a number and a unit", "no arithmetic"],
        id="unit-string-power-tower",
    ),
    pytest.param(
        replaced('"3500 MPa"', '"10**400 Pa"'), [],
        ['material.youngs_modulus = "10**400 Pa"', "a number and a unit"],
        id="unit-string-overflow",
    ),
    pytest.param(
        replaced('"3500 MPa"', '"1e400 Pa"'), [],
        ['material.youngs_modulus = "1e400 Pa"', "must be a finite number"],
        id="unit-string-infinite",
    ),
    pytest.param(
        replaced("poissons_ratio = 0.35", 'poissons_ratio = "high"'), [],
        ['material.poissons_ratio = "high"', "must be a number"],
        id="string-for-number",
    ),
    pytest.param(
        replaced('sides = "roller"', 'sides = "rollers"'), [],
        ['boundary.sides = "rollers"', 'must be one of "free", "roller", "fixed"', 'did you mean "roller"?'],
        id="bad-choice",
    ),
    pytest.param(
        replaced('scheme = "elastic"', 'scheme = "elastic"\ntensile_strength = { law = "inverse_area" }'), [],
        ['fracture.tensile_strength.law = "inverse_area"', 'did you mean "inverse-area"?'],
        id="size-law-typo",
    ),
    pytest.param(
        BASE_DECK, ["--set", "solver.end_time"],
        ['--set "solver.end_time"', "expected dotted.key=value"],
        id="override-without-equals",
    ),
    pytest.param(
        BASE_DECK, ["--set", "material.youngs_modulus.unit=GPa"],
        ['--set "material.youngs_modulus.unit=GPa"', "material.youngs_modulus is a value, not a table"],
        id="override-into-value",
    ),
    pytest.param(
        BASE_DECK, ["--set", "output.frames=-3"],
        ["output.frames = -3", "must be at least 1"],
        id="override-bad-value",
    ),
    pytest.param(
        BASE_DECK + '[[platen]]\nname = "a"\nbox = ["0 m", "12 m", "2 m", "2.5 m"]\n'
                    '[[platen]]\nname = "a"\nbox = ["0 m", "12 m", "3 m", "3.5 m"]\n', [],
        ['platen[1].name: "a" is also the name of platen[0]', "give every platen its own name"],
        id="platen-duplicate-name",
    ),
    pytest.param(
        BASE_DECK + '[[platen]]\nname = "a"\nbox = ["0 m", "12 m", "2.5 m", "2.5 m"]\n', [],
        ['platen[0].box = ["0 m", "12 m", "2.5 m", "2.5 m"]', "has no area",
         "write [x0, x1, y0, y1] with x0 < x1 and y0 < y1"],
        id="platen-zero-size-box",
    ),
    pytest.param(
        BASE_DECK + '[[platen]]\nname = "a"\nbox = ["0 m", "12 m", "2 m", "2.5 m"]\nvelocity = [0, -0.1]\n'
                    'history = { table = [[0, 0], ["1 ms", 1], ["0.5 ms", 2]] }\n', [],
        ['platen[0].history.table = [[0, 0], ["1 ms", 1], ["0.5 ms", 2]]', "times must be strictly increasing"],
        id="platen-bad-history",
    ),
    pytest.param(
        BASE_DECK + '[[platen]]\nname = "upper platen"\nbox = ["0 m", "12 m", "2 m", "2.5 m"]\n', [],
        ['platen[0].name = "upper platen"', "cannot name history.csv columns", 'e.g. "upper"'],
        id="platen-name-not-a-column",
    ),
    pytest.param(
        BASE_DECK + '[[platen]]\nname = "a"\nbox = ["0 m", "12 m", "1.5 m", "2.5 m"]\n', [],
        ['platen[0].box = [0, 12, 1.5, 2.5] m (platen "a") overlaps the body at t = 0', "lies 0.5 m inside it",
         "move the platen up to touch the surface only, e.g. y0 = 2 m"],
        id="platen-overlapping-the-body",
    ),
    pytest.param(
        PLATEN_A + 'velocity = [0, -0.1]\nservo = { force = "1 MN/m", direction = [0, -1], max_speed = "1 m/s" }\n', [],
        ["platen[0].velocity = [0, -0.1]", "on a servo platen (its servo sets the velocity)",
         "remove velocity, or remove servo"],
        id="servo-platen-with-a-velocity",
    ),
    pytest.param(
        PLATEN_A + 'history = { ramp = "1 ms" }\nservo = { force = "1 MN/m", direction = [0, -1], max_speed = "1 m/s" }\n',
        [], ["platen[0].history", "the target force's: move it into servo.history"],
        id="servo-platen-with-a-velocity-history",
    ),
    pytest.param(
        PLATEN_A + 'servo = { direction = [0, -1], max_speed = "1 m/s" }\n', [],
        ["platen[0].servo.force", "give exactly one of force", "and force_rate", "not none"],
        id="servo-without-a-target",
    ),
    pytest.param(
        PLATEN_A + 'servo = { force = "1 MN/m", force_rate = "1 GN/m/s", direction = [0, -1], max_speed = "1 m/s" }\n',
        [], ["platen[0].servo.force", "not force and force_rate"],
        id="servo-with-two-targets",
    ),
    pytest.param(
        PLATEN_A + 'servo = { force_rate = "1 GN/m/s", history = { ramp = "1 ms" }, direction = [0, -1], '
                   'max_speed = "1 m/s" }\n',
        [], ["platen[0].servo.history", "a force_rate has no history", "remove history"],
        id="servo-rate-with-a-history",
    ),
    pytest.param(
        PLATEN_A + 'servo = { force = "1 MN/m", direction = [0, 0], max_speed = "1 m/s" }\n', [],
        ["platen[0].servo.direction = [0, 0]", "has no direction", "e.g. [0, -1]"],
        id="servo-zero-direction",
    ),
    pytest.param(
        PLATEN_A + 'servo = { force = "1 MN/m", direction = [0, -1] }\n', [],
        ["platen[0].servo.max_speed", "missing"],
        id="servo-without-max-speed",
    ),
    pytest.param(
        PLATEN_A + 'servo = { force = "1 MN/m", direction = [0, -1], max_speed = "1 m/s", gain_factor = 2 }\n', [],
        ["platen[0].servo.gain_factor = 2", "1"],
        id="servo-gain-factor-above-one",
    ),
    pytest.param(
        PLATEN_A + 'servo = { force = "1 kg", direction = [0, -1], max_speed = "1 m/s" }\n', [],
        ['platen[0].servo.force = "1 kg"', "a force per unit thickness in N/m", '"2 MN/m"'],
        id="servo-force-in-the-wrong-unit",
    ),
    pytest.param(
        BASE_DECK + '[[platen]]\nname = "a"\nbox = ["20 m", "21 m", "2 m", "2.5 m"]\n'
                    'servo = { force = "1 MN/m", direction = [0, -1], max_speed = "1 m/s" }\n', [],
        ['platen[0].servo.direction = [0, -1] (platen "a")', "does not cover the body",
         "give the direction from the platen towards the body"],
        id="servo-platen-beside-the-body",
    ),
]


def test_base_deck_is_valid(tmp_path):
    path = tmp_path / "base.toml"
    path.write_text(BASE_DECK, encoding="utf-8")
    assert load_deck(path).mesh.size == 0.25


@pytest.mark.parametrize(("text", "options", "expected"), BAD_DECKS)
def test_validate_reports_a_bad_deck(tmp_path, text, options, expected):
    path = tmp_path / "deck.toml"
    path.write_text(text, encoding="utf-8")
    assert_user_error(runner.invoke(app, ["validate", str(path), *options]), *expected)


def test_validate_reports_every_problem_at_once(tmp_path):
    text = replaced("frames = 60", "frames = 0").replace("youngs_modulus", "youngs_modulas")
    text = text.replace("poissons_ratio = 0.35", "poissons_ratio = 0.7")
    path = tmp_path / "deck.toml"
    path.write_text(text, encoding="utf-8")
    assert_user_error(
        runner.invoke(app, ["validate", str(path)]),
        "did you mean 'youngs_modulus'?", "material.poissons_ratio = 0.7", "output.frames = 0",
    )


def test_empty_file(tmp_path):
    path = tmp_path / "empty.toml"
    path.write_text("\n  \n", encoding="utf-8")
    assert_user_error(runner.invoke(app, ["validate", str(path)]), "empty.toml is empty")


def test_non_utf8_file(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(BASE_DECK.replace("Elastic", "Élastique").encode("latin-1"))
    assert_user_error(
        runner.invoke(app, ["validate", str(path)]), "is not UTF-8 text", "byte 0xc9 at line 3, column 10"
    )


def test_directory_instead_of_file(tmp_path):
    assert_user_error(runner.invoke(app, ["validate", str(tmp_path)]), f"{tmp_path} is a directory")


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.toml"
    assert_user_error(runner.invoke(app, ["validate", str(path)]), f"deck file not found: {path}")


RUN_CASES = {"toml-syntax", "scheme-without-its-parameters", "friction-angle-bare-degrees", "override-without-equals"}
RUN_DECKS = [case for case in BAD_DECKS if case.id in RUN_CASES]


@pytest.mark.parametrize(("text", "options", "expected"), RUN_DECKS)
def test_run_refuses_a_bad_deck_before_creating_the_run_directory(tmp_path, text, options, expected):
    path = tmp_path / "deck.toml"
    path.write_text(text, encoding="utf-8")
    out = tmp_path / "r"
    result = runner.invoke(app, ["run", str(path), "--out", str(out), "--quiet", *options])
    assert_user_error(result, *expected)
    assert not out.exists()


def test_run_refuses_a_missing_deck(tmp_path):
    out = tmp_path / "r"
    result = runner.invoke(app, ["run", str(tmp_path / "nowhere.toml"), "--out", str(out)])
    assert_user_error(result, "deck file not found")
    assert not out.exists()
