"""Writes layer-4x1.msh, the mesh of cases/file-mesh.toml: a 4 m x 1 m layer meshed by
fragdem's own unstructured mesher (Shewchuk's Triangle, edges of about 0.2 m), saved as
Gmsh 2.2 (ASCII) with a physical surface "layer" and physical lines "base", "sides" and
"top", in metres. Run from anywhere: python3 cases/meshes/make_layer_mesh.py
"""

from pathlib import Path

import meshio
import numpy as np

from fragdem.mesh import boundary_edges, layer_mesh

LENGTH, THICKNESS, SIZE = 4.0, 1.0, 0.2
OUT = Path(__file__).with_name("layer-4x1.msh")
PHYSICAL = {"layer": (1, 2), "base": (2, 1), "sides": (3, 1), "top": (4, 1)}
"""name -> (physical tag, dimension), as Gmsh numbers them."""


def side_of(midpoints: np.ndarray) -> np.ndarray:
    """The physical line of each boundary edge, from its midpoint."""
    tolerance = 1e-9 * LENGTH
    x, y = midpoints[:, 0], midpoints[:, 1]
    tags = np.full(len(midpoints), PHYSICAL["sides"][0])
    tags[y < tolerance] = PHYSICAL["base"][0]
    tags[y > THICKNESS - tolerance] = PHYSICAL["top"][0]
    return tags


def main() -> None:
    mesh = layer_mesh(LENGTH, THICKNESS, SIZE, "unstructured")
    edges = boundary_edges(mesh.triangles)
    line_tags = side_of(mesh.nodes[edges].mean(axis=1))
    points = np.column_stack([mesh.nodes, np.zeros(len(mesh.nodes))])
    surface = np.full(len(mesh.triangles), PHYSICAL["layer"][0])
    meshio.write(OUT, meshio.Mesh(
        points, [("line", edges), ("triangle", mesh.triangles)],
        cell_data={"gmsh:physical": [line_tags, surface], "gmsh:geometrical": [line_tags, surface]},
        field_data={name: np.array(value) for name, value in PHYSICAL.items()}),
        file_format="gmsh22", binary=False)
    print(f"wrote {OUT}: {len(mesh.nodes)} nodes, {len(mesh.triangles)} triangles, {len(edges)} boundary lines")


if __name__ == "__main__":
    main()
