"""Checks a candidate mesh; returns messages instead of raising, so all problems are reported."""

from __future__ import annotations

import numpy as np

from .errors import describe_ids
from .geometry import _directed_edges, _longest_edge, _undirected_keys, element_areas

# An element whose doubled area is below this fraction of its longest edge squared has an
# aspect ratio at round-off level: its stiffness would be singular, so it counts as degenerate.
_DEGENERATE_RATIO = 1e-12


def check_arrays(nodes: np.ndarray, triangles: np.ndarray) -> list[str]:
    """Shape problems that make every further check meaningless (arrays already converted)."""
    errors = []
    if nodes.ndim != 2 or nodes.shape[1] != 2:
        errors.append(f"nodes must have shape (n, 2), got {nodes.shape}")
    elif nodes.shape[0] < 3:
        errors.append(f"a mesh needs at least 3 nodes, got {nodes.shape[0]}")
    if triangles.ndim != 2 or triangles.shape[1] != 3:
        errors.append(f"triangles must have shape (m, 3), got {triangles.shape}")
    elif triangles.shape[0] == 0:
        errors.append("a mesh needs at least one triangle, got none")
    return errors


def check_topology_and_geometry(nodes: np.ndarray, triangles: np.ndarray) -> list[str]:
    """Problems with well-shaped arrays: nodes (n, 2) float64, triangles (m, 3) int64."""
    n = nodes.shape[0]
    errors = []

    # Whole-array tests first: the per-row search (slow on big meshes) only runs on failure.
    finite = bool(np.isfinite(nodes).all())
    if not finite:
        bad_nodes = np.flatnonzero(~np.isfinite(nodes).all(axis=1))
        errors.append(f"non-finite coordinates at nodes {describe_ids(bad_nodes)}")

    if triangles.min() < 0 or triangles.max() >= n:
        out_of_range = np.flatnonzero(((triangles < 0) | (triangles >= n)).any(axis=1))
        errors.append(
            f"node ids outside [0, {n - 1}] in elements {describe_ids(out_of_range)}"
        )
        return errors  # indexing with bad ids would fail; nothing more can be checked

    unused = np.flatnonzero(np.bincount(triangles.ravel(), minlength=n) == 0)
    if unused.size:
        errors.append(f"nodes used by no element: {describe_ids(unused)}")

    errors += _check_duplicates(triangles)
    errors += _check_manifold_edges(triangles, n)
    if finite:
        errors += _check_areas(nodes, triangles)
    return errors


def _check_areas(nodes: np.ndarray, triangles: np.ndarray) -> list[str]:
    areas = element_areas(nodes, triangles)
    longest = _longest_edge(nodes, triangles)
    repeated = (
        (triangles[:, 0] == triangles[:, 1])
        | (triangles[:, 1] == triangles[:, 2])
        | (triangles[:, 2] == triangles[:, 0])
    )
    degenerate = repeated | (2.0 * np.abs(areas) <= _DEGENERATE_RATIO * longest**2)
    clockwise = ~degenerate & (areas < 0.0)
    errors = []
    if degenerate.any():
        errors.append(
            f"degenerate (zero-area) elements {describe_ids(np.flatnonzero(degenerate))}"
        )
    if clockwise.any():
        errors.append(
            "clockwise (inverted) elements "
            f"{describe_ids(np.flatnonzero(clockwise))}; list vertices counter-clockwise"
        )
    return errors


def _check_duplicates(triangles: np.ndarray) -> list[str]:
    """Elements on the same three nodes as an earlier element (in any vertex order)."""
    canonical = np.sort(triangles, axis=1)
    # lexsort is stable, so within a run of equal rows the earliest element comes first.
    order = np.lexsort(canonical.T[::-1])
    ordered = canonical[order]
    same_as_previous = (ordered[1:] == ordered[:-1]).all(axis=1)
    duplicates = np.sort(order[1:][same_as_previous])
    if duplicates.size:
        return [f"duplicate elements (same nodes as an earlier element) {describe_ids(duplicates)}"]
    return []


def _check_manifold_edges(triangles: np.ndarray, n_nodes: int) -> list[str]:
    """Edges shared by more than two elements: no crack or contact surface can be defined there."""
    directed = _directed_edges(triangles)
    keys = _undirected_keys(directed, n_nodes)
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    bad_elements = np.unique(np.flatnonzero(counts[inverse] > 2) // 3)
    if bad_elements.size:
        return [
            f"edges shared by more than two elements, in elements {describe_ids(bad_elements)}"
        ]
    return []


def check_groups(groups: dict[str, np.ndarray], n_nodes: int) -> list[str]:
    """Group arrays already converted to 1-D int64."""
    errors = []
    for name, ids in groups.items():
        bad = ids[(ids < 0) | (ids >= n_nodes)]
        if bad.size:
            errors.append(
                f"group {name!r} has node ids outside [0, {n_nodes - 1}]: {describe_ids(bad)}"
            )
    return errors
