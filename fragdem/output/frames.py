"""The frames of a run directory: frames/frame_NNNN.vtu with its point and cell data, the
crack lines (cracks/), the indenter polygon (indenter/), their PVD indexes and fragments.csv,
each written whole (fragdem.output.vtu, fragdem.output.fragments) so a stopped run leaves only
complete frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fragdem.kernels.stress import principal_stresses, stress_tensor, von_mises
from fragdem.output.fragments import FragmentWriter
from fragdem.output.vtu import PvdSeries, write_vtu


def frame_fields(model, snap) -> tuple[dict, dict]:
    """Point and cell data of one frame (see docs/contracts.md, 'Output')."""
    n = snap.x.shape[0]
    displacement = np.zeros((n, 3))
    displacement[:, :2] = snap.x - snap.reference_x
    velocity = np.zeros((n, 3))
    velocity[:, :2] = snap.velocity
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
    if model.flows:
        cell_data["yield_function"] = snap.yield_function
        cell_data["vp_effective_strain"] = snap.vp_effective_strain
        cell_data["vp_strain"] = stress_tensor(snap.vp_strain)
        cell_data["yielding"] = snap.yielding
    return {"displacement": displacement, "velocity": velocity}, cell_data


class Frames:
    """Writes frames/frame_NNNN.vtu (+ the indenter polygon) and keeps the PVD indexes current.

    ``resume``: the ``positions()`` of a checkpoint, to carry on from it (frames written after
    the checkpoint are written again under the same names)."""

    def __init__(self, run_dir: Path, model, resume: dict | None = None):
        resume = resume or {}
        self.run_dir, self.model = run_dir, model
        self.series = PvdSeries(run_dir / "series.pvd", resume.get("series"))
        (run_dir / "cracks").mkdir(exist_ok=True)
        self.crack_series = PvdSeries(run_dir / "cracks.pvd", resume.get("cracks"))
        self.fragments = FragmentWriter(run_dir / "fragments.csv", resume.get("fragments"))
        self.indenter_series = None
        if model.indenter is not None:
            (run_dir / "indenter").mkdir(exist_ok=True)
            self.indenter_series = PvdSeries(run_dir / "indenter.pvd", resume.get("indenter"))

    def positions(self) -> dict:
        return {"series": list(self.series.entries), "cracks": list(self.crack_series.entries),
                "fragments": self.fragments.offset(),
                "indenter": None if self.indenter_series is None else list(self.indenter_series.entries)}

    def write(self, snap, fragments: dict) -> None:
        """Frame, crack and indenter files of ``snap``; ``fragments`` the fragment table."""
        index = len(self.series.entries)
        name = f"frames/frame_{index:04d}.vtu"
        point_data, cell_data = frame_fields(self.model, snap)
        field_data = {"time": np.array([snap.time])}
        write_vtu(self.run_dir / name, snap.x, [("triangle", snap.triangles)], point_data,
                  cell_data, field_data)
        crack_name = f"cracks/cracks_{index:04d}.vtu"
        cracks = snap.cracks
        write_vtu(self.run_dir / crack_name, snap.x, [("line", cracks["nodes"])],
                  cell_data={"mode": cracks["mode"], "time": cracks["time"], "misfit": cracks["misfit"]},
                  field_data=field_data)
        self.crack_series.add(snap.time, crack_name)
        self.fragments.write(index, snap.time, fragments)
        if self.indenter_series is not None:
            ind_name = f"indenter/indenter_{index:04d}.vtu"
            polygon = self.model.indenter.polygon(snap.indenter_travel)
            write_vtu(self.run_dir / ind_name, polygon, [("polygon", np.arange(len(polygon))[None, :])],
                      field_data=field_data)
            self.indenter_series.add(snap.time, ind_name)
        self.series.add(snap.time, name)
