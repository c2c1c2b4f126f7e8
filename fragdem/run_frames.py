"""The frames of a run directory: what each holds and the files that carry it.

Per frame N (``NNNN`` = N with four digits):

- ``frames/frame_NNNN.vtu``: the body (triangles), indexed by ``series.pvd``;
- ``cracks/cracks_NNNN.vtu``: the cracked edges (lines over the body's points), ``cracks.pvd``;
- ``indenter/indenter_NNNN.vtu``: the rigid indenter polygon, ``indenter.pvd`` (runs with one);
- ``platens/platens_NNNN.vtu``: the rigid platens, one polygon cell each in deck order (cell
  data ``platen``, its index), ``platens.pvd`` (runs with [[platen]]);
- ``frames/frame_NNNN.vtm``: a multiblock naming those pieces (``body``, ``indenter``,
  ``platens``, ``cracks``) by relative path, indexed by ``run.pvd``, which opens them all together.

Every piece has its points at the reference positions and the point data ``displacement``
to the current ones (fragdem.output.vtu): the body's reference positions are those of the
mesh, a split node's copies sharing their parent's; the indenter's are its polygon at zero
travel, the platens' their rectangles at t = 0. The displacement is ``x - reference_x``, arithmetic on the snapshot's arrays; the
writers compute no physics.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fragdem.kernels.stress import principal_stresses, stress_tensor, von_mises
from fragdem.output.fragments import FragmentWriter
from fragdem.output.vtu import PvdSeries, time_field_data, write_multiblock, write_vtu

SERIES_FILES = {"series": "series.pvd", "cracks": "cracks.pvd", "indenter": "indenter.pvd",
                "platens": "platens.pvd", "multiblock": "run.pvd"}
"""The PVD collection of each series; a checkpoint records each one's entries under its key."""


def _planar_vectors(values: np.ndarray) -> np.ndarray:
    """(n, 2) vectors as (n, 3) with z = 0: ParaView's Warp By Vector takes 3 components."""
    out = np.zeros((values.shape[0], 3))
    out[:, :2] = values
    return out


def frame_fields(model, snap) -> tuple[dict, dict]:
    """Point and cell data of one body frame (see docs/contracts.md, 'Output'): point data
    ``displacement`` (x - reference_x), ``velocity``, ``node_id`` (the solver's node index,
    0..n-1) and ``parent`` (the mesh vertex each node comes from, ``Topology.node_origin``:
    itself for a vertex, for a split copy the original vertex, even when it was split off
    another copy)."""
    n = snap.x.shape[0]
    point_data = {"displacement": _planar_vectors(snap.x - snap.reference_x),
                  "velocity": _planar_vectors(snap.velocity),
                  "node_id": np.arange(n, dtype=np.int64),
                  "parent": np.asarray(snap.node_origin, dtype=np.int64)}
    s_max, s_min = principal_stresses(snap.stress)
    cell_data = {
        "stress": stress_tensor(snap.stress),
        "stress_xx": snap.stress[:, 0], "stress_yy": snap.stress[:, 1],
        "stress_zz": snap.stress[:, 2], "stress_xy": snap.stress[:, 3],
        "s_max": s_max, "s_min": s_min, "von_mises": von_mises(snap.stress),
        "fragment": snap.fragment, "fragment_area": snap.fragment_area[snap.fragment],
        "state": snap.element_state,
    }
    if model.fragmenting:
        cell_data["tensile_strength"] = snap.tensile_strength
        cell_data["compressive_strength"] = snap.compressive_strength
    if snap.strength_factor is not None:
        cell_data["strength_factor"] = snap.strength_factor
    if model.flows:
        cell_data["yield_function"] = snap.yield_function
        cell_data["vp_effective_strain"] = snap.vp_effective_strain
        cell_data["vp_strain"] = stress_tensor(snap.vp_strain)
        cell_data["yielding"] = snap.yielding
    return point_data, cell_data


class FrameWriter:
    """Writes each frame's files (module docstring) and keeps the PVD indexes current.

    ``resume``: the ``positions()`` of a checkpoint, to carry on from it (frames written after
    the checkpoint are written again under the same names)."""

    def __init__(self, run_dir: Path, model, resume: dict | None = None):
        resume = resume or {}
        self.run_dir, self.model = run_dir, model
        self.series = PvdSeries(run_dir / SERIES_FILES["series"], resume.get("series"))
        (run_dir / "cracks").mkdir(exist_ok=True)
        self.crack_series = PvdSeries(run_dir / SERIES_FILES["cracks"], resume.get("cracks"))
        self.fragments = FragmentWriter(run_dir / "fragments.csv", resume.get("fragments"))
        self.indenter_series = None
        if model.indenter is not None:
            (run_dir / "indenter").mkdir(exist_ok=True)
            self.indenter_series = PvdSeries(run_dir / SERIES_FILES["indenter"], resume.get("indenter"))
        self.platen_series = None
        if model.platens:
            (run_dir / "platens").mkdir(exist_ok=True)
            self.platen_series = PvdSeries(run_dir / SERIES_FILES["platens"], resume.get("platens"))
        self.multiblock_series = PvdSeries(run_dir / SERIES_FILES["multiblock"], resume.get("multiblock"))

    def positions(self) -> dict:
        return {"series": list(self.series.entries), "cracks": list(self.crack_series.entries),
                "fragments": self.fragments.offset(),
                "indenter": None if self.indenter_series is None else list(self.indenter_series.entries),
                "platens": None if self.platen_series is None else list(self.platen_series.entries),
                "multiblock": list(self.multiblock_series.entries)}

    def write(self, snap, fragments: dict) -> None:
        """Frame, crack, indenter and multiblock files of ``snap``; ``fragments`` the fragment table."""
        index = len(self.series.entries)
        name = f"frames/frame_{index:04d}.vtu"
        point_data, cell_data = frame_fields(self.model, snap)
        field_data = time_field_data(snap.time)
        write_vtu(self.run_dir / name, snap.reference_x, [("triangle", snap.triangles)], point_data,
                  cell_data, field_data)
        blocks = [("body", Path(name).name)]           # the .vtm sits in frames/, beside the body
        if self.indenter_series is not None:
            ind_name = f"indenter/indenter_{index:04d}.vtu"
            indenter = self.model.indenter
            reference = indenter.polygon(0.0)
            write_vtu(self.run_dir / ind_name, reference, [("polygon", np.arange(len(reference))[None, :])],
                      point_data={"displacement": _planar_vectors(indenter.polygon(snap.indenter_travel) - reference)},
                      field_data=field_data)
            blocks.append(("indenter", f"../{ind_name}"))
        if self.platen_series is not None:
            platen_name = f"platens/platens_{index:04d}.vtu"
            self._write_platens(platen_name, snap, field_data)
            blocks.append(("platens", f"../{platen_name}"))
        crack_name = f"cracks/cracks_{index:04d}.vtu"
        cracks = snap.cracks
        # over the body's points (the crack's two faces are a split node's copies), so the
        # same displacement opens them under a warp
        crack_data = {key: cracks[key] for key in ("mode", "time", "misfit", "damage") if key in cracks}
        write_vtu(self.run_dir / crack_name, snap.reference_x, [("line", cracks["nodes"])],
                  point_data={"displacement": point_data["displacement"]}, cell_data=crack_data,
                  field_data=field_data)
        blocks.append(("cracks", f"../{crack_name}"))
        self.fragments.write(index, snap.time, fragments)
        multiblock_name = f"frames/frame_{index:04d}.vtm"
        write_multiblock(self.run_dir / multiblock_name, snap.time, blocks)
        # the indexes last, each after every file it lists is complete
        self.crack_series.add(snap.time, crack_name)
        if self.indenter_series is not None:
            self.indenter_series.add(snap.time, ind_name)
        if self.platen_series is not None:
            self.platen_series.add(snap.time, platen_name)
        self.multiblock_series.add(snap.time, multiblock_name)
        self.series.add(snap.time, name)

    def _write_platens(self, name: str, snap, field_data) -> None:
        """The platens' polygons (module docstring): four points each, at t = 0 and displaced."""
        platens = self.model.platens
        reference = np.vstack([p.polygon((0.0, 0.0)) for p in platens])
        current = np.vstack([p.polygon(d) for p, d in zip(platens, snap.platen_displacement)])
        cells = np.arange(4 * len(platens), dtype=np.int64).reshape(len(platens), 4)
        write_vtu(self.run_dir / name, reference, [("quad", cells)],
                  point_data={"displacement": _planar_vectors(current - reference)},
                  cell_data={"platen": np.arange(len(platens), dtype=np.int64)}, field_data=field_data)
