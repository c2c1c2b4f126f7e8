"""The explicit step, compiled as one loop so the Python time loop only sees events.

Per step n (state x_n, v_{n-1/2}):
  1. element forces and stress at x_n (stiffness damping with v_{n-1/2}; for viscoplastic
     schemes the viscoplastic strain advanced from t_{n-1} to t_n first); gather to nodes;
  2. contact at x_n (fragdem.contact.dispatch.contact_forces): rigid indenter, rigid platens,
     node-to-face contact between bodies, the cushion springs of a disc's cushioned jaws (the upper
     jaw's springs give the indenter force); the cohesive cracks' tractions
     (fragdem.fracture.cohesive), with the contact forces;
  3. boundary conditions (fragdem.kernels.conditions): tractions and pressures at t_n added to
     the nodal forces (follower pressures on x_n), the prescribed velocities of the step;
  4. central-difference update to v_{n+1/2}, x_{n+1}; reactions of constrained dofs; the
     rotated constraints (along node normals and tangents) and the absorbing dashpots taken
     into the update;
  5. indenter work W += dt/2 F_n . (V_{n-1/2} + V_{n+1/2}) (leapfrog-consistent), and in the
     same form the work of the loads and of the prescribed velocities (State.ledger) and of
     each platen, which then moves on (fragdem.contact.platens.advance_platens);
  6. fragmentation criteria on the stress at x_n.
The loop returns early after a step in which an element fails (the caller inserts cracks
between steps, so the new topology applies from the next step), in which cohesive cracks
have fully softened (the caller retires them and splits the fragments they now bound;
``Cohesive.energy[2]`` counts them, whatever the reason returned) or in which a watched node
(``Contact.watched_nodes``: every node, fragdem.contact.grid.CandidateList) moved more than
half the Verlet skin since the contact candidates were built.
"""

import numpy as np
from numba import njit

from fragdem.contact.dispatch import contact_forces
from fragdem.contact.grid import moved_more_than
from fragdem.fracture.cohesive import cohesive_forces
from fragdem.contact.platens import advance_platens
from fragdem.kernels.conditions import (apply_loads, constrain_rotated, correct_dashpots, history_factors,
                                        keep_dashpot_velocities, keep_rotated_state, ledger_after_update,
                                        prescribe_velocities)
from fragdem.kernels.criteria import evaluate_criteria
from fragdem.kernels.elements import (element_forces, gather_node_forces, prestressed_element_forces,
                                      viscoplastic_element_forces)
from fragdem.kernels.enumerations import (BONDED_INDENTER, CONTACT_ENERGY, CONTACT_REBUILD, DRIVEN,
                                          CRACKS_SEPARATED, ELEMENTS_FAILED, EXTERNAL_WORK, INDENTER_FX, INDENTER_FY, INDENTER_SPEED,
                                          NO_INDENTER, POWER_PLUS, RAN_ALL_STEPS, TIME, TRAVEL)
from fragdem.kernels.nodes import update_nodes
from fragdem.kernels.options import JIT_FLAGS


@njit(**JIT_FLAGS)
def advance(n_steps, first_step, params, nodes, elements, viscoplastic, contact, law, loading, fracture, cohesive,
            conditions, scalars, ledger, platen_state):
    """Advance up to ``n_steps`` steps in place; return (steps done, reason): RAN_ALL_STEPS,
    ELEMENTS_FAILED, CRACKS_SEPARATED or CONTACT_REBUILD (fragdem.kernels.enumerations).

    ``first_step`` is the number of the first step (it seeds the random sign of the shear
    planes); the bundles (fragdem.kernels.bundles) are StepParameters, Nodes, Elements,
    Viscoplastic, Contact, ContactLaw, Loading, Fracture, Cohesive and Conditions; ``scalars``
    (N_SCALARS,) the running scalars (TIME, TRAVEL, the energies and the indenter force);
    ``ledger`` (N_LEDGER,) the energy terms of the boundary conditions; ``platen_state``
    (P, N_PLATEN) the platens' displacements, velocities, forces and work (PL_* columns).
    """
    box = np.empty(4)
    for step in range(n_steps):
        dt = params.dt
        travel = scalars[TRAVEL]
        speed_prev = scalars[INDENTER_SPEED]
        speed = 0.0
        if loading.indenter_kind != NO_INDENTER:
            speed = min(loading.speed, max(0.0, (loading.stop_travel - travel) / dt))
        element_step(params, nodes, elements, viscoplastic)
        contact_force = nodes.contact_force
        for i in range(contact_force.shape[0]):
            contact_force[i, 0] = 0.0
            contact_force[i, 1] = 0.0
        fx, fy, stored = contact_forces(nodes.x, travel, contact, law, loading, contact_force, scalars, box,
                                        platen_state)
        scalars[CONTACT_ENERGY] = stored
        if cohesive.active:
            held, spent, separated = cohesive_forces(nodes.x, elements.triangles, cohesive.edges,
                                                     cohesive.elements, cohesive.corners, cohesive.table,
                                                     cohesive.law, cohesive.stiffness, cohesive.beta,
                                                     cohesive.softening, contact_force)
            cohesive.energy[0] = held
            cohesive.energy[1] = spent
            cohesive.energy[2] = separated
        c = conditions
        history_factors(c, scalars[TIME], c.factor_now)
        history_factors(c, scalars[TIME] + 0.5 * dt, c.factor_mid)
        load_power_minus = apply_loads(c, nodes.x, nodes.v, nodes.node_force)
        prescribe_velocities(c, nodes.v)
        keep_rotated_state(c, nodes.x, nodes.v, nodes.node_damping)
        keep_dashpot_velocities(c, nodes.v)
        update_nodes(nodes.x, nodes.v, nodes.node_force, contact_force, nodes.mass, params.alpha, params.gravity_x,
                     params.gravity_y, nodes.dof_kind, 0.0, -speed, dt, nodes.reaction, nodes.node_damping,
                     c.prescribed)
        constrain_rotated(c, nodes.x, nodes.v, nodes.mass, params.alpha, dt, nodes.node_damping)
        correct_dashpots(c, nodes.x, nodes.v, nodes.mass, nodes.dof_kind, params.alpha, dt, nodes.node_damping,
                         ledger)
        ledger_after_update(c, nodes.v, nodes.reaction, dt, load_power_minus, ledger)
        advance_platens(loading, platen_state, scalars[TIME], dt)
        if loading.indenter_kind == BONDED_INDENTER:
            for k in range(loading.driven_nodes.shape[0]):
                i = loading.driven_nodes[k]
                if nodes.dof_kind[i, 0] == DRIVEN:
                    fx += nodes.reaction[i, 0]
                if nodes.dof_kind[i, 1] == DRIVEN:
                    fy += nodes.reaction[i, 1]
        power_plus = -fy * speed
        scalars[EXTERNAL_WORK] += 0.5 * dt * (-fy * speed_prev + power_plus)
        scalars[POWER_PLUS] = power_plus
        scalars[INDENTER_FX] = fx
        scalars[INDENTER_FY] = fy
        scalars[INDENTER_SPEED] = speed
        scalars[TRAVEL] = travel + speed * dt
        scalars[TIME] += dt
        if fracture.active:
            failing = evaluate_criteria(elements.stress, fracture.fragment, fracture.tensile_strength,
                                        viscoplastic.tensile_factor, fracture.compressive_strength,
                                        fracture.strength_factor, fracture.crack_after, scalars[TIME] - dt,
                                        fracture.kp, fracture.shear_offset, True, True,
                                        fracture.tensile_states_only, fracture.seed, first_step + step,
                                        fracture.mode, fracture.ratio, fracture.plane_angle)
            if failing > 0:
                return step + 1, ELEMENTS_FAILED
        if cohesive.active and cohesive.energy[2] > 0.0:
            return step + 1, CRACKS_SEPARATED
        if contact.bodies_touch and moved_more_than(nodes.x, contact.watched_nodes, contact.watched_x,
                                                    0.5 * law.skin):
            return step + 1, CONTACT_REBUILD
    return n_steps, RAN_ALL_STEPS


# inline="always" here and on contact_forces: as separate calls from the loop they made the
# 20k-element elastic step 1.4-1.5x slower on two threads (0.83 against 1.2-1.3 ms per step,
# old and new loop alternating in one session), the same on one thread.
@njit(inline="always", **JIT_FLAGS)
def element_step(params, nodes, elements, viscoplastic):
    """Element forces and stress at x_n (the elastic-viscoplastic kernel, the elastic one with
    an initial stress or the elastic one, as ``params.flows`` and ``params.prestressed`` say),
    gathered to the nodes' internal forces."""
    e, vp = elements, viscoplastic
    if params.flows:
        viscoplastic_element_forces(nodes.x, nodes.v, e.triangles, e.grad_n, e.area0, params.lam, params.mu,
                                    params.beta, params.dt, vp.params, vp.soft_strain, vp.soft_cohesion,
                                    vp.soft_friction, vp.soft_tensile, vp.strain, vp.vp_strain, vp.vp_rate,
                                    vp.vp_history, vp.vp_work, e.stress, e.elem_force, e.elem_damping,
                                    e.damping_stress)
    elif params.prestressed:
        prestressed_element_forces(nodes.x, nodes.v, e.triangles, e.grad_n, e.area0, params.lam, params.mu,
                                   params.beta, params.dt, e.initial_stress, e.stress, e.elem_force, e.elem_damping,
                                   e.damping_stress)
    else:
        element_forces(nodes.x, nodes.v, e.triangles, e.grad_n, e.area0, params.lam, params.mu, params.beta,
                       params.dt, e.stress, e.elem_force, e.elem_damping, e.damping_stress)
    gather_node_forces(e.node_elem_range, e.node_elem_id, e.node_elem_corner, e.elem_force, nodes.node_force)
