"""Central-difference update of nodal velocities and positions (paper eqs 23-25).

    a_n = (f_n - alpha m v_{n-1/2}) / m
    v_{n+1/2} = v_{n-1/2} + a_n dt
    x_{n+1} = x_n + v_{n+1/2} dt

Mass-proportional Rayleigh damping uses the lagged velocity v_{n-1/2}, as eq 23 does. Its
dissipation is the work of that force in central differences, alpha m v_{n-1/2} .
(v_{n-1/2} + v_{n+1/2}) / 2 dt (alpha m |v_{n-1/2}|^2 dt overstates it where the motion rings
near the highest frequency; the snapshot takes off the v_{n+1/2} half of the last step, as it
does for the external work).
A constrained degree of freedom takes its prescribed velocity instead (zero if FIXED, the
driven velocity if DRIVEN, its own entry of ``prescribed`` if PRESCRIBED), and the force the
constraint had to supply (its reaction) is recorded.
"""

from numba import njit, prange

from fragdem.kernels.enumerations import DRIVEN, FREE, PRESCRIBED
from fragdem.kernels.options import PARALLEL_JIT_FLAGS


@njit(**PARALLEL_JIT_FLAGS)
def update_nodes(x, v, node_force, contact_force, mass, alpha, gravity_x, gravity_y, dof_kind,
                 driven_velocity_x, driven_velocity_y, dt, reaction, damping_energy, prescribed):
    """Advance every node one step.

    x, v: (n, 2) float64 positions [m], velocities [m/s] (in: x_n, v_{n-1/2}; out: x_{n+1},
    v_{n+1/2}); node_force, contact_force: (n, 2) float64 [N/m]; mass: (n,) float64 [kg/m];
    alpha: mass-proportional damping [1/s]; gravity_x, gravity_y: gravity vector [m/s^2];
    dof_kind: (n, 2) int8 FREE / FIXED / DRIVEN / PRESCRIBED; driven_velocity_x/y: velocity of
    DRIVEN dofs during this step [m/s]; reaction: (n, 2) float64 out, force supplied by the
    constraint [N/m] (0 on free dofs); damping_energy: (n,) float64 in/out, mass-damping
    dissipation [J/m]; prescribed: (n, 2) float64 velocities of PRESCRIBED dofs during this
    step [m/s] (read only there, so it may have no rows when no dof is PRESCRIBED).
    """
    n_nodes = x.shape[0]
    for i in prange(n_nodes):
        m = mass[i]
        work = 0.0
        for d in range(2):
            v_old = v[i, d]
            force = node_force[i, d] + contact_force[i, d] - alpha * m * v[i, d]
            force += m * (gravity_x if d == 0 else gravity_y)
            kind = dof_kind[i, d]
            if kind == FREE:
                v[i, d] += dt * force / m
                reaction[i, d] = 0.0
            else:
                target = 0.0
                if kind == DRIVEN:
                    target = driven_velocity_x if d == 0 else driven_velocity_y
                elif kind == PRESCRIBED:
                    target = prescribed[i, d]
                reaction[i, d] = m * (target - v[i, d]) / dt - force
                v[i, d] = target
            x[i, d] += dt * v[i, d]
            work += v_old * (v_old + v[i, d])
        damping_energy[i] += 0.5 * dt * alpha * m * work
