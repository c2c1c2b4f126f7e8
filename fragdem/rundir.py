"""What a run directory is, who holds it, and what a command may remove from it.

- A fragdem run directory holds at least one of ``status.json``, ``summary.json`` or
  ``deck.resolved.toml`` (what ``fragdem run`` writes first). Replacing one (``--overwrite``)
  removes only the entries a run writes (``RUN_ENTRIES``, their temporaries and the PNGs
  ``fragdem render`` writes by default);
  a directory holding anything else is refused, naming the foreign entries, and so is a
  directory that is not a run directory at all, the working directory, the home directory,
  ``/`` and any directory that holds the deck or the working directory.
- A live run holds ``run.lock`` in its directory with ``fcntl.flock`` for as long as it runs.
  The kernel drops the lock when the process ends, however it ends, so a run is live exactly
  when the lock cannot be taken: a pid written in a stale lock file and reused by another
  process does not count. The file also records the pid, host and start time of the holder,
  for the message, and for the file systems that have no ``flock`` (it fails with ENOLCK or
  EOPNOTSUPP on some network and FUSE mounts): there the record decides, and a record names
  a live process only if that pid exists and started at the recorded time
  (``holder_alive``): a reused pid started later. Where /proc is missing there are no start
  times, and the pid alone decides.
- Links are never followed out of a run directory: removal unlinks a link without touching its
  target, and ``links_in`` finds the links a resumed run would otherwise write through.
"""

from __future__ import annotations

import contextlib
import datetime
import errno
import fcntl
import json
import os
import re
import shutil
import socket
from pathlib import Path

RUN_MARKERS = ("status.json", "summary.json", "deck.resolved.toml")
LOCK_FILE = "run.lock"
RUN_ENTRIES = frozenset({
    "deck.resolved.toml", "series.pvd", "run.pvd", "frames", "indenter.pvd", "indenter", "cracks.pvd", "cracks",
    "history.csv", "fragments.csv", "summary.json", "status.json", "checkpoint.npz",
    "checkpoint.pkl", LOCK_FILE, "plots"})
"""Entries ``fragdem run`` (and ``plot``, into plots/) writes in a run directory (checkpoint.pkl:
the checkpoint of earlier versions, so their run directories can be replaced)."""
STARTED_ENTRIES = ("history.csv", "checkpoint.npz", "checkpoint.pkl", "summary.json")
"""A run directory holding none of these never got to its first step (e.g. it was stopped
while the kernels compiled): a new run takes it over without --overwrite."""


class RunDirError(Exception):
    """A run directory that a command must not use as asked; one message per problem."""

    def __init__(self, errors: list[str]):
        super().__init__("; ".join(errors))
        self.errors = list(errors)


_RENDERED = re.compile(r"[\w-]+_\d{4,}\.png")
"""The default name of a PNG of ``fragdem render`` (fragdem.render.default_output_path)."""


def _owned(name: str) -> bool:
    if name in RUN_ENTRIES or _RENDERED.fullmatch(name):
        return True
    # temporaries: "summary.json.tmp" (older builds), ".summary.json.<random>.tmp" and a
    # rendered PNG's ".von_mises_0004.png.<random>.tmp.png" (fragdem.output.files.replacing)
    base = name[1:] if name.startswith(".") else name
    if name.startswith(".") and name.endswith(".tmp.png") and ".png." in base:
        return bool(_RENDERED.fullmatch(base.split(".png.", 1)[0] + ".png"))
    return name.endswith(".tmp") and any(base.startswith(entry + ".") for entry in RUN_ENTRIES)


def foreign_entries(run_dir: Path) -> list[str]:
    """Names in ``run_dir`` that no fragdem run writes, sorted."""
    return sorted(entry.name for entry in Path(run_dir).iterdir() if not _owned(entry.name))


def is_run_directory(run_dir: Path) -> bool:
    return any((Path(run_dir) / name).is_file() and not (Path(run_dir) / name).is_symlink()
               for name in RUN_MARKERS)


def has_started(run_dir: Path) -> bool:
    return any(os.path.lexists(Path(run_dir) / name) for name in STARTED_ENTRIES)


def links_in(run_dir: Path) -> list[Path]:
    """The links in ``run_dir`` and below (not followed), sorted."""
    found = []
    for root, dirs, files in os.walk(run_dir, followlinks=False):
        found += [Path(root) / name for name in dirs + files if os.path.islink(os.path.join(root, name))]
    return sorted(found)


def refuse_links(run_dir: Path) -> None:
    links = links_in(run_dir)
    if links:
        raise RunDirError([f"{link}: is a link (to {os.readlink(link)}); a run writes only files of its own "
                           f"directory: remove the link" for link in links])


def protected_reason(run_dir: Path, deck_path: Path | None = None) -> str | None:
    """Why ``run_dir`` may never be used as a run directory, or None."""
    target = Path(run_dir).resolve()
    cwd, home = Path.cwd().resolve(), Path.home().resolve()
    if target == Path(target.anchor):
        return "is the root directory"
    if target == home:
        return "is the home directory"
    if target == cwd or target in cwd.parents:
        return "is the working directory" if target == cwd else "holds the working directory"
    if deck_path is not None and target in Path(deck_path).resolve().parents:
        return f"holds the deck {deck_path}"
    return None


def process_start(pid: int) -> str | None:
    """The start time of process ``pid`` (clock ticks since boot, /proc/PID/stat field 22),
    None where /proc is missing or has no such process. The command name (field 2) may hold
    spaces and parentheses, so the fields are counted after its last ')'."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        return stat.rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None


def process_alive(pid: int) -> bool:
    """Whether a process with this id exists on this machine (a 'running' status whose process
    is gone was killed without a chance to record it)."""
    if pid <= 0:
        return False                          # kill(0) and kill(-n) signal process groups
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def holder_alive(record: dict) -> bool:
    """Whether the process a lock or status record names (``pid``, ``start``; on this host)
    still runs: the pid exists and, where both start times are known, it started when the
    record says, so a pid reused by a later process does not count. Without /proc (or in a
    record without a start time) the pid alone decides."""
    try:
        pid = int(record.get("pid"))
    except (TypeError, ValueError):
        return False
    if not process_alive(pid):
        return False
    recorded, current = record.get("start"), process_start(pid)
    return recorded is None or current is None or str(recorded) == current


NO_FLOCK = {errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EINVAL}
"""Errors of ``flock`` on a file system that does not support it."""


def _read_record(fd: int) -> dict:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        record = json.loads(os.read(fd, 4096) or b"{}")
    except (OSError, ValueError):
        return {}
    return record if isinstance(record, dict) else {}


def _record_holds(record: dict) -> bool:
    """Without flock: whether the record names a live holder (another host's cannot be told
    apart from a dead one, so it counts as live)."""
    if not record.get("pid"):
        return False                          # released (emptied) or never written
    if record.get("host", socket.gethostname()) != socket.gethostname():
        return True
    return holder_alive(record)


def lock_holder(run_dir: Path) -> dict | None:
    """What the live process holding ``run_dir`` wrote in its lock file ({} if unreadable),
    or None when no live process holds it."""
    path = Path(run_dir) / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0))
    except OSError:
        return None                          # no lock file (or a link, which no run writes)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return _read_record(fd)
        except OSError as error:
            if error.errno not in NO_FLOCK:
                raise
            record = _read_record(fd)
            return record if _record_holds(record) else None
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


def _in_use(run_dir: Path, holder: dict) -> RunDirError:
    who = f"process {holder.get('pid', '?')} on {holder.get('host', '?')}, since {holder.get('since', '?')}"
    return RunDirError([f"{run_dir}: in use by {who}; wait for it to end or stop it (Ctrl-C or SIGTERM "
                        f"writes a checkpoint), then try again"])


class RunLock:
    """The lock a run holds on its directory while it runs (see the module docstring)."""

    def __init__(self, run_dir: Path):
        self.run_dir = Path(run_dir)
        path = self.run_dir / LOCK_FILE
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0), 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise _in_use(self.run_dir, lock_holder(self.run_dir) or {}) from None
        except OSError as error:
            if error.errno not in NO_FLOCK:
                os.close(fd)
                raise
            # no flock here: the record is the lock (a check and a write, not atomic, but a
            # live holder's record is seen)
            record = _read_record(fd)
            if _record_holds(record):
                os.close(fd)
                raise _in_use(self.run_dir, record) from None
        pid = os.getpid()
        record = {"pid": pid, "host": socket.gethostname(), "start": process_start(pid),
                  "since": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps(record).encode())
        self._fd = fd

    def release(self) -> None:
        # the file stays: removing it would let a process that opened it before the removal
        # and one that creates a new one both hold "the" lock; its record is emptied while
        # the lock is still held (without flock, an empty record is a free lock)
        if self._fd is not None:
            with contextlib.suppress(OSError):
                os.ftruncate(self._fd, 0)
            os.close(self._fd)
            self._fd = None


@contextlib.contextmanager
def hold_run_lock(run_dir: Path):
    lock = RunLock(run_dir)
    try:
        yield lock
    finally:
        lock.release()


def _remove(entry: Path) -> None:
    if entry.is_symlink() or not entry.is_dir():
        entry.unlink()                        # a link goes, its target stays
    else:
        shutil.rmtree(entry)                  # rmtree does not follow links inside either


def prepare_run_directory(run_dir: Path, *, overwrite: bool, deck_path: Path | None = None) -> RunLock:
    """Make ``run_dir`` an empty run directory held by this process and return the lock;
    RunDirError (naming what is wrong and the fix) when it may not be used."""
    run_dir = Path(run_dir)
    if os.path.lexists(run_dir) and not run_dir.is_dir():
        raise RunDirError([f"--out {run_dir}: exists and is not a directory; choose another path"])
    reason = protected_reason(run_dir, deck_path)
    if reason is not None:
        raise RunDirError([f"--out {run_dir}: {reason}; a run needs a directory of its own, e.g. "
                           f"--out runs/NAME"])
    existing = run_dir.is_dir() and any(run_dir.iterdir())
    if existing:
        holder = lock_holder(run_dir)
        if holder is not None:
            raise _in_use(run_dir, holder)
        entries = sorted(entry.name for entry in run_dir.iterdir())
        shown = ", ".join(entries[:10]) + (", ..." if len(entries) > 10 else "")
        if not is_run_directory(run_dir):
            raise RunDirError([f"--out {run_dir}: not a fragdem run directory (it holds {shown}); nothing is "
                               f"removed: choose another --out"])
        foreign = foreign_entries(run_dir)
        if foreign:
            raise RunDirError([f"--out {run_dir}: holds files no fragdem run writes ({', '.join(foreign)}); "
                               f"nothing is removed: move them away or choose another --out"])
        if has_started(run_dir) and not overwrite:
            raise RunDirError([f"run directory {run_dir} already exists; pass --overwrite to replace it "
                               f"or --out to choose another directory"])
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
        lock = RunLock(run_dir)
    except OSError as error:
        raise RunDirError([f"--out {run_dir}: cannot create the run directory ({error.strerror})"]) from None
    try:
        for entry in run_dir.iterdir():
            if entry.name != LOCK_FILE and _owned(entry.name):   # checked above; a late arrival stays
                _remove(entry)
        (run_dir / "frames").mkdir()
    except OSError as error:
        lock.release()
        raise RunDirError([f"--out {run_dir}: cannot clear the run directory ({error.strerror}: "
                           f"{error.filename})"]) from None
    return lock


def read_json(path: Path) -> dict:
    """The JSON object in ``path``; RunDirError naming the file if it is damaged."""
    try:
        data = json.loads(Path(path).read_bytes().decode("utf-8"))
    except (ValueError, UnicodeDecodeError) as error:
        raise RunDirError([f"{path}: damaged ({type(error).__name__}: {error}); the run that wrote it was "
                           f"killed while writing it, or it was edited: remove it or run the deck again"]) from None
    except OSError as error:
        raise RunDirError([f"{path}: cannot be read ({error.strerror})"]) from None
    if not isinstance(data, dict):
        raise RunDirError([f"{path}: damaged (not a JSON object); remove it or run the deck again"])
    return data
