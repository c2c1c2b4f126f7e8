"""What a run may delete and write: ``--overwrite`` replaces only a fragdem run directory
that no live process holds, writes never follow a link out of the run directory, damaged
files are named (never a traceback), and a run stopped while compiling leaves nothing that
blocks the next one."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

import fragdem.run as run_module
from fragdem.cli import app

runner = CliRunner(env={"COLUMNS": "1000"})


def _plain(text):
    return re.sub(r"\s+", " ", text)


def _run(deck, out, *options):
    return runner.invoke(app, ["run", str(deck), "--out", str(out), "--quiet", *options])


def _refused(result, *expected):
    text = _plain(result.output)
    assert result.exit_code == 1, text
    assert "Traceback" not in result.output
    for fragment in expected:
        assert fragment in text, f"{fragment!r} not in {text!r}"


@pytest.fixture
def finished_run(small_deck, tmp_path):
    out = tmp_path / "run"
    result = _run(small_deck, out)
    assert result.exit_code == 0, result.output
    return out


class _StopAfter(run_module._StopRequests):
    """A stop request (as from SIGTERM) that arrives at the third event of the run: a
    deterministic stand-in for a signal."""

    def __init__(self):
        self._asked = 0
        self._previous = {}

    @property
    def requested(self):
        self._asked += 1
        return "SIGTERM" if self._asked > 4 else None

    @requested.setter
    def requested(self, value):
        pass

    def __enter__(self):
        return self


@pytest.fixture
def interrupted_run(small_deck, tmp_path, monkeypatch):
    out = tmp_path / "run"
    with monkeypatch.context() as patch:
        patch.setattr(run_module, "_StopRequests", _StopAfter)
        result = _run(small_deck, out)
    assert result.exit_code == 3, result.output
    assert (out / "checkpoint.npz").is_file()
    return out


# 1. --overwrite

def test_overwrite_refuses_a_directory_that_is_not_a_run(small_deck, tmp_path):
    foreign = tmp_path / "thesis"
    foreign.mkdir()
    (foreign / "chapter1.tex").write_text("precious")
    (foreign / "figures").mkdir()
    result = _run(small_deck, foreign, "--overwrite")
    _refused(result, str(foreign), "not a fragdem run directory", "chapter1.tex", "figures")
    assert (foreign / "chapter1.tex").read_text() == "precious" and (foreign / "figures").is_dir()
    assert sorted(p.name for p in foreign.iterdir()) == ["chapter1.tex", "figures"]


def test_overwrite_refuses_a_run_directory_holding_foreign_files(finished_run, small_deck):
    (finished_run / "notes.txt").write_text("mine")
    result = _run(small_deck, finished_run, "--overwrite")
    _refused(result, "notes.txt")
    assert (finished_run / "notes.txt").read_text() == "mine"
    assert (finished_run / "summary.json").is_file()


def test_overwrite_refuses_the_working_directory_home_root_and_ancestors_of_the_deck(small_deck, tmp_path,
                                                                                 monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "keep.txt").write_text("keep")
    for out in (Path("."), tmp_path, Path.home(), Path("/")):
        result = _run(small_deck, out, "--overwrite")
        _refused(result, "--out")
    assert (tmp_path / "keep.txt").read_text() == "keep" and small_deck.is_file()
    # an ancestor of the deck, even one that looks like a run directory
    monkeypatch.chdir("/")
    (tmp_path / "summary.json").write_text("{}")
    (tmp_path / "keep.txt").unlink()
    _refused(_run(small_deck, tmp_path, "--overwrite"), "holds the deck")
    assert small_deck.is_file() and (tmp_path / "summary.json").is_file()


def test_overwrite_replaces_a_run_directory(finished_run, small_deck):
    (finished_run / "frames" / "frame_0099.vtu").write_text("stale frame of the old run")
    result = _run(small_deck, finished_run, "--overwrite")
    assert result.exit_code == 0, result.output
    assert not (finished_run / "frames" / "frame_0099.vtu").exists()
    assert json.loads((finished_run / "summary.json").read_text())["status"] == "finished"


def test_a_live_run_is_neither_overwritten_nor_resumed(interrupted_run, small_deck):
    """A run directory whose lock is held (here by this process, as by a running fragdem) is
    live: --overwrite and --resume refuse it and leave it as it is."""
    from fragdem.rundir import hold_run_lock

    before = sorted(p.name for p in interrupted_run.iterdir())
    with hold_run_lock(interrupted_run):
        _refused(_run(small_deck, interrupted_run, "--overwrite"), "in use by process")
        _refused(runner.invoke(app, ["run", "--resume", str(interrupted_run), "--quiet"]), "in use by process")
    assert sorted(p.name for p in interrupted_run.iterdir()) == before
    # released, the run resumes
    result = runner.invoke(app, ["run", "--resume", str(interrupted_run), "--quiet"])
    assert result.exit_code == 0, result.output


def test_a_stale_lock_with_a_reused_pid_does_not_count_as_live(finished_run, small_deck):
    """The lock file names a process that exists (this one) but holds no lock: the run that
    wrote it is gone, its pid reused."""
    (finished_run / "run.lock").write_text(json.dumps({"pid": os.getpid(), "start": 12345}))
    result = _run(small_deck, finished_run, "--overwrite")
    assert result.exit_code == 0, result.output


def test_info_reports_a_running_status_whose_lock_is_free_as_interrupted(finished_run):
    """status.json says "running" with the pid of a live process (this one: a pid reused after
    the run was killed), but nothing holds the run's lock: the run is gone."""
    status = json.loads((finished_run / "status.json").read_text())
    status.update(status="running", pid=os.getpid())
    (finished_run / "status.json").write_text(json.dumps(status))
    (finished_run / "summary.json").unlink()
    result = runner.invoke(app, ["info", str(finished_run)])
    assert result.exit_code == 0 and "status:     interrupted" in result.output, result.output


def _running_status_without_lock(run_dir: Path, **record) -> None:
    """status.json of a "running" run written by a build that kept no run.lock."""
    status = json.loads((run_dir / "status.json").read_text())
    status.update(status="running", **record)
    (run_dir / "status.json").write_text(json.dumps(status))
    (run_dir / "summary.json").unlink()
    (run_dir / "run.lock").unlink()


def test_info_tells_a_reused_pid_by_its_start_time(finished_run, monkeypatch):
    """Without a lock file, the status's pid and process start time decide: this process's pid
    with another start time is a pid reused since the run was killed; with its own start time
    it is the live writer; where /proc gives no start times, the pid alone decides."""
    import fragdem.rundir as rundir_module
    from fragdem.rundir import process_start

    own = process_start(os.getpid())
    if own is None:
        pytest.skip("no /proc start times here")
    _running_status_without_lock(finished_run, pid=os.getpid(), start=str(int(own) + 1))
    assert "status:     interrupted" in runner.invoke(app, ["info", str(finished_run)]).output
    status = json.loads((finished_run / "status.json").read_text())
    (finished_run / "status.json").write_text(json.dumps({**status, "start": own}))
    assert "status:     running" in runner.invoke(app, ["info", str(finished_run)]).output
    (finished_run / "status.json").write_text(json.dumps({**status, "start": "1"}))
    monkeypatch.setattr(rundir_module, "process_start", lambda pid: None)      # no /proc
    assert "status:     running" in runner.invoke(app, ["info", str(finished_run)]).output


def test_status_json_records_the_writers_start_time(finished_run):
    from fragdem.rundir import process_start

    status = json.loads((finished_run / "status.json").read_text())
    assert status["pid"] == os.getpid() and status["start"] == process_start(os.getpid())


def test_without_flock_the_lock_record_decides_by_pid_and_start_time(finished_run, small_deck, monkeypatch):
    """A file system without flock (ENOLCK): the record in run.lock is the lock. A live holder's
    record (this process, its start time) refuses --overwrite; one whose start time differs (a
    reused pid) or an emptied record (released) does not."""
    import errno
    import socket

    import fragdem.rundir as rundir_module
    from fragdem.rundir import RunDirError, RunLock, lock_holder, process_start

    def no_flock(fd, operation):
        raise OSError(errno.ENOLCK, "No locks available")

    monkeypatch.setattr(rundir_module.fcntl, "flock", no_flock)
    lock = RunLock(finished_run)
    assert json.loads((finished_run / "run.lock").read_text())["pid"] == os.getpid()
    assert lock_holder(finished_run)["pid"] == os.getpid()
    with pytest.raises(RunDirError, match="in use by process"):
        RunLock(finished_run)
    _refused(_run(small_deck, finished_run, "--overwrite"), "in use by process")
    lock.release()
    assert (finished_run / "run.lock").read_bytes() == b"" and lock_holder(finished_run) is None
    own = process_start(os.getpid())
    if own is not None:
        record = {"pid": os.getpid(), "host": socket.gethostname(), "start": str(int(own) + 1)}
        (finished_run / "run.lock").write_text(json.dumps(record))
        assert lock_holder(finished_run) is None
    result = _run(small_deck, finished_run, "--overwrite")
    assert result.exit_code == 0, result.output


# 4. a history.csv shorter than the checkpoint says

def test_resume_refuses_a_history_shorter_than_its_checkpoint(interrupted_run):
    history = interrupted_run / "history.csv"
    data = history.read_bytes()
    history.write_bytes(data[: len(data) // 3])
    result = runner.invoke(app, ["run", "--resume", str(interrupted_run), "--quiet"])
    _refused(result, "history.csv", "shorter")
    assert b"\x00" not in history.read_bytes() and len(history.read_bytes()) == len(data) // 3


# 6. links

def test_writes_do_not_follow_links_out_of_the_run_directory(tmp_path):
    """A link planted at an output file or at its temporary name: the file is written in the
    directory (the link replaced) or refused; the link's target outside is untouched."""
    import numpy as np

    from fragdem.output.checkpoint import write_atomic
    from fragdem.output.history import HistoryWriter
    from fragdem.output.vtu import PvdSeries, write_vtu

    outside, run = tmp_path / "outside", tmp_path / "run"
    outside.mkdir()
    run.mkdir()
    names = ("frame.vtu.tmp", "status.json.tmp", "series.pvd.tmp", "history.csv")
    for name in names:
        (outside / name).write_text("untouched")
        (run / name).symlink_to(outside / name)
    write_vtu(run / "frame.vtu", np.zeros((3, 2)), [("triangle", np.array([[0, 1, 2]]))])
    write_atomic(run / "status.json", b"{}")
    PvdSeries(run / "series.pvd").add(0.0, "frame.vtu")
    with pytest.raises(OSError):
        HistoryWriter(run / "history.csv")
    for name in names:
        assert (outside / name).read_text() == "untouched", name
    assert (run / "frame.vtu").stat().st_size > 100 and not (run / "frame.vtu").is_symlink()
    assert (run / "status.json").read_bytes() == b"{}"


def test_resume_refuses_a_run_directory_with_links(interrupted_run, tmp_path):
    for name in ("history.csv", "frames/frame_0004.vtu.tmp"):
        target = tmp_path / name.replace("/", "_")
        target.write_text("untouched")
        link = interrupted_run / name
        link.unlink(missing_ok=True)
        link.symlink_to(target)
        result = runner.invoke(app, ["run", "--resume", str(interrupted_run), "--quiet"])
        _refused(result, str(link), "link")
        assert target.read_text() == "untouched"
        link.unlink()
        if name == "history.csv":
            link.symlink_to(target)     # both links at once for the second round


def test_render_does_not_follow_a_link_at_its_output(finished_run, tmp_path):
    target = tmp_path / "victim.png"
    target.write_text("untouched")
    png = finished_run / "von_mises_0004.png"
    png.symlink_to(target)
    result = runner.invoke(app, ["render", str(finished_run)])
    assert result.exit_code == 0, result.output
    assert target.read_text() == "untouched"
    assert not png.is_symlink() and png.stat().st_size > 10_000


def test_temporaries_have_unique_names(tmp_path):
    from fragdem.output.checkpoint import write_atomic

    (tmp_path / "status.json.tmp").mkdir()        # a fixed temporary name would collide
    write_atomic(tmp_path / "status.json", b"{}")
    assert (tmp_path / "status.json").read_bytes() == b"{}"


# 7. damaged files

@pytest.mark.parametrize("name", ["summary.json", "status.json"])
def test_a_damaged_json_file_is_named_and_does_not_block_resume(interrupted_run, name):
    """info (and plot, which reads summary.json) name the damaged file; --resume goes on, since
    the checkpoint says where the run got to and both files are written again."""
    (interrupted_run / name).write_text('{"status": "interr')
    commands = [["info", str(interrupted_run)]] + ([["plot", str(interrupted_run)]] if name == "summary.json" else [])
    for args in commands:
        _refused(runner.invoke(app, args), str(interrupted_run / name), "damaged")
    resumed = runner.invoke(app, ["run", "--resume", str(interrupted_run), "--quiet"])
    assert resumed.exit_code == 0, resumed.output
    assert json.loads((interrupted_run / name).read_text())["status"] == "finished"


def test_a_damaged_json_file_in_a_subprocess_exits_1_without_traceback(finished_run):
    (finished_run / "summary.json").write_bytes(b"\xff\xfe not json")
    result = subprocess.run([sys.executable, "-m", "fragdem.cli", "info", str(finished_run)],
                            capture_output=True, text=True)
    assert result.returncode == 1 and "Traceback" not in result.stderr and "summary.json" in result.stderr


# 8. Ctrl-C while the kernels compile

def test_ctrl_c_while_compiling_exits_3_and_leaves_a_directory_the_next_run_takes(small_deck, tmp_path,
                                                                                  monkeypatch):
    from fragdem.solver import Solver

    def interrupted(self):
        raise KeyboardInterrupt

    out = tmp_path / "run"
    with monkeypatch.context() as patch:
        patch.setattr(Solver, "warm_up", interrupted)
        result = _run(small_deck, out)
    assert result.exit_code == 3, result.output
    assert "compiling" in _plain(result.output) and "Traceback" not in result.output
    info = runner.invoke(app, ["info", str(out)])
    assert info.exit_code == 0 and "interrupted" in info.output
    resumed = runner.invoke(app, ["run", "--resume", str(out), "--quiet"])
    _refused(resumed, "before its first step", "no --overwrite needed")
    # no --overwrite needed: nothing had run
    again = _run(small_deck, out)
    assert again.exit_code == 0, again.output


def test_the_first_run_says_it_compiles_the_kernels(small_deck, tmp_path, monkeypatch):
    import fragdem.run_start

    monkeypatch.setattr(fragdem.run_start, "kernels_cached", lambda: False)
    result = runner.invoke(app, ["run", str(small_deck), "--out", str(tmp_path / "run")])
    assert result.exit_code == 0, result.output
    assert "Compiling the kernels" in _plain(result.output)


def test_files_written_through_temporaries_get_the_usual_mode(tmp_path):
    """mkstemp makes owner-only files; outputs get the mode open() would give them."""
    from fragdem.output.files import write_text_atomic

    write_text_atomic(tmp_path / "a.json", "{}")
    (tmp_path / "b.json").write_text("{}")
    assert (tmp_path / "a.json").stat().st_mode == (tmp_path / "b.json").stat().st_mode
