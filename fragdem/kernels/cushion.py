"""Cushioned jaws of the Brazilian disc: compression-only radial springs on the loaded arcs.

The ISRM Brazilian test puts a cardboard or plywood cushion between each steel jaw and the
disc, so that the load comes in as a smooth pressure instead of the rigid punch's, which is
singular at the jaw edges. Here each node i of a loaded arc (``fragdem.disc.disc_cushion``)
is joined to its jaw by a linear spring along the fixed outward unit normal n_i of the disc
at the node's reference position X_i (the radial direction), of stiffness k_i [N/m per metre
thickness]. With the node's displacement u_i = x_i - X_i and the jaw's u_jaw ((0, -travel)
for the upper jaw, the indenter moving down; 0 for the lower jaw), the spring's closure is

    d_i = (u_i - u_jaw) . n_i        (> 0: the cushion is squeezed)

and it stores and exerts on the node

    E_i = k_i / 2 max(d_i, 0)^2,     F_i = -dE_i/dx_i = -k_i max(d_i, 0) n_i.

The spring only pushes (compression-only): once the disc has split, the two halves move
apart under the jaws, and a cushion cannot pull them back together. Tangentially the cushion
is frictionless (no force along the arc). The force on the jaw is -F_i; the jaw's external
work is booked by the step as the work of the force on the disc, sum_i F_i, on the jaw's
displacement (fragdem.integrator.step). E_i is C^1 in x and the forces are its exact gradient.

The per-node data come in one (c, N_CUSHION) array with the columns CU_* of
fragdem.kernels.enumerations: k_i, n_i (x, y), the offset X_i . n_i [m] and 1.0 for a node of
the upper jaw (0.0 for the lower), so that d_i = x_i . n_i - X_i . n_i + upper_i travel n_iy.
"""

from numba import njit

from fragdem.kernels.enumerations import CU_NX, CU_NY, CU_OFFSET, CU_STIFFNESS, CU_UPPER
from fragdem.kernels.options import JIT_FLAGS


@njit(**JIT_FLAGS)
def cushion_forces(x, cushion_nodes, cushion, travel, force):
    """Forces of the cushion springs on the disc at the positions ``x``.

    x: (n, 2) float64 positions [m] at t_n; cushion_nodes: (c,) int64 node ids; cushion:
    (c, N_CUSHION) float64 per-node data (module docstring); travel: the upper jaw's downward
    travel at t_n [m]; force: (n, 2) float64, ACCUMULATED (+=) at the cushioned nodes [N/m].
    Returns (fx, fy, stored): the total force of the upper jaw's springs on the disc [N/m]
    and the energy stored in all the springs [J/m].
    """
    fx = 0.0
    fy = 0.0
    stored = 0.0
    for k in range(cushion_nodes.shape[0]):
        i = cushion_nodes[k]
        nx = cushion[k, CU_NX]
        ny = cushion[k, CU_NY]
        closure = x[i, 0] * nx + x[i, 1] * ny - cushion[k, CU_OFFSET] + cushion[k, CU_UPPER] * travel * ny
        if closure <= 0.0:
            continue
        push = cushion[k, CU_STIFFNESS] * closure
        force[i, 0] -= push * nx
        force[i, 1] -= push * ny
        stored += 0.5 * push * closure
        if cushion[k, CU_UPPER] > 0.0:
            fx -= push * nx
            fy -= push * ny
    return fx, fy, stored
