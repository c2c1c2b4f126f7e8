"""fragments.csv: every fragment at every frame (area, equivalent size, centroid, velocity)."""

from __future__ import annotations

import csv
from pathlib import Path

from fragdem.output.history import open_resumable

FRAGMENT_COLUMNS = ("frame", "time", "fragment", "area", "size", "centroid_x", "centroid_y",
                    "velocity_x", "velocity_y", "elements")
"""Units: time s, area m^2, size d = sqrt(4 A / pi) m, centroid m, velocity m/s."""


class FragmentWriter:
    """Rows of every fragment per frame, flushed per frame; ``offset`` / ``resume_at`` as
    for fragdem.output.history.HistoryWriter."""

    def __init__(self, path: Path, resume_at: int | None = None):
        self._file = open_resumable(path, resume_at)
        self._writer = csv.writer(self._file)
        if resume_at is None:
            self._writer.writerow(FRAGMENT_COLUMNS)
            self._file.flush()

    def offset(self) -> int:
        return self._file.tell()

    def write(self, frame: int, time: float, table: dict) -> None:
        """``table``: arrays keyed area, size, centroid (k,2), velocity (k,2), n_elements."""
        for k in range(table["area"].shape[0]):
            self._writer.writerow([frame, repr(time), k, repr(float(table["area"][k])),
                                   repr(float(table["size"][k])), repr(float(table["centroid"][k, 0])),
                                   repr(float(table["centroid"][k, 1])), repr(float(table["velocity"][k, 0])),
                                   repr(float(table["velocity"][k, 1])), int(table["n_elements"][k])])
        self._file.flush()

    def close(self) -> None:
        self._file.close()
