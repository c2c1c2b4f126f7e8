"""Mesh quality summary (printed by `fragdem info` and at the start of a run)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .core import Mesh
from .geometry import element_altitudes, element_angles, unique_edges


@dataclass(frozen=True)
class MeshQuality:
    """Scalar quality figures of a mesh.

    min_angle_deg, max_angle_deg: extreme interior angles over all elements, degrees.
    min_altitude: smallest element altitude in m (sets the explicit time step, eq 27).
    max_edge: longest edge in m.
    n_nodes, n_elements: counts.
    mean_edge: mean length of the distinct edges in m (each shared edge counted once).
    """

    min_angle_deg: float
    max_angle_deg: float
    min_altitude: float
    max_edge: float
    n_nodes: int
    n_elements: int
    # Last, so positional construction in the order of docs/contracts.md keeps working.
    mean_edge: float


def mesh_quality(mesh: Mesh) -> MeshQuality:
    """Quality figures of ``mesh``; see ``MeshQuality``."""
    angles = np.degrees(element_angles(mesh.nodes, mesh.triangles))
    edges, _ = unique_edges(mesh.triangles)
    edge_lengths = np.linalg.norm(mesh.nodes[edges[:, 1]] - mesh.nodes[edges[:, 0]], axis=1)
    return MeshQuality(
        min_angle_deg=float(angles.min()),
        max_angle_deg=float(angles.max()),
        min_altitude=float(element_altitudes(mesh.nodes, mesh.triangles).min()),
        max_edge=float(edge_lengths.max()),
        n_nodes=mesh.n_nodes,
        n_elements=mesh.n_elements,
        mean_edge=float(edge_lengths.mean()),
    )
