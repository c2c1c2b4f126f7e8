"""A deck whose mesh comes from a Gmsh file runs end to end."""

import meshio
import numpy as np
from typer.testing import CliRunner

from fragdem.cli import app
from fragdem.mesh import layer_mesh
from tests.conftest import SMALL_DECK


def test_gmsh_file_mesh_validates_and_runs(tmp_path):
    mesh = layer_mesh(12.0, 2.0, 0.5, "unstructured")
    points = np.column_stack([mesh.nodes, np.zeros(mesh.nodes.shape[0])])
    meshio.write(tmp_path / "layer.msh", meshio.Mesh(points, [("triangle", mesh.triangles)]),
                 file_format="gmsh22", binary=False)
    deck = SMALL_DECK.replace('kind = "crossed"\nsize = "0.5 m"', 'kind = "file"\nfile = "layer.msh"')
    path = tmp_path / "file.toml"
    path.write_text(deck, encoding="utf-8")
    runner = CliRunner()
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 0, result.output
    assert f"{mesh.triangles.shape[0]} elements" in result.output
    result = runner.invoke(app, ["run", str(path), "--out", str(tmp_path / "run"), "--quiet"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "run" / "frames" / "frame_0004.vtu").is_file()
