"""The Python API (fragdem.api): the example of docs/api.md runs as written, open_run reads a
run directory, errors are fragdem exceptions, and a script's run holds BLAS to one thread."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys

import pytest

import fragdem
from fragdem.api import RunOpenError, default_run_dir
from tests.conftest import CASES, REPOSITORY

DOC = REPOSITORY / "docs" / "api.md"


def python_blocks(path) -> list[str]:
    """The ```python code blocks of a Markdown file, in order."""
    return re.findall(r"^```python\n(.*?)^```", path.read_text(encoding="utf-8"), flags=re.S | re.M)


@pytest.fixture(scope="module")
def documented_run(tmp_path_factory):
    """docs/api.md's code blocks executed in order from a folder holding a copy of cases/;
    returns the namespace they leave and the folder."""
    folder = tmp_path_factory.mktemp("api")
    shutil.copytree(CASES, folder / "cases")
    blocks = python_blocks(DOC)
    assert len(blocks) >= 2, "docs/api.md lost its example"
    namespace: dict = {}
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(folder)
        for block in blocks:
            exec(compile(block, str(DOC), "exec"), namespace)
    return namespace, folder


def test_the_documented_example_runs(documented_run):
    namespace, folder = documented_run
    run = namespace["run"]
    assert run.path == folder / "runs" / "elastic-coarse"
    assert (run.path / "summary.json").is_file()
    assert run.summary["status"] == "finished"
    history = namespace["history"]
    assert list(history["step"])[-1] == run.summary["steps"]
    assert history["indenter_force"].max() > 0
    assert len(run.times) == 5 and run.times[0] == 0.0 and run.times[-1] == pytest.approx(0.004)
    assert namespace["mesh"].n_cells == run.summary["n_elements"]
    fragments = namespace["fragments"]
    assert len(fragments) == 1 and set(fragments["frame"]) == {4}    # elastic: one body
    assert fragments["area"].sum() == pytest.approx(24.0)             # the 12 m x 2 m layer
    assert run.deck["mesh"]["size"] == 0.5
    assert run.deck["solver"]["end_time"] == pytest.approx(0.004)


def test_frames_count_from_either_end(documented_run):
    namespace, folder = documented_run
    run = fragdem.open_run(folder / "runs" / "elastic-coarse")
    assert run.frame(0).n_points == run.frame(-5).n_points
    assert list(run.fragments(0)["frame"]) == [0]
    for index in (5, -6):
        with pytest.raises(RunOpenError, match=r"frame .* out of range: the run has 5 frame\(s\); valid frames "
                                               r"are 0\.\.4"):
            run.frame(index)
    with pytest.raises(RunOpenError, match="frame index must be an integer, not 'last'"):
        run.fragments("last")


def test_a_frame_is_the_deformed_mesh_with_its_reference_positions(documented_run):
    """Run.frame: the file's points (reference positions) plus its displacement, the file's
    points kept as reference_position."""
    import meshio
    import numpy as np

    namespace, folder = documented_run
    run = fragdem.open_run(folder / "runs" / "elastic-coarse")
    mesh = run.frame(-1)
    stored = meshio.read(run.path / "frames" / "frame_0004.vtu")
    assert np.array_equal(mesh.point_data["reference_position"], stored.points)
    assert np.array_equal(mesh.points, stored.points + stored.point_data["displacement"])
    assert np.abs(stored.point_data["displacement"]).max() > 0           # the indenter has pressed in
    assert np.array_equal(mesh.point_data["node_id"], np.arange(mesh.n_points))


def test_open_run_refuses_what_is_not_a_run(tmp_path):
    with pytest.raises(RunOpenError, match="does not exist"):
        fragdem.open_run(tmp_path / "nowhere")
    with pytest.raises(RunOpenError, match="not a run directory written by fragdem"):
        fragdem.open_run(tmp_path)
    (tmp_path / "deck.resolved.toml").write_text("[meta]\ntitle = 'x'\n", encoding="utf-8")
    run = fragdem.open_run(tmp_path)
    with pytest.raises(RunOpenError, match="history.csv does not exist yet"):
        run.history
    (tmp_path / "deck.resolved.toml").write_text("[meta\n", encoding="utf-8")
    with pytest.raises(RunOpenError, match="deck.resolved.toml: damaged"):
        run.deck


def test_default_run_directory_is_that_of_the_command():
    assert default_run_dir("cases/brazilian.toml") == fragdem.api.Path("runs/brazilian")


def test_a_script_run_holds_blas_to_one_thread(monkeypatch, small_deck, tmp_path):
    """run_deck goes through fragdem.run.execute, so the run sees one BLAS thread."""
    import fragdem.run
    from threadpoolctl import threadpool_info

    seen = {}

    def record(deck, model, run_dir, n_threads, quiet, *stop_after):
        seen["blas"] = [pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"]
        seen["environment"] = os.environ.get("OPENBLAS_NUM_THREADS")
        raise fragdem.run.RunError(["stopped by the test"])

    monkeypatch.setattr(fragdem.run, "_execute", record)
    with pytest.raises(fragdem.run.RunError, match="stopped by the test"):
        fragdem.run_deck(small_deck, out=tmp_path / "run")
    assert seen["environment"] == "1"
    assert seen["blas"] and set(seen["blas"]) == {1}


def test_an_invalid_deck_raises_the_deck_error(small_deck, tmp_path):
    from fragdem.deck import DeckError

    with pytest.raises(DeckError) as caught:
        fragdem.run_deck(small_deck, out=tmp_path / "run", overrides=["mesh.sise=0.1"])
    assert any("mesh.sise" in message and "did you mean 'size'" in message for message in caught.value.errors)
    assert not (tmp_path / "run").exists()


def test_importing_fragdem_stays_light():
    code = ("import sys, fragdem; fragdem.open_run; "
            "print(sorted(m for m in ('numba', 'pyvista', 'pandas', 'matplotlib') if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPOSITORY,
                            env={**os.environ, "PYTHONPATH": str(REPOSITORY)})
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"
