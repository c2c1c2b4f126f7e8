"""Named integer codes shared by kernels and the model build (no numba import here)."""

# Degree-of-freedom kinds (Model.dof_kind)
FREE = 0
"""Degree of freedom moves under the forces."""
FIXED = 1
"""Degree of freedom held at zero velocity (bonded base, rollers, fixed sides)."""
DRIVEN = 2
"""Degree of freedom moved at the indenter velocity (bonded indenter)."""
PRESCRIBED = 3
"""Degree of freedom moved at its own prescribed velocity (a velocity condition on a group,
fragdem.kernels.conditions): the target is read per node from ``Conditions.prescribed``."""

# Fracture modes (criteria output, edge states, element states)
NO_FAILURE = 0
"""Criterion not met."""
FAIL_TENSILE = 1
"""Tensile criterion s_max >= sigma_T(A) (eq 10)."""
FAIL_SHEAR = 2
"""Compressive (shear) Mohr-Coulomb criterion (eq 7)."""

# Edge states (Topology.edge_state, int8). The crack codes equal the failure modes above, so a
# criterion's mode can be written to an edge unchanged.
INTACT = 0
"""Edge is uncracked: its two elements are bonded and share both end nodes."""
CRACK_TENSILE = 1
"""Edge cracked by the tensile criterion (eq 10)."""
CRACK_SHEAR = 2
"""Edge cracked by the compressive (shear) criterion (eq 7)."""

# Slots of the viscoplastic parameter vector (fragdem.kernels.viscoplastic)
VP_FLUIDITY = 0          # gamma [1/s]
VP_FLOW = 1              # FLOW_POWER or FLOW_EXPONENTIAL
VP_EXPONENT = 2          # N or M
VP_OMEGA = 3             # Omega of eq 15
VP_F0 = 4                # F0 = c cos(phi) at the peak [Pa]
VP_CUTOFF = 5            # tension cut-off sigma_T [Pa], inf for none
VP_COMPRESSIVE_ONLY = 6  # 1: flow only where both in-plane principal stresses are compressive
VP_COHESION = 7          # peak c [Pa]
VP_SIN_PHI = 8           # sin and cos of the peak friction angle
VP_COS_PHI = 9
N_VP = 10

# Columns of the per-element viscoplastic history (State.vp_history)
VH_EFFECTIVE = 0         # effective viscoplastic strain
VH_DISSIPATION = 1       # viscoplastic dissipation per unit volume [J/m^3]
VH_TENSILE_FACTOR = 2    # softening factor on the tensile strength
N_VH = 3

# Flow functions (eq 4)
FLOW_POWER = 0
"""Phi = (F/F0)^N."""
FLOW_EXPONENTIAL = 1
"""Phi = exp(M F/F0) - 1."""

# Columns of the per-element scratch rows of the Omega > 0 update (State.vp_work): rows are
# indexed rather than arrays allocated, since heap allocation inside the parallel element loop
# costs more than the arithmetic
W_JAC = 0         # H, 4 x 4 row-major
W_SYSTEM = 16     # D^-1 + Omega dt H, 4 x 4 row-major, overwritten by the elimination
W_RHS = 32        # right-hand side, then dsigma
N_WORK = 36

# Columns of the per-node data of the cushioned jaws of a disc (fragdem.kernels.cushion)
CU_STIFFNESS = 0  # k_i [N/m per m thickness]
CU_NX = 1         # outward unit normal n_i at the reference position
CU_NY = 2
CU_OFFSET = 3     # X_i . n_i [m]
CU_UPPER = 4      # 1.0 on the upper jaw (the indenter), 0.0 on the lower
N_CUSHION = 5

# Slots of State.scalars, the running scalars of a run (kernels and writers agree on them)
TIME = 0                # simulated time t_n [s]
TRAVEL = 1              # indenter travel at t_n [m]
EXTERNAL_WORK = 2       # work done on the layer by the indenter up to t_{n+1/2} [J/m]
FRICTION_ENERGY = 3     # frictional dissipation [J/m]
INDENTER_FX = 4         # force of the indenter on the layer at the last step [N/m]
INDENTER_FY = 5
CONTACT_ENERGY = 6      # energy stored in contact springs at the last step [J/m]
POWER_PLUS = 7          # last step's indenter power with v_{n+1/2}: W(t_n) = W - dt/2 POWER_PLUS
INDENTER_SPEED = 8      # indenter speed during the last step [m/s]
INSERTION_ENERGY = 9    # contact energy removed by crack insertions at fixed positions [J/m]
N_SCALARS = 10

# Slots of State.ledger, the running energy terms of the boundary conditions
# (fragdem.kernels.conditions); each *_PLUS slot is the last step's power with v_{n+1/2}, which
# the snapshot takes off (dt/2 of it) to report the term at t_n, as for EXTERNAL_WORK
LOAD_WORK = 0            # work of the tractions and pressures up to t_{n+1/2} [J/m]
LOAD_POWER_PLUS = 1
VELOCITY_WORK = 2        # work of the prescribed velocities (their reactions) up to t_{n+1/2} [J/m]
VELOCITY_POWER_PLUS = 3
ABSORBED_ENERGY = 4      # energy taken out by the absorbing dashpots up to t_{n+1/2} [J/m]
ABSORBED_POWER_PLUS = 5
N_LEDGER = 6

# Columns of the per-platen state (State.platen_state; fragdem.platens): a platen's rectangle at
# t_n is its rectangle at t = 0 moved by (PL_DX, PL_DY)
PL_DX = 0                # displacement at t_n [m]
PL_DY = 1
PL_VX = 2                # velocity during the last step, V_{n-1/2} before a step [m/s]
PL_VY = 3
PL_FX = 4                # force of the platen on the model at the last step [N/m]
PL_FY = 5
PL_WORK = 6              # its work on the model up to t_{n+1/2} [J/m]
PL_POWER_PLUS = 7        # last step's power with V_{n+1/2}: W(t_n) = PL_WORK - dt/2 PL_POWER_PLUS
N_PLATEN = 8

# How a platen's velocity is set (fragdem.kernels.bundles.Loading.platen_control)
PLATEN_VELOCITY = 0
"""Prescribed: velocity x factor(t) of its history."""
PLATEN_SERVO = 1
"""Force-controlled: a servo on the error between the target and the measured force along its
direction (fragdem.contact.platens.servo_speed)."""

# Columns of a platen's servo table (Loading.platen_servo; zeros for a velocity-controlled platen)
SERVO_FORCE = 0          # target force at history factor 1 [N/m]
SERVO_RATE = 1           # target force rate [N/m/s]: target(t) = force x factor(t) + rate x t
SERVO_GAIN = 2           # g of v = g (target - F . d) [m/s per N/m]
SERVO_MAX_SPEED = 3      # cap on |v| [m/s]
SERVO_DX = 4             # unit direction d along which it pushes (its force on the model F . d > 0)
SERVO_DY = 5
N_SERVO = 6

SHEAR_SLOTS = 4
"""Contacts (one per touched body) and shear-history slots per boundary node for node-to-face
contact: a node where several fragments meet touches several of them at once."""

# How the indenter acts on the model (fragdem.kernels.bundles.Loading.indenter_kind)
NO_INDENTER = 0
"""No indenter: nothing loads the top surface."""
RIGID_INDENTER = 1
"""A rigid rectangle in penalty contact with friction (fragdem.contact.indenter)."""
BONDED_INDENTER = 2
"""The nodes under the indenter are driven at its velocity (DRIVEN dofs); the force is their reaction."""
CUSHIONED_INDENTER = 3
"""The upper jaw of a disc, through compression-only cushion springs (fragdem.kernels.cushion)."""

# Why the compiled loop (fragdem.integrator.step.advance) returned
RAN_ALL_STEPS = 0
ELEMENTS_FAILED = 1
"""An element met a fracture criterion: the caller inserts cracks before the next step."""
CONTACT_REBUILD = 2
"""A watched node moved more than half the Verlet skin: the candidate lists are rebuilt."""
CRACKS_SEPARATED = 3
"""Cohesive cracks fully softened: the caller retires them and relabels the fragments."""

# Columns of the per-call face table of the body-contact narrow phase (fragdem.contact.nearest)
GEO_AX, GEO_AY, GEO_DX, GEO_DY, GEO_DD, GEO_LENGTH, GEO_NX, GEO_NY = range(8)
N_GEO = 8
# Columns of a contact row's own-face table (fragdem.contact.nearest)
OWN_LENGTH, OWN_REFERENCE, OWN_NX, OWN_NY, OWN_UX, OWN_UY = range(6)
N_OWN = 6

# Cohesive laws of [fracture.cohesive] (fragdem.fracture.cohesive)
COHESIVE_LINEAR = 0
"""Linear softening from the failure traction (Camacho & Ortiz 1996)."""
COHESIVE_MUNJIZA = 1
"""The Evans-Marathe softening curve of Munjiza's Y2D joint elements."""

# Columns of the per-edge cohesive table (Cohesive.table)
COH_STRENGTH = 0      # sigma_c, the effective traction at failure [Pa]
COH_WIDTH = 1         # the softening width w: opening from the peak to zero traction [m]
COH_PEAK_A = 2        # largest effective opening s_max reached at end a [m]
COH_PEAK_B = 3        # the same at end b [m]
COH_LENGTH = 4        # reference length of the edge [m]
N_COH = 5
