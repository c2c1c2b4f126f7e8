"""``fragdem sweep`` on an embedded LocalCluster and on a scheduler the test starts, ``fragdem
plot SWEEP``, the sweep's bookkeeping (failed members recorded, run again on a re-run,
finished members skipped) and the refusals of ``--grid``."""

import csv
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fragdem.cli import app
from fragdem.sweep import SweepError, members, parse_grid, parse_seeds

runner = CliRunner()
CASE = Path(__file__).resolve().parents[2] / "cases" / "indentation.toml"
SMALL = ["--set", "mesh.size=0.4", "--set", "solver.end_time=0.012", "--set", "output.frames=4"]


def _rows(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.mark.slow
def test_four_member_sweep_records_failures_skips_finished_members_and_plots(tmp_path):
    out = tmp_path / "sweep"
    # two seeds x two tolerances: the 1e-12 members fail their energy check, the others finish
    args = ["sweep", str(CASE), "--seeds", "1-2", "--grid", "solver.energy_tolerance=1e-12,0.05",
            "--workers", "2", "--out", str(out), "--quiet", *SMALL]
    result = runner.invoke(app, args)
    assert result.exit_code == 1, result.output           # some members failed
    rows = _rows(out / "sweep.csv")
    assert [r["seed"] for r in rows] == ["1", "2", "1", "2"]
    assert [r["status"] for r in rows] == ["failed", "failed", "finished", "finished"]
    assert all("energy balance" in r["error"] for r in rows[:2])
    for row in rows[2:]:
        summary = json.loads((out / row["run_dir"] / "summary.json").read_text())
        assert summary["seed"] == int(row["seed"]) and summary["status"] == "finished"
        assert float(row["peak_indenter_force"]) > 0 and int(row["fragments"]) >= 1
        assert float(row["size_p10"]) <= float(row["size_p50"]) <= float(row["size_p90"])
        assert int(row["cracks_tensile"]) + int(row["cracks_shear"]) == \
            summary["final"]["cracks_tensile"] + summary["final"]["cracks_shear"]
    stamps = {r["run_dir"]: (out / r["run_dir"] / "summary.json").stat().st_mtime_ns for r in rows[2:]}
    again = runner.invoke(app, args)
    assert again.exit_code == 1
    assert {r: (out / r / "summary.json").stat().st_mtime_ns for r in stamps} == stamps   # skipped
    assert [r["status"] for r in _rows(out / "sweep.csv")] == ["failed", "failed", "finished", "finished"]
    plotted = runner.invoke(app, ["plot", str(out)])
    assert plotted.exit_code == 0, plotted.output
    for name in ("sweep_fragment_sizes.png", "sweep_force_displacement.png"):
        assert (out / "plots" / name).stat().st_size > 10_000


def test_sweep_arguments_are_checked_before_anything_runs(tmp_path):
    assert parse_seeds("1-3,7") == [1, 2, 3, 7]
    assert [m.overrides for m in members(parse_grid(["a.b=1,2"]), [5, 6])] == [
        ["a.b=1", "meta.seed=5"], ["a.b=1", "meta.seed=6"], ["a.b=2", "meta.seed=5"], ["a.b=2", "meta.seed=6"]]
    for bad in ("1-x", "5-2", ""):
        with pytest.raises(SweepError, match="--seeds"):
            parse_seeds(bad)
    with pytest.raises(SweepError, match="dotted.key"):
        parse_grid(["interface.friction"])
    typo = runner.invoke(app, ["sweep", str(CASE), "--grid", "interface.fricton=0.3", "--out", str(tmp_path / "s")])
    assert typo.exit_code == 1 and "fricton" in typo.output and "Traceback" not in typo.output
    assert not (tmp_path / "s").exists()


# --grid refusals: each is refused before anything runs, with its message, and creates nothing
GRID_REFUSALS = [
    (["interface.friction"], "1", "--grid 'interface.friction': write dotted.key=value1,value2,..."),
    (["=0.3,0.5"], "1", "--grid '=0.3,0.5': write dotted.key=value1,value2,..."),
    (["interface.friction=, ,"], "1", "--grid 'interface.friction=, ,': write dotted.key=value1,value2,..."),
    (["meta.seed=1,2"], "1", "--grid 'meta.seed=1,2': give seeds with --seeds"),
    (["interface.friction=0.3", "interface.friction=0.5"], "1",
     "--grid interface.friction: given twice; list all its values in one --grid"),
    (["interface.friction=" + ",".join(str(k / 200) for k in range(101))], "1-100",
     "--grid/--seeds: 101 x 100 seeds = 10100 members; a sweep has at most 10000: split it into several sweeps"),
    (["interface.fricton=0.3,0.5"], "1",
     "interface.fricton=0.3, meta.seed=1: interface.fricton = 0.3: unknown key; did you mean 'friction'?"),
    (["interface.friction=0.3,-1"], "1", "interface.friction=-1, meta.seed=1: interface.friction = -1: must be at least 0"),
]


@pytest.mark.parametrize("grid, seeds, message", GRID_REFUSALS, ids=[
    "no-equals", "no-key", "no-values", "seed", "twice", "too-many", "typo", "out-of-range"])
def test_each_grid_refusal_names_the_grid_and_runs_nothing(tmp_path, monkeypatch, grid, seeds, message):
    import fragdem.sweep as sweep_module

    ran = []
    monkeypatch.setattr(sweep_module, "run_sweep", lambda *args, **kwargs: ran.append(args) or [])
    out = tmp_path / "sweep"
    args = ["sweep", str(CASE), "--seeds", seeds, "--out", str(out), "--quiet"]
    for entry in grid:
        args += ["--grid", entry]
    result = CliRunner(env={"COLUMNS": "1000"}).invoke(app, args)
    text = " ".join(result.output.split())
    assert result.exit_code == 1 and "Traceback" not in result.output
    assert message in text, text
    assert not ran and not out.exists()


@pytest.fixture(scope="module")
def thread_cluster():
    """A Dask scheduler with one worker thread in this process (distributed.LocalCluster,
    processes=False): what ``--scheduler ADDRESS`` connects to, without starting processes."""
    from distributed import LocalCluster

    # dashboard on a free port (with processes=False, None still takes the default 8787)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0") as cluster:
        yield cluster


# the small elastic deck with an explicit exponential Perzyna flow: with a cohesion of 1 Pa the
# state turns NaN within a few steps (tests/cli/test_run.py), with 10 MPa it never yields; a
# time step of 1e-13 s needs more steps than a model may have (a ModelError when it is built);
# a checkpoint at every frame gives the NaN member one before it fails
FLOWING = ['fracture.scheme="viscoplastic"', 'material.friction_angle="30 deg"',
           'material.viscoplastic={fluidity="1e-9 1/s", flow_function="exponential", exponent=1}',
           "output.frames=20", "output.checkpoint_frames=1"]
OUTCOMES = ["failed", "failed", "failed", "finished"]


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_a_sweep_on_a_scheduler_records_each_failure_and_runs_failed_members_again(thread_cluster, small_deck,
                                                                                tmp_path, monkeypatch):
    """Four members on a scheduler this test started (--scheduler): two whose model cannot be
    built, one whose state turns NaN, one that finishes. sweep.csv names each failure and the
    finished member is complete; run again, the sweep runs the three failed members again
    (the NaN one from the start: a resume would fail at the same step) and leaves the
    finished one as it is."""
    import fragdem.sweep as sweep_module

    out, calls = tmp_path / "sweep", tmp_path / "calls.txt"
    real_run_member = sweep_module.run_member

    def logged_run_member(deck_path, overrides, run_dir, replace=False):
        with open(calls, "a") as log:
            log.write(Path(run_dir).name + "\n")
        return real_run_member(deck_path, overrides, run_dir, replace)

    monkeypatch.setattr(sweep_module, "run_member", logged_run_member)
    args = ["sweep", str(small_deck), "--seeds", "1", "--grid", "solver.time_step=1e-13,auto",
            "--grid", "material.cohesion=1 Pa,10 MPa", "--scheduler", thread_cluster.scheduler_address,
            "--out", str(out), "--quiet"]
    for value in FLOWING:
        args += ["--set", value]
    result = CliRunner(env={"COLUMNS": "1000"}).invoke(app, args)
    assert result.exit_code == 1 and "Traceback" not in result.output, result.output
    rows = _rows(out / "sweep.csv")
    assert [r["status"] for r in rows] == OUTCOMES
    assert [(r["solver.time_step"], r["material.cohesion"]) for r in rows] == [
        ("1e-13", "1 Pa"), ("1e-13", "10 MPa"), ("auto", "1 Pa"), ("auto", "10 MPa")]
    for row in rows[:2]:
        assert "solver: time step 1e-13 s (limit 'deck') needs 4e+10 steps" in row["error"]
        assert not (out / row["run_dir"]).exists()
    assert rows[2]["error"].startswith("non-finite value (NaN or infinity) in positions, velocities or stresses at "
                                       "step ")
    nan_summary = json.loads((out / "member_0002" / "summary.json").read_text())
    assert nan_summary["status"] == "failed" and nan_summary["failure"] == "check"
    assert (out / "member_0002" / "checkpoint.npz").is_file()
    finished = json.loads((out / "member_0003" / "summary.json").read_text())
    assert finished["status"] == "finished" and rows[3]["error"] == "" and int(rows[3]["fragments"]) == 1
    assert float(rows[3]["peak_indenter_force"]) > 0
    text = " ".join(result.output.split())
    assert "1 of 4 members finished" in text and "member_0002 (seed 1): failed: non-finite value" in text
    assert sorted(calls.read_text().split()) == ["member_0000", "member_0001", "member_0002", "member_0003"]

    calls.unlink()
    stamps = {name: (out / name / "summary.json").stat().st_mtime_ns for name in ("member_0002", "member_0003")}
    again = CliRunner(env={"COLUMNS": "1000"}).invoke(app, args)
    assert again.exit_code == 1, again.output
    assert sorted(calls.read_text().split()) == ["member_0000", "member_0001", "member_0002"]
    assert [r["status"] for r in _rows(out / "sweep.csv")] == OUTCOMES
    assert (out / "member_0003" / "summary.json").stat().st_mtime_ns == stamps["member_0003"]
    rerun = json.loads((out / "member_0002" / "summary.json").read_text())
    assert (out / "member_0002" / "summary.json").stat().st_mtime_ns != stamps["member_0002"]
    assert rerun["resumed"] is False and rerun["message"] == nan_summary["message"]
