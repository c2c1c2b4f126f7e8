"""Constraints along the normal or the tangent of a boundary (rotated, or skew, constraints):
``normal = "fixed"`` (a roller on an inclined or curved boundary), ``normal = { velocity }``
and their ``tangential`` counterparts, from the deck's conditions to per-node frames.

What holds, and why:
- The direction at a node is its node normal: the length-weighted sum of the outward normals
  of the group's edges that end at the node (reference configuration), made unit, and the
  tangent t = (-n_y, n_x) counter-clockwise from it. The sum sum_e L_e n_e / 2 is the
  gradient of the enclosed area with respect to the node's position, so a roller with zero
  velocity along it at every node of a closed curve keeps the enclosed area fixed to first
  order (the "consistent normal" of Engelman, Sani & Gresho 1982); on a straight side it is
  the side's normal exactly, and on a uniformly divided circle the radius through the node.
- A corner is refused: where an edge normal at a node departs from the node normal by more
  than CORNER_ANGLE, the mean direction would be a roller along no side of the corner; the
  error asks to split the group there (a box group can leave the corner out) or to fix the
  corner in x and y.
- The step holds v . e at its target along each constrained direction e of a node after the
  free update (fragdem.kernels.conditions.constrain_rotated): the component along e is
  replaced, the rest is kept, and m (target - v* . e) / dt is the reaction along e, whose
  work enters the ledger as the prescribed velocities' does. Dashpots at a node with fixed
  rotated constraints act along its free direction (fragdem.kernels.conditions.correct_dashpots).
- At one node, constraints may meet when they are orthogonal (two rollers at the corner of a
  rotated block, a roller whose normal is along x with a support in y), within
  ALIGNED_TOLERANCE of the cosine; parallel ones agree when they prescribe the same velocity
  along the same line. Any other pair fights and is refused, naming both conditions. A node
  normal within ALIGNED_TOLERANCE of a global axis orthogonal to a global constraint at the
  node is set exactly along that axis, so the two act on separate components.
"""

from __future__ import annotations

import math

import numpy as np

from fragdem.kernels.enumerations import FREE

CORNER_ANGLE = math.radians(30.0)
"""Largest angle between an edge's outward normal and the node normal of a rotated constraint."""
ALIGNED_TOLERANCE = 1e-9
"""|cos| below which two directions count as orthogonal, and 1 - |cos| below which as parallel."""


def node_normals(n_nodes: int, a, b, length, normal):
    """(unit node normals (n, 2), worst edge deviation (n,) [rad], edge count (n,)) of the edges
    a -> b (their lengths and outward normals); nodes on no edge have a zero normal."""
    total = np.zeros((n_nodes, 2))
    np.add.at(total, a, length[:, None] * normal)
    np.add.at(total, b, length[:, None] * normal)
    count = np.bincount(np.concatenate([a, b]), minlength=n_nodes)
    size = np.hypot(total[:, 0], total[:, 1])
    unit = np.divide(total, size[:, None], out=np.zeros_like(total), where=size[:, None] > 0)
    deviation = np.zeros(n_nodes)
    for ends in (a, b):
        cosine = np.clip(np.einsum("ij,ij->i", normal, unit[ends]), -1.0, 1.0)
        np.maximum.at(deviation, ends, np.arccos(cosine))
    return unit, deviation, count


class RotatedClaims:
    """The rotated constraints of the conditions, per mesh vertex: (direction e, claim, label)
    with claim ("fixed",) or ("velocity", value, history), v . e held at value x factor(t)."""

    def __init__(self):
        self.by_node: dict[int, list[tuple[np.ndarray, tuple, str]]] = {}

    def add(self, where: str, label: str, direction: str, nodes, unit, deviation, count, claim, mesh,
            errors: list[str]) -> None:
        """The claim of one condition's ``direction`` ("normal" or "tangential") on ``nodes``."""
        lonely = nodes[count[nodes] == 0]
        if lonely.size:
            errors.append(f"{label}: {describe_nodes(mesh, lonely)} ends no boundary edge of the group, so it has no "
                          "normal; use a group whose nodes all lie on its edges (or a box that holds them)")
            return
        corner = nodes[deviation[nodes] > CORNER_ANGLE]
        if corner.size:
            angle = math.degrees(float(deviation[corner].max()))
            errors.append(f"{where}.{direction}: the group turns a corner at {describe_nodes(mesh, corner)} (an edge normal "
                          f"{angle:.0f} deg from the node normal, more than {math.degrees(CORNER_ANGLE):.0f}): a "
                          "roller there has no one direction; split the group at the corner (a box can leave it "
                          "out) and hold the corner with x and y")
            return
        for i in nodes:
            n = unit[i]
            e = n if direction == "normal" else np.array([-n[1], n[0]])
            self.by_node.setdefault(int(i), []).append((e, claim, label))

    def resolve(self, dof_kind, global_labels, fights) -> dict[int, tuple[np.ndarray, list]]:
        """Per vertex, (frame normal n (2,), [(slot 0 = along n | 1 = along t, claim)]): the
        claims merged where parallel and agreeing, checked against one another and against the
        global constraints in ``dof_kind`` (their labels in ``global_labels[(i, d)]``).
        Conflicts go into ``fights`` as {(label, other label, what): [nodes]}."""
        frames = {}
        for i, entries in sorted(self.by_node.items()):
            slots: list[tuple[np.ndarray, tuple, str]] = []
            broken = False
            for e, claim, label in entries:
                merged = False
                for e0, claim0, label0 in slots:
                    cosine = float(e @ e0)
                    if abs(cosine) <= ALIGNED_TOLERANCE:
                        continue
                    if 1.0 - abs(cosine) <= ALIGNED_TOLERANCE and _same(claim, claim0, cosine):
                        merged = True
                        continue
                    what = (f"rotated velocity (directions {math.degrees(math.acos(min(1.0, abs(cosine)))):.1f} deg "
                            "apart)")
                    fights.setdefault((label, label0, what), []).append(i)
                    broken = True
                if not merged:
                    slots.append((e.copy(), claim, label))
            for d in (0, 1):
                if dof_kind[i, d] == FREE or broken:
                    continue
                for e, _, label in slots:
                    if abs(e[d]) > ALIGNED_TOLERANCE:
                        fights.setdefault((label, global_labels[(i, d)], f"{'xy'[d]} velocity"), []).append(i)
                        broken = True
                    else:
                        e[d] = 0.0
                        e[1 - d] = math.copysign(1.0, e[1 - d])
            if broken:
                continue
            n = slots[0][0]
            t = np.array([-n[1], n[0]])
            held = [(0, slots[0][1])]
            if len(slots) > 1:
                e, claim, _ = slots[1]
                held.append((1, _signed(claim, float(e @ t))))
            frames[i] = (n, held)
        return frames


def _same(claim, other, cosine: float) -> bool:
    """Whether two claims along parallel directions (cosine +-1) prescribe one velocity."""
    if claim[0] != other[0]:
        return False
    return claim[0] == "fixed" or (claim[2] == other[2] and claim[1] == math.copysign(1.0, cosine) * other[1])


def _signed(claim, cosine: float):
    """The claim along a direction at ``cosine`` (+-1) to its own."""
    return claim if claim[0] == "fixed" else ("velocity", math.copysign(1.0, cosine) * claim[1], claim[2])


def describe_nodes(mesh, nodes: np.ndarray) -> str:
    """The first of ``nodes`` by id and position, and how many more."""
    i = int(nodes[0])
    x, y = mesh.nodes[i]
    more = f" and {nodes.size - 1} more" if nodes.size > 1 else ""
    return f"node {i} at ({x:g}, {y:g}) m{more}"
