"""Boundary conditions on groups: from the deck's [[boundary.condition]] list and the mesh to
the arrays of the step (fragdem.kernels.conditions).

What holds, and why:
- A group is a mesh group by name, or the outer-boundary nodes inside a box. Its edges are
  the outer boundary edges whose two end nodes are both in the group.
- A traction t (per unit length) on an edge of length L gives t L / 2 to each end node: for
  a linear element this is the consistent load of a uniform traction, so a uniform stress
  field is in equilibrium with it to round-off (the patch test). The traction of the initial
  stress (``initial_traction``) is linear along an edge, t_a = sigma0(x_a) n at its end nodes,
  and gives L/6 (2 t_a + t_b) and L/6 (t_a + 2 t_b): for a stress linear in space these are
  exact, and so are the CST's internal forces of its centroid value and the lumped gravity
  forces, so an in-situ stress in equilibrium with gravity is held to round-off. Normal and tangent are those
  of the reference configuration (dead loads): n = (dy, -dx) / L for an edge a -> b of a
  counter-clockwise element, the tangent (dx, dy) / L counter-clockwise around the body. A
  follower pressure (``follower = true``) is kept per edge and evaluated by the step on the
  current edge instead (fragdem.kernels.conditions.apply_loads).
- Constraints along the normal or the tangent (``normal = "fixed"``, a roller; a velocity
  along them) are rotated constraints per node (fragdem.conditions_normals); the dofs stay
  FREE and the step holds the node's component along its normal or tangent.
- Constraints on x and y: "fixed" holds a dof at zero velocity (FIXED), a velocity
  moves it at value x factor(t_n + dt/2) over step n (PRESCRIBED), starting at value x
  factor(0). A dof takes one constraint: two that differ
  (in kind, value or history) fight and are refused, naming both; the shorthand supports
  (boundary.base, boundary.sides, the jaws of a disc) and a bonded indenter count as
  constraints. Loads and dashpots add up, and add to constraints (a load on a constrained
  dof goes into its reaction).
- Absorbing dashpots (Lysmer & Kuhlemeyer 1969): per unit length rho c_p across the edge and
  rho c_s along it, each end node taking L / 2 of each edge, so C_node = sum L/2 rho (c_p n n^T
  + c_s s s^T); for a plane wave at normal incidence the boundary traction equals that of the
  wave leaving the body. They act on the free dofs of a node; a dashpot on a dof moved by a
  constraint would take work from the drive, so it is refused (at a node with fixed rotated
  constraints they act along its free direction).
- Entries are stored by mesh element and local edge (loads, follower pressures, dashpots) and
  by original vertex (velocities, rotated constraints), and mapped to the current node ids
  whenever the topology changes (``condition_bundle``, fragdem.conditions_bundle), so a node
  split by a crack keeps the shares of its own edges.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field

import numpy as np

from fragdem.conditions_normals import RotatedClaims, describe_nodes, node_normals
from fragdem.kernels.enumerations import DRIVEN, FIXED, FREE, PRESCRIBED
from fragdem.mesh.groups import BOX_TOLERANCE

AXES = {"x": 0, "y": 1}


@dataclass(frozen=True)
class BoundaryConditions:
    """The conditions of a model, on the mesh (element, local edge) and vertex ids. Shapes: H
    histories with P points, K load edges, J prescribed dofs, D dashpot edges."""

    history_ptr: np.ndarray       # (H + 1,) int64
    history_time: np.ndarray      # (P,) [s]
    history_factor: np.ndarray    # (P,)
    load_element: np.ndarray      # (K,) int64 element of each loaded edge
    load_edge: np.ndarray         # (K,) int64 its local edge (corner k to k + 1)
    load_force: np.ndarray        # (K, 2) force on the edge's first end node (corner k) at factor 1 [N/m]
    load_force_next: np.ndarray   # (K, 2) force on its second end node (corner k + 1) at factor 1 [N/m]
    load_history: np.ndarray      # (K,) int64
    velocity_vertex: np.ndarray   # (J,) int64 mesh vertex of each prescribed dof
    velocity_dof: np.ndarray      # (J,) int64 0 = x, 1 = y
    velocity_value: np.ndarray    # (J,) [m/s] at factor 1
    velocity_history: np.ndarray  # (J,) int64
    dashpot_element: np.ndarray   # (D,) int64
    dashpot_edge: np.ndarray      # (D,) int64
    dashpot_matrix: np.ndarray    # (D, 3) C (xx, xy, yy) on each end node [N s/m per m]
    rotated_vertex: np.ndarray    # (R,) int64 sorted mesh vertices with rotated constraints
    rotated_normal: np.ndarray    # (R, 2) their frame's unit normal n (the tangent is (-n_y, n_x))
    rotated_held: np.ndarray      # (R, 2) int8 1 where v . n (column 0), v . t (column 1) is held
    rotated_value: np.ndarray     # (R, 2) its velocity at factor 1 [m/s] (0 for fixed)
    rotated_history: np.ndarray   # (R, 2) int64 its history
    follower_element: np.ndarray  # (F,) int64 element of each edge under a follower pressure
    follower_edge: np.ndarray     # (F,) int64 its local edge
    follower_pressure: np.ndarray  # (F,) pressure at factor 1 [Pa]
    follower_history: np.ndarray  # (F,) int64
    summary: list[str] = field(default_factory=list)   # one line per condition, for ``fragdem validate``

    @property
    def has_loads(self) -> bool:
        return bool(self.load_element.size)

    @property
    def has_velocities(self) -> bool:
        return bool(self.velocity_vertex.size)

    @property
    def has_dashpots(self) -> bool:
        return bool(self.dashpot_element.size)

    @property
    def has_rotated(self) -> bool:
        return bool(self.rotated_vertex.size)

    @property
    def has_followers(self) -> bool:
        return bool(self.follower_element.size)


def shorthand_dof_kinds(mesh, base: str, sides: str) -> np.ndarray:
    """(n, 2) int8 dof kinds of the shorthand supports of a layer or block: boundary.base on
    the group "base", boundary.sides on "left" and "right"."""
    kind = np.full((mesh.nodes.shape[0], 2), FREE, dtype=np.int8)
    sides_nodes = np.concatenate([mesh.groups["left"], mesh.groups["right"]])
    if sides == "roller":
        kind[sides_nodes, 0] = FIXED
    elif sides == "fixed":
        kind[sides_nodes, :] = FIXED
    if base == "bonded":
        kind[mesh.groups["base"], :] = FIXED
    elif base == "roller":
        kind[mesh.groups["base"], 1] = FIXED
    return kind


def outer_edges(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(element, local edge) of every outer boundary edge (an edge of one element only), in
    element order."""
    a = triangles.ravel()
    b = triangles[:, [1, 2, 0]].ravel()
    key = np.minimum(a, b) * (int(triangles.max()) + 1) + np.maximum(a, b)
    _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    single = np.flatnonzero(counts[inverse.ravel()] == 1)
    return (single // 3).astype(np.int64), (single % 3).astype(np.int64)


def _edge_geometry(nodes, triangles, element, edge):
    """End nodes, lengths, outward normals and counter-clockwise tangents of edges."""
    a = triangles[element, edge]
    b = triangles[element, (edge + 1) % 3]
    d = nodes[b] - nodes[a]
    length = np.hypot(d[:, 0], d[:, 1])
    tangent = d / length[:, None]
    normal = np.column_stack([tangent[:, 1], -tangent[:, 0]])
    return a, b, length, normal, tangent


class _Histories:
    """Distinct time histories, each once, as (time, factor) points."""

    def __init__(self):
        self.index: dict[tuple, int] = {}

    def add(self, history) -> int:
        points = ((0.0, 1.0),) if history is None else history.points()
        return self.index.setdefault(points, len(self.index))

    def arrays(self):
        points = list(self.index)
        ptr = np.cumsum([0] + [len(p) for p in points]).astype(np.int64)
        flat = [pair for p in points for pair in p]
        return (ptr, np.array([t for t, _ in flat], dtype=np.float64).reshape(-1),
                np.array([f for _, f in flat], dtype=np.float64).reshape(-1))


def _group_nodes(mesh, group, boundary: np.ndarray) -> np.ndarray | None:
    """Sorted node ids of a Group (None for an unknown name)."""
    if group.name is not None:
        ids = mesh.groups.get(group.name)
        return None if ids is None else np.asarray(ids, dtype=np.int64)
    x0, x1, y0, y1 = group.box
    lo, hi = mesh.nodes.min(axis=0), mesh.nodes.max(axis=0)
    tol = BOX_TOLERANCE * float(np.hypot(*(hi - lo)))
    p = mesh.nodes[boundary]
    inside = (p[:, 0] >= x0 - tol) & (p[:, 0] <= x1 + tol) & (p[:, 1] >= y0 - tol) & (p[:, 1] <= y1 + tol)
    return boundary[inside]


def _shorthand_sources(deck, mesh, dof_kind) -> dict[tuple[int, int], str]:
    """What set each constrained dof before the conditions: the shorthand key or the indenter."""
    sources = {}
    base, sides = deck.boundary.base, deck.boundary.sides
    in_base = np.zeros(mesh.n_nodes, bool)
    in_base[mesh.groups["base"]] = True
    for i, d in zip(*np.nonzero(dof_kind != FREE)):
        if dof_kind[i, d] == DRIVEN:
            text = 'the bonded indenter (indenter.contact = "bonded")'
        elif deck.geometry.kind == "disc":
            text = f'boundary.base = "{base}" (the lower jaw)'
        elif in_base[i] and (base == "bonded" or (base == "roller" and d == 1)):
            text = f'boundary.base = "{base}"'
        else:
            text = f'boundary.sides = "{sides}"'
        sources[(int(i), int(d))] = text
    return sources


def _initial_traction_forces(nodes, a, b, length, normal, stress_at):
    """(first, second) end-node forces (k, 2) of the linear traction sigma0 n along edges a -> b
    (module docstring); ``stress_at`` maps (k, 2) points to (k, 4) stresses (xx, yy, zz, xy)."""

    def traction(points):
        s = stress_at(points)
        return np.column_stack([s[:, 0] * normal[:, 0] + s[:, 3] * normal[:, 1],
                                s[:, 3] * normal[:, 0] + s[:, 1] * normal[:, 1]])

    t_a, t_b = traction(nodes[a]), traction(nodes[b])
    sixth = length[:, None] / 6.0
    return sixth * (2.0 * t_a + t_b), sixth * (t_a + 2.0 * t_b)


def build_conditions(deck, mesh, dof_kind: np.ndarray, density: float, lam: float, mu: float, stress_at=None):
    """(BoundaryConditions or None, errors): the deck's conditions on ``mesh``. ``dof_kind``
    (n, 2) holds the shorthand supports and the indenter's dofs on entry and takes the
    conditions' constraints (FIXED, PRESCRIBED) in place. ``stress_at``: the initial stress
    at (k, 2) points, (k, 4), for ``initial_traction`` (None without an initial stress)."""
    specs = deck.boundary.condition
    if not specs:
        return None, []
    element, edge = outer_edges(mesh.triangles)
    a, b, length, normal, tangent = _edge_geometry(mesh.nodes, mesh.triangles, element, edge)
    boundary = np.unique(np.concatenate([a, b]))
    errors: list[str] = []
    histories = _Histories()
    loads, velocities, dashpots, summary, followers = [], {}, [], [], []
    rotated = RotatedClaims()
    sources = _shorthand_sources(deck, mesh, dof_kind)
    claims: dict[tuple[int, int], tuple[tuple, str]] = {key: (("fixed",), text) for key, text in sources.items()
                                                        if dof_kind[key] == FIXED}
    claims.update({key: (("driven",), text) for key, text in sources.items() if dof_kind[key] == DRIVEN})
    fights: dict[tuple[str, str, str], list[int]] = {}
    c_p, c_s = math.sqrt((lam + 2.0 * mu) / density), math.sqrt(mu / density)
    absorbing = []
    for k, spec in enumerate(specs):
        where = f"boundary.condition[{k}]"
        nodes = _group_nodes(mesh, spec.group, boundary)
        if nodes is None:
            names = list(mesh.groups)
            close = difflib.get_close_matches(spec.group.name, names, n=1)
            errors.append(f'{where}.group = "{spec.group.name}": no such group; the mesh has '
                          + ", ".join(f'"{name}"' for name in names)
                          + (f'; did you mean "{close[0]}"?' if close else "")
                          + ' (or give a box: group = { box = [x0, x1, y0, y1] })')
            continue
        if nodes.size == 0:
            errors.append(f"{where}.group = {spec.group.describe()}: holds no node of the outer boundary; "
                          "check its name or its box")
            continue
        member = np.zeros(mesh.n_nodes, bool)
        member[nodes] = True
        on_group = np.flatnonzero(member[a] & member[b])
        parts = []
        for direction, prescription in spec.directions():
            kind, value = prescription.kind, prescription.value
            parts.append(f"{direction} {kind}" + (f" {value:g}" if kind not in ("fixed", "free") else ""))
            if kind == "free":
                continue
            label = f"{where} (group {spec.group.describe()}, {direction} = {kind})"
            if kind in ("fixed", "velocity") and direction not in AXES:
                claim = ("fixed",) if kind == "fixed" else ("velocity", value, histories.add(prescription.history))
                rotated.add(where, label, direction, nodes, *node_normals(mesh.n_nodes, a[on_group], b[on_group],
                                                                          length[on_group], normal[on_group]),
                            claim, mesh, errors)
                continue
            if kind in ("fixed", "velocity"):
                d = AXES[direction]
                claim = (("fixed",) if kind == "fixed" else
                         ("velocity", value, histories.add(prescription.history)))
                for i in nodes:
                    held = claims.get((int(i), d))
                    if held is not None and held[0] != claim:
                        fights.setdefault((label, held[1], f"{direction} velocity"), []).append(int(i))
                        continue
                    claims[(int(i), d)] = (claim, label)
                    dof_kind[i, d] = FIXED if kind == "fixed" else PRESCRIBED
                    if kind == "velocity":
                        velocities[(int(i), d)] = (value, claim[2])
                continue
            if on_group.size == 0:
                errors.append(f"{where}: group {spec.group.describe()} has no boundary edge (an outer edge with "
                              f"both end nodes in the group) for a {kind} to act on")
                continue
            if prescription.follower:
                followers.append((on_group, value, histories.add(prescription.history)))
                parts[-1] += " (follower)"
                continue
            if direction in AXES:
                traction = np.zeros((on_group.size, 2))
                traction[:, AXES[direction]] = value
            elif direction == "normal":
                traction = (-value if kind == "pressure" else value) * normal[on_group]
            else:
                traction = value * tangent[on_group]
            share = 0.5 * length[on_group, None] * traction
            loads.append((on_group, share, share, histories.add(prescription.history)))
        if spec.initial_traction is not None:
            parts.append("the initial stress's traction")
            if stress_at is None:
                errors.append(f"{where}.initial_traction: the model has no initial stress ([initial.stress])")
            elif on_group.size == 0:
                errors.append(f"{where}: group {spec.group.describe()} has no boundary edge (an outer edge with "
                              "both end nodes in the group) for the initial traction to act on")
            else:
                first, second = _initial_traction_forces(mesh.nodes, a[on_group], b[on_group], length[on_group],
                                                         normal[on_group], stress_at)
                loads.append((on_group, first, second, histories.add(spec.initial_traction_history())))
        if spec.absorbing:
            parts.append(f"absorbing (rho c_p = {density * c_p:.4g}, rho c_s = {density * c_s:.4g} Pa s/m)")
            if on_group.size == 0:
                errors.append(f"{where}: group {spec.group.describe()} has no boundary edge (an outer edge with "
                              "both end nodes in the group) for dashpots to act on")
            else:
                n, s = normal[on_group], tangent[on_group]
                half = 0.5 * density * length[on_group]
                matrix = half[:, None] * (c_p * np.column_stack([n[:, 0] ** 2, n[:, 0] * n[:, 1], n[:, 1] ** 2])
                                          + c_s * np.column_stack([s[:, 0] ** 2, s[:, 0] * s[:, 1], s[:, 1] ** 2]))
                dashpots.append((on_group, matrix))
                absorbing.append((f"{where} (group {spec.group.describe()}, absorbing)",
                                  np.unique(np.concatenate([a[on_group], b[on_group]]))))
        summary.append(f"{where} on group {spec.group.describe()} ({nodes.size} nodes, {on_group.size} edges): "
                       + ", ".join(parts))
    frames = rotated.resolve(dof_kind, {key: held[1] for key, held in claims.items()}, fights)
    for label, nodes in absorbing:
        for d, axis in enumerate("xy"):
            moving = [int(i) for i in nodes if dof_kind[i, d] in (DRIVEN, PRESCRIBED)]
            if moving:
                fights.setdefault((label, claims[(moving[0], d)][1], f"{axis} velocity"), []).extend(moving)
        for i in nodes:
            for _, claim, other in rotated.by_node.get(int(i), []):
                # as on a global dof: a dashpot on a moving constraint would take work from the drive
                if claim[0] == "velocity":
                    fights.setdefault((label, other, "velocity (dashpots on a moving rotated constraint)"),
                                      []).append(int(i))
    for (label, other, what), nodes in fights.items():
        errors.append(f"{label} and {other} fight over the {what} of "
                      f"{describe_nodes(mesh, np.array(nodes))}: give each degree of freedom one condition (where groups "
                      "meet at a corner, a box group can leave the corner out)")
    if errors:
        return None, errors
    return _assemble(element, edge, histories, loads, velocities, dashpots, frames, followers, summary), []


def _assemble(element, edge, histories, loads, velocities, dashpots, frames, followers,
              summary) -> BoundaryConditions:
    ptr, times, factors = histories.arrays()

    def stacked(parts, width):
        if not parts:
            return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, width))
        rows = np.concatenate([p[0] for p in parts])
        return element[rows], edge[rows], np.concatenate([p[1] for p in parts])

    load_element, load_edge, load_force = stacked(loads, 2)
    load_force_next = np.concatenate([p[2] for p in loads]) if loads else np.zeros((0, 2))
    load_history = (np.concatenate([np.full(p[0].size, p[3], np.int64) for p in loads]) if loads
                    else np.zeros(0, np.int64))
    dashpot_element, dashpot_edge, dashpot_matrix = stacked(dashpots, 3)
    keys = sorted(velocities)
    vertices = sorted(frames)
    held = np.zeros((len(vertices), 2), np.int8)
    value, history = np.zeros((len(vertices), 2)), np.zeros((len(vertices), 2), np.int64)
    for row, i in enumerate(vertices):
        for slot, claim in frames[i][1]:
            held[row, slot] = 1
            if claim[0] == "velocity":
                value[row, slot], history[row, slot] = claim[1], claim[2]
    follower_rows = np.concatenate([p[0] for p in followers]) if followers else np.zeros(0, np.int64)
    return BoundaryConditions(
        history_ptr=ptr, history_time=times, history_factor=factors,
        load_element=load_element, load_edge=load_edge, load_force=load_force, load_force_next=load_force_next,
        load_history=load_history,
        velocity_vertex=np.array([i for i, _ in keys], np.int64), velocity_dof=np.array([d for _, d in keys], np.int64),
        velocity_value=np.array([velocities[key][0] for key in keys], np.float64),
        velocity_history=np.array([velocities[key][1] for key in keys], np.int64),
        dashpot_element=dashpot_element, dashpot_edge=dashpot_edge, dashpot_matrix=dashpot_matrix,
        rotated_vertex=np.array(vertices, np.int64),
        rotated_normal=np.array([frames[i][0] for i in vertices], np.float64).reshape(-1, 2),
        rotated_held=held, rotated_value=value, rotated_history=history,
        follower_element=element[follower_rows], follower_edge=edge[follower_rows],
        follower_pressure=(np.concatenate([np.full(p[0].size, p[1]) for p in followers]) if followers
                           else np.zeros(0)),
        follower_history=(np.concatenate([np.full(p[0].size, p[2], np.int64) for p in followers]) if followers
                          else np.zeros(0, np.int64)),
        summary=summary)


def describe_conditions(conditions: BoundaryConditions | None) -> list[str]:
    """Lines of ``fragdem validate`` for the conditions."""
    if conditions is None:
        return []
    return [f"Condition:  {line}" for line in conditions.summary]


# the step's bundle and the initial velocities, read from here by the solver and the state
from fragdem.conditions_bundle import condition_bundle, initial_velocities  # noqa: E402,F401
