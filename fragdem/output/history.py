"""history.csv: one row per sampled step, flushed as it goes."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

from fragdem.output.files import open_no_follow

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

CONDITION_COLUMNS = (
    ("load_work", "J/m", "work of the tractions and pressures of [[boundary.condition]] (part of external_work)"),
    ("velocity_work", "J/m", "work of the prescribed velocities of [[boundary.condition]], done through their "
     "reactions (part of external_work)"),
    ("absorbed_energy", "J/m", "energy taken out by the absorbing dashpots (a term of the balance)"),
)
"""Columns after HISTORY_COLUMNS in the history of a model with boundary conditions (the
history of one without keeps exactly HISTORY_COLUMNS)."""

VELOCITY_FORCE_COLUMNS = (
    ("velocity_force_x", "N/m", "force of the prescribed velocities of [[boundary.condition]] on the model, x: the "
     "sum of the reactions of their dofs (the force that pulls or pushes a driven group)"),
    ("velocity_force_y", "N/m", "the same, y"),
)
"""Columns after CONDITION_COLUMNS in the history of a model whose conditions prescribe a
velocity."""

COHESIVE_COLUMNS = (
    ("cohesive_energy", "J/m", "energy stored in the cohesive cracks' tractions ([fracture.cohesive])"),
    ("fracture_energy", "J/m", "energy dissipated by the cohesive cracks' softening (a term of the balance; "
     "a fully softened crack has dissipated G per unit length)"),
)
"""Columns after those in the history of a model with cohesive cracks."""


class RowFile:
    """An append-only text file of whole rows: each ``append`` is written unbuffered in one go
    and, if the write fails (a full disk), the file is cut back to where it was, so it never
    ends in a partial row. ``resume_at`` reopens an existing file cut back to that length
    (a resumed run drops the rows written after its checkpoint); ``header`` starts a new file."""

    def __init__(self, path: Path, header: str, resume_at: int | None = None):
        # never through a link (fragdem.output.files): a run writes only its own files
        if resume_at is None:
            self._file = open_no_follow(path, create=True)
            self.append(header)
        else:
            self._file = open_no_follow(path, create=False)
            size = os.fstat(self._file.fileno()).st_size
            if size < resume_at:
                # truncate() would pad the file with NUL bytes up to resume_at
                self._file.close()
                raise ValueError(f"{path}: {size} bytes, shorter than the {resume_at} bytes to resume at")
            self._file.truncate(resume_at)
            self._file.seek(resume_at)

    def append(self, text: str) -> None:
        data = text.encode("utf-8")
        good = self._file.tell()
        try:
            view = memoryview(data)
            while view:
                view = view[self._file.write(view):]
        except OSError:
            self._file.truncate(good)
            self._file.seek(good)
            raise

    def offset(self) -> int:
        return self._file.tell()

    def close(self) -> None:
        self._file.close()


def csv_rows(rows) -> str:
    """Rows (lists of values) as CSV text."""
    buffer = io.StringIO()
    csv.writer(buffer).writerows(rows)
    return buffer.getvalue()


class HistoryWriter:
    """Append rows of named values in the order of ``columns`` (HISTORY_COLUMNS, then
    CONDITION_COLUMNS for a model with boundary conditions; each row written whole, see
    ``RowFile``); ``offset()`` / ``resume_at`` as for RowFile."""

    def __init__(self, path: Path, resume_at: int | None = None, columns=HISTORY_COLUMNS):
        self._names = [name for name, _, _ in columns]
        self._rows = RowFile(path, csv_rows([self._names]), resume_at)

    def write(self, row: dict[str, float]) -> None:
        self._rows.append(csv_rows([[repr(row[name]) if isinstance(row[name], float) else row[name]
                                     for name in self._names]]))

    def offset(self) -> int:
        return self._rows.offset()

    def close(self) -> None:
        self._rows.close()
