"""``fragdem sweep``: ensembles of one deck over seeds and parameter grids, on Dask distributed.

A sweep is the product of a grid (``--grid key=v1,v2,...``, repeatable: every combination)
and a list of seeds (``--seeds 1-32`` or ``1,5,9``). Member k (in that order: grid
combinations outermost, seeds innermost) runs the deck with the grid values and
``meta.seed`` set as ``--set`` overrides, into ``OUT/member_kkkk``; one single-threaded
simulation per Dask worker, so a LocalCluster of N workers uses N cores without
oversubscribing them. ``sweep.csv`` gets one row per member (parameters, seed, status, error,
wall time, peak indenter force, final crack counts, fragment count, fragment size
percentiles), rewritten atomically as members finish.

Re-running the same sweep (same deck, grid and seeds, same OUT) skips members whose run
directory holds a finished run and runs the rest again (failed, interrupted or missing ones).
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

SWEEP_FILE = "sweep.csv"
MEMBER_PREFIX = "member_"
SIZE_PERCENTILES = (10, 50, 90)
"""Percentiles of the fragment size d = sqrt(4 A / pi) in sweep.csv (last frame, by count)."""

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
                seeds.update(range(first, last + 1))
            else:
                seeds.add(int(part))
        except ValueError:
            raise SweepError([f"--seeds {text!r}: {part!r} is not a seed or a range first-last; write e.g. "
                              f"'1-32' or '1,5,9'"]) from None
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


def run_member(deck_path: str, overrides: list[str], run_dir: str) -> dict:
    """Run one member (in a Dask worker): never raises, returns its result columns."""
    from fragdem.deck import DeckError, load_deck
    from fragdem.model import ModelError, build_model
    from fragdem.run import RunError, execute

    start = time.perf_counter()
    failed = {"status": "failed", "wall_time_s": 0.0}
    try:
        deck = load_deck(Path(deck_path), overrides)
        model = build_model(deck, deck_path=Path(deck_path))
        execute(deck, model, Path(run_dir), threads=1, overwrite=True, quiet=True)
    except (DeckError, ModelError) as error:
        return {**failed, "error": "; ".join(error.errors), "wall_time_s": time.perf_counter() - start}
    except RunError:
        pass                              # recorded in summary.json, read below
    except Exception as error:            # a crash of one member must not stop the sweep
        return {**failed, "error": f"{type(error).__name__}: {error}", "wall_time_s": time.perf_counter() - start}
    from fragdem.plot import PlotError

    try:
        return member_result(Path(run_dir))
    except (OSError, ValueError, KeyError, PlotError) as error:
        return {**failed, "error": f"unreadable results ({error})", "wall_time_s": time.perf_counter() - start}


def _finished(run_dir: Path) -> bool:
    try:
        return json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))["status"] == "finished"
    except (OSError, ValueError, KeyError):
        return False


def write_sweep_csv(path: Path, grid_keys: list[str], rows: list[dict]) -> None:
    columns = ["member", "run_dir", "seed", *grid_keys, *RESULT_COLUMNS]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({key: (repr(v) if isinstance(v, float) else v) for key, v in row.items()})
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(buffer.getvalue(), encoding="utf-8")
    os.replace(tmp, path)


def run_sweep(deck_path: Path, seeds: list[int], grid: list[tuple[str, list[str]]], out: Path, *,
              fixed: list[str] = (), workers: int | None = None, scheduler: str | None = None,
              quiet: bool = False) -> list[dict]:
    """Run (or finish) a sweep; return the sweep.csv rows in member order. ``fixed``: --set
    overrides every member takes (before its grid values and seed)."""
    from distributed import Client, LocalCluster, as_completed
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plan = members(grid, seeds)
    grid_keys = [key for key, _ in grid]
    rows = []
    for member in plan:
        row = {"member": member.index, "run_dir": member.name, "seed": member.seed, **dict(member.params)}
        if _finished(out / member.name):
            row.update(member_result(out / member.name))
        else:
            row.update(status="pending")
        rows.append(row)
    todo = [m for m, row in zip(plan, rows) if row["status"] == "pending"]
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
                                     str((out / m.name).resolve()), key=f"fragdem-{out.name}-{m.name}-{time.time_ns()}",
                                     pure=False): m for m in todo}
            done = failed = 0
            with Progress(TextColumn("[bold]sweep[/bold]"), BarColumn(),
                          TextColumn("{task.fields[done]} done, {task.fields[failed]} failed, "
                                     "{task.fields[running]} running of {task.total}"),
                          TimeElapsedColumn(), disable=quiet) as bar:
                task = bar.add_task("sweep", total=len(todo), done=0, failed=0, running=0)
                for future in as_completed(futures):
                    member = futures[future]
                    try:
                        result = future.result()
                    except Exception as error:       # the worker died (killed, out of memory)
                        result = {"status": "failed", "error": f"{type(error).__name__}: {error}"}
                    rows[member.index].update(result)
                    done += result["status"] == "finished"
                    failed += result["status"] != "finished"
                    write_sweep_csv(out / SWEEP_FILE, grid_keys, rows)
                    running = sum(len(keys) for keys in client.processing().values())
                    bar.update(task, completed=done + failed, done=done, failed=failed, running=running)
    finally:
        if cluster is not None:
            cluster.close()
    return rows
