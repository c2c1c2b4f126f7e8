"""The per-run arrays in named bundles, grouped the way the physics is, as the compiled step
(fragdem.integrator.step.advance) takes them.

numba passes a NamedTuple of arrays and scalars to a kernel as a typed tuple: a field is read
as ``nodes.x``, with no cost over a positional argument, and the kernel is compiled (and
cached on disk, since the classes are importable by name) once per combination of field
types. Fields that select a code path are typed (a bool, an int code of
fragdem.kernels.enumerations), never a float compared with 0.0. A bundle holds views of the
solver's arrays: the kernels write into them in place.

Shapes: n active nodes, m elements, B boundary rows (contact nodes), F faces, C candidates.
SI units per metre of thickness.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Nodes(NamedTuple):
    """The active node rows."""

    x: np.ndarray               # (n, 2) positions at t_n (after a step: t_{n+1}) [m]
    v: np.ndarray               # (n, 2) velocities at t_{n-1/2} [m/s]
    mass: np.ndarray            # (n,) lumped masses [kg/m]
    dof_kind: np.ndarray        # (n, 2) int8 FREE / FIXED / DRIVEN
    node_force: np.ndarray      # (n, 2) out: internal nodal forces [N/m]
    contact_force: np.ndarray   # (n, 2) out: contact forces [N/m]
    reaction: np.ndarray        # (n, 2) out: constraint reactions [N/m]
    node_damping: np.ndarray    # (n,) in/out: mass-damping dissipation [J/m]


class Elements(NamedTuple):
    """The elements, their node incidence and their per-step results."""

    triangles: np.ndarray        # (m, 3) int64 current node ids
    grad_n: np.ndarray           # (m, 3, 2) reference shape-function gradients [1/m]
    area0: np.ndarray            # (m,) reference areas [m^2]
    node_elem_range: np.ndarray  # (n, 2) int64 each node's incidences [start, stop) (element, corner)
    node_elem_id: np.ndarray     # int64
    node_elem_corner: np.ndarray  # int64
    stress: np.ndarray           # (m, 4) out: (xx, yy, zz, xy) [Pa]
    elem_force: np.ndarray       # (m, 3, 2) out: corner forces [N/m]
    elem_damping: np.ndarray     # (m,) in/out: stiffness-damping dissipation [J/m]
    damping_stress: np.ndarray   # (m, 5) in/out: last rotation (cos, sin) and damping stress
    initial_stress: np.ndarray   # (m, 4) in-situ stress S0 of each element [Pa] ((0, 4) without one)


class StepParameters(NamedTuple):
    """Constants of the step: time step, material, damping, gravity, and the element kernel."""

    dt: float              # [s]
    lam: float             # Lame constants [Pa]
    mu: float
    alpha: float           # mass-proportional damping [1/s]
    beta: float            # stiffness-proportional damping [s]
    gravity_x: float       # [m/s^2]
    gravity_y: float
    flows: bool            # elastic-viscoplastic element kernel (else the elastic one)
    prestressed: bool      # the elastic kernel with an initial stress (Elements.initial_stress)


class Viscoplastic(NamedTuple):
    """Viscoplastic state and parameters (fragdem.kernels.elements.viscoplastic_element_forces);
    arrays of the right types and no rows' worth of data for schemes without flow."""

    params: np.ndarray          # (N_VP,) VP_* slots
    soft_strain: np.ndarray     # (k,) softening table: effective vp strain,
    soft_cohesion: np.ndarray   # c [Pa],
    soft_friction: np.ndarray   # phi [rad],
    soft_tensile: np.ndarray    # sigma_T factor
    strain: np.ndarray          # (m, 3) rotated total strain of the last force evaluation
    vp_strain: np.ndarray       # (m, 4) rotated viscoplastic strain
    vp_rate: np.ndarray         # (m, 4) its rate [1/s]
    vp_history: np.ndarray      # (m, N_VH) VH_* columns
    vp_work: np.ndarray         # (m, N_WORK) scratch of the Omega > 0 update
    tensile_factor: np.ndarray  # (m,) the softening factor on sigma_T (a column of vp_history)


class EntryPlan(NamedTuple):
    """The entered-body plan of the candidate lists (fragdem.contact.plan.build_entry_plan)."""

    face_ids: np.ndarray       # (C,) int64 candidates grouped by body
    group_end: np.ndarray      # (C,) int64 per row and group: where the group's run ends
    group_start: np.ndarray    # int64 per row and group: its first entry
    group_stop: np.ndarray     # int64 per row and group: past its last entry
    entry_corner: np.ndarray   # (E, 3) int32 corners of each listed element
    entry_mask: np.ndarray     # (E, words) uint64 candidates whose face ends it is at


class Contact(NamedTuple):
    """Contact faces, boundary rows, candidate lists and contact histories."""

    bodies_touch: bool             # body-to-body contact is on (a crack or more than one body)
    boundary_nodes: np.ndarray     # (B,) int64 node of each row
    node_face_range: np.ndarray    # (B, 2) int64 each row's faces in node_face_ids: [start, stop)
    node_face_ids: np.ndarray      # int64
    faces: np.ndarray              # (F, 2) int64 node ids a -> b, the body on the left
    face_body: np.ndarray          # (F,) int64 fragment each face bounds
    face_length: np.ndarray        # (F,) reference lengths [m]
    indenter_face_length: np.ndarray  # (F,) reference lengths of outer faces, 0 for crack faces
    indenter_shear: np.ndarray     # (B, 3) in/out indenter stick point [m], side, stretch [m]
    platen_shear: np.ndarray       # (B, P, 3) in/out the same per platen (fragdem.platens)
    slot_face: np.ndarray          # (B, SHEAR_SLOTS) int64 in/out body-contact history: face,
    slot_spring: np.ndarray        # (B, SHEAR_SLOTS, 2) in/out (anchor, stretch [m])
    candidate_range: np.ndarray    # (B, 2) int64 each row's candidates in plan.face_ids: [start, stop)
    plan: EntryPlan
    lane_force: np.ndarray         # (T, n, 2) int64 scratch fixed-point force sums
    quantum: float                 # their unit [N/m]
    watched_nodes: np.ndarray      # (W,) int64 nodes whose moves ask for a candidate rebuild
    watched_x: np.ndarray          # (W, 2) their positions at the build [m]
    faces_used: np.ndarray         # int64: empty, or the faces an evaluation of some rows reads
    nodes_used: np.ndarray         # int64: empty, or the nodes it can push (face_contact)


class ContactLaw(NamedTuple):
    """The interface's penalty law (paper eqs 12-14) and the candidate lists' geometry."""

    normal_stiffness: float    # k_n [Pa/m]
    shear_stiffness: float     # k_s [Pa/m]
    friction: float            # mu_f
    adhesion: float            # c_f [Pa]
    depth_limit: float         # deepest accepted node-to-face penetration [m]
    skin: float                # Verlet skin [m]


class Loading(NamedTuple):
    """What drives the model: the indenter (or a disc's upper jaw), its cushions, and the rigid
    platens (fragdem.platens; no rows without)."""

    indenter_kind: int         # NO_INDENTER / RIGID_INDENTER / BONDED_INDENTER / CUSHIONED_INDENTER
    xmin: float                # indenter rectangle at zero travel [m]
    xmax: float
    bottom: float
    height: float
    speed: float               # downward speed [m/s]
    stop_travel: float         # travel at which it stops [m]
    driven_nodes: np.ndarray   # (j,) int64 nodes tied to a bonded indenter
    cushion_nodes: np.ndarray  # (c,) int64 nodes on cushioned jaws (empty without)
    cushion: np.ndarray        # (c, N_CUSHION) their springs
    platen_box: np.ndarray     # (P, 4) each platen's rectangle (xmin, xmax, ymin, ymax) at t = 0 [m]
    platen_velocity: np.ndarray  # (P, 2) its velocity at history factor 1 [m/s]
    platen_friction: np.ndarray  # (P,) its Coulomb coefficient mu_f
    platen_history_ptr: np.ndarray  # (P + 1,) int64 CSR of the platens' time histories (velocity or target force)
    platen_history_time: np.ndarray  # [s]
    platen_history_factor: np.ndarray
    platen_control: np.ndarray   # (P,) int64 PLATEN_VELOCITY / PLATEN_SERVO
    platen_servo: np.ndarray     # (P, N_SERVO) the servo's target, gain, speed cap and direction


class Fracture(NamedTuple):
    """Fracture criteria: constants, the fragments' strengths and the criteria's outputs."""

    active: bool                     # fragmenting scheme
    kp: float                        # tan^2(pi/4 + phi/2)
    shear_offset: float              # pi/4 - phi/2 [rad]
    seed: int                        # the run's seed (random plane sign, fragdem.kernels.criteria)
    tensile_states_only: bool        # the tensile criterion in tensile states only (flowing schemes)
    fragment: np.ndarray             # (m,) int64 label of each element's fragment
    tensile_strength: np.ndarray     # (m,) sigma_T(A) of each fragment label [Pa] (capacity m)
    compressive_strength: np.ndarray  # (m,) sigma_c(A) of each fragment label [Pa] (capacity m)
    crack_after: np.ndarray          # (m,) earliest time each element may crack [s]
    strength_factor: np.ndarray      # (m,) each element's factor on both strengths (ones: uniform)
    mode: np.ndarray                 # (m,) int8 out: failure mode of the last step
    ratio: np.ndarray                # (m,) out: overstress
    plane_angle: np.ndarray          # (m,) out: failure plane angle [rad]


class Cohesive(NamedTuple):
    """Cohesive cracks ([fracture.cohesive], fragdem.fracture.cohesive): the law, and per edge
    (rows by edge id, capacity every edge of the mesh) where its two sides' nodes are and the
    state of its traction-separation law."""

    active: bool                 # the deck has cohesive cracks
    law: int                     # COHESIVE_LINEAR / COHESIVE_MUNJIZA
    stiffness: float             # K [Pa/m]: the slope of the law below its peak
    beta: float                  # weight of the sliding in the effective opening
    edges: np.ndarray            # (C,) int64 the cracked edges not yet fully softened, in the order they cracked
    elements: np.ndarray         # (E, 2) int64 the elements on each edge (Topology.edge_elements)
    corners: np.ndarray          # (E, 4) int64 corners of ends a, b in the first element, then in the second
    table: np.ndarray            # (E, N_COH) float64 the law's state per edge (COH_* columns)
    softening: np.ndarray        # (S + 1,) the law's cumulative softening integral on [0, 1] (munjiza)
    energy: np.ndarray           # (3,) out: stored [J/m] and dissipated [J/m] in ``edges`` after the step,
                                 # and how many of them have fully softened


class Conditions(NamedTuple):
    """The boundary conditions on groups (fragdem.conditions) as the step applies them
    (fragdem.kernels.conditions): entries per current node, made again after every crack
    insertion; every array has no rows without conditions. Scratch arrays are written by the
    step and carry nothing between steps."""

    history_ptr: np.ndarray        # (H + 1,) int64 CSR of the time histories' points
    history_time: np.ndarray       # (P,) point times [s], increasing within a history
    history_factor: np.ndarray     # (P,) factors at them
    factor_now: np.ndarray         # (H,) scratch: factors at t_n (loads)
    factor_mid: np.ndarray         # (H,) scratch: factors at t_n + dt/2 (velocities)
    load_node: np.ndarray          # (K,) int64 node of each load entry
    load_force: np.ndarray         # (K, 2) its force at factor 1 [N/m]
    load_history: np.ndarray       # (K,) int64 its history
    load_applied: np.ndarray       # (K, 2) scratch: its force this step [N/m]
    velocity_node: np.ndarray      # (J,) int64 node of each prescribed dof (dof_kind PRESCRIBED)
    velocity_dof: np.ndarray       # (J,) int64 0 = x, 1 = y
    velocity_value: np.ndarray     # (J,) its velocity at factor 1 [m/s]
    velocity_history: np.ndarray   # (J,) int64 its history
    velocity_previous: np.ndarray  # (J,) scratch: its velocity before the step [m/s]
    prescribed: np.ndarray         # (n, 2) scratch: target velocities of PRESCRIBED dofs [m/s]
    dashpot_node: np.ndarray       # (D,) int64 nodes with absorbing dashpots, each once
    dashpot_matrix: np.ndarray     # (D, 3) their damping C (xx, xy, yy) [N s/m per m]
    dashpot_previous: np.ndarray   # (D, 2) scratch: their velocities before the step [m/s]
    rotated_node: np.ndarray       # (R,) int64 nodes with rotated constraints (fragdem.conditions_normals)
    rotated_normal: np.ndarray     # (R, 2) unit normal n of each one's frame; its tangent is (-n_y, n_x)
    rotated_held: np.ndarray       # (R, 2) int8 1 where v . n (column 0), v . t (column 1) is held
    rotated_value: np.ndarray      # (R, 2) that velocity at factor 1 [m/s]
    rotated_history: np.ndarray    # (R, 2) int64 its history
    rotated_previous: np.ndarray   # (R, 2) scratch: v_{n-1/2} (x, y) [m/s]
    rotated_position: np.ndarray   # (R, 2) scratch: x_n [m]
    rotated_damping: np.ndarray    # (R,) scratch: the node's mass-damping dissipation before the step [J/m]
    rotated_reaction: np.ndarray   # (R, 2) scratch: reaction along n and t [N/m]
    follower_first: np.ndarray     # (F,) int64 first end node of each edge under a follower pressure
    follower_second: np.ndarray    # (F,) int64 its second end node (the body on the left of first -> second)
    follower_pressure: np.ndarray  # (F,) pressure at factor 1 [Pa]
    follower_history: np.ndarray   # (F,) int64 its history
    follower_applied: np.ndarray   # (F, 2) scratch: the force on each end node this step [N/m]
    dashpot_rotated: np.ndarray    # (D,) int64 the rotated entry of each dashpot node, -1 where it has none
