"""Writing output files without following links and without fixed temporary names.

Every file a command writes is either

- replaced whole: written to a temporary file created with a unique name in the same
  directory (``tempfile.mkstemp``: O_CREAT | O_EXCL, so it is always a new file of ours, never
  a link planted at a predictable name) and renamed over the target (a rename replaces a
  link at the target itself, it does not write through it); or
- opened in place (the append-only CSV files) with O_NOFOLLOW, so a link at that name is
  refused (ELOOP) instead of written through.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


def _read_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_UMASK = _read_umask()
"""The process's umask, read once at import (reading it means setting it): mkstemp creates
files readable by their owner only, and outputs get the mode an open() would give them."""


@contextlib.contextmanager
def replacing(path: Path, suffix: str = ".tmp"):
    """Yield a new temporary path next to ``path``; on a normal exit it is renamed over
    ``path``, on an exception removed. ``suffix`` ends the temporary name (writers that pick
    the format from the extension need e.g. ".tmp.png")."""
    path = Path(path)
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_UMASK)
    finally:
        os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_bytes_atomic(path: Path, data: bytes, sync: bool = False) -> None:
    """Replace ``path`` by ``data`` (see ``replacing``); ``sync``: fsync before the rename."""
    with replacing(path) as tmp:
        with open(tmp, "wb") as handle:
            handle.write(data)
            if sync:
                handle.flush()
                os.fsync(handle.fileno())


def write_text_atomic(path: Path, text: str) -> None:
    write_bytes_atomic(path, text.encode("utf-8"))


def open_no_follow(path: Path, create: bool):
    """An unbuffered binary file at ``path``, never through a link: ``create`` truncates or
    creates it for writing, else it is opened for reading and writing as it is."""
    flags = os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0)
    flags |= (os.O_WRONLY | os.O_CREAT | os.O_TRUNC) if create else os.O_RDWR
    fd = os.open(path, flags, 0o666)
    return open(fd, "wb" if create else "r+b", buffering=0)
