"""The immutable ``Mesh`` type: reference configuration of the intact body."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from .errors import MeshError
from .groups import STANDARD_GROUPS, bounding_box_groups
from .validation import check_arrays, check_groups, check_topology_and_geometry


def _frozen(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Mesh:
    """A conforming linear triangle mesh (scikit-fem style: plain arrays, validated once).

    Attributes
    ----------
    nodes : (n, 2) float64, C-contiguous, read-only
        Node coordinates in m.
    triangles : (m, 3) int64, read-only
        Node ids of each element, counter-clockwise (positive area).
    groups : read-only mapping str -> (k,) int64, sorted unique node ids
        Always holds "base" (y = ymin), "left" (x = xmin), "right" (x = xmax) and "top"
        (y = ymax), possibly empty; corners belong to both groups they touch. Other names
        (e.g. physical groups of an imported file) may be present too.

    ``groups=None`` derives the four side groups from the bounding box; a given mapping is used
    as is, with any missing side group set to an empty array.

    Construction copies the inputs, fixes the dtypes, makes the arrays read-only and validates:
    finite coordinates, node ids in range, no degenerate, clockwise or duplicate elements, no edge
    shared by more than two elements, no unused nodes. Any failure raises ``MeshError`` listing
    every problem with the offending element or node ids. Clockwise elements are rejected, not
    fixed: silently reordering would hide a bug in the caller (``read_mesh`` does orient files).

    Instances compare and hash by identity (arrays have no useful ``==``).
    """

    nodes: np.ndarray
    triangles: np.ndarray
    groups: Mapping[str, np.ndarray] | None = None

    def __post_init__(self) -> None:
        try:
            nodes = np.array(self.nodes, dtype=np.float64, order="C", copy=True)
            triangles = np.asarray(self.triangles)
        except (TypeError, ValueError) as exc:
            raise MeshError(f"nodes and triangles must be numeric arrays: {exc}") from None
        if triangles.size and not np.issubdtype(triangles.dtype, np.integer):
            raise MeshError(f"triangles must hold integer node ids, got dtype {triangles.dtype}")
        triangles = np.array(triangles, dtype=np.int64, order="C", copy=True)

        errors = check_arrays(nodes, triangles)
        if errors:
            raise MeshError(errors)
        errors = check_topology_and_geometry(nodes, triangles)

        if self.groups is None:
            groups = bounding_box_groups(nodes) if np.isfinite(nodes).all() else {}
        else:
            groups = {}
            for name, ids in self.groups.items():
                ids = np.asarray(ids)
                if ids.size and not np.issubdtype(ids.dtype, np.integer):
                    errors.append(f"group {name!r} must hold integer node ids, got {ids.dtype}")
                    continue
                groups[str(name)] = np.unique(ids.astype(np.int64).ravel())
        # Standard sides first, in a fixed order, so printing and iteration are predictable.
        groups = {
            **{name: groups.get(name, np.empty(0, np.int64)) for name in STANDARD_GROUPS},
            **{name: ids for name, ids in groups.items() if name not in STANDARD_GROUPS},
        }
        errors += check_groups(groups, nodes.shape[0])
        if errors:
            raise MeshError(errors)

        object.__setattr__(self, "nodes", _frozen(nodes))
        object.__setattr__(self, "triangles", _frozen(triangles))
        object.__setattr__(
            self, "groups", MappingProxyType({k: _frozen(v) for k, v in groups.items()})
        )

    # A mappingproxy cannot be pickled; rebuild from plain arrays (multiprocessing, checkpoints).
    def __reduce__(self):
        return (Mesh, (np.array(self.nodes), np.array(self.triangles), dict(self.groups)))

    @property
    def n_nodes(self) -> int:
        return int(self.nodes.shape[0])

    @property
    def n_elements(self) -> int:
        return int(self.triangles.shape[0])

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) in m."""
        lo, hi = self.nodes.min(axis=0), self.nodes.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def __repr__(self) -> str:
        sizes = ", ".join(f"{k}={v.size}" for k, v in self.groups.items())
        return f"Mesh(n_nodes={self.n_nodes}, n_elements={self.n_elements}, groups: {sizes})"
