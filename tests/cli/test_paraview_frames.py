"""The frames as ParaView reads them (fragdem.run_frames, fragdem.output.vtu): points at the
reference positions plus ``displacement`` give the positions the solver had, ``node_id`` and
``parent`` name each node and the mesh vertex it came from, a crack opens under the warp, and
``run.pvd`` over one multiblock per frame opens body, indenter and cracks together, each file
with its time. The second source is the solver's own snapshot of each frame."""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from pathlib import Path
from types import SimpleNamespace

import meshio
import numpy as np
import pytest

from fragdem.fracture.fragments import fragment_properties
from fragdem.run_frames import FrameWriter
from tests.conftest import SMALL_DECK, load_model

BRITTLE = ['fracture.scheme="brittle"', 'material.friction_angle="30 deg"',
           'fracture.tensile_strength={law="inverse-area", coefficient="0.3125 MPa*m^2", area_limit="0.625 m^2"}',
           'fracture.compressive_strength={law="inverse-area", coefficient="0.9375 MPa*m^2", '
           'area_limit="0.625 m^2"}',
           "solver.end_time=0.012", "solver.energy_tolerance=1.0"]
"""The small indentation deck made brittle: by its last step (259) the 0.5 m mesh has split
some thirty nodes along some 25 cracked edges into several fragments."""


def _positions_equal(points: np.ndarray, expected: np.ndarray) -> None:
    """reference + (x - reference) is x up to the rounding of the two operations: half an
    ulp each, so 2 ulps of the largest coordinate bound the difference."""
    bound = 2 * np.finfo(float).eps * np.abs(expected).max()
    assert np.abs(points - expected).max() <= bound


@pytest.fixture(scope="module")
def frames(tmp_path_factory):
    """Three frames of the brittle small deck (t = 0, mid-way, the end) written by the
    run's frame writer, with the solver's snapshot of each and the mesh's vertex count."""
    from fragdem.solver import Solver

    folder = tmp_path_factory.mktemp("paraview")
    _, model = load_model(SMALL_DECK, folder, BRITTLE)
    solver = Solver(model)
    run_dir = folder / "run"
    (run_dir / "frames").mkdir(parents=True)
    writer = FrameWriter(run_dir, model)
    snaps = []
    for step in (0, model.n_steps // 2, model.n_steps):
        snap = solver.snapshot_at(step)
        writer.write(snap, fragment_properties(snap.fragment, snap.n_fragments, snap.triangles, snap.x,
                                               snap.velocity, snap.mass, model.area))
        snaps.append(snap)
    # nodes are only appended, so the first n entries hold for the last frame's n nodes
    return SimpleNamespace(run_dir=run_dir, snaps=snaps, n_vertices=model.n_nodes, model=model,
                           split_from=solver.topology.node_parent.copy())


def test_points_plus_displacement_are_the_solver_positions(frames):
    import pyvista as pv

    for index, snap in enumerate(frames.snaps):
        frame = meshio.read(frames.run_dir / "frames" / f"frame_{index:04d}.vtu")
        displacement = frame.point_data["displacement"]
        assert displacement.shape == (snap.x.shape[0], 3) and np.all(displacement[:, 2] == 0.0)
        assert np.array_equal(frame.points[:, :2], snap.reference_x) and np.all(frame.points[:, 2] == 0.0)
        _positions_equal(frame.points[:, :2] + displacement[:, :2], snap.x)
        assert np.array_equal(frame.point_data["velocity"][:, :2], snap.velocity)
        assert np.array_equal(frame.cells_dict["triangle"], snap.triangles)
        # the cracks lie over the same points with the same displacement (pyvista: meshio
        # cannot read the compressed empty cell block of a frame without cracks)
        cracks = pv.read(frames.run_dir / "cracks" / f"cracks_{index:04d}.vtu")
        assert np.array_equal(np.asarray(cracks.points), frame.points)
        assert np.array_equal(cracks.point_data["displacement"], displacement)


def test_node_id_and_parent_name_each_node_and_its_mesh_vertex(frames):
    snap = frames.snaps[-1]
    n = snap.x.shape[0]
    assert n > frames.n_vertices + 10, "the run should have split nodes"
    frame = meshio.read(frames.run_dir / "frames" / "frame_0002.vtu")
    node_id, parent = frame.point_data["node_id"], frame.point_data["parent"]
    assert node_id.dtype == np.int64 and np.array_equal(node_id, np.arange(n))
    assert parent.dtype == np.int64 and np.all((parent >= 0) & (parent < frames.n_vertices))
    vertices = np.arange(frames.n_vertices)
    assert np.array_equal(parent[vertices], vertices)                  # a mesh vertex is its own parent
    assert np.array_equal(parent, snap.node_origin)
    split = np.arange(frames.n_vertices, n)
    # a second source: the chain of nodes each copy was split from ends at its parent vertex
    ancestor = split.copy()
    while np.any(ancestor >= frames.n_vertices):
        ancestor = np.where(ancestor >= frames.n_vertices, frames.split_from[ancestor], ancestor)
    assert np.array_equal(parent[split], ancestor)
    # a split copy sits, in the reference configuration, where its parent vertex does
    assert np.array_equal(frame.points[split], frame.points[parent[split]])
    assert np.array_equal(frame.points[:frames.n_vertices], np.column_stack(
        [frames.model.reference_nodes, np.zeros(frames.n_vertices)]))


def test_cracks_open_under_the_warp(frames):
    """Two copies of a split vertex: the same reference point, different displaced points."""
    frame = meshio.read(frames.run_dir / "frames" / "frame_0002.vtu")
    parent = frame.point_data["parent"]
    split = np.arange(frames.n_vertices, len(parent))
    warped = frame.points + frame.point_data["displacement"]
    gap = np.linalg.norm(warped[split] - warped[parent[split]], axis=1)
    assert np.all(np.linalg.norm(frame.points[split] - frame.points[parent[split]], axis=1) == 0.0)
    assert gap.max() > 1e-6, f"no split node has moved away from its parent vertex (largest gap {gap.max():.3g} m)"


def _collection(path: Path) -> list[tuple[float, str]]:
    root = ElementTree.parse(path).getroot()
    return [(float(entry.get("timestep")), entry.get("file")) for entry in root.iter("DataSet")]


def test_run_pvd_lists_one_multiblock_per_frame_with_its_time(frames):
    import pyvista as pv

    listed = _collection(frames.run_dir / "run.pvd")
    times = [snap.time for snap in frames.snaps]
    assert [file for _, file in listed] == [f"frames/frame_{index:04d}.vtm" for index in range(3)]
    assert [time for time, _ in listed] == pytest.approx(times, rel=1e-9, abs=0.0)    # written to 9 digits
    # the per-piece collections stay as they were
    assert [file for _, file in _collection(frames.run_dir / "series.pvd")] == [
        f"frames/frame_{index:04d}.vtu" for index in range(3)]
    for index, snap in enumerate(frames.snaps):
        blocks = pv.read(frames.run_dir / "frames" / f"frame_{index:04d}.vtm")
        assert isinstance(blocks, pv.MultiBlock)
        assert blocks.keys() == ["body", "indenter", "cracks"]
        assert blocks.field_data["TimeValue"][0] == snap.time
        body, indenter, cracks = blocks["body"], blocks["indenter"], blocks["cracks"]
        assert body.n_cells == snap.triangles.shape[0] and body.n_points == snap.x.shape[0]
        assert cracks.n_cells == snap.cracks["nodes"].shape[0]
        for piece in (body, indenter, cracks):
            assert piece.field_data["TimeValue"][0] == snap.time
            assert piece.field_data["points_at_reference"][0] == 1
        # the indenter: its polygon at zero travel, displaced to the frame's travel
        polygon = frames.model.indenter.polygon(snap.indenter_travel)
        _positions_equal(indenter.points[:, :2] + indenter.point_data["displacement"][:, :2], polygon)
    assert frames.snaps[-1].cracks["nodes"].shape[0] > 0


def test_the_warp_ParaView_applies_gives_the_deformed_body(frames):
    """VTK's own Warp By Vector (what ParaView runs) of the body block, scale 1."""
    import pyvista as pv

    body = pv.read(frames.run_dir / "frames" / "frame_0002.vtm")["body"]
    warped = body.warp_by_vector("displacement", factor=1.0)
    _positions_equal(np.asarray(warped.points)[:, :2], frames.snaps[-1].x)


def test_reading_a_frame_gives_the_deformed_mesh_and_keeps_the_reference(frames):
    """fragdem.render.read_frame_mesh, through which render and Run.frame read frames."""
    from fragdem.render import read_frame_mesh

    mesh = read_frame_mesh(frames.run_dir / "frames" / "frame_0002.vtu")
    _positions_equal(np.asarray(mesh.points)[:, :2], frames.snaps[-1].x)
    assert np.array_equal(mesh.point_data["reference_position"][:, :2], frames.snaps[-1].reference_x)
    assert mesh.field_data["points_at_reference"][0] == 0        # the points in memory are current
