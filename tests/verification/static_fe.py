"""Independent static linear finite-element solve (scipy sparse) for verification.

Small-strain plane-strain CST, assembled from scratch here (no fragdem kernels), used as the
reference for the quasi-static punch: K u = 0 with prescribed displacements, reaction
R = K u at the prescribed degrees of freedom.
"""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def stiffness_matrix(nodes, triangles, youngs_modulus, poissons_ratio):
    """Global (2n, 2n) CSR stiffness, dof 2i = x, 2i+1 = y of node i."""
    e, nu = youngs_modulus, poissons_ratio
    d = e / ((1 + nu) * (1 - 2 * nu)) * np.array(
        [[1 - nu, nu, 0.0], [nu, 1 - nu, 0.0], [0.0, 0.0, (1 - 2 * nu) / 2]])
    rows, cols, vals = [], [], []
    for tri in triangles:
        (x1, y1), (x2, y2), (x3, y3) = nodes[tri]
        two_a = (x2 - x1) * (y3 - y1) - (x3 - x1) * (y2 - y1)
        b = np.array([y2 - y3, y3 - y1, y1 - y2]) / two_a
        c = np.array([x3 - x2, x1 - x3, x2 - x1]) / two_a
        bm = np.zeros((3, 6))
        bm[0, 0::2] = b
        bm[1, 1::2] = c
        bm[2, 0::2] = c
        bm[2, 1::2] = b
        ke = 0.5 * two_a * bm.T @ d @ bm
        dofs = np.ravel(np.column_stack([2 * tri, 2 * tri + 1]))
        rows.append(np.repeat(dofs, 6))
        cols.append(np.tile(dofs, 6))
        vals.append(ke.ravel())
    n = 2 * nodes.shape[0]
    return sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()


def solve_prescribed(stiffness, prescribed):
    """Solve K u = 0 on free dofs with u fixed on ``prescribed`` ({dof: value}).

    Returns (u, reaction) with reaction = K u (nonzero only on prescribed dofs)."""
    n = stiffness.shape[0]
    fixed = np.array(sorted(prescribed), dtype=np.int64)
    values = np.array([prescribed[i] for i in fixed])
    free = np.setdiff1d(np.arange(n), fixed)
    u = np.zeros(n)
    u[fixed] = values
    rhs = -stiffness[free][:, fixed] @ values
    u[free] = spla.spsolve(stiffness[free][:, free].tocsc(), rhs)
    return u, stiffness @ u


def driven_supports(dof_kind, fixed_kind, driven_kind, travel):
    """Prescribed dofs of a pushed body: x held wherever its kind is not free (0), y held where
    it is ``fixed_kind`` and moved down by ``travel`` [m] where it is ``driven_kind``.

    dof_kind (n, 2) int8 per node and direction. Returns ({dof: value}, driven node ids (k,))."""
    prescribed = {}
    for i, (kind_x, kind_y) in enumerate(dof_kind):
        if kind_x != 0:
            prescribed[2 * i] = 0.0
        if kind_y == fixed_kind:
            prescribed[2 * i + 1] = 0.0
        elif kind_y == driven_kind:
            prescribed[2 * i + 1] = -travel
    return prescribed, np.flatnonzero(np.asarray(dof_kind)[:, 1] == driven_kind)
