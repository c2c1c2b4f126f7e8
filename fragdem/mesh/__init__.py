"""Meshes of the intact body: the ``Mesh`` type, layer, disc and plate generators, file import, quality.

Public API (docs/contracts.md, "Mesh")::

    Mesh(nodes, triangles, groups)        # immutable, validated; raises MeshError
    layer_mesh(length, thickness, size, pattern, min_angle_deg=30.0) -> Mesh
    disc_mesh(diameter, size, min_angle_deg=30.0, arc_half_angle=0.0) -> Mesh
    plate_mesh(width, height, size, centre, radius, hole_size=None, growth=0.25, min_angle_deg=30.0) -> Mesh
    read_mesh(path) -> Mesh
    read_mesh_file(path) -> MeshFile(mesh, group_sources)   # where each node group came from
    mesh_quality(mesh) -> MeshQuality

plus array helpers shared with the model build and the fracture code: ``element_areas``,
``element_altitudes``, ``element_angles``, ``element_edge_lengths``, ``boundary_edges``,
``unique_edges``, ``node_element_incidence``.
"""

from .core import Mesh
from .errors import MeshError
from .generators import PATTERNS, disc_mesh, layer_mesh
from .geometry import (
    boundary_edges,
    element_altitudes,
    element_angles,
    element_areas,
    element_edge_lengths,
    node_element_incidence,
    unique_edges,
)
from .groups import STANDARD_GROUPS
from .plate import plate_mesh
from .quality import MeshQuality, mesh_quality
from .reader import MeshFile, read_mesh, read_mesh_file

__all__ = [
    "PATTERNS",
    "STANDARD_GROUPS",
    "Mesh",
    "MeshError",
    "MeshFile",
    "MeshQuality",
    "boundary_edges",
    "disc_mesh",
    "element_altitudes",
    "element_angles",
    "element_areas",
    "element_edge_lengths",
    "node_element_incidence",
    "layer_mesh",
    "mesh_quality",
    "plate_mesh",
    "read_mesh",
    "read_mesh_file",
    "unique_edges",
]
