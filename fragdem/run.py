"""``fragdem run``: march a Model through time and write the run directory.

Layout (DESIGN.md section 5): deck.resolved.toml, series.pvd + frames/*.vtu,
indenter.pvd + indenter/*.vtu, cracks.pvd + cracks/*.vtu, history.csv, fragments.csv,
summary.json. A run that stops on a failed check
still writes summary.json with ``"status": "failed"`` and the reason.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path

import numpy as np

from fragdem import __version__
from fragdem.kernels.stress import principal_stresses, stress_tensor, von_mises
from fragdem.fracture.fragments import fragment_properties
from fragdem.output.fragments import FragmentWriter
from fragdem.output.history import HistoryWriter
from fragdem.output.vtu import PvdSeries, write_vtu


class RunError(Exception):
    """A run could not start or stopped on a failed check."""

    def __init__(self, errors: list[str]):
        super().__init__("; ".join(errors))
        self.errors = errors


def _prepare_directory(run_dir: Path, overwrite: bool) -> None:
    if run_dir.exists() and not run_dir.is_dir():
        raise RunError([f"--out {run_dir}: exists and is not a directory; choose another path"])
    if run_dir.exists() and any(run_dir.iterdir()):
        if not overwrite:
            raise RunError([f"run directory {run_dir} already exists; pass --overwrite to replace it "
                            f"or --out to choose another directory"])
        shutil.rmtree(run_dir)
    try:
        (run_dir / "frames").mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise RunError([f"--out {run_dir}: cannot create the run directory ({error.strerror})"]) from None


def _set_threads(threads: int | None) -> int:
    import numba

    if threads is not None:
        if threads > numba.config.NUMBA_NUM_THREADS:
            raise RunError([f"--threads {threads}: at most {numba.config.NUMBA_NUM_THREADS} threads are "
                            f"available on this machine"])
        numba.set_num_threads(threads)
    return int(numba.get_num_threads())


def _history_row(snap) -> dict:
    return {
        "step": snap.step, "time": snap.time, "indenter_displacement": snap.indenter_travel,
        "indenter_force": snap.indenter_force, "indenter_force_x": snap.indenter_force_x,
        "kinetic_energy": snap.kinetic_energy, "strain_energy": snap.strain_energy,
        "contact_energy": snap.contact_energy, "damping_energy": snap.damping_energy,
        "friction_energy": snap.friction_energy, "viscoplastic_energy": snap.viscoplastic_energy,
        "insertion_energy": snap.insertion_energy,
        "external_work": snap.external_work,
        "energy_error": snap.energy_error, "relative_energy_error": snap.relative_energy_error,
        "fragments": snap.n_fragments, "largest_fragment_area": float(snap.fragment_area.max()),
        "cracks_tensile": snap.crack_counts[0], "cracks_shear": snap.crack_counts[1],
    }


def frame_fields(model, snap) -> tuple[dict, dict]:
    """Point and cell data of one frame (see docs/contracts.md, 'Output')."""
    n = snap.x.shape[0]
    displacement = np.zeros((n, 3))
    displacement[:, :2] = snap.x - snap.reference_x
    velocity = np.zeros((n, 3))
    velocity[:, :2] = snap.velocity
    s_max, s_min = principal_stresses(snap.stress)
    cell_data = {
        "stress": stress_tensor(snap.stress),
        "stress_xx": snap.stress[:, 0], "stress_yy": snap.stress[:, 1],
        "stress_zz": snap.stress[:, 2], "stress_xy": snap.stress[:, 3],
        "s_max": s_max, "s_min": s_min, "von_mises": von_mises(snap.stress),
        "fragment": snap.fragment, "fragment_area": snap.fragment_area[snap.fragment],
        "state": snap.element_state,
    }
    if model.fragmenting:
        cell_data["tensile_strength"] = snap.tensile_strength
        cell_data["compressive_strength"] = snap.compressive_strength
    if model.flows:
        cell_data["yield_function"] = snap.yield_function
        cell_data["vp_effective_strain"] = snap.vp_effective_strain
        cell_data["vp_strain"] = stress_tensor(snap.vp_strain)
        cell_data["yielding"] = snap.yielding
    return {"displacement": displacement, "velocity": velocity}, cell_data


class _Frames:
    """Writes frames/frame_NNNN.vtu (+ the indenter polygon) and keeps the PVD indexes current."""

    def __init__(self, run_dir: Path, model):
        self.run_dir, self.model = run_dir, model
        self.series = PvdSeries(run_dir / "series.pvd")
        (run_dir / "cracks").mkdir(exist_ok=True)
        self.crack_series = PvdSeries(run_dir / "cracks.pvd")
        self.fragments = FragmentWriter(run_dir / "fragments.csv")
        self.indenter_series = None
        if model.indenter is not None:
            (run_dir / "indenter").mkdir(exist_ok=True)
            self.indenter_series = PvdSeries(run_dir / "indenter.pvd")

    def write(self, snap, fragments: dict) -> None:
        """Frame, crack and indenter files of ``snap``; ``fragments`` the fragment table."""
        index = len(self.series.entries)
        name = f"frames/frame_{index:04d}.vtu"
        point_data, cell_data = frame_fields(self.model, snap)
        field_data = {"time": np.array([snap.time])}
        write_vtu(self.run_dir / name, snap.x, [("triangle", snap.triangles)], point_data,
                  cell_data, field_data)
        crack_name = f"cracks/cracks_{index:04d}.vtu"
        cracks = snap.cracks
        write_vtu(self.run_dir / crack_name, snap.x, [("line", cracks["nodes"])],
                  cell_data={"mode": cracks["mode"], "time": cracks["time"], "misfit": cracks["misfit"]},
                  field_data=field_data)
        self.crack_series.add(snap.time, crack_name)
        self.fragments.write(index, snap.time, fragments)
        if self.indenter_series is not None:
            ind_name = f"indenter/indenter_{index:04d}.vtu"
            polygon = self.model.indenter.polygon(snap.indenter_travel)
            write_vtu(self.run_dir / ind_name, polygon, [("polygon", np.arange(len(polygon))[None, :])],
                      field_data=field_data)
            self.indenter_series.add(snap.time, ind_name)
        self.series.add(snap.time, name)


def _check(model, snap) -> str | None:
    """Return why the run must stop, or None."""
    if not snap.finite:
        return "non-finite value (NaN or infinity) in positions, velocities or stresses"
    if snap.relative_energy_error > model.energy_tolerance:
        return (f"energy balance: relative error {snap.relative_energy_error:.3g} exceeds "
                f"solver.energy_tolerance = {model.energy_tolerance:g}")
    return None


def _progress(quiet: bool):
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    return Progress(
        TextColumn("[bold]fragdem[/bold]"), BarColumn(),
        TextColumn("t = {task.fields[sim_time]:.4g} s"),
        TextColumn("{task.fields[rate]:,.0f} steps/s"),
        TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
        disable=quiet, transient=False)


def execute(deck, model, run_dir: Path, *, threads: int | None = None, overwrite: bool = False,
            quiet: bool = False) -> dict:
    """Run ``model`` and write ``run_dir``; return the summary dict. Raise RunError on failure."""
    import tomli_w

    from fragdem.deck import resolved_deck_dict

    run_dir = Path(run_dir)
    n_threads = _set_threads(threads)
    _prepare_directory(run_dir, overwrite)
    (run_dir / "deck.resolved.toml").write_text(tomli_w.dumps(resolved_deck_dict(deck)), encoding="utf-8")

    from fragdem.solver import Solver

    start = time.perf_counter()
    solver = Solver(model)
    solver.warm_up()
    compile_time = time.perf_counter() - start

    frame_steps = set(int(s) for s in model.frame_steps)
    history_steps = set(range(0, model.n_steps + 1, model.history_interval)) | {model.n_steps}
    events = sorted(frame_steps | history_steps)
    frames = _Frames(run_dir, model)
    history = HistoryWriter(run_dir / "history.csv")
    status, message, last = "finished", "", None
    max_error = 0.0
    loop_start = time.perf_counter()
    try:
        with _progress(quiet) as progress:
            task = progress.add_task("run", total=model.n_steps, sim_time=0.0, rate=0.0)
            for step in events:
                snap = solver.snapshot_at(step)
                last = snap
                if step in history_steps:
                    history.write(_history_row(snap))
                if step in frame_steps:
                    frames.write(snap, fragment_properties(
                        snap.fragment, snap.n_fragments, snap.triangles, snap.x, snap.velocity, snap.mass,
                        model.area))
                max_error = max(max_error, snap.relative_energy_error)
                reason = _check(model, snap)
                if reason is not None:
                    status = "failed"
                    message = f"{reason} at step {step} (t = {snap.time:.6g} s)"
                    break
                elapsed = time.perf_counter() - loop_start
                progress.update(task, completed=step, sim_time=snap.time,
                                rate=solver.state.step / elapsed if elapsed > 0 else 0.0)
    except KeyboardInterrupt:
        status, message = "interrupted", "interrupted by the user"
    finally:
        history.close()
        frames.fragments.close()
    loop_time = time.perf_counter() - loop_start
    quality = model.quality
    steps_done = 0 if last is None else last.step
    summary = {
        "fragdem_version": __version__, "title": model.title, "seed": model.seed,
        "status": status, "message": message, "deck": "deck.resolved.toml",
        "wall_time_s": loop_time, "compile_time_s": compile_time, "threads": n_threads,
        "steps": steps_done, "dt": model.dt, "dt_governing": model.dt_governing,
        "dt_limits": model.dt_limits, "safety": model.safety, "end_time": model.end_time,
        "n_nodes": model.n_nodes, "n_elements": model.n_elements, "mesh": model.mesh_description,
        "mesh_quality": {"min_angle_deg": quality.min_angle_deg, "max_angle_deg": quality.max_angle_deg,
                         "min_altitude_m": quality.min_altitude, "max_edge_m": quality.max_edge},
        "element_steps_per_s": model.n_elements * steps_done / loop_time if loop_time > 0 else 0.0,
        "frames": len(frames.series.entries), "max_relative_energy_error": max_error,
        "final": None if last is None else {
            "time": last.time, "indenter_displacement": last.indenter_travel,
            "indenter_force": last.indenter_force, "kinetic_energy": last.kinetic_energy,
            "strain_energy": last.strain_energy, "viscoplastic_energy": last.viscoplastic_energy,
            "relative_energy_error": last.relative_energy_error,
            "fragments": last.n_fragments, "cracks_tensile": last.crack_counts[0],
            "cracks_shear": last.crack_counts[1]},
        "scheme": model.scheme,
    }
    tmp = run_dir / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, run_dir / "summary.json")
    if status != "finished":
        raise RunError([f"{message}; partial results and summary.json (status '{status}') are in {run_dir}"])
    return summary
