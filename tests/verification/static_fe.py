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


def solve_cushioned(stiffness, nodes, centre, spring_nodes, spring_stiffness, normal, jaw_displacement):
    """Static solve of a body held by linear springs along fixed directions (a disc's cushioned
    jaws, fragdem.kernels.cushion, all springs taken as closed): node ``spring_nodes[j]`` (c,)
    is joined by a spring of stiffness ``spring_stiffness[j]`` [N/m per m] along the unit
    ``normal[j]`` (c, 2) to a jaw displaced by ``jaw_displacement[j]`` (c, 2) [m], so

        (K + sum_j k_j n_j n_j^T) u = sum_j k_j (u_jaw,j . n_j) n_j.

    Radial springs leave the rotation about ``centre`` free (n_j is normal to it and so is the
    load), so r . u = 0 is imposed with a Lagrange multiplier, r the rotation field about
    ``centre`` of the reference ``nodes`` (n, 2). Returns (u (2n,), closure (c,) = (u_j -
    u_jaw,j) . n_j, spring force on the body (c, 2) = -k_j closure_j n_j)."""
    n = stiffness.shape[0]
    dofs = np.column_stack([2 * spring_nodes, 2 * spring_nodes + 1])             # (c, 2)
    rows = np.repeat(dofs, 2, axis=1).ravel()
    cols = np.tile(dofs, (1, 2)).ravel()
    nn = spring_stiffness[:, None, None] * normal[:, :, None] * normal[:, None, :]   # (c, 2, 2)
    springs = sp.coo_matrix((nn.ravel(), (rows, cols)), shape=(n, n))
    load = np.zeros(n)
    np.add.at(load, dofs.ravel(), ((spring_stiffness * np.einsum("ij,ij->i", jaw_displacement, normal))[:, None]
                                    * normal).ravel())
    rotation = np.column_stack([-(nodes[:, 1] - centre[1]), nodes[:, 0] - centre[0]]).ravel()
    system = sp.bmat([[stiffness + springs, sp.csr_matrix(rotation[:, None])],
                      [sp.csr_matrix(rotation[None, :]), None]]).tocsc()
    u = spla.spsolve(system, np.concatenate([load, [0.0]]))[:n]
    displacement = u.reshape(-1, 2)[spring_nodes]
    closure = np.einsum("ij,ij->i", displacement - jaw_displacement, normal)
    return u, closure, -(spring_stiffness * closure)[:, None] * normal


def element_frequencies(nodes, triangles, youngs_modulus, poissons_ratio, density):
    """Largest eigenfrequency omega [rad/s] of each element's stiffness K_e (as above) over its
    lumped corner masses density * A / 3, (m,): the generalised eigenproblem K_e u = omega^2 M_e u."""
    import scipy.linalg

    omegas = np.empty(len(triangles))
    local = np.arange(3)[None, :]
    for e, tri in enumerate(triangles):
        k = stiffness_matrix(nodes[tri], local, youngs_modulus, poissons_ratio).toarray()
        (x1, y1), (x2, y2), (x3, y3) = nodes[tri]
        area = 0.5 * abs((x2 - x1) * (y3 - y1) - (x3 - x1) * (y2 - y1))
        mass = np.diag(np.full(6, density * area / 3))
        omegas[e] = np.sqrt(scipy.linalg.eigh(k, mass, eigvals_only=True)[-1])
    return omegas
