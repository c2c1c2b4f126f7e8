"""The frames of a run directory: its PVD collections, frame indices and frame files.

A run directory (see ``docs/contracts.md``, section "Output") holds ``series.pvd``, a ParaView
collection listing ``frames/frame_NNNN.vtu`` with their times, and optionally ``indenter.pvd``
(the rigid indenter polygon per frame) and ``cracks.pvd`` (the cracked edges per frame).

Frame files keep their points at the reference positions, with the point data
``displacement`` (fragdem.output.vtu); :func:`read_frame_mesh` is the one place that adds
the displacement, so every picture (and ``fragdem.api.Run.frame``) shows the deformed
configuration, split nodes apart and the cracks open. Files of earlier versions, whose points
are already the current positions, carry no POINTS_AT_REFERENCE flag and are read as they are.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from fragdem.output.vtu import POINTS_AT_REFERENCE

REFERENCE_POSITION = "reference_position"
"""Point data of a mesh read by :func:`read_frame_mesh`: the positions as stored in the file
(the reference configuration), its points being the deformed ones."""


class RenderError(Exception):
    """A frame cannot be rendered; ``errors`` holds one message per problem."""

    def __init__(self, errors: Sequence[str]):
        self.errors = list(errors)
        super().__init__("; ".join(self.errors))


@dataclass(frozen=True)
class FrameEntry:
    """One ``<DataSet>`` of a PVD collection: its time and the absolute file path."""

    time: float
    path: Path


def read_collection(pvd_path: Path) -> list[FrameEntry]:
    """Parse a ParaView ``.pvd`` collection into frames sorted by time."""
    try:
        root = ElementTree.parse(pvd_path).getroot()
    except (OSError, ElementTree.ParseError) as error:
        raise RenderError([f"cannot read {pvd_path}: {error}"]) from None
    entries = []
    for dataset in root.iter("DataSet"):
        file_name = dataset.get("file")
        if not file_name:
            raise RenderError([f"{pvd_path}: a <DataSet> has no 'file' attribute"])
        try:
            time = float(dataset.get("timestep", "0"))
        except ValueError:
            raise RenderError([f"{pvd_path}: bad timestep {dataset.get('timestep')!r} for {file_name}"]) from None
        entries.append(FrameEntry(time, pvd_path.parent / file_name))
    if not entries:
        raise RenderError([f"{pvd_path} lists no frames"])
    return sorted(entries, key=lambda entry: entry.time)


def run_frames(run_dir: Path) -> list[FrameEntry]:
    """The frames of ``run_dir`` (its series.pvd); RenderError if it is not a run directory."""
    if not run_dir.is_dir():
        raise RenderError([f"run directory {run_dir} does not exist"])
    series_path = run_dir / "series.pvd"
    if not series_path.is_file():
        raise RenderError([f"{run_dir} has no series.pvd; is it a run directory written by 'fragdem run'?"])
    return read_collection(series_path)


def resolve_frame_index(frame: int | str, n_frames: int) -> int:
    """Turn ``frame`` ("last", an int or an int-like string; negative counts from the end)
    into an index in ``range(n_frames)``."""
    valid = f"valid frames are 0..{n_frames - 1} (or -{n_frames}..-1, or 'last')"
    if isinstance(frame, str):
        text = frame.strip().lower()
        if text == "last":
            return n_frames - 1
        try:
            frame = int(text)
        except ValueError:
            raise RenderError([f"frame must be an integer or 'last', not {frame!r}; {valid}"]) from None
    if not -n_frames <= frame < n_frames:
        raise RenderError([f"frame {frame} is out of range: the run has {n_frames} frame(s); {valid}"])
    return frame % n_frames


def read_frame_mesh(path: Path):
    """Read one ``.vtu`` file with pyvista, in its deformed configuration (:func:`deformed`);
    an empty or broken file is a RenderError."""
    import pyvista as pv

    if not path.is_file():
        raise RenderError([f"frame file {path} does not exist"])
    try:
        with quiet_vtk():
            mesh = pv.read(path)
    except Exception as error:  # readers raise many kinds of errors
        raise RenderError([f"cannot read frame file {path}: {error}"]) from None
    if mesh.n_cells == 0 or mesh.n_points == 0:
        raise RenderError([f"frame file {path} is empty or unreadable"])
    return deformed(mesh, path)


def deformed(mesh, path: Path):
    """``mesh`` (read from ``path``) moved to its deformed configuration: a file whose field
    data flags POINTS_AT_REFERENCE gets its points plus its point data ``displacement``, the
    stored points kept as the point data REFERENCE_POSITION and the flag cleared (the points
    in memory are now the current positions); any other file is returned as it is."""
    flag = mesh.field_data[POINTS_AT_REFERENCE] if POINTS_AT_REFERENCE in mesh.field_data else None
    if flag is None or np.asarray(flag).size == 0 or int(np.asarray(flag).ravel()[0]) != 1:
        return mesh
    if "displacement" not in mesh.point_data:
        raise RenderError([f"frame file {path}: its points are reference positions ({POINTS_AT_REFERENCE} = 1) "
                           f"but it has no point data 'displacement' to deform them; write the run again"])
    reference = np.array(mesh.points, dtype=float)
    displacement = np.asarray(mesh.point_data["displacement"], dtype=float)
    if displacement.shape != reference.shape:
        raise RenderError([f"frame file {path}: point data 'displacement' has shape {displacement.shape}, "
                           f"not that of the points {reference.shape}; write the run again"])
    mesh.points = reference + displacement
    mesh.point_data[REFERENCE_POSITION] = reference
    mesh.field_data[POINTS_AT_REFERENCE] = np.array([0], dtype=np.int64)
    return mesh


def read_matching_series(pvd_path: Path, time: float, frame_index: int, n_frames: int):
    """The dataset of a companion series (indenter, cracks) for this frame: same index if it
    has as many frames as the series, otherwise the one closest in time; None if absent."""
    if not pvd_path.is_file():
        return None
    entries = read_collection(pvd_path)
    if len(entries) == n_frames:
        entry = entries[frame_index]
    else:
        entry = min(entries, key=lambda each: abs(each.time - time))
    return read_frame_mesh(entry.path)


def format_time(time: float, frame_times: Sequence[float]) -> str:
    """Time with at least 4 decimals, more if needed to tell frames apart, the same
    format for every frame of a series (e.g. 0.06 s -> "0.0600")."""
    spacings = np.diff(np.unique(np.asarray(frame_times, dtype=float)))
    spacing = float(spacings.min()) if spacings.size else abs(time)
    if spacing <= 0 or not math.isfinite(spacing):
        return f"{time:.4f}"
    decimals = max(4, 1 - math.floor(math.log10(spacing)))
    if decimals > 7:
        return f"{time:.3e}"
    return f"{time:.{decimals}f}"


@contextmanager
def quiet_vtk():
    """Silence VTK warnings (e.g. "bad X server connection" under EGL) for a while."""
    from vtkmodules.vtkCommonCore import vtkObject

    warnings_were_shown = vtkObject.GetGlobalWarningDisplay()
    vtkObject.GlobalWarningDisplayOff()
    try:
        yield
    finally:
        vtkObject.SetGlobalWarningDisplay(warnings_were_shown)
