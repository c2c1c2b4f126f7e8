"""A cell grid of the boundary rows, so that crack insertion finds the rows and faces near a
change without scanning the model.

Built with every full build of the candidate lists, at the positions of that build: the
Verlet rule rebuilds before any node has moved more than skin / 2 from them (every node is
watched), so a row's cell says where its node is to within skin / 2. A row that joins the
boundary later is put in the cell of where its node is when it joins (it is watched from
there). Cells are squares of side ``h`` over the rows' bounding box at the build; a position
outside the box counts in the nearest border cell, on both sides of a query, so a query
never misses a row (clamping keeps the order of positions).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from fragdem.kernels.options import JIT_FLAGS

MAX_CELLS_PER_ROW = 4
"""The grid has at most this many cells per row at its build (h grows on a sparse box)."""


@njit(**JIT_FLAGS)
def _cell(px, py, origin_x, origin_y, h, nx, ny):
    i = int(np.floor((px - origin_x) / h))
    j = int(np.floor((py - origin_y) / h))
    return min(max(i, 0), nx - 1), min(max(j, 0), ny - 1)


@njit(**JIT_FLAGS)
def _insert(x, nodes, rows, origin_x, origin_y, h, nx, ny, head, next_row):
    for k in range(rows.shape[0]):
        i, j = _cell(x[nodes[k], 0], x[nodes[k], 1], origin_x, origin_y, h, nx, ny)
        c = j * nx + i
        next_row[rows[k]] = head[c]
        head[c] = rows[k]


@njit(**JIT_FLAGS)
def _query(centers, reach, origin_x, origin_y, h, nx, ny, head, next_row, seen):
    """The rows in the cells within ``reach`` of any of ``centers`` (each once; ``seen`` (rows,)
    bool scratch, all False, left so)."""
    out = np.empty(16, np.int64)
    n = 0
    for k in range(centers.shape[0]):
        i0, j0 = _cell(centers[k, 0] - reach, centers[k, 1] - reach, origin_x, origin_y, h, nx, ny)
        i1, j1 = _cell(centers[k, 0] + reach, centers[k, 1] + reach, origin_x, origin_y, h, nx, ny)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                r = head[j * nx + i]
                while r >= 0:
                    if not seen[r]:
                        seen[r] = True
                        if n == out.shape[0]:
                            grown = np.empty(2 * n, np.int64)
                            grown[:n] = out
                            out = grown
                        out[n] = r
                        n += 1
                    r = next_row[r]
    for q in range(n):
        seen[out[q]] = False
    return np.sort(out[:n])


@njit(**JIT_FLAGS)
def longest_edge(x, triangles):
    """The longest edge [m] of the elements ``triangles`` (m, 3) at positions x."""
    longest = 0.0
    for e in range(triangles.shape[0]):
        for k in range(3):
            a = triangles[e, k]
            b = triangles[e, (k + 1) % 3]
            dx = x[b, 0] - x[a, 0]
            dy = x[b, 1] - x[a, 1]
            longest = max(longest, dx * dx + dy * dy)
    return np.sqrt(longest)


class RowGrid:
    """Rows by cell (module docstring): ``build`` over every row, ``add`` for rows that join,
    ``near(centers, reach)`` the rows whose node may lie within ``reach`` of a center (a
    superset: every row in a cell the reach, plus the ``slack`` of the positions, touches)."""

    def __init__(self, capacity: int, slack: float):
        self.slack = float(slack)
        self.next_row = np.full(capacity, -1, np.int64)
        self.seen = np.zeros(capacity, bool)
        self.head = np.full(1, -1, np.int64)
        self.geometry = (0.0, 0.0, 1.0, 1, 1)      # origin x, y, h, nx, ny

    def build(self, x, nodes, h: float) -> None:
        """Every row (row k's node ``nodes[k]``) at positions x, in cells of at least h."""
        points = x[nodes]
        if points.shape[0] == 0:
            self.head = np.full(1, -1, np.int64)
            self.geometry = (0.0, 0.0, 1.0, 1, 1)
            return
        low, high = points.min(axis=0), points.max(axis=0)
        h = max(float(h), 1e-12)
        span = np.maximum(high - low, h)
        while (np.floor(span[0] / h) + 1) * (np.floor(span[1] / h) + 1) > MAX_CELLS_PER_ROW * points.shape[0] + 64:
            h *= 1.5
        nx, ny = int(np.floor(span[0] / h)) + 1, int(np.floor(span[1] / h)) + 1
        self.geometry = (float(low[0]), float(low[1]), h, nx, ny)
        self.head = np.full(nx * ny, -1, np.int64)
        self.next_row[: nodes.shape[0]] = -1
        self.add(x, np.arange(nodes.shape[0], dtype=np.int64), nodes)

    def add(self, x, rows, nodes) -> None:
        """Rows ``rows`` with nodes ``nodes``, in the cells of their positions x."""
        _insert(x, np.ascontiguousarray(nodes, dtype=np.int64), np.ascontiguousarray(rows, dtype=np.int64),
                *self.geometry, self.head, self.next_row)

    def near(self, centers, reach: float) -> np.ndarray:
        """Rows (ascending) in the cells within reach + slack of any of ``centers`` (C, 2)."""
        centers = np.ascontiguousarray(centers, dtype=np.float64).reshape(-1, 2)
        if centers.shape[0] == 0:
            return np.zeros(0, np.int64)
        return _query(centers, float(reach) + self.slack, *self.geometry, self.head, self.next_row, self.seen)
