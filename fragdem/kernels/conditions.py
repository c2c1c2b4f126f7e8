"""Boundary conditions in the step: tractions and pressures (dead or follower), prescribed
velocities (per global dof or rotated, along a node's normal and tangent) and the absorbing
dashpots of Lysmer & Kuhlemeyer (1969), with their work in the energy ledger.

The step (fragdem.integrator.step.advance) calls, around the node update,
  1. ``history_factors`` at t_n (loads) and t_n + dt/2 (velocities, which act over the step);
  2. ``apply_loads``: F_n = factor(t_n) F_0 added to the nodal forces, and the follower
     pressures at x_n (each end of an edge a -> b takes p (b - a) turned clockwise / 2, the
     traction -p n on the current length: the current normal times the current length is the
     edge vector turned clockwise); returns F_n . v_{n-1/2};
  3. ``prescribe_velocities``: the target v_{n+1/2} of every PRESCRIBED dof;
     ``keep_rotated_state``: x_n, v_{n-1/2} and the damping dissipation of the rotated nodes;
  4. ``keep_dashpot_velocities``: v_{n-1/2} of the dashpot nodes;
  5. the node update (fragdem.kernels.nodes.update_nodes), then ``constrain_rotated``: the
     held components of the rotated nodes set to their targets (reaction m (target - v* . e)
     / dt along each held e), x_{n+1} and the mass damping's dissipation of the step made
     again from the final velocity in the update's own arithmetic;
  6. ``correct_dashpots``: the dashpot force -C (v_{n-1/2} + v_{n+1/2}) / 2 taken implicitly,
     (M + dt/2 C) v_{n+1/2} = M v* - dt/2 C v_{n-1/2}, v* the update without it, so the
     dashpots are stable at any dt and dissipate exactly dt v_avg . C v_avg;
  7. ``ledger_after_update``: the work of the loads (a follower load is not conservative: its
     work is booked as its power integrated, not as a potential) and of the prescribed
     velocities and rotated constraints (their reactions), dt/2 F_n . (v_{n-1/2} + v_{n+1/2}),
     leapfrog-consistent like the indenter's work.

Every loop runs over the entries of the Conditions bundle (fragdem.kernels.bundles), which are
empty without conditions, so that path does no extra arithmetic. Loops are serial and in
entry order, so the sums do not depend on the thread count.
"""

from numba import njit

from fragdem.kernels.enumerations import (ABSORBED_ENERGY, ABSORBED_POWER_PLUS, FREE, LOAD_POWER_PLUS, LOAD_WORK,
                                          VELOCITY_POWER_PLUS, VELOCITY_WORK)
from fragdem.kernels.options import JIT_FLAGS


@njit(**JIT_FLAGS)
def history_factor(ptr, times, factors, h, t):
    """Factor of time history ``h`` at time ``t`` [s]: piecewise linear through its points
    (times[ptr[h]:ptr[h+1]] increasing, factors alongside), constant before the first point
    and after the last."""
    start, stop = ptr[h], ptr[h + 1]
    if t <= times[start]:
        return factors[start]
    for k in range(start + 1, stop):
        if t <= times[k]:
            t0, t1 = times[k - 1], times[k]
            return factors[k - 1] + (t - t0) / (t1 - t0) * (factors[k] - factors[k - 1])
    return factors[stop - 1]


@njit(inline="always", **JIT_FLAGS)
def history_factors(c, t, out):
    """Every history's factor at time ``t`` into ``out`` (H,)."""
    for h in range(out.shape[0]):
        out[h] = history_factor(c.history_ptr, c.history_time, c.history_factor, h, t)


@njit(inline="always", **JIT_FLAGS)
def apply_loads(c, x, v, node_force):
    """Add the loads at the factors in ``c.factor_now`` to node_force, the follower pressures
    on the positions ``x`` (x_n); keep them in ``c.load_applied`` and ``c.follower_applied``;
    return their power with the velocities ``v`` (v_{n-1/2})."""
    power = 0.0
    for k in range(c.follower_first.shape[0]):
        a, b = c.follower_first[k], c.follower_second[k]
        half = 0.5 * c.follower_pressure[k] * c.factor_now[c.follower_history[k]]
        fx = -half * (x[b, 1] - x[a, 1])
        fy = half * (x[b, 0] - x[a, 0])
        c.follower_applied[k, 0] = fx
        c.follower_applied[k, 1] = fy
        node_force[a, 0] += fx
        node_force[a, 1] += fy
        node_force[b, 0] += fx
        node_force[b, 1] += fy
        power += fx * (v[a, 0] + v[b, 0]) + fy * (v[a, 1] + v[b, 1])
    for k in range(c.load_node.shape[0]):
        i = c.load_node[k]
        factor = c.factor_now[c.load_history[k]]
        fx = factor * c.load_force[k, 0]
        fy = factor * c.load_force[k, 1]
        c.load_applied[k, 0] = fx
        c.load_applied[k, 1] = fy
        node_force[i, 0] += fx
        node_force[i, 1] += fy
        power += fx * v[i, 0] + fy * v[i, 1]
    return power


@njit(inline="always", **JIT_FLAGS)
def prescribe_velocities(c, v):
    """The target velocity of each prescribed dof during the step (factors ``c.factor_mid``,
    at t_n + dt/2) into ``c.prescribed``; its velocity before the step into
    ``c.velocity_previous``."""
    for j in range(c.velocity_node.shape[0]):
        i, d = c.velocity_node[j], c.velocity_dof[j]
        c.velocity_previous[j] = v[i, d]
        c.prescribed[i, d] = c.velocity_value[j] * c.factor_mid[c.velocity_history[j]]


@njit(inline="always", **JIT_FLAGS)
def keep_rotated_state(c, x, v, node_damping):
    """x_n, v_{n-1/2} and the mass-damping dissipation so far of every rotated node."""
    for j in range(c.rotated_node.shape[0]):
        i = c.rotated_node[j]
        c.rotated_previous[j, 0] = v[i, 0]
        c.rotated_previous[j, 1] = v[i, 1]
        c.rotated_position[j, 0] = x[i, 0]
        c.rotated_position[j, 1] = x[i, 1]
        c.rotated_damping[j] = node_damping[i]


@njit(inline="always", **JIT_FLAGS)
def constrain_rotated(c, x, v, mass, alpha, dt, node_damping):
    """After the node update: hold v . n and v . t where held (targets at ``c.factor_mid``),
    the reactions along n and t into ``c.rotated_reaction``, and x_{n+1} = x_n + dt v_{n+1/2}
    and the step's mass-damping dissipation dt/2 alpha m v_{n-1/2} . (v_{n-1/2} + v_{n+1/2})
    made again as the update makes them (module docstring, step 5). A global constraint at
    the node lies along an axis orthogonal to every held direction (fragdem.conditions_normals),
    so the update's value there is kept exactly."""
    for j in range(c.rotated_node.shape[0]):
        i = c.rotated_node[j]
        m = mass[i]
        nx, ny = c.rotated_normal[j, 0], c.rotated_normal[j, 1]
        vx, vy = v[i, 0], v[i, 1]
        for slot in range(2):
            c.rotated_reaction[j, slot] = 0.0
            if c.rotated_held[j, slot] == 0:
                continue
            ex, ey = (nx, ny) if slot == 0 else (-ny, nx)
            target = c.rotated_value[j, slot] * c.factor_mid[c.rotated_history[j, slot]]
            delta = target - (vx * ex + vy * ey)
            vx += delta * ex
            vy += delta * ey
            c.rotated_reaction[j, slot] = m * delta / dt
        v[i, 0] = vx
        v[i, 1] = vy
        ox, oy = c.rotated_previous[j, 0], c.rotated_previous[j, 1]
        x[i, 0] = c.rotated_position[j, 0] + dt * vx
        x[i, 1] = c.rotated_position[j, 1] + dt * vy
        work = 0.0
        work += ox * (ox + vx)
        work += oy * (oy + vy)
        node_damping[i] = c.rotated_damping[j] + 0.5 * dt * alpha * m * work


@njit(inline="always", **JIT_FLAGS)
def keep_dashpot_velocities(c, v):
    """v_{n-1/2} of every dashpot node into ``c.dashpot_previous``."""
    for k in range(c.dashpot_node.shape[0]):
        i = c.dashpot_node[k]
        c.dashpot_previous[k, 0] = v[i, 0]
        c.dashpot_previous[k, 1] = v[i, 1]


@njit(inline="always", **JIT_FLAGS)
def correct_dashpots(c, x, v, mass, dof_kind, alpha, dt, node_damping, ledger):
    """Take the dashpot forces into the update just made (module docstring, step 6), on the
    FREE dofs of each dashpot node (a FIXED dof has v = 0, so it takes no dashpot force and
    couples to nothing; the model refuses dashpots on moving constrained dofs), and at a node
    with fixed rotated constraints along its free direction f alone: (m + dt/2 f.Cf) w =
    m v*.f - dt/2 f.C (v_{n-1/2} + u g), u the held component along g, the dashpot force along
    g going into that direction's reaction. Moves x_{n+1} with the corrected velocity, corrects the mass-damping work of the step (its force
    -alpha m v_{n-1/2} now works on the corrected velocity) and books the absorbed energy."""
    absorbed = 0.0
    plus = 0.0
    for k in range(c.dashpot_node.shape[0]):
        i = c.dashpot_node[k]
        m = mass[i]
        cxx, cxy, cyy = c.dashpot_matrix[k, 0], c.dashpot_matrix[k, 1], c.dashpot_matrix[k, 2]
        ox, oy = c.dashpot_previous[k, 0], c.dashpot_previous[k, 1]
        ex, ey = v[i, 0], v[i, 1]
        free_x = dof_kind[i, 0] == FREE
        free_y = dof_kind[i, 1] == FREE
        h = 0.5 * dt
        nx, ny = ex, ey
        j = c.dashpot_rotated[k]
        if j >= 0:
            # a rotated node (its constraints fixed, fragdem.conditions): the dashpot acts along
            # its one free direction f, if it has one; the held direction g keeps its value
            rn_x, rn_y = c.rotated_normal[j, 0], c.rotated_normal[j, 1]
            if free_x and free_y and c.rotated_held[j, 0] + c.rotated_held[j, 1] == 1:
                fx_, fy_ = (-rn_y, rn_x) if c.rotated_held[j, 0] == 1 else (rn_x, rn_y)
                gx_, gy_ = (rn_x, rn_y) if c.rotated_held[j, 0] == 1 else (-rn_y, rn_x)
                # dt/2 C f, grouped so that a roller along an axis is the axis's dashpot to the bit
                hf_x, hf_y = h * (cxx * fx_ + cxy * fy_), h * (cxy * fx_ + cyy * fy_)
                along = ex * gx_ + ey * gy_
                w = ((m * (ex * fx_ + ey * fy_) - (hf_x * (ox + along * gx_) + hf_y * (oy + along * gy_)))
                     / (m + (hf_x * fx_ + hf_y * fy_)))
                nx = along * gx_ + w * fx_
                ny = along * gy_ + w * fy_
        elif free_x and free_y:
            a11, a12, a22 = m + h * cxx, h * cxy, m + h * cyy
            b1 = m * ex - h * (cxx * ox + cxy * oy)
            b2 = m * ey - h * (cxy * ox + cyy * oy)
            det = a11 * a22 - a12 * a12
            nx = (a22 * b1 - a12 * b2) / det
            ny = (a11 * b2 - a12 * b1) / det
        elif free_x:
            nx = (m * ex - h * cxx * ox) / (m + h * cxx)
        elif free_y:
            ny = (m * ey - h * cyy * oy) / (m + h * cyy)
        x[i, 0] += dt * (nx - ex)
        x[i, 1] += dt * (ny - ey)
        v[i, 0] = nx
        v[i, 1] = ny
        node_damping[i] += h * alpha * m * (ox * (nx - ex) + oy * (ny - ey))
        ax, ay = 0.5 * (ox + nx), 0.5 * (oy + ny)
        # the dashpot force is -C v_avg; what it takes out over the step is dt v_avg . C v_avg
        fx, fy = cxx * ax + cxy * ay, cxy * ax + cyy * ay
        absorbed += dt * (fx * ax + fy * ay)
        plus += fx * nx + fy * ny
        if j >= 0:
            # the reaction along a held direction takes the dashpot force there, C v_avg . e
            rn_x, rn_y = c.rotated_normal[j, 0], c.rotated_normal[j, 1]
            if c.rotated_held[j, 0] == 1:
                c.rotated_reaction[j, 0] += fx * rn_x + fy * rn_y
            if c.rotated_held[j, 1] == 1:
                c.rotated_reaction[j, 1] += -fx * rn_y + fy * rn_x
    ledger[ABSORBED_ENERGY] += absorbed
    ledger[ABSORBED_POWER_PLUS] = plus


@njit(inline="always", **JIT_FLAGS)
def ledger_after_update(c, v, reaction, dt, load_power_minus, ledger):
    """Book the step's work of the loads (their forces kept by ``apply_loads``, power
    ``load_power_minus`` with v_{n-1/2}) and of the prescribed velocities and rotated
    constraints (their reactions)."""
    plus = 0.0
    for k in range(c.follower_first.shape[0]):
        a, b = c.follower_first[k], c.follower_second[k]
        plus += c.follower_applied[k, 0] * (v[a, 0] + v[b, 0]) + c.follower_applied[k, 1] * (v[a, 1] + v[b, 1])
    for k in range(c.load_node.shape[0]):
        i = c.load_node[k]
        plus += c.load_applied[k, 0] * v[i, 0] + c.load_applied[k, 1] * v[i, 1]
    ledger[LOAD_WORK] += 0.5 * dt * (load_power_minus + plus)
    ledger[LOAD_POWER_PLUS] = plus
    work = 0.0
    velocity_plus = 0.0
    for j in range(c.velocity_node.shape[0]):
        i, d = c.velocity_node[j], c.velocity_dof[j]
        r = reaction[i, d]
        work += 0.5 * dt * r * (c.velocity_previous[j] + v[i, d])
        velocity_plus += r * v[i, d]
    for j in range(c.rotated_node.shape[0]):
        i = c.rotated_node[j]
        nx, ny = c.rotated_normal[j, 0], c.rotated_normal[j, 1]
        ox, oy = c.rotated_previous[j, 0], c.rotated_previous[j, 1]
        for slot in range(2):
            if c.rotated_held[j, slot] == 0:
                continue
            ex, ey = (nx, ny) if slot == 0 else (-ny, nx)
            r = c.rotated_reaction[j, slot]
            now = v[i, 0] * ex + v[i, 1] * ey
            work += 0.5 * dt * r * (ox * ex + oy * ey + now)
            velocity_plus += r * now
    ledger[VELOCITY_WORK] += work
    ledger[VELOCITY_POWER_PLUS] = velocity_plus
