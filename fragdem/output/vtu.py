"""VTU frames (meshio), VTM multiblocks and PVD collections for ParaView.

The points of every piece (body, cracks, indenter) are its reference positions, with the
point data ``displacement`` (3 components, z = 0) that takes them to the current ones:
ParaView's Warp By Vector with scale 1 shows the deformed configuration, and a split node's
copies, which share their parent's reference position but move apart, open the crack. Each
such file says so in its field data (``POINTS_AT_REFERENCE`` = 1), which is how a reader
tells these frames from those of earlier versions (points at the current positions). Every
file carries its time: ``TIME_FIELD`` in the field data of each .vtu and .vtm (ParaView shows
it for a file opened alone) and the ``timestep`` of each PVD entry.

Frames are written to a temporary file (a new one, with a unique name: fragdem.output.files)
and renamed, so a killed run never leaves a truncated frame, and the PVD index is rewritten
(also atomically) after each frame so it lists only complete files.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from fragdem.output.files import replacing, write_text_atomic

TIME_FIELD = "TimeValue"
"""Field data array holding a file's time [s]: the name VTK's readers and ParaView look for."""
POINTS_AT_REFERENCE = "points_at_reference"
"""Field data flag (1): the points are reference positions; add ``displacement`` to deform."""


def time_field_data(time: float) -> dict[str, np.ndarray]:
    """The field data of a frame's .vtu files: the time [s] under TIME_FIELD and ``time``
    (the name docs/contracts.md gave it first), and the POINTS_AT_REFERENCE flag."""
    return {"time": np.array([float(time)]), TIME_FIELD: np.array([float(time)]),
            POINTS_AT_REFERENCE: np.array([1], dtype=np.int64)}


def write_vtu(path: Path, points: np.ndarray, cells: list[tuple[str, np.ndarray]],
              point_data: dict[str, np.ndarray] | None = None,
              cell_data: dict[str, np.ndarray] | None = None,
              field_data: dict[str, np.ndarray] | None = None) -> None:
    """Write one unstructured-grid file. points (n, 2) or (n, 3) [m]; cells meshio-style;
    cell_data arrays refer to the single cell block; field_data: short 1-D numeric arrays."""
    import meshio

    points3 = np.zeros((points.shape[0], 3))
    points3[:, : points.shape[1]] = points
    mesh = meshio.Mesh(
        points3, cells,
        point_data=point_data or {},
        cell_data={name: [np.ascontiguousarray(values)] for name, values in (cell_data or {}).items()},
    )
    with replacing(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu", binary=True, compression="zlib")
        if field_data:
            _insert_field_data(tmp, field_data)


GRID_TAG = b"<UnstructuredGrid>"


def _insert_field_data(path: Path, field_data: dict[str, np.ndarray]) -> None:
    """Put a ``<FieldData>`` element first in the grid of the .vtu at ``path``: meshio's
    writer leaves field data out (its reader reads it), and VTK reads it from there."""
    text = path.read_bytes()
    at = text.find(GRID_TAG)
    if at < 0:
        raise RuntimeError(f"{path}: no {GRID_TAG.decode()} element in meshio's output to put the field data in")
    at += len(GRID_TAG)
    path.write_bytes(text[:at] + b"\n" + _field_data_xml(field_data).encode("utf-8") + text[at:])


def _field_data_xml(field_data: dict[str, np.ndarray]) -> str:
    """A ``<FieldData>`` element holding ``field_data`` as ASCII arrays, floats in full precision."""
    lines = ["<FieldData>"]
    for name, values in field_data.items():
        values = np.asarray(values).ravel()
        if np.issubdtype(values.dtype, np.integer):
            vtk_type, text = "Int64", " ".join(str(int(value)) for value in values)
        elif np.issubdtype(values.dtype, np.floating):
            vtk_type, text = "Float64", " ".join(repr(float(value)) for value in values)
        else:
            raise TypeError(f"field data {name!r}: numbers only, not {values.dtype}")
        lines.append(f'  <DataArray type="{vtk_type}" Name={quoteattr(name)} NumberOfTuples="{values.size}" '
                     f'format="ascii">{text}</DataArray>')
    lines.append("</FieldData>")
    return "\n".join(lines)


def write_multiblock(path: Path, time: float, blocks: list[tuple[str, str]]) -> None:
    """Write a multiblock ``.vtm`` naming ``blocks`` (name, file relative to ``path``'s
    directory): it references the pieces' files, it copies no data. ``time`` goes to its
    field data (TIME_FIELD), written in full precision."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="vtkMultiBlockDataSet" version="1.0" byte_order="LittleEndian">',
             "  <vtkMultiBlockDataSet>"]
    lines += [f'    <DataSet index="{index}" name={quoteattr(name)} file={quoteattr(file)}/>'
              for index, (name, file) in enumerate(blocks)]
    lines += ["  </vtkMultiBlockDataSet>", _field_data_xml({TIME_FIELD: np.array([float(time)])}),
              "</VTKFile>", ""]
    write_text_atomic(path, "\n".join(lines))


class PvdSeries:
    """A growing ParaView collection: ``add(time, relative_file)`` rewrites the ``.pvd`` at ``path``."""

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
