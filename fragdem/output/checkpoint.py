"""checkpoint.npz and status.json of a run directory.

- ``checkpoint.npz``: everything a run needs to continue as if it had not stopped (the
  solver's arrays and counters, where the event list and the output files had got to). It is
  data only: numpy arrays in an uncompressed ``.npz`` read with ``allow_pickle=False`` (an
  object array is refused, never unpickled), plus one entry ``meta`` holding UTF-8 JSON:
  the format name and version, the fragdem version and a fingerprint of its sources, the
  run's progress and the solver's scalars, and a SHA-256 over every other entry (name,
  dtype, shape and bytes). Nothing in the file is executed. A checkpoint of another build is
  refused, since the arrays it holds are those of the code that wrote them.
- ``status.json``: what ``fragdem info`` reports (running / finished / failed / interrupted,
  progress, the last checkpoint), rewritten at every frame and checkpoint.

Both are written to a temporary name and renamed, so a killed run leaves either the old file
or the new one, never a truncated one.
"""

from __future__ import annotations

import datetime
import functools
import hashlib
import io
import json
import os
import socket
import zipfile
from pathlib import Path

import numpy as np

from fragdem import __version__
from fragdem.kernels.options import source_digest
from fragdem.output.files import write_bytes_atomic
from fragdem.rundir import process_start

CHECKPOINT_FILE = "checkpoint.npz"
LEGACY_CHECKPOINT_FILE = "checkpoint.pkl"
"""The pickled checkpoints of earlier versions: refused unread (a pickle can run code)."""
STATUS_FILE = "status.json"
CHECKPOINT_FORMAT = "fragdem-checkpoint"
CHECKPOINT_FORMAT_VERSION = 2
"""2: the fragment labels as the solver keeps them (``fracture.fragment``) and their areas in
quanta (``fragdem.fracture.fragments.area_quanta``); version 1 relabelled on restore."""
META_ENTRY = "meta"


class CheckpointError(Exception):
    """A checkpoint cannot be read or does not belong to this build."""


@functools.lru_cache(maxsize=1)
def source_fingerprint() -> str:
    """``source_digest`` of the package's Python sources: the build of fragdem whose solver
    arrays a checkpoint holds."""
    root = Path(__file__).resolve().parents[1]
    return source_digest(root, root.rglob("*.py"))


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a new temporary file of a unique name (never a link
    planted at a fixed name), synced before the rename."""
    write_bytes_atomic(Path(path), data, sync=True)


def arrays_digest(arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 (hex) over the arrays in name order: each name, dtype, shape and C-order bytes."""
    digest = hashlib.sha256()
    for name in sorted(arrays):
        array = np.ascontiguousarray(arrays[name])
        digest.update(json.dumps([name, array.dtype.str, list(array.shape)]).encode("utf-8"))
        digest.update(array.tobytes())
    return digest.hexdigest()


def save_checkpoint(run_dir: Path, arrays: dict[str, np.ndarray], meta: dict) -> None:
    """Write checkpoint.npz: ``arrays`` (numeric numpy arrays, names without ``meta``) and
    ``meta`` (JSON-serialisable) with the format, build and checksum added."""
    if META_ENTRY in arrays:
        raise ValueError(f"'{META_ENTRY}' is reserved in a checkpoint")
    for name, array in arrays.items():
        if not isinstance(array, np.ndarray) or array.dtype.hasobject:
            raise TypeError(f"checkpoint entry {name}: {type(array).__name__} {getattr(array, 'dtype', '')} is not a "
                            f"numeric array")
    meta = {"format": CHECKPOINT_FORMAT, "format_version": CHECKPOINT_FORMAT_VERSION,
            "fragdem_version": __version__, "fragdem_sources": source_fingerprint(), **meta,
            "checksum": arrays_digest(arrays)}
    text = json.dumps(meta, allow_nan=True).encode("utf-8")
    buffer = io.BytesIO()
    np.savez(buffer, **arrays, **{META_ENTRY: np.frombuffer(text, dtype=np.uint8)})
    write_atomic(Path(run_dir) / CHECKPOINT_FILE, buffer.getvalue())


def load_checkpoint(run_dir: Path) -> tuple[dict[str, np.ndarray], dict]:
    """(arrays, meta) of the run directory's checkpoint; CheckpointError, with the file and the
    reason, if there is none, if it is not a fragdem checkpoint of this build, or if it is
    damaged. Nothing in the file is unpickled or executed."""
    run_dir = Path(run_dir)
    path = run_dir / CHECKPOINT_FILE
    if not path.is_file():
        if (run_dir / LEGACY_CHECKPOINT_FILE).is_file():
            raise CheckpointError(f"{run_dir / LEGACY_CHECKPOINT_FILE}: a checkpoint in the pickle format of an earlier "
                                  f"fragdem, which can run code when loaded: it is not read; start the run again "
                                  f"with 'fragdem run DECK --overwrite'")
        raise CheckpointError(f"{run_dir}: no {CHECKPOINT_FILE} (the run wrote no checkpoint, or this is "
                              f"not a run directory); start it again with 'fragdem run DECK --overwrite'")
    try:
        with np.load(path, allow_pickle=False) as archive:
            entries = {name: archive[name] for name in archive.files}
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError) as error:
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(error).__name__}: {error}); "
                              f"nothing in it was loaded") from None
    raw = entries.pop(META_ENTRY, None)
    try:
        meta = json.loads(raw.tobytes().decode("utf-8")) if raw is not None and raw.dtype == np.uint8 else None
    except (UnicodeDecodeError, json.JSONDecodeError):
        meta = None
    if not isinstance(meta, dict) or meta.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path}: not a fragdem checkpoint (no '{META_ENTRY}' entry of the "
                              f"{CHECKPOINT_FORMAT} format)")
    if meta.get("format_version") != CHECKPOINT_FORMAT_VERSION:
        raise CheckpointError(f"{path}: checkpoint format {meta.get('format_version')}, this build reads "
                              f"{CHECKPOINT_FORMAT_VERSION}; start the run again")
    version = meta.get("fragdem_version")
    if version != __version__:
        raise CheckpointError(f"{path}: written by fragdem {version}, this is {__version__}; resume it with "
                              f"that version or start the run again")
    sources = meta.get("fragdem_sources")
    if sources != source_fingerprint():
        raise CheckpointError(f"{path}: written by another build of fragdem {version} (sources {sources}, "
                              f"these are {source_fingerprint()}): its saved solver need not fit this code; "
                              f"resume it with that build or start the run again")
    if meta.get("checksum") != arrays_digest(entries):
        raise CheckpointError(f"{path}: damaged (its arrays do not match their checksum); start the run again")
    return entries, meta


def write_status(run_dir: Path, status: dict) -> None:
    """status.json: ``status`` and who wrote it (pid, its start time, host: fragdem.report
    tells a live writer from a pid reused since) and when."""
    status = {**status, "pid": os.getpid(), "start": process_start(os.getpid()), "host": socket.gethostname(),
              "updated": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}
    write_atomic(Path(run_dir) / STATUS_FILE, (json.dumps(status, indent=2) + "\n").encode("utf-8"))


def read_status(run_dir: Path) -> dict | None:
    path = Path(run_dir) / STATUS_FILE
    if not path.is_file():
        return None
    return json.loads(path.read_text(encoding="utf-8"))

