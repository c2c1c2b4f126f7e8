"""The one place that sets numba compilation flags for every kernel.

``fastmath`` stays off on purpose: NaN checks in the solver must see NaNs, and results
must not depend on reassociation chosen by the compiler. ``cache`` keeps compiled kernels on
disk so the test suite and repeated runs do not pay compilation again.

Where the cache lives: numba checks a cached kernel only against its own source file, not
against the kernels it calls from other modules, so after a callee changes (an upgrade in
place, ``git pull`` on an editable install) it would load stale machine code, which can
crash the interpreter. The cache directory is therefore keyed by a hash of every module
that holds kernels: ``$NUMBA_CACHE_DIR`` (or ``~/.cache/fragdem/numba``) / ``kernels-<hash>``.
Every module defining a kernel imports this one first, so the directory is set before any
kernel is decorated.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba
import numpy as np

KERNEL_PACKAGES = ("kernels", "contact", "fracture", "integrator")
"""Subpackages of fragdem whose modules define numba kernels (their sources key the cache)."""


def source_digest(root: Path, sources) -> str:
    """The first 16 hex digits of a SHA-256 over ``sources`` (paths under ``root``), their
    paths relative to root and their contents, in sorted order: a fingerprint of a build
    (the kernel cache below; checkpoints, ``fragdem.output.checkpoint``)."""
    root = Path(root)
    digest = hashlib.sha256()
    for source in sorted(Path(path) for path in sources):
        digest.update(source.relative_to(root).as_posix().encode())
        digest.update(source.read_bytes())
    return digest.hexdigest()[:16]


def kernel_cache_dir(root: Path | None = None) -> Path:
    """The cache directory for this build of the kernels (see the module docstring); ``root``
    is the fragdem package directory (this one's by default)."""
    root = Path(__file__).resolve().parents[1] if root is None else Path(root)
    sources = [source for package in KERNEL_PACKAGES for source in (root / package).glob("*.py")]
    base = os.environ.get("NUMBA_CACHE_DIR") or str(
        Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "fragdem" / "numba")
    return Path(base) / f"kernels-{source_digest(root, sources)}"


numba.config.CACHE_DIR = str(kernel_cache_dir())

JIT_FLAGS = {"cache": True, "fastmath": False, "error_model": "numpy"}
"""Flags for serial kernels."""

PARALLEL_JIT_FLAGS = {**JIT_FLAGS, "parallel": True}
"""Flags for kernels with ``prange`` loops. Every such loop writes only its own slots
(gather, never scatter-add), so results are bitwise identical for any thread count."""


@numba.njit(inline="always", **JIT_FLAGS)
def unsigned(index):
    """``index`` (>= 0) as an unsigned integer, for indexing an array with an id read from
    another array (a node of a face, a corner of an element): numba wraps a signed index
    that may be negative round the array's end, which costs a sign test, a mask and an add
    before every such load, and LLVM cannot drop them for ids it cannot see are >= 0; an
    unsigned index skips them (numba PR #929). The ids are non-negative by construction
    (docs/contracts.md), so the loads are the same; the contact narrow phase, whose
    dependent loads are its cost, took 9-10% less time on one thread and 13-19% less on two
    (the saved end state of the Fig. 3 case, alternating with the signed version)."""
    return np.uint64(index)
