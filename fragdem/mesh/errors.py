"""The single error type of the mesh package and the helper that formats id lists."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

# How many offending ids an error message lists before it only gives the count: enough to find
# the culprits in a viewer, short enough that a million bad elements do not flood the terminal.
_IDS_SHOWN = 8


class MeshError(ValueError):
    """A mesh that cannot be built, read or accepted.

    ``errors`` holds one human-readable message per problem, so a caller (the CLI) can print them
    all at once instead of making the user fix one problem per run. It derives from ``ValueError``
    (bad input data), hence from ``Exception``.
    """

    def __init__(self, errors: str | Iterable[str]):
        self.errors: list[str] = [errors] if isinstance(errors, str) else [str(e) for e in errors]
        if not self.errors:
            self.errors = ["invalid mesh"]
        super().__init__("; ".join(self.errors))


def describe_ids(ids: Sequence[int] | np.ndarray) -> str:
    """Format ids as "3, 7, 9" or "0, 1, 2, ..., 7, ... (120 in total)" for an error message."""
    ids = np.asarray(ids).ravel()
    shown = ", ".join(str(int(i)) for i in ids[:_IDS_SHOWN])
    if ids.size <= _IDS_SHOWN:
        return shown
    return f"{shown}, ... ({ids.size} in total)"
