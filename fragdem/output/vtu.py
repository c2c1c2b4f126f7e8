"""VTU frames (meshio) and PVD collections for ParaView.

Frames are written to a temporary file (a new one, with a unique name: fragdem.output.files)
and renamed, so a killed run never leaves a truncated frame, and the PVD index is rewritten
(also atomically) after each frame so it lists only complete files.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from fragdem.output.files import replacing, write_text_atomic


def write_vtu(path: Path, points: np.ndarray, cells: list[tuple[str, np.ndarray]],
              point_data: dict[str, np.ndarray] | None = None,
              cell_data: dict[str, np.ndarray] | None = None,
              field_data: dict[str, np.ndarray] | None = None) -> None:
    """Write one unstructured-grid file. points (n, 2) or (n, 3) [m]; cells meshio-style;
    cell_data arrays refer to the single cell block."""
    import meshio

    points3 = np.zeros((points.shape[0], 3))
    points3[:, : points.shape[1]] = points
    mesh = meshio.Mesh(
        points3, cells,
        point_data=point_data or {},
        cell_data={name: [np.ascontiguousarray(values)] for name, values in (cell_data or {}).items()},
        field_data=field_data or {},
    )
    with replacing(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu", binary=True, compression="zlib")


class PvdSeries:
    """A growing ParaView collection: ``add(time, relative_file)`` rewrites ``series.pvd``."""

    def __init__(self, path: Path, entries: list[tuple[float, str]] | None = None):
        self.path = path
        self.entries: list[tuple[float, str]] = []
        if entries:                      # resuming: the frames written up to the checkpoint
            self.entries = list(entries)
            self._write()

    def add(self, time: float, relative_file: str) -> None:
        self.entries.append((time, relative_file))
        self._write()

    def _write(self) -> None:
        lines = ['<?xml version="1.0"?>',
                 '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
                 "  <Collection>"]
        lines += [f'    <DataSet timestep="{t:.9g}" group="" part="0" file={quoteattr(f)}/>'
                  for t, f in self.entries]
        lines += ["  </Collection>", "</VTKFile>", ""]
        write_text_atomic(self.path, "\n".join(lines))
