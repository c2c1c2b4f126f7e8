"""``fragdem info RUN``: what a run directory holds, read from its files (nothing is computed).

Status comes from status.json (rewritten at every frame and checkpoint). A status of
"running" whose process no longer holds the run's lock (fragdem.rundir) is reported as interrupted: the
process was killed (SIGKILL, power loss) without a chance to record it, and the last
checkpoint, if any, can be resumed.
"""

from __future__ import annotations

import socket
from pathlib import Path

from fragdem.output.checkpoint import CHECKPOINT_FILE, STATUS_FILE
from fragdem.rundir import LOCK_FILE, holder_alive, lock_holder, read_json


class InfoError(Exception):
    def __init__(self, errors: list[str]):
        super().__init__("; ".join(errors))
        self.errors = errors


def _deck_lines(run_dir: Path) -> list[str]:
    import tomllib

    path = run_dir / "deck.resolved.toml"
    if not path.is_file():
        return ["deck:       (no deck.resolved.toml)"]
    try:
        deck = tomllib.loads(path.read_text(encoding="utf-8"))
    except (ValueError, OSError) as error:
        raise InfoError([f"{path}: damaged ({error}); remove it or run the deck again"]) from None
    meta, geometry, mesh = deck.get("meta", {}), deck.get("geometry", {}), deck.get("mesh", {})
    fracture, solver = deck.get("fracture", {}), deck.get("solver", {})
    kind = geometry.get("kind")
    if kind == "disc":
        shape = f"disc D = {geometry.get('diameter')}"
    elif kind in ("block", "plate"):
        hole = f" with a hole of radius {geometry.get('hole', {}).get('radius')}" if kind == "plate" else ""
        shape = f"{kind} {geometry.get('width')} x {geometry.get('height')}{hole}"
    else:
        shape = f"layer {geometry.get('length')} x {geometry.get('thickness')}"
    return [f"deck:       {path.name}: {meta.get('title', '')!s} (seed {meta.get('seed')})",
            f"            {shape}, mesh {mesh.get('kind')} {mesh.get('size')}, scheme {fracture.get('scheme')}, "
            f"end time {solver.get('end_time')}"]


def _alive(run_dir: Path, status: dict) -> bool:
    """Whether the process that wrote a "running" status still runs: it holds run.lock
    (fragdem.rundir), which a reused pid cannot fake; a run directory without a lock file
    (an older build) falls back to the status's pid and its start time (``holder_alive``)."""
    if (run_dir / LOCK_FILE).is_file():
        return lock_holder(run_dir) is not None
    return holder_alive(status)


def run_info(run_dir: Path) -> str:
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise InfoError([f"{run_dir}: no such directory; give a run directory written by 'fragdem run'"])
    # a damaged file raises fragdem.rundir.RunDirError, naming it
    status = read_json(run_dir / STATUS_FILE) if (run_dir / STATUS_FILE).is_file() else None
    summary_path = run_dir / "summary.json"
    summary = read_json(summary_path) if summary_path.is_file() else None
    if status is None and summary is None:
        raise InfoError([f"{run_dir}: neither status.json nor summary.json; this is not a fragdem run directory"])
    status = status or {"status": summary["status"], "step": summary["steps"], "n_steps": None,
                        "message": summary.get("message", ""), "checkpoint": summary.get("checkpoint")}
    state = status["status"]
    note = status.get("message") or ""
    if state == "running" and status.get("host", socket.gethostname()) == socket.gethostname() \
            and not _alive(run_dir, status):
        state = "interrupted"
        note = "the process ended without recording it (killed?)"
    lines = [f"run:        {run_dir}", f"status:     {state}" + (f" ({note})" if note else "")]
    n_steps = status.get("n_steps")
    if n_steps:
        lines.append(f"progress:   step {status['step']} of {n_steps} ({100.0 * status['step'] / n_steps:.1f}%), "
                     f"t = {status.get('time', 0.0):.6g} of {status.get('end_time', 0.0):.6g} s; "
                     f"updated {status.get('updated', '?')}")
    checkpoint = status.get("checkpoint")
    if checkpoint and (run_dir / CHECKPOINT_FILE).is_file():
        lines.append(f"checkpoint: step {checkpoint['step']} (t = {checkpoint['time']:.6g} s) in {CHECKPOINT_FILE}"
                     + (f"; continue with: fragdem run --resume {run_dir}" if state == "interrupted" else ""))
    else:
        lines.append("checkpoint: none")
    lines += _deck_lines(run_dir)
    if summary is not None and summary.get("final"):
        final = summary["final"]
        lines.append(f"final:      t = {final['time']:.6g} s, force {final['indenter_force']:.4g} N/m, "
                     f"{final['fragments']} fragments, cracks {final['cracks_tensile']} tensile / "
                     f"{final['cracks_shear']} shear; largest energy error "
                     f"{100.0 * summary['max_relative_energy_error']:.3g}%; wall {summary['wall_time_s']:.1f} s")
    return "\n".join(lines)
