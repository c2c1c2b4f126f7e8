"""The explicit step, compiled as one loop so the Python time loop only sees events.

Per step n (state x_n, v_{n-1/2}):
  1. element forces and stress at x_n (stiffness damping with v_{n-1/2}; for viscoplastic
     schemes the viscoplastic strain advanced from t_{n-1} to t_n first); gather to nodes;
  2. contact at x_n: rigid indenter, then node-to-face contact between bodies, then the
     cushion springs of a disc's cushioned jaws (fragdem.kernels.cushion; the upper jaw's
     springs give the indenter force);
  3. central-difference update to v_{n+1/2}, x_{n+1}; reactions of constrained dofs;
  4. indenter work W += dt/2 F_n . (V_{n-1/2} + V_{n+1/2}) (leapfrog-consistent);
  5. fragmentation criteria on the stress at x_n.
The loop returns early after a step in which an element fails (the caller inserts cracks
between steps, so the new topology applies from the next step) or in which a watched node
(``build_nodes``: every node, fragdem.contact.grid.CandidateList) moved more than half the
Verlet skin since the contact candidates were built.
"""

import numpy as np
from numba import njit

from fragdem.contact.grid import moved_more_than
from fragdem.contact.indenter import indenter_contact
from fragdem.contact.nearest import face_contact
from fragdem.kernels.criteria import evaluate_criteria
from fragdem.kernels.cushion import cushion_forces
from fragdem.kernels.elements import element_forces, gather_node_forces, viscoplastic_element_forces
from fragdem.kernels.enumerations import DRIVEN
from fragdem.kernels.nodes import update_nodes
from fragdem.kernels.options import JIT_FLAGS
from fragdem.state import (CONTACT_ENERGY, EXTERNAL_WORK, FRICTION_ENERGY, INDENTER_FX, INDENTER_FY,
                           INDENTER_SPEED, POWER_PLUS, TRAVEL, TIME)

# Slots of the indenter parameter vector
IND_PRESENT, IND_BONDED, IND_XMIN, IND_XMAX, IND_BOTTOM, IND_HEIGHT, IND_SPEED, IND_STOP, IND_CUSHIONED = range(9)
N_INDENTER = 9

# Slots of the fracture parameter vector
FR_ACTIVE, FR_KP, FR_SHEAR_OFFSET, FR_SEED, FR_TENSILE_STATES_ONLY = range(5)
N_FRACTURE = 5

# Why advance() returned
RAN_ALL_STEPS = 0
ELEMENTS_FAILED = 1
CONTACT_REBUILD = 2


@njit(**JIT_FLAGS)
def advance(n_steps, first_step, dt, x, v, triangles, grad_n, area0, lam, mu, alpha, beta, gravity_x,
            gravity_y, mass,
            node_elem_ptr, node_elem_id, node_elem_corner, dof_kind, driven_nodes, cushion_nodes, cushion,
            boundary_nodes, node_face_ptr, node_face_ids, faces, face_body, face_length,
            indenter_face_length,
            face_contact_on,
            indenter_shear, candidate_ptr, candidate_face, group_end, group_start, group_stop, entry_corner,
            entry_mask, contact_lane_force, contact_quantum,
            slot_face, slot_spring, build_nodes, build_x, skin, depth_limit,
            normal_stiffness, shear_stiffness, friction, adhesion, indenter,
            fracture, tensile_strength, compressive_strength, crack_after, mode, ratio, plane_angle,
            viscoplastic, vp_params, soft_strain, soft_cohesion, soft_friction, soft_tensile, strain, vp_strain,
            vp_rate, vp_history, vp_work, tensile_factor,
            stress, elem_force, node_force, contact_force, reaction, elem_damping, damping_stress, node_damping,
            scalars):
    """Advance up to ``n_steps`` steps in place; return (steps done, reason).

    Node arrays are the active rows only (n nodes). Shapes and units as in
    fragdem.state.State; ``candidate_face`` .. ``entry_mask`` the entered-body plan of the
    candidate lists (fragdem.contact.plan, the candidates grouped by body first);
    ``contact_lane_force`` the per-lane fixed-point force sums and ``contact_quantum`` their
    unit [N/m] (fragdem.contact.nearest.face_contact); ``indenter``
    (N_INDENTER,) and ``fracture`` (N_FRACTURE,) float64
    parameter vectors; ``driven_nodes`` (j,) nodes tied to a bonded indenter; ``cushion_nodes``
    (c,) int64 and ``cushion`` (c, N_CUSHION) the springs of cushioned jaws (empty without
    them; fragdem.kernels.cushion), their energy counted with the contact energy; ``faces`` all
    boundary faces (outer boundary and crack faces), ``face_contact_on`` whether they take
    part in body-to-body contact (there is a crack or more than one body); ``viscoplastic``
    selects the elastic-viscoplastic element kernel, with the arrays of
    fragdem.kernels.elements.viscoplastic_element_forces; ``tensile_factor`` (m,) the
    softening factor on sigma_T (a column of vp_history, ones for other schemes).
    """
    box = np.empty(4)
    n_nodes = x.shape[0]
    fragmenting = fracture[FR_ACTIVE] > 0.0
    for step in range(n_steps):
        travel = scalars[TRAVEL]
        speed_prev = scalars[INDENTER_SPEED]
        speed = 0.0
        if indenter[IND_PRESENT] > 0.0:
            speed = min(indenter[IND_SPEED], max(0.0, (indenter[IND_STOP] - travel) / dt))
        if viscoplastic:
            viscoplastic_element_forces(x, v, triangles, grad_n, area0, lam, mu, beta, dt, vp_params, soft_strain,
                                        soft_cohesion, soft_friction, soft_tensile, strain, vp_strain, vp_rate,
                                        vp_history, vp_work, stress, elem_force, elem_damping, damping_stress)
        else:
            element_forces(x, v, triangles, grad_n, area0, lam, mu, beta, dt, stress, elem_force, elem_damping,
                           damping_stress)
        gather_node_forces(node_elem_ptr, node_elem_id, node_elem_corner, elem_force, node_force)
        for i in range(n_nodes):
            contact_force[i, 0] = 0.0
            contact_force[i, 1] = 0.0
        fx = 0.0
        fy = 0.0
        stored = 0.0
        if indenter[IND_PRESENT] > 0.0 and indenter[IND_BONDED] == 0.0 and indenter[IND_CUSHIONED] == 0.0:
            box[0] = indenter[IND_XMIN]
            box[1] = indenter[IND_XMAX]
            box[2] = indenter[IND_BOTTOM] - travel
            box[3] = box[2] + indenter[IND_HEIGHT]
            fx, fy, stored_indenter, dissipated = indenter_contact(
                x, boundary_nodes, node_face_ptr, node_face_ids, faces, indenter_face_length, box,
                normal_stiffness, shear_stiffness, friction, adhesion, indenter_shear, contact_force)
            stored += stored_indenter
            scalars[FRICTION_ENERGY] += dissipated
        if face_contact_on:
            stored_faces, dissipated = face_contact(
                x, faces, face_body, boundary_nodes, node_face_ptr, node_face_ids, face_length, candidate_ptr,
                candidate_face, group_end, group_start, group_stop, entry_corner, entry_mask, normal_stiffness,
                shear_stiffness, friction, adhesion, depth_limit, slot_face, slot_spring, contact_force,
                contact_lane_force, contact_quantum)
            stored += stored_faces
            scalars[FRICTION_ENERGY] += dissipated
        if cushion_nodes.shape[0] > 0:
            fx_cushion, fy_cushion, stored_cushion = cushion_forces(x, cushion_nodes, cushion, travel, contact_force)
            fx += fx_cushion
            fy += fy_cushion
            stored += stored_cushion
        scalars[CONTACT_ENERGY] = stored
        update_nodes(x, v, node_force, contact_force, mass, alpha, gravity_x, gravity_y, dof_kind,
                     0.0, -speed, dt, reaction, node_damping)
        if indenter[IND_PRESENT] > 0.0 and indenter[IND_BONDED] > 0.0:
            for k in range(driven_nodes.shape[0]):
                i = driven_nodes[k]
                if dof_kind[i, 0] == DRIVEN:
                    fx += reaction[i, 0]
                if dof_kind[i, 1] == DRIVEN:
                    fy += reaction[i, 1]
        power_plus = -fy * speed
        scalars[EXTERNAL_WORK] += 0.5 * dt * (-fy * speed_prev + power_plus)
        scalars[POWER_PLUS] = power_plus
        scalars[INDENTER_FX] = fx
        scalars[INDENTER_FY] = fy
        scalars[INDENTER_SPEED] = speed
        scalars[TRAVEL] = travel + speed * dt
        scalars[TIME] += dt
        if fragmenting:
            failing = evaluate_criteria(stress, tensile_strength, tensile_factor, compressive_strength, crack_after,
                                        scalars[TIME] - dt, fracture[FR_KP], fracture[FR_SHEAR_OFFSET], True, True,
                                        fracture[FR_TENSILE_STATES_ONLY] > 0.0, np.int64(fracture[FR_SEED]),
                                        first_step + step, mode, ratio, plane_angle)
            if failing > 0:
                return step + 1, ELEMENTS_FAILED
        if face_contact_on and moved_more_than(x, build_nodes, build_x, 0.5 * skin):
            return step + 1, CONTACT_REBUILD
    return n_steps, RAN_ALL_STEPS
