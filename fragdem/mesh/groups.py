"""Named node groups: the four sides of a layer, used by the boundary conditions."""

from __future__ import annotations

import numpy as np

#: Group names every ``Mesh`` has (possibly empty): the sides of the bounding box.
STANDARD_GROUPS: tuple[str, ...] = ("base", "left", "right", "top")

#: Nodes within this fraction of the bounding-box diagonal of a side belong to it. Relative, so it
#: works at any length scale; tiny, so interior nodes are never caught.
BOX_TOLERANCE = 1e-9


def bounding_box_groups(
    nodes: np.ndarray, tolerance: float = BOX_TOLERANCE
) -> dict[str, np.ndarray]:
    """Side groups from the bounding box of ``nodes``.

    nodes: (n, 2) float64 coordinates in m. Returns {"base", "left", "right", "top"} ->
    sorted (k,) int64 node ids with y = ymin, x = xmin, x = xmax, y = ymax respectively, within
    ``tolerance`` times the bounding-box diagonal. Corners belong to both groups they touch.
    """
    lo = nodes.min(axis=0)
    hi = nodes.max(axis=0)
    tol = tolerance * float(np.hypot(*(hi - lo)))
    x, y = nodes[:, 0], nodes[:, 1]
    masks = {
        "base": y <= lo[1] + tol,
        "left": x <= lo[0] + tol,
        "right": x >= hi[0] - tol,
        "top": y >= hi[1] - tol,
    }
    return {name: np.flatnonzero(mask).astype(np.int64) for name, mask in masks.items()}


def split_sides(nodes: np.ndarray, side_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split a "sides" group into (left, right) by the nearer vertical side of the bounding box.

    nodes: (n, 2) float64 in m; side_ids: (k,) int64. Returns two sorted int64 id arrays.
    """
    x = nodes[side_ids, 0]
    xmin, xmax = nodes[:, 0].min(), nodes[:, 0].max()
    nearer_left = (x - xmin) <= (xmax - x)
    return np.sort(side_ids[nearer_left]), np.sort(side_ids[~nearer_left])
