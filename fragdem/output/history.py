"""history.csv: one row per sampled step, flushed as it goes."""

from __future__ import annotations

import csv
from pathlib import Path

HISTORY_COLUMNS = (
    ("step", "", "step number"),
    ("time", "s", "simulated time"),
    ("indenter_displacement", "m", "downward travel of the indenter"),
    ("indenter_force", "N/m", "downward force of the indenter on the layer, per metre thickness"),
    ("indenter_force_x", "N/m", "horizontal force of the indenter on the layer"),
    ("kinetic_energy", "J/m", ""),
    ("strain_energy", "J/m", ""),
    ("contact_energy", "J/m", "energy stored in the penalty contact springs (and in the cushions of a disc's "
     "cushioned jaws)"),
    ("damping_energy", "J/m", "dissipated by Rayleigh damping"),
    ("friction_energy", "J/m", "dissipated by Coulomb friction"),
    ("viscoplastic_energy", "J/m", "dissipated by viscoplastic flow (0 for schemes without flow)"),
    ("insertion_energy", "J/m", "contact energy removed by crack insertions at fixed positions "
     "(node-to-face contact is not continuous across a topology change)"),
    ("external_work", "J/m", "work of the indenter and of gravity, plus the kinetic energy given at t = 0"),
    ("energy_error", "J/m", "external_work minus all the energies"),
    ("relative_energy_error", "", "|energy_error| / max(|external_work|, sum of energies)"),
    ("fragments", "", "number of fragments (connected bodies)"),
    ("largest_fragment_area", "m^2", "reference area of the largest fragment"),
    ("cracks_tensile", "", "edges cracked in tension"),
    ("cracks_shear", "", "edges cracked in shear"),
)


class HistoryWriter:
    """Append rows of named values in the order of HISTORY_COLUMNS.

    Rows are flushed as written; ``offset()`` is the length of the file after the last
    complete row, and ``HistoryWriter(path, resume_at=offset)`` reopens a file cut back to it
    (a run resumed from a checkpoint drops the rows written after the checkpoint)."""

    def __init__(self, path: Path, resume_at: int | None = None):
        self._file = open_resumable(path, resume_at)
        self._writer = csv.writer(self._file)
        if resume_at is None:
            self._writer.writerow([name for name, _, _ in HISTORY_COLUMNS])
            self._file.flush()

    def write(self, row: dict[str, float]) -> None:
        self._writer.writerow([repr(row[name]) if isinstance(row[name], float) else row[name]
                               for name, _, _ in HISTORY_COLUMNS])
        self._file.flush()

    def offset(self) -> int:
        return self._file.tell()

    def close(self) -> None:
        self._file.close()


def open_resumable(path: Path, resume_at: int | None):
    """A text file for appending CSV rows: new (``resume_at`` None) or the existing file cut
    back to ``resume_at`` bytes."""
    if resume_at is None:
        return open(path, "w", newline="", encoding="utf-8")
    with open(path, "r+b") as handle:
        handle.truncate(resume_at)
    return open(path, "a", newline="", encoding="utf-8")
