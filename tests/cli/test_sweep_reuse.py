"""A sweep reuses a member only if it ran with the same settings, never rewrites a finished
member, resumes unfinished ones from their checkpoints, and bounds its size."""

import csv
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

import fragdem.run as run_module
from fragdem.cli import app
from fragdem.sweep import SweepError, members, parse_grid, parse_seeds, run_member

runner = CliRunner(env={"COLUMNS": "1000"})
CASE = Path(__file__).resolve().parents[2] / "cases" / "indentation.toml"
SMALL = ["--set", "mesh.size=0.4", "--set", "solver.end_time=0.012", "--set", "output.frames=4"]


def _rows(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def test_a_sweep_with_other_settings_does_not_reuse_the_old_members(tmp_path):
    out = tmp_path / "sweep"
    args = ["sweep", str(CASE), "--seeds", "1", "--workers", "1", "--out", str(out), "--quiet", *SMALL]
    assert runner.invoke(app, args).exit_code == 0
    summary = out / "member_0000" / "summary.json"
    stamp = summary.stat().st_mtime_ns
    other = [*args, "--set", "solver.energy_tolerance=0.06"]
    refused = runner.invoke(app, other)
    assert refused.exit_code == 1 and "Traceback" not in refused.output
    text = " ".join(refused.output.split())
    assert "member_0000" in text and "other settings" in text and "--overwrite" in text
    assert summary.stat().st_mtime_ns == stamp                 # nothing was touched
    again = runner.invoke(app, [*other, "--overwrite"])
    assert again.exit_code == 0, again.output
    resolved = (out / "member_0000" / "deck.resolved.toml").read_text()
    assert "energy_tolerance = 0.06" in resolved
    assert summary.stat().st_mtime_ns != stamp
    assert [r["status"] for r in _rows(out / "sweep.csv")] == ["finished"]


def test_a_recomputed_member_does_not_rewrite_a_finished_one(tmp_path):
    """Dask recomputes a task whose result a dead worker held: run_member called again on a
    finished member returns its result and writes nothing."""
    out = tmp_path / "member_0000"
    overrides = [*(s for s in SMALL if s != "--set"), "meta.seed=1"]
    first = run_member(str(CASE), overrides, str(out))
    assert first["status"] == "finished"
    stamps = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
    again = run_member(str(CASE), overrides, str(out))
    assert again["status"] == "finished"
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == stamps


def test_an_interrupted_member_is_resumed_from_its_checkpoint(tmp_path, monkeypatch):
    from tests.cli.test_run_directory import _StopAfter

    out = tmp_path / "member_0000"
    overrides = [*(s for s in SMALL if s != "--set"), "meta.seed=1"]
    with monkeypatch.context() as patch:
        patch.setattr(run_module, "_StopRequests", _StopAfter)
        stopped = run_member(str(CASE), overrides, str(out))
    assert stopped["status"] == "interrupted" and (out / "checkpoint.npz").is_file()
    done = run_member(str(CASE), overrides, str(out))
    assert done["status"] == "finished"
    assert json.loads((out / "summary.json").read_text())["resumed"] is True


def test_sweep_sizes_are_bounded_before_anything_is_allocated():
    for seeds in ("1-20000", "1-1000000000000", "5,1-1000000000000000000000"):
        with pytest.raises(SweepError, match="--seeds.*at most"):
            parse_seeds(seeds)
    with pytest.raises(SweepError, match="at most"):
        members(parse_grid(["a.b=" + ",".join(map(str, range(200)))]), parse_seeds("1-200"))
    result = runner.invoke(app, ["sweep", str(CASE), "--seeds", "1-20000", "--out", "/nonexistent/x"])
    assert result.exit_code == 1 and "--seeds" in result.output and "Traceback" not in result.output


async def _die():
    """Kill the worker process at once (client.run(wait=False) wants a coroutine function)."""
    import os

    os._exit(1)


def test_a_dying_worker_does_not_rewrite_a_finished_member(tmp_path, monkeypatch):
    """Every worker is killed (os._exit) as soon as the first member has finished (most likely
    the shorter one) while the other runs: the finished member is not run again (its future was
    released, and a recomputation would find it finished), the second is run to the end, and
    sweep.csv says what the directories hold."""
    import time as clock

    from distributed import Client, LocalCluster

    import fragdem.sweep as sweep_module

    out = tmp_path / "sweep"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      env={"NUMBA_NUM_THREADS": "1"}) as cluster, Client(cluster) as client:
        real_write = sweep_module.write_sweep_csv
        killed = []

        def write_and_kill(path, keys, rows):
            real_write(path, keys, rows)
            finished = [row for row in rows if row["status"] == "finished"]
            if not killed and finished:
                summary = out / finished[0]["run_dir"] / "summary.json"
                killed.append((len(finished), summary, summary.stat().st_mtime_ns))
                client.run(_die, wait=False)

        monkeypatch.setattr(sweep_module, "write_sweep_csv", write_and_kill)
        fixed = [s for s in SMALL if s != "--set" and not s.startswith("solver.end_time")]
        rows = sweep_module.run_sweep(CASE, [1], [("solver.end_time", ["0.012", "0.06"])], out, fixed=fixed,
                                      scheduler=cluster.scheduler_address, quiet=True)
        assert killed and killed[0][0] == 1          # one member had finished, the other was running
        _, first, stamp = killed[0]
        deadline = clock.monotonic() + 300          # whatever the workers still run, let it end
        while any(client.processing().values()) and clock.monotonic() < deadline:
            clock.sleep(0.2)
        assert first.stat().st_mtime_ns == stamp
        assert [r["status"] for r in rows] == ["finished", "finished"], rows
        assert [r["status"] for r in _rows(out / "sweep.csv")] == ["finished", "finished"]
        for member in ("member_0000", "member_0001"):
            summary = json.loads((out / member / "summary.json").read_text())
            assert summary["status"] == "finished" and summary["steps"] > 0


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_a_member_that_failed_a_check_is_run_again_and_one_stopped_by_a_full_disk_is_resumed(small_deck, tmp_path,
                                                                                          monkeypatch):
    """A re-run sweep calls run_member again on its failed members. One that failed a check (a
    NaN) holds a checkpoint, but resuming would fail at the same step: it runs from the start.
    One stopped by a full disk resumes from its checkpoint and ends as the uninterrupted member."""
    import errno

    import fragdem.run_frames as frames_module
    from fragdem.sweep import member_state, resolved_text
    from tests.cli.run_compare import assert_same_run

    every_frame = ["output.frames=20", "output.checkpoint_frames=1", "meta.seed=1"]
    nan = ['fracture.scheme="viscoplastic"', 'material.cohesion="1 Pa"', 'material.friction_angle="30 deg"',
           'material.viscoplastic={fluidity="1e-9 1/s", flow_function="exponential", exponent=1}', *every_frame]
    failing = tmp_path / "member_0000"
    assert run_member(str(small_deck), nan, str(failing))["status"] == "failed"
    assert (failing / "checkpoint.npz").is_file()
    assert member_state(failing, resolved_text(small_deck, nan)) == "failed"
    again = run_member(str(small_deck), nan, str(failing))
    summary = json.loads((failing / "summary.json").read_text())
    assert again["status"] == "failed" and summary["resumed"] is False and summary["failure"] == "check"

    whole, full = tmp_path / "whole", tmp_path / "member_0001"
    assert run_member(str(small_deck), every_frame, str(whole))["status"] == "finished"
    real = frames_module.write_vtu

    def filling(path, *args, **kwargs):
        if path.name == "frame_0011.vtu":
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(path, *args, **kwargs)

    with monkeypatch.context() as patch:
        patch.setattr(frames_module, "write_vtu", filling)
        stopped = run_member(str(small_deck), every_frame, str(full))
    assert stopped["status"] == "failed" and "No space left on device" in stopped["error"]
    assert member_state(full, resolved_text(small_deck, every_frame)) == "resumable"
    assert run_member(str(small_deck), every_frame, str(full))["status"] == "finished"
    assert json.loads((full / "summary.json").read_text())["resumed"] is True
    assert_same_run(full, whole)
