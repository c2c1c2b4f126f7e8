"""Comparing a whole run directory with the uninterrupted run's (the resume and sweep tests).

Every entry of the two directories is compared: the same names, and the same bytes, except
what ``VARYING`` lists, which records the process and the wall clock rather than the run.
"""

from __future__ import annotations

import json
from pathlib import Path

VARYING = {
    "run.lock": None,
    "summary.json": {"wall_time_s", "compile_time_s", "element_steps_per_s", "threads", "resumed"},
    "status.json": {"pid", "start", "host", "updated", "resumed"},
}
"""What may legitimately differ between a resumed run and the uninterrupted one, and why:

- ``run.lock``, the whole file: the pid, host and start time of the process that last held
  the directory (fragdem.rundir);
- ``summary.json``: wall and compile times and the throughput made of them (measured, not
  computed), the thread count (``--threads`` of the part that finished) and ``resumed``;
- ``status.json``: who wrote it (pid, its start time, host), when (``updated``) and
  ``resumed``.

Every other key of these two files, and every byte of every other file (frames, PVD indexes,
CSV files, the resolved deck), must be equal."""


def entries(run_dir: Path) -> list[str]:
    """Every file and directory under ``run_dir``, as sorted relative POSIX paths."""
    return sorted(path.relative_to(run_dir).as_posix() for path in Path(run_dir).rglob("*"))


def differences(run_dir: Path, reference: Path) -> list[str]:
    """What differs between ``run_dir`` and ``reference`` beyond ``VARYING``: missing or extra
    entries (a leftover temporary, a checkpoint a finished run should have removed), files
    whose bytes differ, JSON keys whose values differ."""
    run_dir, reference = Path(run_dir), Path(reference)
    ours, theirs = entries(run_dir), entries(reference)
    found = [f"only in {run_dir}: {name}" for name in sorted(set(ours) - set(theirs))]
    found += [f"only in {reference}: {name}" for name in sorted(set(theirs) - set(ours))]
    for name in sorted(set(ours) & set(theirs)):
        a, b = run_dir / name, reference / name
        if a.is_dir() or b.is_dir():
            if a.is_dir() != b.is_dir():
                found.append(f"{name}: a directory in only one of them")
            continue
        if name in VARYING:
            ignored = VARYING[name]
            if ignored is None:
                continue
            mine, other = json.loads(a.read_bytes()), json.loads(b.read_bytes())
            for key in sorted((set(mine) | set(other)) - ignored):
                if mine.get(key, "<absent>") != other.get(key, "<absent>"):
                    found.append(f"{name}: {key} = {mine.get(key, '<absent>')!r} != {other.get(key, '<absent>')!r}")
        elif a.read_bytes() != b.read_bytes():
            found.append(f"{name}: bytes differ ({a.stat().st_size} and {b.stat().st_size} bytes)")
    return found


def assert_same_run(run_dir: Path, reference: Path) -> None:
    """``run_dir`` holds what the uninterrupted run in ``reference`` holds (see ``VARYING``)."""
    found = differences(run_dir, reference)
    assert not found, "\n".join(found)
