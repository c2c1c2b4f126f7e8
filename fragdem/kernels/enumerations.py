"""Named integer codes shared by kernels and the model build (no numba import here)."""

# Degree-of-freedom kinds (Model.dof_kind)
FREE = 0
"""Degree of freedom moves under the forces."""
FIXED = 1
"""Degree of freedom held at zero velocity (bonded base, rollers, fixed sides)."""
DRIVEN = 2
"""Degree of freedom moved at the indenter velocity (bonded indenter)."""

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
