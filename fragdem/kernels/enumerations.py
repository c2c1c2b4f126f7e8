"""Named integer codes shared by kernels and the model build (no numba import here)."""

# Degree-of-freedom kinds (Model.dof_kind)
FREE = 0
"""Degree of freedom moves under the forces."""
FIXED = 1
"""Degree of freedom held at zero velocity (bonded base, rollers, fixed sides)."""
DRIVEN = 2
"""Degree of freedom moved at the indenter velocity (bonded indenter)."""
