"""Checkpoint and resume: a run stopped by SIGTERM and resumed ends bit for bit where the
uninterrupted run ends; refusals and ``fragdem info``."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fragdem.cli import app

runner = CliRunner()
CASE = Path(__file__).resolve().parents[2] / "cases" / "indentation.toml"
# the shipped brittle case, coarse and short: it fragments (cracks, contact between fragments,
# random shear-plane signs) within a few hundred steps
SETTINGS = ["--set", "mesh.size=0.2", "--set", "solver.end_time=0.03", "--set", "output.frames=10",
            "--set", "output.checkpoint_frames=2", "--quiet"]
COMPARED = ["history.csv", "fragments.csv", "series.pvd", "cracks.pvd", "indenter.pvd",
            "frames/frame_0010.vtu", "cracks/cracks_0010.vtu", "frames/frame_0005.vtu"]


def _fragdem(*args):
    return [sys.executable, "-m", "fragdem.cli", *map(str, args)]


def _status_step(run_dir: Path) -> int:
    try:
        return json.loads((run_dir / "status.json").read_text())["step"]
    except (OSError, ValueError, KeyError):
        return -1


@pytest.mark.slow
def test_a_run_stopped_by_sigterm_and_resumed_equals_the_uninterrupted_run(tmp_path):
    """Reference: the uninterrupted run of the same deck (fragdem/run.py docstring): every
    output file of the resumed run is byte-identical to it, whatever step the signal hit."""
    whole, stopped = tmp_path / "whole", tmp_path / "stopped"
    subprocess.run(_fragdem("run", CASE, "--out", whole, *SETTINGS), check=True, timeout=600)
    summary = json.loads((whole / "summary.json").read_text())
    assert summary["status"] == "finished" and summary["final"]["fragments"] > 10
    assert not (whole / "checkpoint.pkl").exists()      # a finished run keeps none
    n_steps = summary["steps"]

    process = subprocess.Popen(_fragdem("run", CASE, "--out", stopped, *SETTINGS), stderr=subprocess.PIPE,
                               text=True)
    deadline = time.monotonic() + 600
    while _status_step(stopped) < n_steps // 3 and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert process.poll() is None, "the run finished before it could be interrupted"
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=600)
    assert process.returncode == 3, stderr
    assert "fragdem run --resume" in " ".join(stderr.split())
    interrupted = json.loads((stopped / "summary.json").read_text())
    assert interrupted["status"] == "interrupted" and 0 < interrupted["steps"] < n_steps
    info = subprocess.run(_fragdem("info", stopped), capture_output=True, text=True, check=True).stdout
    assert "status:     interrupted" in info and f"step {interrupted['steps']}" in info

    subprocess.run(_fragdem("run", "--resume", stopped, "--quiet"), check=True, timeout=600)
    for name in COMPARED:
        assert (stopped / name).read_bytes() == (whole / name).read_bytes(), name
    resumed = json.loads((stopped / "summary.json").read_text())
    assert resumed["status"] == "finished" and resumed["resumed"] and resumed["final"] == summary["final"]
    assert "status:     finished" in runner.invoke(app, ["info", str(stopped)]).output


def test_resume_refuses_clearly(small_deck, tmp_path):
    out = tmp_path / "run"
    nothing = runner.invoke(app, ["run", "--resume", str(tmp_path / "absent")])
    assert nothing.exit_code == 1 and "no checkpoint.pkl" in " ".join(nothing.output.split())
    assert runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet"]).exit_code == 0
    finished = runner.invoke(app, ["run", "--resume", str(out)])
    assert finished.exit_code == 1 and "nothing to resume" in " ".join(finished.output.split())
    both = runner.invoke(app, ["run", str(small_deck), "--resume", str(out)])
    assert both.exit_code == 1 and "give no DECK" in " ".join(both.output.split())
    assert "Traceback" not in nothing.output + finished.output + both.output


def test_info_reports_a_killed_run_as_interrupted(small_deck, tmp_path):
    """A status.json left at "running" by a process that no longer exists (SIGKILL gives no
    chance to record anything) is reported as interrupted."""
    out = tmp_path / "run"
    assert runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet"]).exit_code == 0
    status = json.loads((out / "status.json").read_text())
    finished = runner.invoke(app, ["info", str(out)])
    assert finished.exit_code == 0 and "status:     finished" in finished.output
    assert "progress:   step" in finished.output and "checkpoint: none" in finished.output
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    status.update(status="running", pid=dead.pid)
    (out / "status.json").write_text(json.dumps(status))
    (out / "summary.json").unlink()
    killed = runner.invoke(app, ["info", str(out)])
    assert killed.exit_code == 0 and "status:     interrupted" in killed.output, killed.output
    bad = runner.invoke(app, ["info", str(tmp_path / "nowhere")])
    assert bad.exit_code == 1 and "no such directory" in bad.output
