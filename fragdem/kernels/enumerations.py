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
