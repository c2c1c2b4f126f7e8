"""``fragdem validate`` beyond the model summary: the cost estimate, a warning when nothing
loads the model, the groups of a file mesh and where they came from, and warnings about a
file mesh's extent (against the sizes [geometry] gives its kind, and millimetres read as
metres)."""

from __future__ import annotations

import re

import meshio
import numpy as np
from typer.testing import CliRunner

from fragdem.cli import app
from fragdem.mesh import layer_mesh
from fragdem.deck.geometry import KIND_KEYS
from fragdem.preflight import EXTENT_KEYS, extent_warnings
from tests.conftest import CASES, INDENTATION_CASE, SMALL_DECK

runner = CliRunner()
FILE_CASE = CASES / "file-mesh.toml"


def validate(*args) -> str:
    result = runner.invoke(app, ["validate", *map(str, args)])
    assert result.exit_code == 0, result.output
    return " ".join(result.output.split())


def test_cost_is_elements_times_steps_at_the_stated_rate(small_deck):
    text = validate(small_deck)
    found = re.search(r"Cost: (\d+) elements x (\d+) steps = ([\d.e+]+) element-steps", text)
    assert found, text
    elements, steps, product = int(found[1]), int(found[2]), float(found[3])
    assert f"Mesh: crossed, size 0.5 m: " in text and f"{elements} elements" in text
    assert re.search(rf"Steps: {steps} to t =", text)
    assert product == float(f"{elements * steps:.3g}")
    assert "at 20 M element-steps/s (a run that does not fragment, 2 threads, measured on a 2-core machine" in text


def _interior_edges(triangles) -> int:
    """Edges shared by two triangles, counted edge by edge (independently of preflight)."""
    seen = {}
    for a, b, c in triangles.tolist():
        for edge in ((a, b), (b, c), (c, a)):
            key = frozenset(edge)
            seen[key] = seen.get(key, 0) + 1
    return sum(count == 2 for count in seen.values())


def _cost(text: str) -> re.Match:
    found = re.search(r"Cost: (\d+) elements x (\d+) steps = ([\d.e+]+) element-steps; (?:about )?(.+?) at 5 M "
                      r"element-steps/s \(a fragmenting run, 2 threads, measured on a 2-core machine\), plus up to "
                      r"(.+?) of crack insertions \(at most (\d+), as many as the interior edges or the steps, "
                      r"whichever are fewer, at about 10 ms each, measured on 362 to 153,600 elements\): in all "
                      r"from (.+?) to (.+?), nearer the first on a large mesh and the second on a small one that "
                      r"breaks much \(more on a loaded machine", text)
    assert found, text
    return found


def test_a_fragmenting_run_is_costed_as_a_range_up_to_its_most_insertions():
    """The Fig. 3 case: the step loop at 5 M element-steps/s (108 s), and at most one insertion
    per step (14,099, fewer than its interior edges) at 10 ms each (141 s) on top."""
    text = validate(INDENTATION_CASE)
    found = _cost(text)
    assert found[1] == "38400" and found[2] == "14099" and found[3] == "5.41e+08" and found[4] == "108 s"
    assert found[6] == "14099" and found[5] == "2 min"
    assert found[7] == "108 s" and found[8] == "4 min"          # 108 s + 141 s = 249 s


def test_a_small_mesh_that_can_break_is_costed_by_its_insertions(tmp_path):
    """cases/file-mesh.toml, 362 elements, 1233 steps: the step loop alone is under a second
    (0.09 s at 5 M element-steps/s), but the run takes seconds (measured 1.6-3.2 s of step
    loop and 95 insertions, 0.5-0.7 s of it the loop): the range ends at as many insertions
    as the mesh has interior edges (fewer than the steps), 10 ms each. The elastic scheme on
    the same mesh cannot crack, so it gets no insertion term."""
    from fragdem.deck import load_deck
    from fragdem.model import build_model
    from fragdem.preflight import INSERTION_SECONDS, max_insertions

    text = validate(FILE_CASE)
    found = _cost(text)
    model = build_model(load_deck(FILE_CASE), deck_path=FILE_CASE)
    interior = _interior_edges(model.triangles)
    assert int(found[1]) == model.n_elements == 362 and int(found[2]) == model.n_steps
    assert interior < model.n_steps and int(found[6]) == interior == max_insertions(model)
    assert found[4] == "under a second" and found[7] == "under a second"
    assert found[5] == f"{interior * INSERTION_SECONDS:.0f} s" == found[8]
    elastic = validate(FILE_CASE, "--set", "fracture.scheme='elastic'")
    assert "crack insertions" not in elastic and "a run that does not fragment" in elastic


def test_the_most_insertions_are_the_steps_when_they_are_fewer(tmp_path):
    from fragdem.deck import load_deck
    from fragdem.model import build_model
    from fragdem.preflight import max_insertions

    deck = load_deck(FILE_CASE, ["solver.end_time=0.002 s"])
    model = build_model(deck, deck_path=FILE_CASE)
    assert model.n_steps < _interior_edges(model.triangles)
    assert max_insertions(model) == model.n_steps


def test_nothing_loading_the_model_is_warned(tmp_path):
    unloaded = SMALL_DECK[: SMALL_DECK.index("[indenter]")] + SMALL_DECK[SMALL_DECK.index("[boundary]"):]
    path = tmp_path / "unloaded.toml"
    path.write_text(unloaded, encoding="utf-8")
    text = validate(path)
    assert ("Warning: nothing loads the model: there is no [indenter], no moving [[platen]], no load or velocity in "
            "[[boundary.condition]], no initial velocity and solver.gravity is 0") in text
    assert "Deck is valid." in text
    assert "nothing loads" not in validate(path, "--set", "solver.gravity=9.81")
    pushed = tmp_path / "pushed.toml"
    pushed.write_text(unloaded + '[[boundary.condition]]\ngroup = "top"\nnormal = { pressure = "1 MPa" }\n',
                      encoding="utf-8")
    assert "nothing loads" not in validate(pushed)
    moving = tmp_path / "moving.toml"
    moving.write_text(unloaded + '[initial.velocity]\nuniform = ["0 m/s", "-1 m/s"]\n', encoding="utf-8")
    assert "nothing loads" not in validate(moving)


def test_a_loaded_model_has_no_warning(small_deck):
    assert "Warning" not in validate(small_deck)


def test_file_mesh_groups_are_listed_with_their_source():
    text = validate(FILE_CASE)
    assert ("Groups: base 21 nodes (from the file), left 6 nodes (from the file's 'sides'), right 6 nodes "
            "(from the file's 'sides'), top 21 nodes (from the file)") in text
    assert "Extent: 4 m x 1 m" in text
    assert "Warning" not in text


def _write_layer(path, scale=1.0):
    """A 4 m x 1 m layer with no physical groups, its coordinates times ``scale``."""
    mesh = layer_mesh(4.0, 1.0, 0.25, "crossed")
    points = np.column_stack([scale * mesh.nodes, np.zeros(len(mesh.nodes))])
    meshio.write(path, meshio.Mesh(points, [("triangle", mesh.triangles)]), file_format="gmsh22", binary=False)


def _deck(tmp_path, geometry: str) -> str:
    text = (SMALL_DECK.replace('kind = "crossed"\nsize = "0.5 m"', 'kind = "file"\nfile = "layer.msh"')
            .replace('width = "2.4 m"', 'width = "0.8 m"'))
    text = re.sub(r'length = "12 m"\nthickness = "2 m"\n', geometry, text)
    path = tmp_path / "deck.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_sides_from_the_bounding_box_are_named(tmp_path):
    _write_layer(tmp_path / "layer.msh")
    text = validate(_deck(tmp_path, 'length = "4 m"\nthickness = "1 m"\n'))
    assert "base 17 nodes (from the bounding box)" in text and "top 17 nodes (from the bounding box)" in text
    assert "Warning: the mesh file defines no physical line 'base', 'left', 'right', 'top'" in text


def test_extent_against_the_geometry(tmp_path):
    _write_layer(tmp_path / "layer.msh")
    text = validate(_deck(tmp_path, 'length = "5 m"\nthickness = "1 m"\n'))
    assert "Warning: geometry.length = 5 m but the mesh file spans 4 m (0.8 times)" in text
    assert "geometry.thickness" not in text.split("Warning", 1)[1]


def test_a_mesh_in_millimetres_is_spotted(tmp_path):
    _write_layer(tmp_path / "layer.msh", scale=1000.0)
    with_geometry = validate(_deck(tmp_path, 'length = "4 m"\nthickness = "1 m"\n'))
    assert "geometry.length = 4 m but the mesh file spans 4000 m (1000 times); the file looks like it is " \
           "in millimetres" in with_geometry
    assert "geometry.thickness = 1 m but the mesh file spans 1000 m" in with_geometry
    without = validate(_deck(tmp_path, ""))
    assert "the mesh file spans 4000 m x 1000 m; the file looks like it is in millimetres" in without


def _block_deck(tmp_path, sizes: str) -> str:
    """The file-mesh deck with geometry.kind = "block" and ``sizes`` (width and height lines)."""
    path = _deck(tmp_path, sizes)
    path.write_text(path.read_text(encoding="utf-8").replace('kind = "layer"', 'kind = "block"'), encoding="utf-8")
    return path


def test_a_block_mesh_is_checked_against_width_and_height(tmp_path):
    _write_layer(tmp_path / "layer.msh")
    assert "Warning: geometry" not in validate(_block_deck(tmp_path, 'width = "4 m"\nheight = "1 m"\n'))
    text = validate(_block_deck(tmp_path, 'width = "4 m"\nheight = "1.5 m"\n'))
    assert "Warning: geometry.height = 1.5 m but the mesh file spans 1 m (0.6667 times); the mesh sets the " \
           "body, so correct geometry.height or the mesh file" in text
    assert "geometry.width" not in text.split("Warning", 1)[1]
    assert "geometry.length" not in text and "geometry.thickness" not in text


def test_a_block_mesh_in_millimetres_is_spotted(tmp_path):
    _write_layer(tmp_path / "layer.msh", scale=1000.0)
    with_geometry = validate(_block_deck(tmp_path, 'width = "4 m"\nheight = "1 m"\n'))
    assert "geometry.width = 4 m but the mesh file spans 4000 m (1000 times); the file looks like it is " \
           "in millimetres" in with_geometry
    assert "geometry.height = 1 m but the mesh file spans 1000 m (1000 times); the file looks like it is " \
           "in millimetres" in with_geometry
    without = validate(_block_deck(tmp_path, ""))
    assert "the mesh file spans 4000 m x 1000 m; the file looks like it is in millimetres" in without


def test_every_geometry_kind_has_its_extent_checked_or_refuses_a_mesh_file(tmp_path):
    """A kind [geometry] offers either names the sizes a file mesh is checked against (the
    x then the y size of its kind) or is refused with a mesh file before validate reports."""
    for kind, keys in KIND_KEYS.items():
        if kind in EXTENT_KEYS:
            assert set(EXTENT_KEYS[kind]) == set(keys) and len(keys) == 2, kind
            continue
        path = tmp_path / f"{kind}.toml"
        _write_layer(tmp_path / "m.msh")
        # every key a size, but a plate's hole, which is a table
        sizes = "".join(f'{key} = {{ radius = "0.1 m" }}\n' if key == "hole" else f'{key} = "1 m"\n' for key in keys)
        path.write_text(SMALL_DECK.replace('kind = "crossed"\nsize = "0.5 m"', 'kind = "file"\nfile = "m.msh"')
                        .replace('kind = "layer"\nlength = "12 m"\nthickness = "2 m"\n', f'kind = "{kind}"\n{sizes}'),
                        encoding="utf-8")
        result = runner.invoke(app, ["validate", str(path)])
        assert result.exit_code == 1, (kind, result.output)
        assert "mesh.kind" in result.output and f'geometry.kind = "{kind}"' in result.output, result.output


def test_extent_rules():
    layer = {"geometry.length": 4.0, "geometry.thickness": 1.0}
    assert extent_warnings(4.0, 1.0, layer) == []
    assert extent_warnings(4.002, 1.0, {"geometry.length": 4.0, "geometry.thickness": None}) == []  # within 1e-3
    assert extent_warnings(40.0, 10.0, {"geometry.width": None, "geometry.height": None}) == []  # large, nothing given
    assert len(extent_warnings(4.01, 1.0, layer)) == 1
    assert extent_warnings(1.0, 2.0, {"geometry.width": 1.0, "geometry.height": 4.0}) == [
        "geometry.height = 4 m but the mesh file spans 2 m (0.5 times); the mesh sets the body, so correct "
        "geometry.height or the mesh file"]
