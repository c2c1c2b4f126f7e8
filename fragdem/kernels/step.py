"""The explicit step, compiled as one loop so the Python time loop only sees events.

Per step n (state x_n, v_{n-1/2}):
  1. element forces and stress at x_n (stiffness damping with v_{n-1/2});
  2. gather to nodes; 3. indenter contact at x_n;
  4. central-difference update to v_{n+1/2}, x_{n+1}; reactions of constrained dofs;
  5. indenter work W += dt/2 F_n . (V_{n-1/2} + V_{n+1/2}) (leapfrog-consistent).
"""

from numba import njit

from fragdem.contact.indenter import indenter_contact
from fragdem.kernels.elements import element_forces, gather_node_forces
from fragdem.kernels.enumerations import DRIVEN
from fragdem.kernels.nodes import update_nodes
from fragdem.kernels.options import JIT_FLAGS
from fragdem.state import (CONTACT_ENERGY, EXTERNAL_WORK, FRICTION_ENERGY, INDENTER_FX, INDENTER_FY,
                           INDENTER_SPEED, POWER_PLUS, TIME, TRAVEL)

import numpy as np

# Slots of the indenter parameter vector
IND_PRESENT, IND_BONDED, IND_XMIN, IND_XMAX, IND_BOTTOM, IND_HEIGHT, IND_SPEED, IND_STOP = range(8)
N_INDENTER = 8


@njit(**JIT_FLAGS)
def advance(n_steps, dt, x, v, triangles, grad_n, area0, lam, mu, alpha, beta, gravity, mass,
            node_elem_ptr, node_elem_id, node_elem_corner, dof_kind, driven_nodes,
            contact_nodes, tributary_length, normal_stiffness, shear_stiffness, friction, adhesion,
            indenter, stress, elem_force, node_force, contact_force, reaction, elem_damping,
            node_damping, shear_traction, scalars):
    """Advance ``n_steps`` explicit steps in place. Arrays as in fragdem.state.State and
    fragdem.model.Model; ``indenter`` is the (N_INDENTER,) float64 parameter vector and
    ``driven_nodes`` the (j,) int64 nodes tied to a bonded indenter."""
    box = np.empty(4)
    for _ in range(n_steps):
        travel = scalars[TRAVEL]
        speed_prev = scalars[INDENTER_SPEED]
        speed = 0.0
        if indenter[IND_PRESENT] > 0.0:
            speed = min(indenter[IND_SPEED], max(0.0, (indenter[IND_STOP] - travel) / dt))
        element_forces(x, v, triangles, grad_n, area0, lam, mu, beta, dt, stress, elem_force, elem_damping)
        gather_node_forces(node_elem_ptr, node_elem_id, node_elem_corner, elem_force, node_force)
        fx = 0.0
        fy = 0.0
        if indenter[IND_PRESENT] > 0.0 and indenter[IND_BONDED] == 0.0:
            box[0] = indenter[IND_XMIN]
            box[1] = indenter[IND_XMAX]
            box[2] = indenter[IND_BOTTOM] - travel
            box[3] = box[2] + indenter[IND_HEIGHT]
            fx, fy, stored, dissipated = indenter_contact(
                x, v, contact_nodes, tributary_length, box, 0.0, -speed_prev, normal_stiffness,
                shear_stiffness, friction, adhesion, dt, shear_traction, contact_force)
            scalars[CONTACT_ENERGY] = stored
            scalars[FRICTION_ENERGY] += dissipated
        update_nodes(x, v, node_force, contact_force, mass, alpha, gravity, dof_kind,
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
