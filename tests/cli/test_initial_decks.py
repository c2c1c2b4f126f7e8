"""Decks with a plate (geometry.kind = "plate") and an [initial] section: the exact messages of
bad ones through ``fragdem validate`` (exit code 1, no traceback), the summary of good ones,
the resolved deck's round trip, and the model's initial arrays.

Reference: the deck contract (docs/contracts.md, "Deck"): every problem is reported with its
dotted key, the value as written, the reason and a fix."""

import numpy as np
import pytest
import tomli_w
from typer.testing import CliRunner

from fragdem.cli import app
from fragdem.deck import load_deck, resolved_deck_dict
from fragdem.kernels.enumerations import FIXED
from tests.cli.test_bad_decks import assert_user_error
from tests.conftest import load_model

runner = CliRunner(env={"COLUMNS": "1000"})

PLATE = """\
[geometry]
kind = "plate"
width = "2 m"
height = "2 m"
hole = { radius = "0.1 m", size = "0.02 m" }
[mesh]
kind = "unstructured"
size = "0.1 m"
[material]
density = "2500 kg/m^3"
youngs_modulus = "10 GPa"
poissons_ratio = 0.25
[solver]
end_time = "1 ms"
[output]
frames = 2
history_points = 10
"""

HELD = "".join(f'[[boundary.condition]]\ngroup = "{group}"\ninitial_traction = "constant"\n'
               for group in ("base", "top", "left", "right"))
STRESS = '[initial.stress]\nxx = "-10 MPa"\nyy = "-20 MPa"\n'
HOLE = 'hole = { radius = "0.1 m", size = "0.02 m" }'


def _validate(tmp_path, text: str):
    deck = tmp_path / "plate.toml"
    deck.write_text(text, encoding="utf-8")
    return runner.invoke(app, ["validate", str(deck)])


BAD_PLATES = [
    pytest.param(PLATE.replace(HOLE, 'hole = { radius = "0.1 m", centre = ["3 m", "1 m"] }'),
                 'geometry.hole.centre = ["3 m", "1 m"]: [3, 1] m lies outside the plate [0, 2] x [0, 2] m; give a '
                 "centre inside it, or omit centre for the plate's centre", id="centre-outside"),
    pytest.param(PLATE.replace(HOLE, 'hole = { radius = "0.1 m", centre = ["0.15 m", "1 m"] }'),
                 'geometry.hole.radius = "0.1 m": 0.1 m about [0.15, 1] m leaves 0.05 m, less than one element '
                 "(mesh.size = 0.1 m), to the left side (x = 0); reduce the radius, move hole.centre, enlarge the "
                 "plate or refine mesh.size", id="too-close"),
    pytest.param(PLATE.replace(HOLE, 'hole = { radius = "0.1 m", centre = ["1 m", "1.95 m"] }'),
                 'geometry.hole.radius = "0.1 m": 0.1 m about [1, 1.95] m cuts through the top (y = 2 m)',
                 id="cuts-an-edge"),
    pytest.param(PLATE.replace('size = "0.02 m"', 'size = "0.2 m"'),
                 'geometry.hole.size = "0.2 m": 0.2 m is coarser than mesh.size (0.1 m): the wall\'s element size '
                 "grades up to mesh.size; give a size <= mesh.size, or omit it", id="coarse-wall"),
    pytest.param(PLATE.replace(HOLE, ""),
                 'geometry.hole: required when kind = "plate", e.g. hole = { radius = "1 m" } (centred in the plate)',
                 id="no-hole"),
    pytest.param(PLATE.replace('kind = "unstructured"\n', ""),
                 'mesh.kind: a plate is meshed by quality Delaunay triangulation around its hole: write kind = '
                 '"unstructured" (the default, "crossed", is a grid of squares, which does not fit a circle)',
                 id="default-mesh-kind"),
    pytest.param(PLATE.replace('kind = "plate"', 'kind = "block"'),
                 'geometry.hole = { radius = "0.1 m", size = "0.02 m" }: only read when kind = "plate" (kind is '
                 '"block"): remove it, or set kind = "plate"', id="hole-on-a-block"),
    pytest.param(PLATE.replace('kind = "plate"', 'kind = "layer"').replace(HOLE, ""),
                 'geometry.width = "2 m": only read when kind = "block" or "plate" (kind is "layer"): remove it, or '
                 'set kind = "block" or "plate"', id="width-on-a-layer"),
    pytest.param(PLATE.replace('size = "0.02 m" }', 'size = "0.02 m", growth = 2 }'),
                 "geometry.hole.growth = 2: must be at most 1", id="growth"),
]


@pytest.mark.parametrize(("text", "message"), BAD_PLATES)
def test_bad_plate_is_reported_exactly(tmp_path, text, message):
    assert_user_error(_validate(tmp_path, text), message)


BAD_INITIAL = [
    pytest.param(PLATE.replace("[solver]", '[solver]\ngravity = "9.81 m/s^2"') + STRESS + HELD,
                 "initial.stress.datum_y: required under gravity (solver.gravity = 9.81 m/s^2): syy grows by rho g = "
                 "24525 Pa/m downwards from it, e.g. the top of the model with yy its overburden; or set "
                 "solver.gravity = 0 for a uniform stress", id="gravity-without-datum"),
    pytest.param(PLATE + STRESS + 'lateral_ratio = 0.5\ndatum_y = "2 m"\n' + HELD,
                 "initial.stress.lateral_ratio = 0.5: needs gravity (d sxx/dy = K0 rho g, and solver.gravity is 0): "
                 "set solver.gravity, or give gradient_xx (or nothing, for a uniform sxx)", id="ratio-without-gravity"),
    pytest.param(PLATE + STRESS + 'lateral_ratio = 0.5\ngradient_xx = "1 Pa/m"\n' + HELD,
                 "initial.stress.lateral_ratio = 0.5: give lateral_ratio or gradient_xx, not both", id="two-gradients"),
    pytest.param(PLATE + STRESS + 'gradient_xx = "1000 Pa/m"\n' + HELD,
                 "initial.stress.datum_y: required with gradient_xx: the height at which sxx = xx",
                 id="gradient-without-datum"),
    pytest.param(PLATE.replace("[solver]", '[solver]\ngravity = "9.81 m/s^2"\ngravity_tilt = "10 deg"') + STRESS
                 + 'datum_y = "2 m"\n',
                 'solver.gravity_tilt = "10 deg": an initial stress in equilibrium with tilted gravity is not built',
                 id="tilted-gravity"),
    pytest.param(PLATE + HELD,
                 "boundary.condition[0].initial_traction: takes the traction of the initial stress, and the deck has "
                 "none: add [initial.stress] (xx, yy, xy), or remove the key", id="traction-without-stress"),
    pytest.param(PLATE + STRESS + HELD.replace('"constant"', '"const"', 1),
                 'boundary.condition[0].initial_traction = "const": must be "constant" or a table: '
                 '{ table = [[0, 1], ["5 ms", 0]] } or { ramp = "1 ms" }', id="traction-word"),
    pytest.param(PLATE.replace("[solver]", '[fracture]\nscheme = "viscoplastic"\n[solver]') + STRESS,
                 'initial.stress = { xx = "-10 MPa", yy = "-20 MPa" }: not built for scheme "viscoplastic" yet (the viscoplastic element kernel has no '
                 'initial stress): use scheme "elastic" or "brittle", or remove [initial.stress]', id="viscoplastic"),
    pytest.param(PLATE + '[initial.velocity]\nexpansion_rate = "1 1/s"\n',
                 'initial.velocity.centre: required with a strain rate or expansion rate: the point left at rest, '
                 'e.g. centre = ["0.5 m", "0.5 m"]', id="rate-without-centre"),
    pytest.param(PLATE + '[initial.velocity]\n',
                 'initial.velocity.uniform: the velocity is empty: give uniform = ["1 m/s", "0 m/s"], strain_rate or '
                 "expansion_rate, or remove [initial.velocity]", id="empty-velocity"),
    pytest.param(PLATE + '[initial.velocity]\nexpansion_rate = "1 1/s"\nstrain_rate = [1, 1, 0]\ncentre = [0, 0]\n',
                 'initial.velocity.expansion_rate = "1 1/s": give strain_rate or expansion_rate, not both',
                 id="two-rates"),
    pytest.param(PLATE + '[initial.velocity]\nuniform = ["1 m/s", 0]\ncentre = [0, 0]\n',
                 "initial.velocity.centre = [0, 0]: only read with strain_rate or expansion_rate: remove it, or give "
                 "one", id="centre-without-rate"),
]


@pytest.mark.parametrize(("text", "message"), BAD_INITIAL)
def test_bad_initial_state_is_reported_exactly(tmp_path, text, message):
    assert_user_error(_validate(tmp_path, text), message)


def test_a_plate_in_in_situ_stress_validates_and_round_trips(tmp_path):
    text = (PLATE.replace("[solver]", '[solver]\ngravity = "9.81 m/s^2"') + STRESS
            + 'lateral_ratio = 1\ndatum_y = "2 m"\n' + HELD
            + '[[boundary.condition]]\ngroup = "hole"\ninitial_traction = { table = [[0, 1], ["0.5 ms", 0]] }\n'
            + '[initial.velocity]\nuniform = ["1 m/s", 0]\nexpansion_rate = "-2 1/s"\ncentre = ["1 m", "1 m"]\n')
    result = _validate(tmp_path, text)
    assert result.exit_code == 0, result.output
    output = " ".join(result.output.split())
    assert ("Mesh: plate 2 m x 2 m with a hole of radius 0.1 m at (1, 1) m, unstructured, size 0.1 m, 0.02 m at the "
            "hole growing by 0.25 per m") in output
    assert 'boundary.condition[4] on group "hole" (31 nodes, 31 edges): the initial stress\'s traction' in output
    assert ("Initial: stress xx -1e+07, yy -2e+07, xy 0 Pa at y = 2 m, d/dy: xx 24525, yy 24525 Pa/m; "
            "zz = nu (xx + yy)") in output
    assert ("Initial: velocity uniform (1, 0) m/s + strain rate (xx -2, yy -2, xy 0) 1/s about (1, 1) m on the free "
            "degrees of freedom") in output
    deck = load_deck(tmp_path / "plate.toml")
    resolved = resolved_deck_dict(deck)
    assert resolved["initial"]["stress"] == {"xx": -1e7, "yy": -2e7, "xy": 0.0, "datum_y": 2.0, "lateral_ratio": 1.0}
    assert resolved["boundary"]["condition"][0]["initial_traction"] == "constant"
    again = tmp_path / "resolved.toml"
    again.write_text(tomli_w.dumps(resolved), encoding="utf-8")
    assert load_deck(again) == deck


def test_the_model_holds_the_initial_velocity_on_free_dofs_only(tmp_path):
    """v = uniform + r (x - centre) on the free dofs; a roller base keeps v_y = 0 there, and
    the state starts with it (the kinetic energy given at t = 0)."""
    text = PLATE + ('[boundary]\nbase = "roller"\n[initial.velocity]\nuniform = ["0.5 m/s", "0.25 m/s"]\n'
                    'strain_rate = ["1 1/s", "-1 1/s", "0.5 1/s"]\ncentre = ["1 m", "0.5 m"]\n')
    _, model = load_model(text, tmp_path)
    x, y = model.reference_nodes.T
    expected = np.column_stack([0.5 + (x - 1.0) + 0.5 * (y - 0.5), 0.25 + 0.5 * (x - 1.0) - (y - 0.5)])
    base = model.mesh.groups["base"]
    assert np.all(model.dof_kind[base, 1] == FIXED)
    expected[base, 1] = 0.0
    assert np.allclose(model.initial_velocity, expected, rtol=0, atol=1e-15)
    from fragdem.state import State

    state = State.initial(model)
    assert np.array_equal(state.v[: model.n_nodes], model.initial_velocity)
