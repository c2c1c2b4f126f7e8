"""The Brazilian disc's jaws: the loaded arcs, their supports and their cushions.

A disc (geometry.kind = "disc") is loaded along its vertical diameter by two jaws on arcs of
its boundary, 2 alpha with alpha = asin(indenter.width / D) (``jaw_half_angle``). A jaw is
either bonded (the upper arc's nodes DRIVEN, the lower arc FIXED or on rollers,
``disc_dof_kinds``) or cushioned (``disc_cushion``: compression-only radial springs whose
stiffness tapers as 1 - (s/a)^2 along the chord; fragdem.kernels.cushion has the force law).
numpy only, as the rest of the model build.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fragdem.kernels.enumerations import CU_NX, CU_NY, CU_OFFSET, CU_STIFFNESS, CU_UPPER, FIXED, FREE, N_CUSHION
from fragdem.mesh import Mesh, unique_edges

GROUP_TOLERANCE = 1e-9
"""Relative tolerance (of the disc's width) on the arc ends when picking the loaded nodes."""


def jaw_half_angle(diameter: float, width: float) -> float:
    """Half-angle [rad] of the arc of a disc of ``diameter`` whose chord is ``width`` (m)."""
    return math.asin(width / diameter)


def disc_jaw_nodes(nodes: np.ndarray, boundary: np.ndarray, width: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes of the two loaded arcs of a disc: boundary nodes with |x - x_c| <= width/2, above
    and below the centre (x_c, y_c) of the bounding box. nodes (n, 2) [m]; boundary (k,) ids.
    Returns (top, bottom), sorted int64 ids."""
    xmin, ymin = nodes.min(axis=0)
    xmax, ymax = nodes.max(axis=0)
    centre_x, centre_y = 0.5 * (xmin + xmax), 0.5 * (ymin + ymax)
    x, y = nodes[boundary, 0], nodes[boundary, 1]
    on_arc = np.abs(x - centre_x) <= 0.5 * width + GROUP_TOLERANCE * (xmax - xmin)
    return np.sort(boundary[on_arc & (y > centre_y)]), np.sort(boundary[on_arc & (y < centre_y)])


@dataclass(frozen=True)
class Cushion:
    """The cushions of a disc's jaws: compression-only radial springs joining the nodes of the
    loaded arcs to their jaws (fragdem.kernels.cushion has the force law).

    The cushion's stiffness per unit area, k_c [Pa/m], tapers along the chord coordinate
    s = x - x_c of the arc (|s| <= a, a = indenter.width / 2) as k_c (1 - (s/a)^2): the pressure
    of a uniformly squeezed cushion is parabolic and vanishes at the arc ends, so the rigid
    punch's edge singularity is gone (the Hertz-like load of a soft layer between a flat jaw
    and the disc). Node i gets k_i = k_c w_i, w_i = integral over the arc of (1 - (s/a)^2) N_i(s)
    ds with N_i the piecewise-linear hat of the boundary polygon (in s; exact by Simpson's
    rule), so sum_i w_i = 4a/3. The weights are stored per arc edge and end: when a crack splits
    an arc node, each copy keeps the shares of the arc edges of its own elements, so the springs'
    stiffness (and energy) is partitioned exactly. Shapes: e arc edges.

    Rigid-body modes: both arcs cushioned and no dof held, the springs' inclined normals (up to
    alpha from the vertical) hold the disc in x with about sin^2 alpha of their vertical stiffness,
    so no x-constraint is added (a node on a roller would be a point support, a stress
    concentration of its own). Rotation about the disc's centre is free: radial springs exert no
    torque about it (to first order in the displacements), so nothing excites it but the second-
    order torque of displaced nodes, which mass damping takes out; the explicit time loop needs
    no constraint for a zero-stiffness mode (a static solve does: tests.verification.static_fe).
    """

    stiffness: float             # k_c [Pa/m] at the arc's centre (s = 0)
    half_width: float            # a [m]
    centre: tuple[float, float]  # disc centre (x_c, y_c) [m]; the normals point away from it
    element: np.ndarray          # (e,) int64 element of each arc edge (an outer boundary face)
    corners: np.ndarray          # (e, 2) int64 the edge's corners in that element (local edge k: k, k+1)
    edge_stiffness: np.ndarray   # (e, 2) float64 k_c w of the edge's share at each end [N/m per m]
    upper: np.ndarray            # (e,) bool: on the upper jaw (the indenter)

    def node_arrays(self, triangles: np.ndarray, reference_x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-node kernel data for the current topology: (nodes (c,) int64 ascending,
        data (c, N_CUSHION) float64 with the CU_* columns). ``triangles`` (m, 3) current node ids,
        ``reference_x`` (>= n, 2) reference positions (copied to split nodes) [m]."""
        ends = triangles[self.element[:, None], self.corners]                  # (e, 2)
        nodes = np.unique(ends)
        row = np.searchsorted(nodes, ends)
        data = np.zeros((nodes.size, N_CUSHION))
        data[:, CU_STIFFNESS] = np.bincount(row.ravel(), weights=self.edge_stiffness.ravel(), minlength=nodes.size)
        radial = reference_x[nodes] - np.asarray(self.centre)
        normal = radial / np.linalg.norm(radial, axis=1)[:, None]
        data[:, CU_NX], data[:, CU_NY] = normal[:, 0], normal[:, 1]
        data[:, CU_OFFSET] = reference_x[nodes, 0] * normal[:, 0] + reference_x[nodes, 1] * normal[:, 1]
        upper = np.zeros(nodes.size, dtype=bool)
        upper[row[self.upper].ravel()] = True
        data[:, CU_UPPER] = upper.astype(np.float64)
        return nodes.astype(np.int64), data

    def node_stiffness(self, triangles: np.ndarray, n_nodes: int) -> np.ndarray:
        """(n_nodes,) k_i [N/m per m] of every node (0 off the cushioned arcs)."""
        ends = triangles[self.element[:, None], self.corners]
        return np.bincount(ends.ravel(), weights=self.edge_stiffness.ravel(), minlength=n_nodes)

    def omega_sq(self, triangles: np.ndarray, mass: np.ndarray, corner_mass: np.ndarray | None) -> float:
        """Largest k_i / m_i [1/s^2] of the springs, for the time step: over the mesh's nodes,
        or, with ``corner_mass`` (m,) (fragmenting schemes: a corner may end up alone), over
        element corners with the stiffness of their arc edges and one corner's mass."""
        bound = float(np.max(self.node_stiffness(triangles, mass.size) / mass))
        if corner_mass is not None:
            corner_k = np.zeros(triangles.shape)
            np.add.at(corner_k, (np.repeat(self.element, 2), self.corners.ravel()), self.edge_stiffness.ravel())
            bound = max(bound, float(np.max(corner_k.sum(axis=1) / corner_mass)))
        return bound


def _profile(s: np.ndarray, half_width: float) -> np.ndarray:
    """The cushion's stiffness profile 1 - (s/a)^2, clipped at 0 (arc ends within round-off)."""
    return np.maximum(1.0 - (s / half_width) ** 2, 0.0)


def disc_cushion(nodes: np.ndarray, triangles: np.ndarray, boundary: np.ndarray, width: float, stiffness: float,
                 upper: bool, lower: bool) -> Cushion:
    """The Cushion of a disc's loaded arcs (``disc_jaw_nodes``): the upper arc's if ``upper``,
    the lower's if ``lower``. nodes (n, 2) [m], triangles (m, 3) CCW, boundary (k,) circle node
    ids, width the chord [m], stiffness k_c [Pa/m]."""
    xmin, ymin = nodes.min(axis=0)
    xmax, ymax = nodes.max(axis=0)
    centre = (0.5 * (xmin + xmax), 0.5 * (ymin + ymax))
    top, bottom = disc_jaw_nodes(nodes, boundary, width)
    on_jaw = np.zeros(nodes.shape[0], dtype=np.int8)     # 1 upper arc, 2 lower arc, 0 neither
    if upper:
        on_jaw[top] = 1
    if lower:
        on_jaw[bottom] = 2
    _, element_edges = unique_edges(triangles)
    outer = np.bincount(element_edges.ravel(), minlength=int(element_edges.max()) + 1)[element_edges] == 1
    a, b = triangles, np.roll(triangles, -1, axis=1)     # local edge k runs from corner k to k + 1
    arc = outer & (on_jaw[a] > 0) & (on_jaw[a] == on_jaw[b])
    element, local = np.nonzero(arc)
    corners = np.column_stack([local, (local + 1) % 3]).astype(np.int64)
    s = nodes[triangles[element[:, None], corners], 0] - centre[0]          # (e, 2) chord coordinates
    half = 0.5 * width
    length = np.abs(s[:, 1] - s[:, 0])
    p_a, p_m, p_b = _profile(s[:, 0], half), _profile(s.mean(axis=1), half), _profile(s[:, 1], half)
    weights = np.column_stack([length / 6.0 * (p_a + 2.0 * p_m), length / 6.0 * (2.0 * p_m + p_b)])
    return Cushion(stiffness=float(stiffness), half_width=half, centre=(float(centre[0]), float(centre[1])),
                   element=element.astype(np.int64), corners=corners, edge_stiffness=stiffness * weights,
                   upper=on_jaw[triangles[element, local]] == 1)


def disc_dof_kinds(mesh: Mesh, base: str, width: float | None) -> np.ndarray:
    """Supports of a disc: the lower jaw holds the arc mirroring the indenter's (``width`` its
    chord [m]; None without an indenter, when the deck only allows base = "free"); a cushioned
    lower jaw leaves the arc's dofs free (its springs hold it)."""
    kind = np.full((mesh.nodes.shape[0], 2), FREE, dtype=np.int8)
    if width is not None:
        _, bottom = disc_jaw_nodes(mesh.nodes, mesh.groups["boundary"], width)
        if base == "bonded":
            kind[bottom, :] = FIXED
        elif base == "roller":
            kind[bottom, 1] = FIXED
    return kind
