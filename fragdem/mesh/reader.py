"""Import of triangle meshes from files (anything meshio reads: Gmsh .msh 2.2/4.1, .vtu, ...)."""

from __future__ import annotations

import contextlib
import io
import warnings
from collections import defaultdict
from os import PathLike
from pathlib import Path
from typing import NamedTuple

import meshio
import numpy as np

from .core import Mesh
from .errors import MeshError, describe_ids
from .geometry import element_areas
from .groups import BOX_TOLERANCE, STANDARD_GROUPS, bounding_box_groups, split_sides

# Lower-dimensional cells that may carry named groups, with their topological dimension (Gmsh
# physical tags are only unique within one dimension).
_GROUP_CELL_DIMS = {"vertex": 0, "line": 1, "line3": 1}


class MeshFile(NamedTuple):
    """A mesh read from a file and where each of its node groups came from."""

    mesh: Mesh
    group_sources: dict[str, str]
    """group name -> "file" (a named group of the file), "file sides" (split from the file's
    "sides" group) or "bounding box" (a standard side the file does not define)."""


def read_mesh(path: str | PathLike) -> Mesh:
    """Read a 2-D linear triangle mesh from ``path`` (``read_mesh_file(path).mesh``).

    * Only "triangle" cells become elements; line and vertex cells only supply node groups, other
      cell types are ignored. A file without triangle cells is rejected.
    * z is dropped (the mesh must lie in a plane z = const); nodes used by no triangle are
      removed and the rest renumbered in their file order; clockwise triangles are reordered
      counter-clockwise.
    * Groups: line/vertex cells in named groups (Gmsh physical groups, meshio cell sets) give
      node groups under their names. "base", "left", "right", "top" and "sides" are matched
      case-insensitively; "sides" is split into left and right by the nearer vertical side of
      the bounding box. Any side group the file does not define is taken from the bounding box
      (nodes within 1e-9 of its diagonal from that side).

    Every problem (missing or unreadable file, no triangles, invalid elements) raises
    ``MeshError``. Element ids in its messages count the file's triangle cells from 0, in order.
    """
    return read_mesh_file(path).mesh


def read_mesh_file(path: str | PathLike) -> MeshFile:
    """``read_mesh``, with the source of each node group (``MeshFile.group_sources``)."""
    path = Path(path)
    if not path.exists():
        raise MeshError(f"mesh file not found: {path}")
    if not path.is_file():
        raise MeshError(f"mesh path is not a file: {path}")
    data = _meshio_read(path)

    try:
        return _to_mesh(data)
    except MeshError as exc:
        raise MeshError([f"{path}: {message}" for message in exc.errors]) from None


# meshio 5.3 fails on Gmsh 4.1 files in which some element blocks have no physical group.
_GMSH41_UNTAGGED_HINT = (
    " (meshio cannot read Gmsh 4.1 files where only some elements belong to physical groups:"
    " put every curve and surface in a physical group, or save without Mesh.SaveAll)"
)


def _meshio_read(path: Path) -> meshio.Mesh:
    """meshio.read, with its failures turned into MeshError and its console output captured.

    When no reader accepts a file, meshio prints the reasons and calls sys.exit(1); other
    failures surface as assorted exceptions (ReadError, ValueError, IndexError, ...).
    """
    captured = io.StringIO()
    try:
        with contextlib.redirect_stdout(captured), contextlib.redirect_stderr(captured):
            data = meshio.read(path)
    except (Exception, SystemExit) as exc:
        printed = " ".join(captured.getvalue().replace("Error:", "").split())
        reason = (printed if isinstance(exc, SystemExit) else "") or str(exc) or type(exc).__name__
        if "gmsh:physical" in reason:
            reason += _GMSH41_UNTAGGED_HINT
        raise MeshError(f"cannot read mesh file {path}: {reason}") from None
    printed = " ".join(captured.getvalue().split())
    if printed:  # meshio's own warnings, e.g. Gmsh tags it cannot use: pass them on
        warnings.warn(f"meshio, reading {path}: {printed}", stacklevel=3)
    return data


def _to_mesh(data: meshio.Mesh) -> MeshFile:
    blocks = [block.data for block in data.cells if block.type == "triangle"]
    if not blocks:
        found = ", ".join(sorted({block.type for block in data.cells})) or "none"
        raise MeshError(
            f"no triangle cells (cell types found: {found}); fragdem needs linear 3-node triangles"
        )
    triangles = np.concatenate(blocks).astype(np.int64)
    points = np.asarray(data.points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] not in (2, 3) or points.shape[0] == 0:
        raise MeshError(f"points must have 2 or 3 coordinates, got array of shape {points.shape}")
    bad = np.flatnonzero(((triangles < 0) | (triangles >= points.shape[0])).any(axis=1))
    if bad.size:
        raise MeshError(f"elements {describe_ids(bad)} refer to node ids not in the file")
    _check_planar(points[np.unique(triangles)])

    # Keep only nodes used by triangles (Gmsh files also hold geometry points, line mid-nodes).
    used = np.unique(triangles)
    new_id = np.full(points.shape[0], -1, dtype=np.int64)
    new_id[used] = np.arange(used.size)
    nodes = np.ascontiguousarray(points[used, :2])
    triangles = new_id[triangles]

    clockwise = element_areas(nodes, triangles) < 0.0
    triangles[clockwise] = triangles[clockwise][:, [0, 2, 1]]

    groups, sources = {}, {}
    for name, old_ids in _named_node_groups(data).items():
        ids = new_id[old_ids]
        ids = ids[ids >= 0]  # group nodes that no triangle uses are gone
        key = name.lower() if name.lower() in (*STANDARD_GROUPS, "sides") else name
        groups[key] = np.union1d(groups.get(key, np.empty(0, np.int64)), ids)
        sources[key] = "file"
    if "sides" in groups:
        left, right = split_sides(nodes, groups["sides"])
        for key, ids in (("left", left), ("right", right)):
            groups[key] = np.union1d(groups.get(key, np.empty(0, np.int64)), ids)
            sources.setdefault(key, "file sides")
    from_box = bounding_box_groups(nodes)
    for name in STANDARD_GROUPS:
        if name not in groups:
            groups[name] = from_box[name]
            sources[name] = "bounding box"
    return MeshFile(Mesh(nodes, triangles, groups), sources)


def _check_planar(points: np.ndarray) -> None:
    """Reject a mesh that is not in a plane z = const: dropping z would distort it."""
    if points.shape[1] < 3:
        return
    extent = np.ptp(points, axis=0)
    if extent[2] > BOX_TOLERANCE * max(float(np.hypot(extent[0], extent[1])), 1e-300):
        raise MeshError(
            f"the mesh is not plane: z spans {extent[2]:g} (fragdem is 2-D and uses x, y only)"
        )


def _named_node_groups(data: meshio.Mesh) -> dict[str, np.ndarray]:
    """Node ids (file numbering) of the line/vertex cells in each named group of ``data``."""
    parts: dict[str, list[np.ndarray]] = defaultdict(list)
    n_blocks = len(data.cells)

    # meshio cell sets: per block, the indices of the member cells (Gmsh 4.1 and other formats).
    for name, per_block in (data.cell_sets or {}).items():
        if name.startswith("gmsh:") or per_block is None or len(per_block) != n_blocks:
            continue
        for block, members in zip(data.cells, per_block):
            if block.type in _GROUP_CELL_DIMS and members is not None and len(members):
                parts[name].append(block.data[np.asarray(members, dtype=np.int64)].ravel())

    # Gmsh physical tags per cell + names (tag, dim) in field_data: what the 2.2 reader gives.
    # meshio's 4.1 reader omits blocks without a tag from this list, so it is only trusted when
    # aligned with the blocks; its cell sets (above) cover that case.
    tags = data.cell_data.get("gmsh:physical")
    if tags is not None and len(tags) == n_blocks:
        for name, value in (data.field_data or {}).items():
            value = np.asarray(value).ravel()
            if value.size < 2:
                continue
            tag, dim = int(value[0]), int(value[1])
            for block, block_tags in zip(data.cells, tags):
                block_tags = np.asarray(block_tags).ravel()
                if _GROUP_CELL_DIMS.get(block.type) != dim or len(block_tags) != len(block.data):
                    continue
                selected = block_tags == tag
                if selected.any():
                    parts[name].append(block.data[selected].ravel())

    return {
        name: np.unique(np.concatenate(arrays)).astype(np.int64) for name, arrays in parts.items()
    }
