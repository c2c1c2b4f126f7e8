"""All contact forces of one configuration, as the step applies them and as crack insertion
evaluates their energy: the rigid indenter, the rigid platens, contact between bodies, and the
cushion springs of a disc's cushioned jaws."""

from numba import njit

from fragdem.contact.indenter import indenter_contact
from fragdem.contact.nearest import face_contact
from fragdem.contact.platens import platen_contacts
from fragdem.kernels.cushion import cushion_forces
from fragdem.kernels.enumerations import FRICTION_ENERGY, RIGID_INDENTER
from fragdem.kernels.options import JIT_FLAGS


@njit(inline="always", **JIT_FLAGS)
def contact_forces(x, travel, contact, law, loading, contact_force, scalars, box, platen_state):
    """Add every contact force at positions x (indenter travel ``travel`` [m], the platens where
    ``platen_state`` (P, N_PLATEN) puts them) to contact_force (n, 2), which the caller zeroes
    (``box`` (4,) is scratch for the indenter's and platens' rectangles); add the frictional
    dissipation of the step to scalars[FRICTION_ENERGY]; write each platen's force on the model
    into platen_state (fragdem.contact.platens); return (fx, fy, stored): the force of the
    indenter (or upper jaw) on the model [N/m] and the energy stored in all contact springs [J/m].

    ``contact`` (fragdem.kernels.bundles.Contact), ``law`` (ContactLaw) and ``loading``
    (Loading) as the step has them. The shear histories in ``contact`` are advanced in place:
    an evaluation that must leave the state alone passes copies. The order of the terms (the
    indenter, the platens, the bodies, the cushions) is fixed, so the sums are reproducible."""
    fx = 0.0
    fy = 0.0
    stored = 0.0
    if loading.indenter_kind == RIGID_INDENTER:
        box[0] = loading.xmin
        box[1] = loading.xmax
        box[2] = loading.bottom - travel
        box[3] = box[2] + loading.height
        fx, fy, stored_indenter, dissipated = indenter_contact(
            x, contact.boundary_nodes, contact.node_face_range, contact.node_face_ids, contact.faces,
            contact.indenter_face_length, box, law.normal_stiffness, law.shear_stiffness, law.friction,
            law.adhesion, contact.indenter_shear, contact_force)
        stored += stored_indenter
        scalars[FRICTION_ENERGY] += dissipated
    if loading.platen_box.shape[0] > 0:
        stored_platens, dissipated = platen_contacts(x, contact, law, loading, platen_state, contact_force, box)
        stored += stored_platens
        scalars[FRICTION_ENERGY] += dissipated
    if contact.bodies_touch:
        plan = contact.plan
        stored_faces, dissipated = face_contact(
            x, contact.faces, contact.face_body, contact.boundary_nodes, contact.node_face_range,
            contact.node_face_ids, contact.face_length, contact.candidate_range, plan.face_ids, plan.group_end,
            plan.group_start, plan.group_stop, plan.entry_corner, plan.entry_mask, law.normal_stiffness,
            law.shear_stiffness, law.friction, law.adhesion, law.depth_limit, contact.slot_face,
            contact.slot_spring, contact_force, contact.lane_force, contact.quantum,
            contact.faces_used, contact.nodes_used)
        stored += stored_faces
        scalars[FRICTION_ENERGY] += dissipated
    if loading.cushion_nodes.shape[0] > 0:
        fx_cushion, fy_cushion, stored_cushion = cushion_forces(x, loading.cushion_nodes, loading.cushion, travel,
                                                                contact_force)
        fx += fx_cushion
        fy += fy_cushion
        stored += stored_cushion
    return fx, fy, stored
