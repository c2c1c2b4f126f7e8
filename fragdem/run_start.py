"""How a run starts (``fragdem.run``): compiling the kernels, and what a resumed run checks
before it takes its directory.

- The kernels are compiled once per build of fragdem (numba caches them, see
  fragdem.kernels.options) and that takes about a minute, so a run whose cache is empty says
  so first. Ctrl-C (or SIGTERM) during the compilation stops the run before its first step:
  status.json records it as interrupted and the directory holds no history, checkpoint or
  summary, which is what lets the next ``fragdem run`` take it over without --overwrite
  (fragdem.rundir.STARTED_ENTRIES).
- A run's parallelism is numba's: BLAS is held to one thread while it runs
  (``single_threaded_blas``).
- ``FRAGDEM_STOP_AFTER_STEP=N`` (a testing hook, docs/runs.md) is read once, before the run
  directory is taken: the run then stops as a SIGTERM arriving while it marches to its first
  event (history row or frame) at or after step N would stop it (checkpoint, exit code 3).
- A resumed run continues the output files from the byte lengths and PVD entries its
  checkpoint records. A file shorter than that, a missing frame or a link in the directory
  means the directory was changed after the run stopped: continuing would pad the file
  (with NUL bytes) or write through the link, so the resume is refused, naming the file.
- A run that failed a check (a NaN, the energy balance) is not resumed: the resumed run would
  repeat the same steps bit for bit and fail at the same step. One stopped by a write that
  failed (a full disk: summary.json ``"failure": "write"``) is resumed from its checkpoint.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from pathlib import Path

from fragdem.output.checkpoint import CHECKPOINT_FILE, CheckpointError, load_checkpoint, write_status
from fragdem.rundir import RunDirError, RunLock, _in_use, links_in, lock_holder, read_json, refuse_links

STOP_AFTER_STEP_VARIABLE = "FRAGDEM_STOP_AFTER_STEP"


def stop_after_step() -> int | None:
    """The step of ``FRAGDEM_STOP_AFTER_STEP`` (None when unset or empty); RunError naming the
    variable and its value if it is not a whole number >= 0."""
    text = os.environ.get(STOP_AFTER_STEP_VARIABLE, "").strip()
    if not text:
        return None
    try:
        step = int(text)
    except ValueError:
        step = -1
    if step < 0:
        from fragdem.run import RunError

        raise RunError([f"{STOP_AFTER_STEP_VARIABLE}={text!r}: not a step number; set it to a whole number "
                        f">= 0 (the run stops at its first history row or frame at or after that step, as on "
                        f"SIGTERM) or unset it"])
    return step


COMPILING = "Compiling the kernels (once for this build of fragdem, about a minute)..."


def kernels_cached() -> bool:
    """Whether numba's cache directory for this build holds compiled kernels."""
    import numba

    cache = Path(numba.config.CACHE_DIR)
    return cache.is_dir() and any(cache.rglob("*.nbi"))


@contextlib.contextmanager
def sigterm_interrupts():
    """SIGTERM raises KeyboardInterrupt (as Ctrl-C does) inside the block: while the kernels
    compile, and while a sweep waits for its members. Handlers can only be set in the main
    thread (not in a sweep's worker), so elsewhere the block runs as it is."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(number, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def compile_kernels(make_solver, run_dir: Path, model, quiet: bool, resumed: bool = False):
    """``make_solver()`` warmed up (its kernels compiled or loaded) and the time it took;
    RunInterrupted if Ctrl-C or SIGTERM stops it."""
    if not quiet and not kernels_cached():
        from rich.console import Console

        Console(stderr=True).print(COMPILING, highlight=False)
    start = time.perf_counter()
    try:
        with sigterm_interrupts():
            solver = make_solver()
            solver.warm_up()
    except KeyboardInterrupt:
        from fragdem.run import RunInterrupted

        if resumed:
            message = (f"interrupted while compiling the kernels, before the first step; the checkpoint is "
                       f"untouched: continue with: fragdem run --resume {run_dir}")
        else:
            message = (f"interrupted while compiling the kernels, before the first step: nothing was run; run "
                       f"the deck again with the same --out (no --overwrite needed), or remove {run_dir}")
            write_status(run_dir, {"status": "interrupted", "message": message, "step": 0,
                                   "n_steps": model.n_steps, "time": 0.0, "end_time": model.end_time,
                                   "checkpoint": None, "resumed": False})
        raise RunInterrupted([message]) from None
    return solver, time.perf_counter() - start


def resume_problems(run_dir: Path) -> list[str]:
    """Why ``run_dir`` cannot be resumed, before anything is read at length ([] if it can be
    tried). A damaged summary.json or status.json does not stop a resume: the checkpoint
    says where the run got to, and both files are written again."""
    summary = None
    with contextlib.suppress(RunDirError):
        summary = read_json(run_dir / "summary.json") if (run_dir / "summary.json").is_file() else None
    if summary is not None and summary.get("status") == "finished":
        return [f"{run_dir}: the run has finished; there is nothing to resume"]
    if failed_check(summary):
        return [f"{run_dir}: the run failed a check ({summary.get('message', '')}); resumed, it would repeat "
                f"the same steps bit for bit and fail there again: change the deck and run it again with "
                f"--overwrite"]
    if not run_dir.is_dir() or not (run_dir / CHECKPOINT_FILE).is_file():
        try:
            load_checkpoint(run_dir)
        except CheckpointError as error:
            status = None
            with contextlib.suppress(RunDirError):
                status = read_json(run_dir / "status.json") if (run_dir / "status.json").is_file() else None
            if status and status.get("status") == "interrupted" and not status.get("step"):
                return [f"{run_dir}: the run was stopped before its first step, so there is no checkpoint; "
                        f"run the deck again with --out {run_dir} (no --overwrite needed)"]
            return [str(error)]
    try:
        refuse_links(run_dir)
    except RunDirError as error:
        return error.errors
    return []


def failed_check(summary: dict | None) -> bool:
    """Whether a run's summary.json says it stopped on a failed check (not resumable)."""
    return summary is not None and summary.get("status") == "failed" and summary.get("failure") == "check"


def prepare_resume(run_dir: Path) -> RunLock:
    """The lock on ``run_dir`` for a resumed run; RunDirError if a live process holds it."""
    holder = lock_holder(run_dir)
    if holder is not None:
        raise _in_use(run_dir, holder)
    try:
        lock = RunLock(run_dir)
    except OSError as error:
        raise RunDirError([f"{run_dir}: cannot take the run directory ({error.strerror})"]) from None
    if links_in(run_dir):                 # a link planted since resume_problems looked
        lock.release()
        refuse_links(run_dir)
    return lock


def check_outputs(run_dir: Path, progress: dict) -> list[str]:
    """The output files that do not hold what the checkpoint's ``progress`` records."""
    checkpoint = progress.get("checkpoint") or {}
    at = f"the checkpoint (step {checkpoint.get('step', '?')})"
    fix = "the directory was changed after the run stopped; start the run again with --overwrite"
    problems = []
    frames = progress.get("frames") or {}
    for name, offset in (("history.csv", progress.get("history")), ("fragments.csv", frames.get("fragments"))):
        if offset is None:
            continue
        path = run_dir / name
        size = os.path.getsize(path) if path.is_file() else None
        if size is None:
            problems.append(f"{path}: missing, but {at} records {offset} bytes of it; {fix}")
        elif size < offset:
            problems.append(f"{path}: {size} bytes, shorter than the {offset} bytes {at} records (the file "
                            f"was cut); {fix}")
    for key in ("series", "cracks", "indenter", "platens", "multiblock"):
        missing = [file for _, file in frames.get(key) or [] if not (run_dir / file).is_file()]
        if missing:
            problems.append(f"{run_dir / missing[0]}: missing ({len(missing)} file(s) listed by {at}); {fix}")
    return problems


BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
"""Environment variables that set the thread count of a BLAS library when it is loaded."""


@contextlib.contextmanager
def single_threaded_blas():
    """A context in which BLAS (numpy's and scipy's OpenBLAS, or MKL) uses one thread: a run's
    parallelism is numba's.

    Why: after each call, OpenBLAS keeps its worker threads spinning for a while (of the order
    of 0.1 s) in wait for the next one, on the cores the step kernel's threads need. Any
    numpy call that reaches BLAS between steps (a vector dot product in a snapshot, say, taken
    at every history row) then stalls the steps that follow: on the Fig. 3 case, with a
    snapshot every two steps, the compiled step took 9.3 ms instead of 2.0 and crack
    insertion 2.6 times as long, with 40% of the CPU time spent in OpenBLAS's idle loop.

    The libraries loaded already are limited through threadpoolctl; one loaded during the run
    (numba loads scipy's when it first loads a kernel that does linear algebra) reads the
    environment variables, set to 1 for the run (and it keeps one thread after it). Both are
    restored at the end."""
    from threadpoolctl import threadpool_limits

    saved = {name: os.environ.get(name) for name in BLAS_THREAD_VARIABLES}
    os.environ.update({name: "1" for name in BLAS_THREAD_VARIABLES})
    try:
        with threadpool_limits(limits=1, user_api="blas"):
            yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


@contextlib.contextmanager
def numba_threads_restored():
    """A context that gives numba's thread count back as it was (``--threads`` sets it for the run)."""
    import numba

    before = numba.get_num_threads()
    try:
        yield
    finally:
        numba.set_num_threads(before)
