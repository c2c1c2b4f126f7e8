"""checkpoint.pkl and status.json of a run directory.

- ``checkpoint.pkl``: everything a run needs to continue as if it had not stopped (the
  solver with its model and state, where the event list and the output files had got to).
  It is a pickle, so it is only to be loaded from run directories one trusts, and by the
  fragdem build that wrote it: the version and a fingerprint of the package's sources are
  checked, since a pickled solver holds the internal arrays of the code that made it (a
  change between commits of one version, e.g. a new array the narrow phase needs, would
  otherwise fail deep inside the resumed run).
- ``status.json``: what ``fragdem info`` reports (running / finished / failed / interrupted,
  progress, the last checkpoint), rewritten at every frame and checkpoint.

Both are written to a temporary name and renamed, so a killed run leaves either the old file
or the new one, never a truncated one.
"""

from __future__ import annotations

import datetime
import functools
import json
import os
import pickle
import socket
from pathlib import Path

from fragdem import __version__
from fragdem.kernels.options import source_digest
from fragdem.output.files import write_bytes_atomic

CHECKPOINT_FILE = "checkpoint.pkl"
STATUS_FILE = "status.json"


class CheckpointError(Exception):
    """A checkpoint cannot be read or does not belong to this build."""


@functools.lru_cache(maxsize=1)
def source_fingerprint() -> str:
    """``source_digest`` of the package's Python sources: the build of fragdem whose solver
    objects a checkpoint holds."""
    root = Path(__file__).resolve().parents[1]
    return source_digest(root, root.rglob("*.py"))


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a new temporary file of a unique name (never a link
    planted at a fixed name), synced before the rename."""
    write_bytes_atomic(Path(path), data, sync=True)


def save_checkpoint(run_dir: Path, payload: dict) -> None:
    payload = {"fragdem_version": __version__, "fragdem_sources": source_fingerprint(), **payload}
    write_atomic(Path(run_dir) / CHECKPOINT_FILE, pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL))


def load_checkpoint(run_dir: Path) -> dict:
    path = Path(run_dir) / CHECKPOINT_FILE
    if not path.is_file():
        raise CheckpointError(f"{run_dir}: no {CHECKPOINT_FILE} (the run wrote no checkpoint, or this is "
                              f"not a run directory); start it again with 'fragdem run DECK --overwrite'")
    try:
        with open(path, "rb") as handle:
            payload = pickle.load(handle)
    except Exception as error:   # a foreign or damaged file: say so rather than trace back
        raise CheckpointError(f"{path}: cannot be read ({type(error).__name__}: {error})") from None
    version = payload.get("fragdem_version") if isinstance(payload, dict) else None
    if version != __version__:
        raise CheckpointError(f"{path}: written by fragdem {version}, this is {__version__}; resume it with "
                              f"that version or start the run again")
    sources = payload.get("fragdem_sources")
    if sources != source_fingerprint():
        raise CheckpointError(f"{path}: written by another build of fragdem {version} (sources {sources}, "
                              f"these are {source_fingerprint()}): its saved solver need not fit this code; "
                              f"resume it with that build or start the run again")
    return payload


def write_status(run_dir: Path, status: dict) -> None:
    status = {**status, "pid": os.getpid(), "host": socket.gethostname(),
              "updated": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}
    write_atomic(Path(run_dir) / STATUS_FILE, (json.dumps(status, indent=2) + "\n").encode("utf-8"))


def read_status(run_dir: Path) -> dict | None:
    path = Path(run_dir) / STATUS_FILE
    if not path.is_file():
        return None
    return json.loads(path.read_text(encoding="utf-8"))


def process_alive(pid: int) -> bool:
    """Whether a process with this id exists on this machine (a 'running' status whose process
    is gone was killed without a chance to record it)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
