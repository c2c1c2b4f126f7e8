"""fragments.csv: every fragment at every frame (area, equivalent size, centroid, velocity)."""

from __future__ import annotations

from pathlib import Path

from fragdem.output.history import RowFile, csv_rows

FRAGMENT_COLUMNS = ("frame", "time", "fragment", "area", "size", "centroid_x", "centroid_y",
                    "velocity_x", "velocity_y", "elements")
"""Units: time s, area m^2, size d = sqrt(4 A / pi) m, centroid m, velocity m/s."""


class FragmentWriter:
    """Rows of every fragment per frame, one frame's rows written whole (``RowFile``);
    ``offset`` / ``resume_at`` as for fragdem.output.history.HistoryWriter."""

    def __init__(self, path: Path, resume_at: int | None = None):
        self._rows = RowFile(path, csv_rows([FRAGMENT_COLUMNS]), resume_at)

    def offset(self) -> int:
        return self._rows.offset()

    def write(self, frame: int, time: float, table: dict) -> None:
        """``table``: arrays keyed area, size, centroid (k,2), velocity (k,2), n_elements."""
        self._rows.append(csv_rows(
            [frame, repr(time), k, repr(float(table["area"][k])), repr(float(table["size"][k])),
             repr(float(table["centroid"][k, 0])), repr(float(table["centroid"][k, 1])),
             repr(float(table["velocity"][k, 0])), repr(float(table["velocity"][k, 1])),
             int(table["n_elements"][k])] for k in range(table["area"].shape[0])))

    def close(self) -> None:
        self._rows.close()
