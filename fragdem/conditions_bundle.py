"""The step's Conditions bundle (fragdem.kernels.bundles) from a model's BoundaryConditions
(fragdem.conditions) on the current topology, and the initial velocities the conditions set.

Entries are stored by mesh element and local edge (loads, follower pressures, dashpots) and by
original vertex (prescribed velocities, rotated constraints) and are mapped to the current node
ids here whenever the topology changes, so a node split by a crack keeps the shares of its own
edges and the constraints of its vertex.
"""

from __future__ import annotations

import numpy as np

from fragdem.kernels.bundles import Conditions
from fragdem.kernels.enumerations import PRESCRIBED

def _per_node(nodes: np.ndarray, values: np.ndarray, groups: np.ndarray | None = None, n_groups: int = 1):
    """Sum ``values`` (k, w) over equal (node, group) pairs: (nodes, groups, sums), sorted."""
    groups = np.zeros(nodes.size, np.int64) if groups is None else groups
    key, inverse = np.unique(nodes * n_groups + groups, return_inverse=True)
    sums = np.zeros((key.size, values.shape[1]))
    np.add.at(sums, inverse, values)
    return (key // n_groups).astype(np.int64), (key % n_groups).astype(np.int64), sums


def condition_bundle(conditions, triangles: np.ndarray, node_origin: np.ndarray,
                     dof_kind: np.ndarray) -> Conditions:
    """The step's Conditions bundle of ``conditions`` (a fragdem.conditions.BoundaryConditions,
    or None) on the current topology: ``triangles`` (m, 3) current node ids, ``node_origin``
    (n,) and ``dof_kind`` (n, 2) of the active nodes."""
    n = dof_kind.shape[0]
    if conditions is None:
        empty_int, empty, pairs = np.zeros(0, np.int64), np.zeros(0), np.zeros((0, 2))
        return Conditions(np.zeros(1, np.int64), empty, empty, empty, empty, empty_int, pairs, empty_int,
                          pairs, empty_int, empty_int, empty, empty_int, empty, pairs,
                          empty_int, np.zeros((0, 3)), pairs,
                          empty_int, pairs, np.zeros((0, 2), np.int8), pairs, np.zeros((0, 2), np.int64), pairs,
                          pairs, empty, pairs, empty_int, empty_int, empty, empty_int, pairs, empty_int)
    c = conditions
    h = c.history_ptr.size - 1

    def ends(element, edge, values, values_next=None):
        a = triangles[element, edge]
        b = triangles[element, (edge + 1) % 3]
        return np.concatenate([a, b]), np.concatenate([values, values if values_next is None else values_next])

    load_nodes, load_values = ends(c.load_element, c.load_edge, c.load_force, c.load_force_next)
    load_node, load_history, load_force = _per_node(load_nodes, load_values, np.tile(c.load_history, 2), max(h, 1))
    dashpot_nodes, dashpot_values = ends(c.dashpot_element, c.dashpot_edge, c.dashpot_matrix)
    dashpot_node, _, dashpot_matrix = _per_node(dashpot_nodes, dashpot_values)
    # prescribed dofs: every current node descending from a prescribed vertex (dof kinds are
    # copied when a node is split)
    node, dof = np.nonzero(dof_kind == PRESCRIBED)
    table = c.velocity_vertex * 2 + c.velocity_dof
    row = np.searchsorted(table, node_origin[node] * 2 + dof)
    # rotated constraints: every current node descending from a constrained vertex
    rotated_node = np.flatnonzero(np.isin(node_origin, c.rotated_vertex)).astype(np.int64)
    turn = np.searchsorted(c.rotated_vertex, node_origin[rotated_node])
    r = rotated_node.size
    slot = np.searchsorted(rotated_node, dashpot_node)
    dashpot_rotated = np.where(np.isin(dashpot_node, rotated_node), slot, -1).astype(np.int64)
    return Conditions(
        history_ptr=c.history_ptr, history_time=c.history_time, history_factor=c.history_factor,
        factor_now=np.zeros(h), factor_mid=np.zeros(h),
        load_node=load_node, load_force=load_force, load_history=load_history,
        load_applied=np.zeros((load_node.size, 2)),
        velocity_node=node.astype(np.int64), velocity_dof=dof.astype(np.int64), velocity_value=c.velocity_value[row],
        velocity_history=c.velocity_history[row], velocity_previous=np.zeros(node.size),
        prescribed=np.zeros((n if node.size else 0, 2)),
        dashpot_node=dashpot_node, dashpot_matrix=dashpot_matrix, dashpot_previous=np.zeros((dashpot_node.size, 2)),
        rotated_node=rotated_node, rotated_normal=c.rotated_normal[turn], rotated_held=c.rotated_held[turn],
        rotated_value=c.rotated_value[turn], rotated_history=c.rotated_history[turn],
        rotated_previous=np.zeros((r, 2)), rotated_position=np.zeros((r, 2)), rotated_damping=np.zeros(r),
        rotated_reaction=np.zeros((r, 2)),
        follower_first=triangles[c.follower_element, c.follower_edge],
        follower_second=triangles[c.follower_element, (c.follower_edge + 1) % 3],
        follower_pressure=c.follower_pressure, follower_history=c.follower_history,
        follower_applied=np.zeros((c.follower_element.size, 2)), dashpot_rotated=dashpot_rotated)


def initial_velocities(conditions, v: np.ndarray) -> None:
    """Given ``conditions`` (BoundaryConditions or None), set the prescribed dofs of ``v``
    (n, 2) to their velocity at t = 0 (the histories' times are >= 0, so their factor at 0 is
    their first), and the held components of the rotated nodes (along n, then t) likewise."""
    if conditions is None:
        return
    c = conditions
    first = c.history_factor[c.history_ptr[:-1]]
    if c.has_velocities:
        v[c.velocity_vertex, c.velocity_dof] = c.velocity_value * first[c.velocity_history]
    if c.has_rotated:
        n = c.rotated_normal
        for slot, e in enumerate((n, np.column_stack([-n[:, 1], n[:, 0]]))):
            held = c.rotated_held[:, slot] == 1
            i = c.rotated_vertex[held]
            target = c.rotated_value[held, slot] * first[c.rotated_history[held, slot]]
            v[i] += (target - np.einsum("ij,ij->i", v[i], e[held]))[:, None] * e[held]
