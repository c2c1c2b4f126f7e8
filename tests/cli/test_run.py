"""End-to-end ``fragdem run`` on a small deck: outputs, refusals, failure reporting, threads."""

import json
import re

import meshio
import numba
import numpy as np
import pytest
from typer.testing import CliRunner

from fragdem.cli import app

runner = CliRunner()


def _plain(text):
    return re.sub(r"\s+", " ", text)


def test_run_writes_the_run_directory(small_deck, tmp_path):
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    for name in ["series.pvd", "history.csv", "summary.json", "deck.resolved.toml", "indenter.pvd"]:
        assert (out / name).is_file(), name
    frames = sorted((out / "frames").glob("frame_*.vtu"))
    assert len(frames) == 5
    frame = meshio.read(frames[-1])
    assert set(frame.point_data) >= {"displacement", "velocity"}
    assert set(frame.cell_data) >= {"stress", "stress_xx", "stress_yy", "stress_zz", "stress_xy",
                                    "s_max", "s_min", "von_mises"}
    assert frame.cell_data["stress"][0].shape[1] == 9
    assert np.all(frame.cell_data["s_max"][0] >= frame.cell_data["s_min"][0])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "finished" and summary["steps"] > 0
    assert summary["dt_governing"] in summary["dt_limits"]
    header = (out / "history.csv").read_text().splitlines()[0].split(",")
    assert {"time", "indenter_displacement", "indenter_force", "kinetic_energy", "strain_energy",
            "damping_energy", "external_work", "energy_error"} <= set(header)
    # the resolved deck is itself a valid deck that gives the same model
    again = runner.invoke(app, ["validate", str(out / "deck.resolved.toml")])
    assert again.exit_code == 0, again.output
    # the run renders (its crack frames hold no cells)
    png = tmp_path / "vm.png"
    rendered = runner.invoke(app, ["render", str(out), "--field", "von_mises", "--out", str(png)])
    assert rendered.exit_code == 0, rendered.output
    assert png.stat().st_size > 10_000
    # an existing run directory is not overwritten silently
    refused = runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet"])
    assert refused.exit_code == 1
    assert "--overwrite" in _plain(refused.output)
    replaced = runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet", "--overwrite"])
    assert replaced.exit_code == 0, replaced.output


def test_failed_energy_check_stops_the_run_and_says_why(small_deck, tmp_path):
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet",
                                 "--set", "solver.energy_tolerance=1e-12"])
    assert result.exit_code == 1
    text = _plain(result.output)
    assert "energy balance" in text and "at step" in text and "t =" in text
    assert "Traceback" not in result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "energy balance" in summary["message"]


def test_non_finite_state_is_reported():
    from types import SimpleNamespace

    from fragdem.run import _check

    reason = _check(SimpleNamespace(energy_tolerance=0.05),
                    SimpleNamespace(finite=False, relative_energy_error=float("nan")))
    assert "non-finite" in reason


BRITTLE = ["--set", 'fracture.scheme="brittle"', "--set", 'material.friction_angle="30 deg"',
           "--set", 'fracture.tensile_strength={law="inverse-area", coefficient="0.3125 MPa*m^2", area_limit="0.625 m^2"}',
           "--set", 'fracture.compressive_strength={law="inverse-area", coefficient="0.9375 MPa*m^2", area_limit="0.625 m^2"}',
           "--set", "solver.end_time=0.012", "--set", "solver.energy_tolerance=1.0"]
# brittle-viscoplastic with a weak cohesion, so that the layer both flows and breaks early
BRITTLE_VISCOPLASTIC = BRITTLE + ["--set", 'fracture.scheme="brittle-viscoplastic"',
                                  "--set", 'material.cohesion="0.2 MPa"',
                                  "--set", 'material.viscoplastic={fluidity="1 1/s", flow_function="power"}']
EXTRA = {"elastic": [], "brittle": BRITTLE, "brittle-viscoplastic": BRITTLE_VISCOPLASTIC}


@pytest.mark.slow
@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="compares 1 thread with several: needs 2 threads")
@pytest.mark.parametrize("scheme", ["elastic", "brittle", "brittle-viscoplastic"])
def test_bitwise_identical_on_one_and_all_threads(small_deck, tmp_path, scheme):
    """Parallel loops gather, never race, and crack insertion is serial: 1 thread and all of
    numba's threads give identical bytes, with and without fragmentation and viscoplastic flow."""
    outputs = []
    extra = EXTRA[scheme]
    for threads in (1, numba.config.NUMBA_NUM_THREADS):
        out = tmp_path / f"t{threads}"
        result = runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet",
                                     "--threads", str(threads), "--set", "mesh.size=0.25", *extra])
        assert result.exit_code == 0, result.output
        outputs.append(out)
    a, b = outputs
    assert (a / "history.csv").read_bytes() == (b / "history.csv").read_bytes()
    for fa in sorted((a / "frames").glob("*.vtu")):
        ma, mb = meshio.read(fa), meshio.read(b / "frames" / fa.name)
        assert np.array_equal(ma.points, mb.points)
        for name in ma.cell_data:
            assert np.array_equal(ma.cell_data[name][0], mb.cell_data[name][0], equal_nan=True), name
    assert (a / "fragments.csv").read_bytes() == (b / "fragments.csv").read_bytes()
    if scheme != "elastic":
        summary = json.loads((a / "summary.json").read_text())
        assert summary["final"]["cracks_shear"] + summary["final"]["cracks_tensile"] > 0
    if scheme == "brittle-viscoplastic":
        assert summary["final"]["viscoplastic_energy"] > 0


@pytest.mark.slow
def test_brittle_run_writes_cracks_fragments_and_renders_them(small_deck, tmp_path):
    """A brittle run writes cracks/*.vtu, fragments.csv and the fracture cell data, and
    `fragdem render --field fragment` draws the fragments with the cracks."""
    out = tmp_path / "brittle"
    result = runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet",
                                 "--set", "mesh.size=0.25", *BRITTLE])
    assert result.exit_code == 0, result.output
    frame = meshio.read(sorted((out / "frames").glob("*.vtu"))[-1])
    assert {"fragment", "fragment_area", "state", "tensile_strength", "compressive_strength"} <= set(frame.cell_data)
    cracks = meshio.read(sorted((out / "cracks").glob("*.vtu"))[-1])
    assert cracks.cells_dict["line"].shape[0] > 0
    assert set(cracks.cell_data) >= {"mode", "time", "misfit"}
    header = (out / "fragments.csv").read_text().splitlines()[0].split(",")
    assert header[:5] == ["frame", "time", "fragment", "area", "size"]
    history = (out / "history.csv").read_text().splitlines()
    assert "cracks_shear" in history[0] and "fragments" in history[0]
    png = tmp_path / "fragments.png"
    rendered = runner.invoke(app, ["render", str(out), "--field", "fragment", "--out", str(png)])
    assert rendered.exit_code == 0, rendered.output
    assert png.stat().st_size > 10_000


@pytest.mark.slow
def test_brittle_viscoplastic_run_writes_the_flow_fields_and_plots(small_deck, tmp_path):
    """A brittle-viscoplastic run writes F, eps_vp and the yielding flag; elements flow only
    where both in-plane principal stresses are compressive (at the frame, the flag is set
    where the rate at that stress is not zero); `fragdem plot` writes its four figures."""
    out = tmp_path / "bvp"
    result = runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet",
                                 "--set", "mesh.size=0.25", *BRITTLE_VISCOPLASTIC])
    assert result.exit_code == 0, result.output
    frame = meshio.read(sorted((out / "frames").glob("*.vtu"))[-1])
    data = {name: values[0] for name, values in frame.cell_data.items()}
    assert {"yield_function", "vp_effective_strain", "vp_strain", "yielding"} <= set(data)
    flowing = data["yielding"] == 1
    assert flowing.any() and (data["vp_effective_strain"] > 0).any()
    assert np.all(data["s_max"][flowing] < 0) and np.all(data["yield_function"][flowing] > 0)
    history = (out / "history.csv").read_text().splitlines()
    assert "viscoplastic_energy" in history[0]
    plots = tmp_path / "plots"
    result = runner.invoke(app, ["plot", str(out), str(out), "--out", str(plots), "--label", "a", "--label", "b"])
    assert result.exit_code == 0, result.output
    for name in ("force_displacement", "energies", "cracks_fragments", "fragment_sizes"):
        assert (plots / f"{name}.png").stat().st_size > 20_000


def test_plot_refuses_what_is_not_a_run(tmp_path):
    result = runner.invoke(app, ["plot", str(tmp_path / "nowhere")])
    assert result.exit_code == 1 and "run directory not found" in _plain(result.output)
    result = runner.invoke(app, ["plot", str(tmp_path)])
    assert result.exit_code == 1 and "no history.csv" in _plain(result.output)


def test_blas_runs_on_one_thread_during_a_run(small_deck, tmp_path, monkeypatch):
    """BLAS worker threads that spin between calls stall the step kernel's threads
    (fragdem.run._single_threaded_blas): during a run every BLAS library is held to one
    thread, those loaded before it as well as one loaded during it, and the libraries loaded
    before get their thread counts back afterwards."""
    threadpoolctl = pytest.importorskip("threadpoolctl")
    import numpy  # noqa: F401  (loads numpy's BLAS, so that threadpoolctl sees it)

    from fragdem.solver import Solver

    def blas_threads():
        return {pool["filepath"]: pool["num_threads"] for pool in threadpoolctl.threadpool_info()
                if pool["user_api"] == "blas"}

    if not blas_threads():
        pytest.skip("numpy loaded no BLAS library that threadpoolctl can see")
    seen = []
    advance = Solver.advance

    def recording_advance(self, n_steps):
        seen.append(blas_threads())
        return advance(self, n_steps)

    monkeypatch.setattr(Solver, "advance", recording_advance)
    # two BLAS threads before the run (on any machine), so that the limit shows
    with threadpoolctl.threadpool_limits(limits=2, user_api="blas"):
        before = blas_threads()
        assert set(before.values()) == {2}
        result = runner.invoke(app, ["run", str(small_deck), "--out", str(tmp_path / "run"), "--quiet"])
        assert result.exit_code == 0, result.output
        assert seen and all(set(threads.values()) == {1} and set(before) <= set(threads) for threads in seen)
        after = blas_threads()
        assert {path: after[path] for path in before} == before


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 threads to tell a changed count")
def test_run_gives_numba_its_thread_count_back(small_deck, tmp_path):
    """``--threads`` sets numba's thread count for the run only: after a run that finishes and
    after one that fails, the caller's count is back (a sweep worker or a script that runs
    several decks would otherwise inherit it)."""
    before = numba.get_num_threads()
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    try:
        for name, extra, code in (("ok", [], 0), ("failed", ["--set", "solver.energy_tolerance=1e-12"], 1)):
            result = runner.invoke(app, ["run", str(small_deck), "--out", str(tmp_path / name), "--quiet",
                                         "--threads", "1", *extra])
            assert result.exit_code == code, result.output
            assert numba.get_num_threads() == numba.config.NUMBA_NUM_THREADS, name
    finally:
        numba.set_num_threads(before)


# Explicit Perzyna flow with the exponential flow function and a cohesion of 1 Pa: once the
# overstress passes ~700 F0 the rate exp(M F / F0) - 1 overflows to infinity within a few
# steps of loading, whatever the (tiny) fluidity, and the state turns NaN. A deterministic route
# to a blow-up through the deck alone (eq 21 holds only up to an overstress of F0).
BLOWS_UP = ["--set", 'fracture.scheme="viscoplastic"', "--set", 'material.cohesion="1 Pa"',
            "--set", 'material.friction_angle="30 deg"',
            "--set", 'material.viscoplastic={fluidity="1e-9 1/s", flow_function="exponential", exponent=1}']


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
def test_a_state_that_turns_nan_stops_the_run_with_status_failed(small_deck, tmp_path):
    """End to end: the check after each sample sees the non-finite state, stops the run well
    before its end, says why on the console (no traceback) and leaves summary.json and
    status.json with status "failed" and the failed check's message."""
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", str(small_deck), "--out", str(out), "--quiet", *BLOWS_UP])
    assert result.exit_code == 1
    text = _plain(result.output)
    assert "non-finite value (NaN or infinity)" in text and "at step" in text
    assert "Traceback" not in result.output
    summary = json.loads((out / "summary.json").read_text())
    status = json.loads((out / "status.json").read_text())
    assert summary["status"] == "failed" and status["status"] == "failed"
    assert summary["message"].startswith("non-finite value (NaN or infinity)")
    assert status["message"] == summary["message"]
    assert 0 < summary["steps"] and 0 < status["step"] < status["n_steps"]
