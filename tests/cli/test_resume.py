"""Checkpoint and resume: a run stopped (by FRAGDEM_STOP_AFTER_STEP, a full disk, a second
signal while its checkpoint is written, a real SIGTERM) and resumed ends with its whole run
directory byte for byte that of the uninterrupted run (tests/cli/run_compare.py says what may
differ); refusals and ``fragdem info``."""

import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fragdem.cli import app
from tests.cli.run_compare import assert_same_run, differences, entries
from tests.conftest import COARSE_FIG3, INDENTATION_CASE

runner = CliRunner(env={"COLUMNS": "1000"})
STOP = "FRAGDEM_STOP_AFTER_STEP"
# the coarse Fig. 3 case (conftest.COARSE_FIG3): it fragments (cracks, contact between
# fragments, random shear-plane signs) within its 1177 steps; a history row at every step,
# frames at steps 0, 118, 235, 353, 471, 589, 706, ... and a checkpoint every second frame
# (235, 471, 706, 942)
SETTINGS = [option for value in COARSE_FIG3 for option in ("--set", value)] + [
    "--set", "output.frames=10", "--set", "output.checkpoint_frames=2", "--quiet"]
N_STEPS = 1177
# one thread unless a test says otherwise: numba's parallel loops slow down by ten times when
# other jobs load the cores, and the step's results do not depend on the thread count


def _plain(text: str) -> str:
    return " ".join(text.split())


def _run(out: Path, *options: str, threads: int = 1):
    return runner.invoke(app, ["run", str(INDENTATION_CASE), "--out", str(out), *SETTINGS, "--threads", str(threads),
                               *options])


def _resume(run_dir: Path, *options: str, threads: int = 1):
    return runner.invoke(app, ["run", "--resume", str(run_dir), "--quiet", "--threads", str(threads), *options])


def _summary(run_dir: Path) -> dict:
    return json.loads((run_dir / "summary.json").read_text())


@pytest.fixture(scope="module")
def whole(tmp_path_factory) -> Path:
    """The uninterrupted run of SETTINGS: the reference of every resumed run below."""
    out = tmp_path_factory.mktemp("whole") / "run"
    result = _run(out)
    assert result.exit_code == 0, result.output
    summary = _summary(out)
    assert summary["steps"] == N_STEPS and summary["final"]["fragments"] > 10
    assert not (out / "checkpoint.npz").exists()      # a finished run keeps none
    return out


@pytest.fixture(scope="module")
def whole_without_checkpoints(tmp_path_factory) -> Path:
    """The uninterrupted run of SETTINGS with output.checkpoint_frames = 0."""
    out = tmp_path_factory.mktemp("whole0") / "run"
    result = _run(out, "--set", "output.checkpoint_frames=0")
    assert result.exit_code == 0, result.output
    return out


def _stopped(result, run_dir: Path, step: int) -> None:
    """``result`` is a run stopped by FRAGDEM_STOP_AFTER_STEP at ``step``, as SIGTERM stops one."""
    assert result.exit_code == 3, result.output
    text = _plain(result.output)
    assert f"stopped by {STOP}=" in text and f"at step {step} " in text and "fragdem run --resume" in text
    summary = _summary(run_dir)
    assert summary["status"] == "interrupted" and summary["steps"] == step
    assert summary["checkpoint"]["step"] == step and (run_dir / "checkpoint.npz").is_file()


def test_a_run_stopped_twice_and_resumed_equals_the_uninterrupted_run(whole, tmp_path, monkeypatch):
    """Stopped after step 400 (between checkpoints), resumed and stopped again after step 800,
    resumed to the end: the whole directory is the uninterrupted run's. A resumed run ignores
    a stop step at or before its checkpoint (the last resume, with 800 still set, finishes)."""
    out = tmp_path / "run"
    monkeypatch.setenv(STOP, "400")
    _stopped(_run(out), out, 400)
    info = runner.invoke(app, ["info", str(out)])
    assert "status:     interrupted" in info.output and "checkpoint: step 400" in info.output
    monkeypatch.setenv(STOP, "800")
    _stopped(_resume(out), out, 800)
    assert _summary(out)["resumed"] is True
    finished = _resume(out)
    assert finished.exit_code == 0, finished.output
    assert_same_run(out, whole)
    assert "status:     finished" in runner.invoke(app, ["info", str(out)]).output


def test_a_resume_on_other_threads_is_bit_identical(whole, tmp_path, monkeypatch):
    """Stopped after 200 steps on two threads, resumed on one: the reference ran on one."""
    import numba

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs two threads")
    out = tmp_path / "run"
    monkeypatch.setenv(STOP, "200")
    _stopped(_run(out, threads=2), out, 200)
    assert _summary(out)["threads"] == 2
    monkeypatch.delenv(STOP)
    result = _resume(out, threads=1)
    assert result.exit_code == 0, result.output
    assert _summary(out)["threads"] == 1 and _summary(whole)["threads"] == 1
    assert_same_run(out, whole)


def test_a_stop_with_checkpoint_frames_0_writes_the_checkpoint_it_resumes_from(whole_without_checkpoints,
                                                                             tmp_path, monkeypatch):
    """output.checkpoint_frames = 0 (fragdem.deck.sections: no periodic checkpoint, one only on
    a stop request): no checkpoint until the stop, then one that resumes bit for bit."""
    out = tmp_path / "run"
    written = []
    import fragdem.run as run_module

    real = run_module.save_checkpoint
    monkeypatch.setattr(run_module, "save_checkpoint", lambda *args: (written.append(1), real(*args)))
    monkeypatch.setenv(STOP, "500")
    _stopped(_run(out, "--set", "output.checkpoint_frames=0"), out, 500)
    assert written == [1]                             # the stop's, and only it
    monkeypatch.delenv(STOP)
    assert _resume(out).exit_code == 0
    assert_same_run(out, whole_without_checkpoints)


def _fill_disk_at(monkeypatch, frame: str) -> None:
    """Writing ``frame`` (e.g. frame_0005.vtu) raises ENOSPC, as on a full disk."""
    import errno

    import fragdem.run_frames as frames_module

    real = frames_module.write_vtu

    def filling(path, *args, **kwargs):
        if path.name == frame:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(path, *args, **kwargs)

    monkeypatch.setattr(frames_module, "write_vtu", filling)


def test_a_run_stopped_by_a_full_disk_resumes_from_its_last_checkpoint(whole, tmp_path, monkeypatch):
    """The disk fills while frame 5 (step 589) is written, after the checkpoint of step 471: the
    run fails (exit code 1) naming the cause and the checkpoint to resume from; once there is
    space the resume ends as the uninterrupted run."""
    out = tmp_path / "run"
    with monkeypatch.context() as patch:
        _fill_disk_at(patch, "frame_0005.vtu")
        result = _run(out)
    text = _plain(result.output)
    assert result.exit_code == 1 and "Traceback" not in result.output
    assert "No space left on device" in text and "frame_0005.vtu" in text
    assert f"resume from the last checkpoint (step 471): fragdem run --resume {out}" in text
    summary = _summary(out)
    assert summary["status"] == "failed" and summary["failure"] == "write" and summary["checkpoint"]["step"] == 471
    resumed = _resume(out)
    assert resumed.exit_code == 0, resumed.output
    assert_same_run(out, whole)


def test_a_full_disk_without_checkpoints_says_to_run_again_and_resume_refuses(tmp_path, monkeypatch):
    """With output.checkpoint_frames = 0 a full disk leaves no checkpoint: the message says so
    and the resume is refused, naming the missing file."""
    out = tmp_path / "run"
    with monkeypatch.context() as patch:
        _fill_disk_at(patch, "frame_0005.vtu")
        result = _run(out, "--set", "output.checkpoint_frames=0")
    text = _plain(result.output)
    assert result.exit_code == 1 and "No space left on device" in text
    assert "no checkpoint was written yet" in text and "run the deck again with --overwrite" in text
    assert "resume from the last checkpoint" not in text and not (out / "checkpoint.npz").exists()
    refused = _resume(out)
    assert refused.exit_code == 1 and "no checkpoint.npz" in _plain(refused.output)
    assert "Traceback" not in refused.output


# tests/cli/test_run.py: an explicit Perzyna flow with a cohesion of 1 Pa turns the state NaN
# within a few steps (at step 4 of the small deck); a checkpoint at every frame (20 frames: one
# every 2 steps) gives it one before
BLOWS_UP = ["--set", 'fracture.scheme="viscoplastic"', "--set", 'material.cohesion="1 Pa"',
            "--set", 'material.friction_angle="30 deg"',
            "--set", 'material.viscoplastic={fluidity="1e-9 1/s", flow_function="exponential", exponent=1}',
            "--set", "output.frames=20", "--set", "output.checkpoint_frames=1"]


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_resume_of_a_run_that_failed_a_check_is_refused_and_changes_nothing(small_deck, tmp_path):
    """A failed check (here the NaN check) would fail again at the same step on resume (the
    resumed run is bit for bit the same): --resume refuses it, saying so, and leaves the
    directory exactly as it was, although it holds a checkpoint."""
    out = tmp_path / "run"
    failed = runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet", *BLOWS_UP])
    assert failed.exit_code == 1 and "non-finite value" in _plain(failed.output)
    summary = _summary(out)
    assert summary["status"] == "failed" and summary["failure"] == "check"
    assert 0 < summary["checkpoint"]["step"] < summary["steps"] and (out / "checkpoint.npz").is_file()
    before = tmp_path / "before"
    shutil.copytree(out, before, symlinks=True)
    refused = _resume(out)
    text = _plain(refused.output)
    assert refused.exit_code == 1 and "Traceback" not in refused.output
    assert "failed a check (non-finite value" in text and "fail there again" in text and "--overwrite" in text
    assert differences(out, before) == [] and (out / "run.lock").read_bytes() == (before / "run.lock").read_bytes()


def test_a_second_signal_while_the_checkpoint_is_written_keeps_the_last_one(whole, tmp_path, monkeypatch):
    """A stop request after step 600; while its checkpoint is being written (half of it on disk)
    a real SIGTERM arrives: the run stops at once (exit code 3), the checkpoint of step 471 is
    still there, whole and loadable, no temporary is left, and resuming from it ends as the
    uninterrupted run."""
    import fragdem.output.files as files_module
    from fragdem.output.checkpoint import load_checkpoint

    out = tmp_path / "run"
    opened, kept = [], {}
    real_open = open

    class SignalledHalfway:
        """A file that takes half of the data, then receives SIGTERM (the second signal)."""

        def __init__(self, handle):
            self.handle = handle

        def write(self, data):
            self.handle.write(bytes(data[: len(data) // 2]))
            self.handle.flush()
            signal.raise_signal(signal.SIGTERM)
            raise AssertionError("the second signal did not stop the write")

        def __getattr__(self, name):
            return getattr(self.handle, name)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.handle.close()
            return False

    def interrupting_open(path, mode="r", *args, **kwargs):
        if not isinstance(path, int) and "checkpoint.npz" in Path(path).name:
            opened.append(path)
            if len(opened) == 3:                       # 235, 471, then the stop's at 600
                kept["bytes"] = (out / "checkpoint.npz").read_bytes()
                return SignalledHalfway(real_open(path, mode, *args, **kwargs))
        return real_open(path, mode, *args, **kwargs)

    monkeypatch.setattr(files_module, "open", interrupting_open, raising=False)
    monkeypatch.setenv(STOP, "600")
    result = _run(out)
    monkeypatch.undo()
    assert result.exit_code == 3, result.output
    text = _plain(result.output)
    assert "a second signal" in text and "the last checkpoint (step 471) can be resumed" in text
    assert (out / "checkpoint.npz").read_bytes() == kept["bytes"]
    assert load_checkpoint(out)[1]["progress"]["checkpoint"]["step"] == 471
    assert not [name for name in entries(out) if name.endswith(".tmp")]
    summary = _summary(out)
    assert summary["status"] == "interrupted" and summary["checkpoint"]["step"] == 471
    assert _resume(out).exit_code == 0
    assert_same_run(out, whole)


# the child pauses at its first frame after step 0 until it has handled the signal, so the
# signal arrives mid-run whatever the load of the machine, and nothing waits on a clock
_PAUSED_RUN = """
import os, sys, time
from pathlib import Path
import fragdem.run as run
from fragdem.cli import app

handled = []
original = run._StopRequests._handle

def handle(self, number, frame):
    original(self, number, frame)
    handled.append(number)

run._StopRequests._handle = handle
real_status = run.write_status

def status(run_dir, record):
    real_status(run_dir, record)
    if record["status"] == "running" and record["step"] > 0 and not handled:
        Path(os.environ["PAUSED_AT"]).write_text(str(record["step"]))
        deadline = time.monotonic() + 600
        while not handled and time.monotonic() < deadline:
            time.sleep(0.01)

run.write_status = status
app(sys.argv[1:], prog_name="fragdem")
"""


def test_sigterm_exits_3_with_a_resumable_checkpoint(small_deck, tmp_path):
    """The real signal path: SIGTERM sent by another process to a running fragdem."""
    import time

    out, paused = tmp_path / "run", tmp_path / "paused"
    process = subprocess.Popen([sys.executable, "-c", _PAUSED_RUN, "run", str(small_deck), "--out", str(out),
                                "--quiet"], stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "PAUSED_AT": str(paused)})
    try:
        deadline = time.monotonic() + 600
        while not paused.exists() and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert paused.exists(), process.communicate()[1]
        process.send_signal(signal.SIGTERM)
        _, stderr = process.communicate(timeout=600)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 3, stderr
    text = _plain(stderr)
    assert "stopped by SIGTERM" in text and f"fragdem run --resume {out}" in text
    summary = _summary(out)
    assert summary["status"] == "interrupted" and summary["checkpoint"]["step"] > int(paused.read_text())
    resumed = _resume(out)
    assert resumed.exit_code == 0, resumed.output
    assert _summary(out)["status"] == "finished"


@pytest.mark.parametrize("value", ["abc", "-1", "1.5"])
def test_a_bad_stop_step_is_refused_before_the_run_directory_is_made(small_deck, tmp_path, monkeypatch, value):
    monkeypatch.setenv(STOP, value)
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet"])
    text = _plain(result.output)
    assert result.exit_code == 1 and "Traceback" not in result.output
    assert f"{STOP}={value!r}: not a step number" in text and "unset it" in text
    assert not out.exists()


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
    """A status.json left at "running" by a run that was killed (SIGKILL gives no chance to
    record anything) is reported as interrupted: nothing holds its lock, even though its pid
    names a live process (this one: the pid was reused)."""
    out = tmp_path / "run"
    assert runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet"]).exit_code == 0
    status = json.loads((out / "status.json").read_text())
    finished = runner.invoke(app, ["info", str(out)])
    assert finished.exit_code == 0 and "status:     finished" in finished.output
    assert "progress:   step" in finished.output and "checkpoint: none" in finished.output
    status.update(status="running", pid=os.getpid())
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
    listed = (out / "series.pvd").read_text()
    assert listed.count("<DataSet") == 2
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


def test_a_cohesive_run_stopped_and_resumed_equals_the_uninterrupted_run(tmp_path, monkeypatch):
    """The coarse Fig. 3 case with cohesive cracks ([fracture.cohesive]): the law's per-edge
    state (strength, width, the ends' largest openings), its lists of cracked and of live
    edges, the retired edges' dissipation and the fragments bounded by fully softened cracks
    go into the checkpoint, so a run stopped after step 400 (9.5 ms, while cracks soften) and
    resumed is byte for byte the uninterrupted one, history.csv's cohesive_energy and
    fracture_energy columns included. G_I = 20 J/m^2 lets cracks soften fully within the run."""
    bond = ["--set", 'fracture.cohesive.law="munjiza"', "--set", "fracture.cohesive.tensile_energy=20 J/m^2",
            "--set", "fracture.cohesive.shear_energy=60 J/m^2"]
    whole_run = tmp_path / "whole"
    result = _run(whole_run, *bond)
    assert result.exit_code == 0, result.output
    header = (whole_run / "history.csv").read_text().splitlines()[0]
    assert header.endswith("cohesive_energy,fracture_energy")
    final = _summary(whole_run)["final"]
    assert final["fragments"] >= 2 and final["cracks_tensile"] + final["cracks_shear"] > 100
    out = tmp_path / "run"
    monkeypatch.setenv(STOP, "400")
    _stopped(_run(out, *bond), out, 400)
    monkeypatch.delenv(STOP)
    finished = _resume(out)
    assert finished.exit_code == 0, finished.output
    assert_same_run(out, whole_run)
