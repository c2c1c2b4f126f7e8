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


def test_bodies_touching_at_one_vertex_are_refused(tmp_path):
    """Two triangles sharing only a node (a "bow tie") cannot be told apart by fragments
    (which connect through edges): the model build refuses them, naming the node."""
    points = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.5, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    meshio.write(tmp_path / "bowtie.vtu", meshio.Mesh(points, [("triangle", np.array([[0, 1, 2], [2, 3, 4]]))]))
    deck = SMALL_DECK.replace('kind = "crossed"\nsize = "0.5 m"', 'kind = "file"\nfile = "bowtie.vtu"')
    deck = deck[: deck.index("[indenter]")] + deck[deck.index("[boundary]"):]
    path = tmp_path / "bowtie.toml"
    path.write_text(deck, encoding="utf-8")
    result = CliRunner().invoke(app, ["validate", str(path)])
    assert result.exit_code == 1
    assert "node(s) 2 join bodies at a single vertex" in " ".join(result.output.split())


def test_unstructured_min_angle_reaches_the_mesher(small_deck):
    runner = CliRunner()
    angles = []
    for angle in ("20 deg", "33 deg"):
        result = runner.invoke(app, ["validate", str(small_deck), "--set", "mesh.kind=unstructured",
                                     "--set", f"mesh.min_angle={angle}"])
        assert result.exit_code == 0, result.output
        angles.append(float(result.output.split("min angle ")[1].split(" deg")[0]))
    assert angles[0] >= 20.0 and angles[1] >= 33.0 and angles[1] > angles[0]
