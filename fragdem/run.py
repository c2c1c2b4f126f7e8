"""``fragdem run``: march a Model through time and write the run directory.

Layout: deck.resolved.toml, series.pvd + frames/*.vtu,
indenter.pvd + indenter/*.vtu, cracks.pvd + cracks/*.vtu, run.pvd + frames/*.vtm (each
frame's pieces together; fragdem.run_frames), history.csv, fragments.csv, summary.json,
status.json and checkpoint.npz. A run that stops on a failed check still
writes summary.json with ``"status": "failed"`` and the reason.

Checkpoints (fragdem.output.checkpoint) are written every ``output.checkpoint_frames``
frames and when SIGINT (Ctrl-C) or SIGTERM asks the run to stop; ``resume`` continues from
the last one. What makes the continuation exact: the checkpoint holds the whole Solver (the
state, the fracture topology, the contact lists and histories, the step count on which the
random plane signs of eq 9 depend), the index of the next event, and how far each output
had got (the byte length of history.csv and fragments.csv, the PVD entries); a resumed run
cuts the CSV files back to those lengths and writes the later frames again, so its
directory ends up byte for byte that of an uninterrupted run (summary.json and status.json
aside, which record wall times and the resumption).
"""

from __future__ import annotations

import json
import signal
import threading
import time
from pathlib import Path

from fragdem import __version__
from fragdem.fracture.fragments import fragment_properties
from fragdem.output.checkpoint import (CHECKPOINT_FILE, CheckpointError, load_checkpoint, save_checkpoint,
                                       write_atomic, write_status)
from fragdem.output.history import (COHESIVE_COLUMNS, CONDITION_COLUMNS, HISTORY_COLUMNS, VELOCITY_FORCE_COLUMNS,
                                    HistoryWriter)
from fragdem.rundir import RunDirError, prepare_run_directory
from fragdem.platens import platen_columns, platen_row
from fragdem.run_frames import FrameWriter
from fragdem.run_start import (BLAS_THREAD_VARIABLES, check_outputs, compile_kernels, prepare_resume,  # noqa: F401
                                numba_threads_restored, resume_problems, single_threaded_blas as _single_threaded_blas,
                                stop_after_step, STOP_AFTER_STEP_VARIABLE)


class RunError(Exception):
    """A run could not start or stopped on a failed check."""

    def __init__(self, errors: list[str]):
        super().__init__("; ".join(errors))
        self.errors = errors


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
        "load_work": snap.load_work, "velocity_work": snap.velocity_work, "absorbed_energy": snap.absorbed_energy,
        "cohesive_energy": snap.cohesive_energy, "fracture_energy": snap.fracture_energy,
        "velocity_force_x": snap.velocity_force[0], "velocity_force_y": snap.velocity_force[1],
    }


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


class RunInterrupted(RunError):
    """The run stopped on a signal after writing a checkpoint; ``fragdem run --resume`` continues it."""


class _StopRequests:
    """SIGINT (Ctrl-C) and SIGTERM ask the run to stop at the next event (history row), after a
    checkpoint; a second signal stops it at once. Handlers are only installed in the main
    thread (signal handlers cannot be set elsewhere, e.g. in a worker of a sweep)."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.requested = None
        self._previous = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for number in self.SIGNALS:
                self._previous[number] = signal.signal(number, self._handle)
        return self

    def _handle(self, number, frame):
        if self.requested is not None:
            raise KeyboardInterrupt
        self.requested = signal.Signals(number).name

    def __exit__(self, *exc):
        for number, handler in self._previous.items():
            signal.signal(number, handler)
        return False


def _final(snap) -> dict:
    return {"step": snap.step, "time": snap.time, "indenter_displacement": snap.indenter_travel,
            "indenter_force": snap.indenter_force, "kinetic_energy": snap.kinetic_energy,
            "strain_energy": snap.strain_energy, "viscoplastic_energy": snap.viscoplastic_energy,
            "relative_energy_error": snap.relative_energy_error,
            "fragments": snap.n_fragments, "cracks_tensile": snap.crack_counts[0],
            "cracks_shear": snap.crack_counts[1]}


def execute(deck, model, run_dir: Path, *, threads: int | None = None, overwrite: bool = False,
            quiet: bool = False, deck_path: Path | None = None) -> dict:
    """Run ``model`` and write ``run_dir``; return the summary dict. Raise RunError on failure
    (RunInterrupted after a signal, with a checkpoint to resume from). ``overwrite`` replaces
    a run directory (only one, see fragdem.rundir); ``deck_path``: the deck file, whose
    directories are never used as ``run_dir``."""
    with _single_threaded_blas(), numba_threads_restored():
        n_threads = _set_threads(threads)
        stop_after = stop_after_step()
        try:
            lock = prepare_run_directory(Path(run_dir), overwrite=overwrite, deck_path=deck_path)
        except RunDirError as error:
            raise RunError(error.errors) from None
        try:
            return _execute(deck, model, Path(run_dir), n_threads, quiet, stop_after)
        finally:
            lock.release()


def _execute(deck, model, run_dir: Path, n_threads: int, quiet: bool, stop_after: int | None) -> dict:
    import tomli_w

    from fragdem.deck import resolved_deck_dict

    write_atomic(run_dir / "deck.resolved.toml", tomli_w.dumps(resolved_deck_dict(deck)).encode("utf-8"))
    from fragdem.solver import Solver

    solver, compile_time = compile_kernels(lambda: Solver(model), run_dir, model, quiet)
    progress = {"next_event": 0, "max_error": 0.0, "wall_time_s": 0.0, "compile_time_s": compile_time,
                "final": None, "history": None, "frames": None, "checkpoint": None}
    return _march(run_dir, solver, progress, n_threads, quiet, stop_after)


def resume(run_dir: Path, *, threads: int | None = None, quiet: bool = False) -> dict:
    """Continue the run in ``run_dir`` from its checkpoint; the result is bit for bit that of
    the run had it not stopped. Raise RunError if there is nothing to resume, if a live
    process holds the directory, or if it is damaged (links, a CSV file shorter than the
    checkpoint records)."""
    with _single_threaded_blas(), numba_threads_restored():
        run_dir = Path(run_dir)
        problems = resume_problems(run_dir)
        if problems:
            raise RunError(problems)
        stop_after = stop_after_step()
        try:
            lock = prepare_resume(run_dir)
        except RunDirError as error:
            raise RunError(error.errors) from None
        try:
            return _resume(run_dir, threads=threads, quiet=quiet, stop_after=stop_after)
        finally:
            lock.release()


def _resume(run_dir: Path, *, threads: int | None, quiet: bool, stop_after: int | None) -> dict:
    try:
        arrays, meta = load_checkpoint(run_dir)
    except CheckpointError as error:
        raise RunError([str(error)]) from None
    progress = meta["progress"]
    problems = check_outputs(run_dir, progress)
    if problems:
        raise RunError(problems)
    n_threads = _set_threads(threads)
    from fragdem.persist import solver_from_checkpoint

    try:
        solver, compile_time = compile_kernels(lambda: solver_from_checkpoint(run_dir, arrays, meta), run_dir,
                                               None, quiet, resumed=True)
    except CheckpointError as error:
        raise RunError([str(error)]) from None
    progress["compile_time_s"] += compile_time
    return _march(run_dir, solver, progress, n_threads, quiet, stop_after)


def _checkpoint(run_dir: Path, solver, progress: dict, next_event: int, history, frames, wall_time: float,
                event_step: int) -> dict:
    """Write the checkpoint for a continuation at event ``next_event``; return its {step, time}."""
    from fragdem.persist import checkpoint_contents

    progress = {**progress, "next_event": next_event, "wall_time_s": wall_time,
                "history": history.offset(), "frames": frames.positions(),
                "checkpoint": {"step": event_step, "time": event_step * solver.model.dt}}
    arrays, meta = checkpoint_contents(solver)
    save_checkpoint(run_dir, arrays, {"progress": progress, **meta})
    return progress["checkpoint"]


def _march(run_dir: Path, solver, progress: dict, n_threads: int, quiet: bool, stop_after: int | None) -> dict:
    """The event loop shared by a new run and a resumed one: snapshots at the history and
    frame steps, checkpoints at the deck's interval and on a stop request, summary.json.
    ``stop_after`` (FRAGDEM_STOP_AFTER_STEP): a stop request at the first event at or after
    that step, tested once per event like a signal's; a resumed run has passed a step at or
    before its checkpoint's, so it ignores it there."""
    model = solver.model
    frame_steps = set(int(s) for s in model.frame_steps)
    history_steps = set(range(0, model.n_steps + 1, model.history_interval)) | {model.n_steps}
    checkpoint_steps = set(int(s) for s in model.checkpoint_steps)
    events = sorted(frame_steps | history_steps)
    resuming = progress["history"] is not None
    frames = FrameWriter(run_dir, model, progress["frames"])
    columns = (HISTORY_COLUMNS + (CONDITION_COLUMNS if model.conditions is not None else ())
               + (VELOCITY_FORCE_COLUMNS if model.conditions is not None and model.conditions.has_velocities else ())
               + (COHESIVE_COLUMNS if model.cohesive is not None else ())
               + (platen_columns(model.platens) if model.platens else ()))
    history = HistoryWriter(run_dir / "history.csv", resume_at=progress["history"], columns=columns)
    # failure: "check" (a failed check, which a resume would repeat bit for bit: refused) or
    # "write" (the disk or the directory: resumable from the last checkpoint once fixed)
    status, message, failure = "finished", "", None
    max_error, final, checkpoint = progress["max_error"], progress["final"], progress["checkpoint"]
    if stop_after is not None and checkpoint is not None and stop_after <= checkpoint["step"]:
        stop_after = None
    loop_start = time.perf_counter()
    wall_before = progress["wall_time_s"]

    def report(state: str, step: int, text: str = "") -> None:
        write_status(run_dir, {"status": state, "message": text, "step": step, "n_steps": model.n_steps,
                               "time": step * model.dt, "end_time": model.end_time, "checkpoint": checkpoint,
                               "resumed": resuming, "fragdem_version": __version__})

    report("running", 0 if final is None else final["step"])
    try:
        with _progress(quiet) as bar, _StopRequests() as stop:
            task = bar.add_task("run", total=model.n_steps, sim_time=0.0, rate=0.0)
            for index in range(progress["next_event"], len(events)):
                step = events[index]
                snap = solver.snapshot_at(step)
                final = _final(snap)
                if step in history_steps:
                    history.write(_history_row(snap) | platen_row(model.platens, snap))
                if step in frame_steps:
                    frames.write(snap, fragment_properties(
                        snap.fragment, snap.n_fragments, snap.triangles, snap.x, snap.velocity, snap.mass,
                        model.area))
                max_error = max(max_error, snap.relative_energy_error)
                reason = _check(model, snap)
                if reason is not None:
                    status, failure = "failed", "check"
                    message = f"{reason} at step {step} (t = {snap.time:.6g} s)"
                    break
                wall = wall_before + time.perf_counter() - loop_start
                if stop_after is not None and step >= stop_after and stop.requested is None:
                    stop.requested = f"{STOP_AFTER_STEP_VARIABLE}={stop_after}"
                if stop.requested is not None or (step in checkpoint_steps and index + 1 < len(events)):
                    checkpoint = _checkpoint(run_dir, solver, {**progress, "max_error": max_error, "final": final},
                                             index + 1, history, frames, wall, step)
                if stop.requested is not None:
                    status = "interrupted"
                    message = (f"stopped by {stop.requested} at step {step} (t = {snap.time:.6g} s) after writing "
                               f"a checkpoint; continue with: fragdem run --resume {run_dir}")
                    break
                if step in frame_steps:
                    report("running", step)
                elapsed = time.perf_counter() - loop_start
                bar.update(task, completed=step, sim_time=snap.time,
                           rate=solver.state.step / elapsed if elapsed > 0 else 0.0)
    except KeyboardInterrupt:
        status = "interrupted"
        message = "interrupted by the user (a second signal) before a checkpoint could be written"
        if checkpoint is not None:
            message += f"; the last checkpoint (step {checkpoint['step']}) can be resumed: fragdem run --resume {run_dir}"
    except OSError as error:
        # a full disk or a directory that became unwritable: every file is written whole or
        # not at all (temporary names, rows cut back), so what is there is complete
        status, failure = "failed", "write"
        at = "" if final is None else f" after step {final['step']} (t = {final['time']:.6g} s)"
        then = (f"free space and resume from the last checkpoint (step {checkpoint['step']}): fragdem run --resume "
                f"{run_dir}" if checkpoint else "no checkpoint was written yet (output.checkpoint_frames sets how "
                "often): free space and run the deck again with --overwrite")
        message = (f"cannot write to the run directory {run_dir}{at}: {error.strerror or error}"
                   f"{' (' + str(error.filename) + ')' if error.filename else ''}; the frames and rows written "
                   f"before are complete; {then}")
    finally:
        history.close()
        frames.fragments.close()
    loop_time = wall_before + time.perf_counter() - loop_start
    if status == "finished":
        # nothing is left to resume (and a checkpoint is as large as the state)
        (run_dir / CHECKPOINT_FILE).unlink(missing_ok=True)
        checkpoint = None
    quality = model.quality
    steps_done = 0 if final is None else final["step"]
    summary = {
        "fragdem_version": __version__, "title": model.title, "seed": model.seed,
        "status": status, "message": message, "failure": failure, "deck": "deck.resolved.toml",
        "wall_time_s": loop_time, "compile_time_s": progress["compile_time_s"], "threads": n_threads,
        "resumed": resuming,
        "steps": steps_done, "dt": model.dt, "dt_governing": model.dt_governing,
        "dt_limits": model.dt_limits, "safety": model.safety, "end_time": model.end_time,
        "n_nodes": model.n_nodes, "n_elements": model.n_elements, "mesh": model.mesh_description,
        "mesh_quality": {"min_angle_deg": quality.min_angle_deg, "max_angle_deg": quality.max_angle_deg,
                         "min_altitude_m": quality.min_altitude, "max_edge_m": quality.max_edge},
        "element_steps_per_s": model.n_elements * steps_done / loop_time if loop_time > 0 else 0.0,
        "frames": len(frames.series.entries), "max_relative_energy_error": max_error,
        "checkpoint": checkpoint,
        "final": final,
        "scheme": model.scheme,
    }
    try:
        write_atomic(run_dir / "summary.json", (json.dumps(summary, indent=2) + "\n").encode("utf-8"))
        report(status, steps_done, message)
    except OSError as error:
        if status == "finished":
            status, message = "failed", f"cannot write summary.json in {run_dir}: {error.strerror or error}"
        else:
            message += f" (summary.json could not be written either: {error.strerror or error})"
    if status == "interrupted":
        raise RunInterrupted([message])
    if status != "finished":
        raise RunError([f"{message}; partial results and summary.json (status '{status}') are in {run_dir}"])
    return summary
