"""Why the local refresh of the contact candidate lists after a crack insertion is exact.

An insertion changes the faces, candidates and entered-body plan of the boundary nodes near
it only (``fragdem.contact.lists.ContactLists.rows_near``: within the cutoff plus the skin plus the
longest edge at the changed nodes). Building every list afresh after each insertion cost
about as much as ten steps of contact at the end of the Fig. 3 case, and insertions come
every few steps; ``fragdem.contact.candidates.CandidateList.refresh`` rebuilds the rows near
the change and keeps the others as they are (faces and rows keep their ids).

Why the kept rows stay valid: their lists were built at the last full build (time t0, the
reference positions of the Verlet rule) and no face within their reach changed. A new face
has an end at a changed node, so it lies farther than cutoff + skin from a kept row's node
now, and until the next full build every node stays within skin / 2 of its reference, hence
within one skin of where it is now: point and face come at most two skins closer, to no less
than cutoff - skin = twice the depth limit, the narrow phase's reach.

Why the rebuilt rows use a longer cutoff (cutoff + skin) and entry reach (2 skin): they are
built now, at t1, while the rule still measures moves from t0. A node within skin / 2 of its
t0 position has moved at most one skin since t1 (new nodes: skin / 2, from where they were
made), so node and face come at most two skins closer, one more than a full build allows for.

The narrow phase decides each contact from the candidates within its reach and the plan's
elements that can hold the node; candidates and elements beyond those change nothing, and a
row's candidates are in ascending face id either way, so the forces are those of a full
build, to the bit.
"""

from __future__ import annotations

import numpy as np


def faces_near(x, faces, positions, reach):
    """Ids (ascending) of the faces whose bounding box comes within ``reach`` of the box
    round ``positions`` (P, 2): every face within reach of one of them, among others."""
    if positions.shape[0] == 0 or faces.shape[0] == 0:
        return np.zeros(0, np.int64)
    low = positions.min(axis=0) - reach
    high = positions.max(axis=0) + reach
    a, b = x[faces[:, 0]], x[faces[:, 1]]
    near = ((np.maximum(a[:, 0], b[:, 0]) >= low[0]) & (np.minimum(a[:, 0], b[:, 0]) <= high[0])
            & (np.maximum(a[:, 1], b[:, 1]) >= low[1]) & (np.minimum(a[:, 1], b[:, 1]) <= high[1]))
    return np.flatnonzero(near).astype(np.int64)
