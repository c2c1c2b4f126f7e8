"""Decks with [[boundary.condition]] tables and the block geometry: the exact messages of bad
ones through ``fragdem validate`` (exit code 1, no traceback), a block's free defaults, the
resolved deck's round trip, and a run's history columns.

Reference: the deck contract (docs/contracts.md, "Deck"): every problem is reported with its
dotted key, the value as written, the reason and a fix; a condition on an unknown group names
the groups there are; two conditions that fight over a degree of freedom are both named."""

import csv

import pytest
import tomli_w
from typer.testing import CliRunner

from fragdem.cli import app
from fragdem.deck import load_deck, resolved_deck_dict
from fragdem.output.history import CONDITION_COLUMNS, HISTORY_COLUMNS
from tests.cli.test_bad_decks import assert_user_error

runner = CliRunner(env={"COLUMNS": "1000"})

BLOCK = """\
[geometry]
kind = "block"
width = "1 m"
height = "2 m"
[mesh]
kind = "right"
size = "0.5 m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "1 GPa"
poissons_ratio = 0.25
[solver]
end_time = "1 ms"
[output]
frames = 2
history_points = 10
"""


def _validate(tmp_path, conditions: str):
    deck = tmp_path / "block.toml"
    deck.write_text(BLOCK + conditions, encoding="utf-8")
    return runner.invoke(app, ["validate", str(deck)])


BAD = [
    pytest.param('[[boundary.condition]]\ngroup = "topp"\ny = "fixed"\n',
                 'boundary.condition[0].group = "topp": no such group; the mesh has "base", "left", "right", "top"; '
                 'did you mean "top"? (or give a box: group = { box = [x0, x1, y0, y1] })', id="unknown-group"),
    pytest.param('[[boundary.condition]]\ngroup = "top"\ny = { velocity = "-1 m/s" }\n'
                 '[[boundary.condition]]\ngroup = "right"\ny = "fixed"\n',
                 'boundary.condition[1] (group "right", y = fixed) and boundary.condition[0] (group "top", '
                 'y = velocity) fight over the y velocity of node 14 at (1, 2) m: give each degree of freedom one '
                 'condition (where groups meet at a corner, a box group can leave the corner out)', id="fight"),
    pytest.param('[boundary]\nbase = "bonded"\n[[boundary.condition]]\ngroup = "left"\n'
                 'y = { velocity = "1 m/s", history = { ramp = "1 ms" } }\n',
                 'boundary.condition[0] (group "left", y = velocity) and boundary.base = "bonded" fight over the '
                 'y velocity of node 0 at (0, 0) m: give each degree of freedom one condition', id="fight-shorthand"),
    pytest.param('[[boundary.condition]]\ngroup = "base"\nabsorbing = true\n'
                 '[[boundary.condition]]\ngroup = "left"\nx = { velocity = "1 m/s" }\n',
                 'boundary.condition[0] (group "base", absorbing) and boundary.condition[1] (group "left", '
                 'x = velocity) fight over the x velocity of node 0 at (0, 0) m', id="fight-dashpot"),
    pytest.param('[[boundary.condition]]\ngroup = { box = [5, 6, 0, 1] }\nx = "fixed"\n',
                 "boundary.condition[0].group = box [5, 6, 0, 1] m: holds no node of the outer boundary; check its "
                 "name or its box", id="empty-box"),
    pytest.param('[[boundary.condition]]\ngroup = { box = [0, 0, 0, 0] }\nnormal = { pressure = "1 MPa" }\n',
                 'boundary.condition[0]: group box [0, 0, 0, 0] m has no boundary edge (an outer edge with both '
                 'end nodes in the group) for a pressure to act on', id="no-edge"),
    pytest.param('[[boundary.condition]]\ngroup = "top"\nx = { pressure = "1 MPa" }\n',
                 'boundary.condition[0].x = { pressure = "1 MPa" }: a pressure acts along the normal: write '
                 'normal = { pressure = ... }, or a traction here', id="pressure-on-x"),
    pytest.param('[[boundary.condition]]\ngroup = "top"\nnormal = { traction = "1 MPa", follower = true }\n',
                 'boundary.condition[0].normal.follower = true: true only with a pressure (a follower pressure acts '
                 'on the current normal): write { pressure = "1 MPa", follower = true }, or remove follower',
                 id="follower-traction"),
    pytest.param('[[boundary.condition]]\ngroup = { box = [0.5, 1, 1.5, 2] }\nnormal = "fixed"\n',
                 'boundary.condition[0].normal: the group turns a corner at node 14 at (1, 2) m (an edge normal '
                 '45 deg from the node normal, more than 30): a roller there has no one direction; split the group '
                 'at the corner (a box can leave it out) and hold the corner with x and y', id="roller-corner"),
    pytest.param('[[boundary.condition]]\ngroup = "left"\nnormal = "fixed"\n'
                 '[[boundary.condition]]\ngroup = "top"\nx = { velocity = "1 m/s" }\n',
                 'boundary.condition[0] (group "left", normal = fixed) and boundary.condition[1] (group "top", '
                 'x = velocity) fight over the x velocity of node 12 at (0, 2) m', id="fight-rotated-global"),
    pytest.param('[[boundary.condition]]\ngroup = "left"\nnormal = "fixed"\n'
                 '[[boundary.condition]]\ngroup = "left"\nnormal = { velocity = "1 m/s" }\n',
                 'boundary.condition[1] (group "left", normal = velocity) and boundary.condition[0] (group "left", '
                 'normal = fixed) fight over the rotated velocity (directions 0.0 deg apart) of node 0 at (0, 0) m',
                 id="fight-rotated"),
    pytest.param('[[boundary.condition]]\ngroup = "base"\nabsorbing = true\n'
                 '[[boundary.condition]]\ngroup = "left"\ntangential = { velocity = "1 m/s" }\n',
                 'boundary.condition[0] (group "base", absorbing) and boundary.condition[1] (group "left", '
                 'tangential = velocity) fight over the velocity (dashpots on a moving rotated constraint) of '
                 'node 0 at (0, 0) m', id="fight-dashpot-rotated"),
    pytest.param('[[boundary.condition]]\ngroup = { box = [0, 0, 0, 0] }\nnormal = "fixed"\n',
                 'boundary.condition[0] (group box [0, 0, 0, 0] m, normal = fixed): node 0 at (0, 0) m ends no '
                 'boundary edge of the group, so it has no normal; use a group whose nodes all lie on its edges '
                 '(or a box that holds them)', id="roller-no-edge"),
    pytest.param('[[boundary.condition]]\ngroup = "top"\nnormal = { pressure = "1 MPa", follower = "yes" }\n',
                 'boundary.condition[0].normal.follower = "yes": must be true (along the current normal) or false (the '
                 'reference normal, the default), without quotes', id="follower-not-bool"),
    pytest.param('[[boundary.condition]]\ngroup = "top"\ny = "fix"\n',
                 'boundary.condition[0].y = "fix": must be "fixed", "free" or a table such as '
                 '{ velocity = "-0.1 m/s" }, { traction = "1 MPa" } or { pressure = "1 MPa" }', id="bad-word"),
    pytest.param('[[boundary.condition]]\ngroup = "top"\ny = { traction = "1 MPa", history = { table = '
                 '[[0, 0], ["2 ms", 1], ["1 ms", 0]] } }\n',
                 'boundary.condition[0].y.history.table = [[0, 0], ["2 ms", 1], ["1 ms", 0]]: times must be strictly '
                 'increasing', id="table-order"),
    pytest.param('[[boundary.condition]]\ngroup = "top"\ny = { traction = "1 MPa", history = { ramp = "-1 ms" } }\n',
                 'boundary.condition[0].y.history.ramp = "-1 ms": must be greater than 0 s', id="negative-ramp"),
    pytest.param('[[boundary.condition]]\ngroup = 3\nx = "fixed"\n',
                 'boundary.condition[0].group = 3: must be a group name, e.g. "top", or a box: '
                 '{ box = [x0, x1, y0, y1] }', id="group-number"),
    pytest.param('[[boundary.condition]]\ngroup = "top"\ny = 1\n',
                 'boundary.condition[0].y = 1: must be "fixed", "free" or a table such as', id="direction-number"),
    pytest.param('[[boundary.condition]]\ngroup = "top"\n',
                 "boundary.condition[0].x: the condition prescribes nothing: give x, y, normal, tangential, "
                 "initial_traction or absorbing = true", id="nothing"),
    pytest.param('[[boundary.condition]]\ngroup = "top"\nabsorbing = true\ny = "fixed"\n',
                 "boundary.condition[0].absorbing = true: dashpots act on free degrees of freedom, and y is fixed "
                 "here: remove one", id="absorbing-fixed"),
]


@pytest.mark.parametrize(("conditions", "message"), BAD)
def test_bad_condition_is_reported_exactly(tmp_path, conditions, message):
    assert_user_error(_validate(tmp_path, conditions), message)


def test_block_dimensions_are_named_when_missing_or_misplaced(tmp_path):
    deck = tmp_path / "block.toml"
    deck.write_text(BLOCK.replace('width = "1 m"', 'length = "1 m"'), encoding="utf-8")
    assert_user_error(runner.invoke(app, ["validate", str(deck)]),
                      'geometry.length = "1 m": only read when kind = "layer" (kind is "block"): remove it, or set '
                      'kind = "layer"')
    deck.write_text(BLOCK.replace('width = "1 m"\n', ''), encoding="utf-8")
    assert_user_error(runner.invoke(app, ["validate", str(deck)]),
                      'geometry.width: required for a generated mesh (mesh.kind = "right")')
    deck.write_text(BLOCK.replace('size = "0.5 m"', 'size = "3 m"'), encoding="utf-8")
    assert_user_error(runner.invoke(app, ["validate", str(deck)]),
                      'mesh.size = "3 m": must be smaller than geometry.height (2 m)')


def test_agreeing_constraints_at_a_corner_are_one(tmp_path):
    """"fixed" from two groups meeting at a corner, and a condition repeating the shorthand's
    support, do not fight."""
    result = _validate(tmp_path, '[boundary]\nbase = "roller"\n[[boundary.condition]]\ngroup = "left"\nx = "fixed"\n'
                                 '[[boundary.condition]]\ngroup = "base"\nx = "fixed"\ny = "fixed"\n')
    assert result.exit_code == 0, result.output
    assert 'boundary.condition[1] on group "base" (3 nodes, 2 edges): x fixed, y fixed' in result.output


def test_rollers_meet_orthogonal_constraints_at_a_corner(tmp_path):
    """Rollers on the left side and the top (normals (-1, 0) and (0, 1): orthogonal) share the
    corner (0, 2), and a roller on the left side meets y = "fixed" of the base at (0, 0): both are
    accepted, the corners then held in x and y."""
    result = _validate(tmp_path, '[[boundary.condition]]\ngroup = "left"\nnormal = "fixed"\n'
                                 '[[boundary.condition]]\ngroup = "top"\nnormal = { velocity = "-1 m/s" }\n'
                                 '[[boundary.condition]]\ngroup = "base"\ny = "fixed"\n')
    assert result.exit_code == 0, result.output
    assert 'boundary.condition[0] on group "left" (5 nodes, 4 edges): normal fixed' in result.output
    assert 'boundary.condition[1] on group "top" (3 nodes, 2 edges): normal velocity -1' in result.output


def test_block_supports_default_to_free_and_the_deck_round_trips(tmp_path):
    path = tmp_path / "block.toml"
    path.write_text(BLOCK + '[[boundary.condition]]\ngroup = { box = [0, 1, 0, 0] }\nabsorbing = true\n'
                    '[[boundary.condition]]\ngroup = "top"\nnormal = { pressure = "1 MPa", history = { table = '
                    '[[0, 0], ["1 ms", 1]] } }\nx = "free"\n', encoding="utf-8")
    deck = load_deck(path)
    assert (deck.boundary.base, deck.boundary.sides) == ("free", "free")
    resolved = resolved_deck_dict(deck)
    assert resolved["boundary"]["condition"][1] == {
        "group": "top", "x": "free", "normal": {"pressure": 1e6, "history": {"table": [[0.0, 0.0], [0.001, 1.0]]}},
        "absorbing": False}
    again = tmp_path / "resolved.toml"
    again.write_text(tomli_w.dumps(resolved), encoding="utf-8")
    assert load_deck(again) == deck


def test_history_has_the_condition_columns_only_with_conditions(tmp_path):
    path = tmp_path / "block.toml"
    path.write_text(BLOCK + '[[boundary.condition]]\ngroup = "base"\ny = "fixed"\n[[boundary.condition]]\n'
                    'group = "top"\nnormal = { pressure = "1 MPa", history = { ramp = "0.5 ms" } }\n', encoding="utf-8")
    result = runner.invoke(app, ["run", str(path), "--out", str(tmp_path / "run"), "--quiet"])
    assert result.exit_code == 0, result.output
    with open(tmp_path / "run" / "history.csv", newline="") as file:
        rows = list(csv.DictReader(file))
    assert list(rows[0]) == [name for name, _, _ in HISTORY_COLUMNS + CONDITION_COLUMNS]
    last = rows[-1]
    assert float(last["load_work"]) > 0
    assert float(last["external_work"]) == pytest.approx(float(last["load_work"]), rel=1e-12)
    # the balance closes to the corotational elements' nonlinearity, O(strain): 2.5e-6 at this
    # strain of 1e-3 (linear in the load; tests/verification/test_boundary_conditions.py)
    assert float(last["relative_energy_error"]) < 2.5e-5
    plain = tmp_path / "plain.toml"
    plain.write_text(BLOCK + '[boundary]\nbase = "bonded"\n', encoding="utf-8")
    result = runner.invoke(app, ["run", str(plain), "--out", str(tmp_path / "plain"), "--quiet"])
    assert result.exit_code == 0, result.output
    header = (tmp_path / "plain" / "history.csv").read_text().splitlines()[0]
    assert header == ",".join(name for name, _, _ in HISTORY_COLUMNS)


def test_a_gmsh_physical_line_is_a_group_for_conditions(tmp_path):
    """A Gmsh 2.2 file's physical line "loaded" (the top edges with x <= 0.5 m) carries a
    pressure: its nodes, and only they, are loaded, with p L / 2 per edge end; a misspelt
    name lists the file's groups."""
    import meshio
    import numpy as np

    from fragdem.conditions import condition_bundle
    from fragdem.mesh import layer_mesh
    from tests.conftest import load_model

    mesh = layer_mesh(1.0, 0.5, 0.25, "right")
    top = np.sort(mesh.groups["top"])
    top = top[np.argsort(mesh.nodes[top, 0])]
    line = np.column_stack([top[:-1], top[1:]])[mesh.nodes[top[1:], 0] <= 0.5 + 1e-12]
    points = np.column_stack([mesh.nodes, np.zeros(mesh.n_nodes)])
    cells = [("line", line), ("triangle", mesh.triangles)]
    physical = [np.full(len(line), 7), np.full(len(mesh.triangles), 8)]
    meshio.write(tmp_path / "plate.msh", meshio.Mesh(
        points, cells, cell_data={"gmsh:physical": physical, "gmsh:geometrical": physical},
        field_data={"loaded": np.array([7, 1]), "body": np.array([8, 2])}), file_format="gmsh22", binary=False)
    deck = BLOCK.replace('kind = "right"\nsize = "0.5 m"', 'kind = "file"\nfile = "plate.msh"').replace(
        'width = "1 m"\nheight = "2 m"\n', "")
    text = deck + '[[boundary.condition]]\ngroup = "loaded"\nnormal = { pressure = "1 MPa" }\n'
    _, model = load_model(text, tmp_path)
    bundle = condition_bundle(model.conditions, model.triangles, np.arange(model.n_nodes), model.dof_kind)
    loaded = np.unique(line)
    assert np.array_equal(np.sort(bundle.load_node), np.sort(loaded))
    assert np.isclose(bundle.load_force[:, 1].sum(), -1e6 * 0.5)
    (tmp_path / "bad.toml").write_text(text.replace('"loaded"', '"loadd"'), encoding="utf-8")
    assert_user_error(runner.invoke(app, ["validate", str(tmp_path / "bad.toml")]),
                      'boundary.condition[0].group = "loadd": no such group; the mesh has "base", "left", "right", '
                      '"top", "loaded"; did you mean "loaded"?')


PLATE = """\
[geometry]
kind = "plate"
width = "1 m"
height = "1 m"
hole = { radius = "0.1 m", size = "0.05 m" }
[mesh]
kind = "unstructured"
size = "0.2 m"
[material]
density = "2000 kg/m^3"
youngs_modulus = "1 GPa"
poissons_ratio = 0.25
[solver]
end_time = "1 ms"
[[boundary.condition]]
group = "hole"
normal = "fixed"
[[boundary.condition]]
group = { box = [0.55, 0.7, 0.3, 0.7] }
normal = { velocity = "1 m/s" }
"""


def test_rotated_constraints_at_an_angle_fight(tmp_path):
    """A box over the right half of a hole on a roller, pushing along the normal: inside the
    box the two normals agree in direction but not in velocity (0 deg apart), and at the box's
    end nodes its normal (of one edge) departs from the hole's (of two) by half the angle
    between edges; both are refused, naming both conditions."""
    deck = tmp_path / "plate.toml"
    deck.write_text(PLATE, encoding="utf-8")
    result = runner.invoke(app, ["validate", str(deck)])
    text = " ".join(result.output.split())
    assert result.exit_code == 1, result.output
    assert ('boundary.condition[1] (group box [0.55, 0.7, 0.3, 0.7] m, normal = velocity) and boundary.condition[0] '
            '(group "hole", normal = fixed) fight over the rotated velocity (directions 0.0 deg apart)') in text
    angled = text.split("fight over the rotated velocity (directions ")
    assert any(not part.startswith("0.0 deg") for part in angled[1:]), result.output
