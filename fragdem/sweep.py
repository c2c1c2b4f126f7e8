"""``fragdem sweep``: ensembles of one deck over seeds and parameter grids, on Dask distributed.

A sweep is the product of a grid (``--grid key=v1,v2,...``, repeatable: every combination)
and a list of seeds (``--seeds 1-32`` or ``1,5,9``). Member k (in that order: grid
combinations outermost, seeds innermost) runs the deck with the grid values and
``meta.seed`` set as ``--set`` overrides, into ``OUT/member_kkkk``; one single-threaded
simulation per Dask worker, so a LocalCluster of N workers uses N cores without
oversubscribing them. ``sweep.csv`` gets one row per member (parameters, seed, status, error,
wall time, peak indenter force, final crack counts, fragment count, fragment size
percentiles), rewritten atomically as members finish.

Re-running a sweep into the same OUT reuses a member's run directory only if its
deck.resolved.toml is the one the member would run now (the deck with the --set, grid and
seed overrides resolved, and the fragdem version): a finished one is kept as it is, an
unfinished one with a checkpoint is resumed from it (unless it failed a check, which the
resume would repeat bit for bit), anything else is run again. A member
directory holding a run with other settings stops the sweep before anything runs, naming it,
unless ``--overwrite`` is given (then it is run again with the new settings).

Each member's result lives in its run directory: a worker returns only whether it ran, its
future is released as soon as it is done (so a worker that dies later holds no result that
Dask would recompute), a member never replaces a finished run of its own settings (a
recomputed or duplicated task finds it finished and writes nothing; the run lock,
fragdem.rundir, keeps two copies from running at once), and sweep.csv is written from what
the directories hold.
A member that fails (a model that cannot be built, a failed energy check, a crash of its worker)
is recorded with its error and does not stop the others. Deck errors (a mistyped key or a
value out of range in ``--grid`` or ``--set``) are caught before anything runs, for every grid
combination, since they would fail every seed alike.

Where it runs: an embedded ``LocalCluster`` by default (``--workers N``, default the number of
cores), or an existing cluster (``--scheduler tcp://host:8786``; start one with
``dask scheduler`` on one machine and ``dask worker tcp://host:8786 --nthreads 1`` on each
machine, with fragdem installed everywhere and OUT on a file system all of them see).
dask is imported inside the functions that need it.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fragdem.output.files import write_text_atomic

SWEEP_FILE = "sweep.csv"
MEMBER_PREFIX = "member_"
SIZE_PERCENTILES = (10, 50, 90)
"""Percentiles of the fragment size d = sqrt(4 A / pi) in sweep.csv (last frame, by count)."""

MAX_MEMBERS = 10_000
"""At most this many members in one sweep (seeds times grid combinations): each is a run
directory and a task; the counts are checked before any list is built."""

RESULT_COLUMNS = ("status", "error", "wall_time_s", "peak_indenter_force", "cracks_tensile", "cracks_shear",
                  "fragments") + tuple(f"size_p{p}" for p in SIZE_PERCENTILES)


class SweepError(Exception):
    def __init__(self, errors: list[str]):
        super().__init__("; ".join(errors))
        self.errors = errors


@dataclass(frozen=True)
class Member:
    index: int
    seed: int
    params: tuple[tuple[str, str], ...]     # (dotted key, value as given) of the grid

    @property
    def name(self) -> str:
        return f"{MEMBER_PREFIX}{self.index:04d}"

    @property
    def overrides(self) -> list[str]:
        return [f"{key}={value}" for key, value in self.params] + [f"meta.seed={self.seed}"]


def parse_seeds(text: str) -> list[int]:
    """'1-32', '1,5,9' or '1-4,10' -> sorted unique seeds; SweepError naming the bad part."""
    seeds: set[int] = set()
    for part in (p.strip() for p in text.split(",")):
        try:
            if "-" in part:
                first, last = (int(v) for v in part.split("-", 1))
                if last < first:
                    raise ValueError
            else:
                first = last = int(part)
        except ValueError:
            raise SweepError([f"--seeds {text!r}: {part!r} is not a seed or a range first-last; write e.g. "
                              f"'1-32' or '1,5,9'"]) from None
        if last - first + 1 + len(seeds) > MAX_MEMBERS:      # before the range is built
            raise SweepError([f"--seeds {text!r}: more than {MAX_MEMBERS} seeds; a sweep has at most "
                              f"{MAX_MEMBERS} members: split it into several sweeps"])
        seeds.update(range(first, last + 1))
    return sorted(seeds)


def parse_grid(entries: list[str]) -> list[tuple[str, list[str]]]:
    """['interface.friction=0.3,0.577', ...] -> [(key, values)]; SweepError on a malformed entry."""
    grid = []
    for entry in entries:
        key, sep, values = entry.partition("=")
        key = key.strip()
        items = [v.strip() for v in values.split(",") if v.strip()]
        if not sep or not key or not items:
            raise SweepError([f"--grid {entry!r}: write dotted.key=value1,value2,..."])
        if key == "meta.seed":
            raise SweepError([f"--grid {entry!r}: give seeds with --seeds"])
        if any(key == other for other, _ in grid):
            raise SweepError([f"--grid {key}: given twice; list all its values in one --grid"])
        grid.append((key, items))
    return grid


def members(grid: list[tuple[str, list[str]]], seeds: list[int]) -> list[Member]:
    count = len(seeds)
    for _, values in grid:
        count *= len(values)
    if count > MAX_MEMBERS:
        sizes = " x ".join([*(str(len(values)) for _, values in grid), f"{len(seeds)} seeds"])
        raise SweepError([f"--grid/--seeds: {sizes} = {count} members; a sweep has at most {MAX_MEMBERS}: "
                          f"split it into several sweeps"])
    combos = itertools.product(*[[(key, v) for v in values] for key, values in grid]) if grid else [()]
    return [Member(k, seed, tuple(combo))
            for k, (combo, seed) in enumerate(itertools.product(list(combos), seeds))]


def member_result(run_dir: Path) -> dict:
    """The result columns of a member from its run directory (reads what the run wrote)."""
    from fragdem.plot import RunData

    run = RunData(run_dir)
    summary = run.summary
    final = summary.get("final") or {}
    row = {"status": summary["status"], "error": "" if summary["status"] == "finished" else summary["message"],
           "wall_time_s": summary["wall_time_s"], "cracks_tensile": final.get("cracks_tensile", ""),
           "cracks_shear": final.get("cracks_shear", ""), "fragments": final.get("fragments", ""),
           "peak_indenter_force": float(run.history["indenter_force"].max())}
    sizes = run.last_fragments()[2]
    for p in SIZE_PERCENTILES:
        row[f"size_p{p}"] = float(np.percentile(sizes, p)) if sizes.size else ""
    return row


def resolved_text(deck_path: Path, overrides: list[str]) -> str:
    """The deck.resolved.toml a member with these overrides writes (DeckError if invalid)."""
    import tomli_w

    from fragdem.deck import load_deck, resolved_deck_dict

    return tomli_w.dumps(resolved_deck_dict(load_deck(Path(deck_path), overrides)))


def member_state(run_dir: Path, expected: str) -> str:
    """What ``run_dir`` holds for a member that would write ``expected`` as its resolved deck:
    "absent" (nothing, or a run that never got to its first step), "other" (a run with other
    settings), "finished", "resumable" (a checkpoint) or "failed" (stopped without one, or on
    a failed check, which a resume would repeat: it is run again)."""
    from fragdem.rundir import has_started

    resolved = run_dir / "deck.resolved.toml"
    if not run_dir.is_dir() or not has_started(run_dir):
        return "absent"
    try:
        same = resolved.read_text(encoding="utf-8") == expected
    except (OSError, UnicodeDecodeError):
        same = False
    if not same:
        return "other"
    if _finished(run_dir):
        return "finished"
    from fragdem.output.checkpoint import CHECKPOINT_FILE
    from fragdem.run_start import failed_check

    if failed_check(_summary(run_dir)):
        return "failed"
    return "resumable" if (run_dir / CHECKPOINT_FILE).is_file() else "failed"


def run_member(deck_path: str, overrides: list[str], run_dir: str, replace: bool = False) -> dict:
    """Run one member (in a Dask worker) unless its directory holds its finished run; resume it
    from its checkpoint if it has one. Never raises; returns {"status", "error"} (the result
    columns are read from the directory, ``member_result``). ``replace``: a directory holding
    a run with other settings is run again (else the member fails, naming it)."""
    from fragdem.deck import DeckError, load_deck
    from fragdem.model import ModelError, build_model
    from fragdem.run import RunError, execute, resume

    start = time.perf_counter()
    run_dir = Path(run_dir)

    def failed(error: str) -> dict:
        return {"status": "failed", "error": error, "wall_time_s": time.perf_counter() - start}

    try:
        state = member_state(run_dir, resolved_text(Path(deck_path), overrides))
        if state == "finished":
            return {"status": "finished", "error": ""}       # a recomputation: nothing is written
        if state == "other" and not replace:
            return failed(f"{run_dir} holds a run with other settings; give --overwrite to run it again")
        if state == "resumable" and _checkpoint_loads(run_dir):
            try:
                resume(run_dir, threads=1, quiet=True)
            except RunError as error:      # refused (damaged, in use) or stopped: summary.json says which
                status = _status(run_dir)
                return status if status["status"] == "finished" else {**status, "error": str(error)}
            return _status(run_dir)
        deck = load_deck(Path(deck_path), overrides)
        model = build_model(deck, deck_path=Path(deck_path))
        execute(deck, model, run_dir, threads=1, overwrite=True, quiet=True, deck_path=Path(deck_path))
    except (DeckError, ModelError) as error:
        return failed("; ".join(error.errors))
    except RunError:
        pass                              # recorded in summary.json, read below
    except Exception as error:            # a crash of one member must not stop the sweep
        return failed(f"{type(error).__name__}: {error}")
    return _status(run_dir)


def _checkpoint_loads(run_dir: Path) -> bool:
    """Whether this build can resume the checkpoint (one of another build is run again)."""
    from fragdem.output.checkpoint import CheckpointError, load_checkpoint

    try:
        load_checkpoint(run_dir)
    except CheckpointError:
        return False
    return True


def _status(run_dir: Path) -> dict:
    from fragdem.rundir import RunDirError, read_json

    try:
        summary = read_json(run_dir / "summary.json")
        return {"status": summary["status"], "error": summary.get("message", "")}
    except (RunDirError, KeyError) as error:
        return {"status": "failed", "error": f"unreadable results ({error})"}


def directory_result(run_dir: Path, fallback: dict | None = None) -> dict:
    """The result columns of a member from what its directory holds; ``fallback`` (status and
    error) when it holds no readable results (the member never ran, or its worker died)."""
    from fragdem.plot import PlotError

    if (run_dir / "summary.json").is_file():
        try:
            return member_result(run_dir)
        except (OSError, ValueError, KeyError, PlotError) as error:
            return {"status": "failed", "error": f"unreadable results ({error})"}
    return dict(fallback or {"status": "pending", "error": ""})


def _summary(run_dir: Path) -> dict | None:
    """summary.json of ``run_dir``, None if it is missing or unreadable."""
    try:
        summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return summary if isinstance(summary, dict) else None


def _finished(run_dir: Path) -> bool:
    return (_summary(run_dir) or {}).get("status") == "finished"


def write_sweep_csv(path: Path, grid_keys: list[str], rows: list[dict]) -> None:
    columns = ["member", "run_dir", "seed", *grid_keys, *RESULT_COLUMNS]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({key: (repr(v) if isinstance(v, float) else v) for key, v in row.items()})
    write_text_atomic(path, buffer.getvalue())


def _state(run_dir: Path, deck_path: Path, overrides: list[str]) -> str:
    from fragdem.deck import DeckError

    try:
        expected = resolved_text(deck_path, overrides)
    except DeckError:
        return "absent"                  # the member fails in its worker, with the deck's message
    return member_state(run_dir, expected)


def run_sweep(deck_path: Path, seeds: list[int], grid: list[tuple[str, list[str]]], out: Path, *,
              fixed: list[str] = (), workers: int | None = None, scheduler: str | None = None,
              quiet: bool = False, overwrite: bool = False) -> list[dict]:
    """Run (or finish) a sweep; return the sweep.csv rows in member order. ``fixed``: --set
    overrides every member takes (before its grid values and seed). SweepError, before
    anything runs, if a member directory holds a run with other settings and not
    ``overwrite``."""
    from distributed import Client, LocalCluster, as_completed
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    out = Path(out)
    plan = members(grid, seeds)
    grid_keys = [key for key, _ in grid]
    states = {m.index: _state(out / m.name, deck_path, [*fixed, *m.overrides]) for m in plan}
    other = [m.name for m in plan if states[m.index] == "other"]
    if other and not overwrite:
        shown = ", ".join(other[:8]) + (f" and {len(other) - 8} more" if len(other) > 8 else "")
        raise SweepError([f"{out}: {shown} ran with other settings (deck.resolved.toml differs from this sweep's "
                          f"deck, --set, --grid or seeds, or another fragdem version); give --overwrite to run "
                          f"them again, or --out another directory"])
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for member in plan:
        row = {"member": member.index, "run_dir": member.name, "seed": member.seed, **dict(member.params)}
        finished = states[member.index] == "finished"
        row.update(directory_result(out / member.name) if finished else {"status": "pending", "error": ""})
        rows.append(row)
    todo = [m for m in plan if states[m.index] != "finished"]
    write_sweep_csv(out / SWEEP_FILE, grid_keys, rows)
    if not todo:
        return rows
    cluster = None
    if scheduler is None:
        n_workers = workers or os.cpu_count() or 1
        # one single-threaded simulation per worker process (numba threads set to 1 per member)
        cluster = LocalCluster(n_workers=min(n_workers, len(todo)), threads_per_worker=1, processes=True,
                               dashboard_address=None, env={"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"})
    try:
        with Client(cluster if cluster is not None else scheduler) as client:
            futures = {client.submit(run_member, str(Path(deck_path).resolve()), [*fixed, *m.overrides],
                                     str((out / m.name).resolve()), overwrite,
                                     key=f"fragdem-{out.name}-{m.name}-{time.time_ns()}", pure=False): m
                       for m in todo}
            done = failed = 0
            with Progress(TextColumn("[bold]sweep[/bold]"), BarColumn(),
                          TextColumn("{task.fields[done]} done, {task.fields[failed]} failed, "
                                     "{task.fields[running]} running of {task.total}"),
                          TimeElapsedColumn(), disable=quiet) as bar:
                task = bar.add_task("sweep", total=len(todo), done=0, failed=0, running=0)
                for future in as_completed(futures):
                    member = futures.pop(future)
                    try:
                        outcome = future.result()
                    except Exception as error:       # the worker died (killed, out of memory)
                        outcome = {"status": "failed", "error": f"{type(error).__name__}: {error} (a re-run of "
                                   f"the sweep resumes it from its last checkpoint)"}
                    # released now: a worker dying later holds no result for Dask to recompute
                    future.release()
                    del future
                    # the row is what the directory holds; the outcome only when it holds nothing
                    rows[member.index].update(directory_result(out / member.name, outcome))
                    if rows[member.index]["status"] != "finished" and outcome.get("error"):
                        rows[member.index]["error"] = outcome["error"]
                    done += rows[member.index]["status"] == "finished"
                    failed += rows[member.index]["status"] != "finished"
                    write_sweep_csv(out / SWEEP_FILE, grid_keys, rows)
                    running = sum(len(keys) for keys in client.processing().values())
                    bar.update(task, completed=done + failed, done=done, failed=failed, running=running)
    finally:
        if cluster is not None:
            cluster.close()
    return rows
