"""``fragdem validate`` beyond the model summary: the cost estimate, a warning when nothing
loads the model, the groups of a file mesh and where they came from, and warnings about a
file mesh's extent (against [geometry], and millimetres read as metres)."""

from __future__ import annotations

import re

import meshio
import numpy as np
from typer.testing import CliRunner

from fragdem.cli import app
from fragdem.mesh import layer_mesh
from fragdem.preflight import extent_warnings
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


def test_a_fragmenting_run_is_costed_at_the_fragmenting_rate():
    text = validate(INDENTATION_CASE)
    assert "38400 elements x 14099 steps = 5.41e+08 element-steps; about 108 s at 5 M element-steps/s " \
           "(a fragmenting run, 2 threads, measured on a 2-core machine" in text


def test_nothing_loading_the_model_is_warned(tmp_path):
    unloaded = SMALL_DECK[: SMALL_DECK.index("[indenter]")] + SMALL_DECK[SMALL_DECK.index("[boundary]"):]
    path = tmp_path / "unloaded.toml"
    path.write_text(unloaded, encoding="utf-8")
    text = validate(path)
    assert ("Warning: nothing loads the model: there is no [indenter], no moving [[platen]] and solver.gravity "
            "is 0") in text
    assert "Deck is valid." in text
    assert "nothing loads" not in validate(path, "--set", "solver.gravity=9.81")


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


def test_extent_rules():
    assert extent_warnings(4.0, 1.0, 4.0, 1.0) == []
    assert extent_warnings(4.002, 1.0, 4.0, None) == []          # within 1e-3
    assert extent_warnings(40.0, 10.0, None, None) == []          # a large body, no geometry to compare
    assert len(extent_warnings(4.01, 1.0, 4.0, 1.0)) == 1
