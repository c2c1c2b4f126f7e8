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
COMPARED = ["history.csv", "fragments.csv", "series.pvd", "cracks.pvd", "indenter.pvd", "run.pvd",
            "frames/frame_0010.vtu", "cracks/cracks_0010.vtu", "frames/frame_0005.vtu", "frames/frame_0010.vtm",
            "indenter/indenter_0010.vtu"]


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
    assert not (whole / "checkpoint.npz").exists()      # a finished run keeps none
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
    assert nothing.exit_code == 1 and "no checkpoint.npz" in " ".join(nothing.output.split())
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


def test_a_full_disk_stops_the_run_cleanly_and_keeps_what_was_written(small_deck, tmp_path, monkeypatch):
    """The disk fills up while the third frame is written: the run reports it (exit code 1, no
    traceback), the frames before it and the PVD index are complete, and history.csv holds
    whole rows only."""
    import errno

    import meshio

    import fragdem.run_frames as frames_module

    calls = {"frames": 0}
    real_write_vtu = frames_module.write_vtu

    def filling_write_vtu(path, *args, **kwargs):
        if path.parent.name == "frames":
            calls["frames"] += 1
            if calls["frames"] == 3:
                raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real_write_vtu(path, *args, **kwargs)

    monkeypatch.setattr(frames_module, "write_vtu", filling_write_vtu)
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet"])
    text = " ".join(result.output.split())
    assert result.exit_code == 1 and "No space left on device" in text and "Traceback" not in result.output
    for index in ("series.pvd", "run.pvd"):                 # both indexes list the complete frames only
        assert (out / index).read_text().count("<DataSet") == 2
    assert not (out / "frames" / "frame_0002.vtm").exists()
    for name in ("frame_0000.vtu", "frame_0001.vtu"):
        assert meshio.read(out / "frames" / name).points.shape[0] > 0
    lines = (out / "history.csv").read_bytes().split(b"\r\n")
    assert lines[-1] == b"" and all(len(line.split(b",")) == len(lines[0].split(b",")) for line in lines[:-1])


def test_a_row_that_does_not_fit_on_the_disk_is_cut_back(tmp_path):
    """fragdem.output.history.RowFile: a write that fails half-way leaves the file as it was."""
    import errno

    from fragdem.output.history import RowFile

    path = tmp_path / "rows.csv"
    rows = RowFile(path, "a,b\r\n")
    rows.append("1,2\r\n")
    real = rows._file

    class FillingFile:
        def write(self, data):
            real.write(bytes(data[: len(data) // 2]))
            raise OSError(errno.ENOSPC, "No space left on device")

        def __getattr__(self, name):
            return getattr(real, name)

    rows._file = FillingFile()
    with pytest.raises(OSError):
        rows.append("3,4\r\n")
    rows._file = real
    rows.append("5,6\r\n")
    rows.close()
    assert path.read_bytes() == b"a,b\r\n1,2\r\n5,6\r\n"


def test_an_unwritable_run_directory_is_refused_clearly(small_deck, tmp_path):
    """A run directory that cannot be created (here under a regular file, which fails for
    every user, root included) or that is a file: exit code 1, the path and the reason."""
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a directory")
    for out, expected in ((blocker / "run", "cannot create the run directory"),
                          (blocker, "exists and is not a directory")):
        result = runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet"])
        text = " ".join(result.output.split())
        assert result.exit_code == 1 and expected in text and str(out) in text, text
        assert "Traceback" not in result.output
    assert blocker.read_text() == "not a directory"


class _RunsCode:
    """Unpickling this writes a marker file: the stand-in for a payload that runs code."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


@pytest.mark.parametrize("name", ["checkpoint.npz", "checkpoint.pkl"])
@pytest.mark.parametrize("crafted", ["pickle", "npz with an object array"])
def test_resume_of_a_crafted_checkpoint_runs_no_code(small_deck, tmp_path, name, crafted):
    """A run directory someone sends: an interrupted run whose checkpoint is a pickle (or an npz
    holding a pickled object array) that would create a file when unpickled. ``--resume``
    refuses it with a message naming the file, and the file is never created."""
    import io
    import pickle

    import numpy as np

    out = tmp_path / "run"
    assert runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet"]).exit_code == 0
    (out / "summary.json").unlink()
    (out / "status.json").write_text(json.dumps({"status": "interrupted", "step": 5}))
    marker = tmp_path / "code-ran"
    if crafted == "pickle":
        data = pickle.dumps(_RunsCode(marker))
    else:
        buffer = io.BytesIO()
        np.savez(buffer, payload=np.array([_RunsCode(marker)], dtype=object))
        data = buffer.getvalue()
    (out / name).write_bytes(data)
    refused = runner.invoke(app, ["run", "--resume", str(out)])
    output = " ".join(refused.output.split())
    assert refused.exit_code == 1 and name in output and "Traceback" not in output
    assert not marker.exists()
