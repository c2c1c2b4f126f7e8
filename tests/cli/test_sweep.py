"""``fragdem sweep`` on an embedded LocalCluster, ``fragdem plot SWEEP``, and the sweep's
bookkeeping (failed members recorded, finished members skipped on a re-run)."""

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
