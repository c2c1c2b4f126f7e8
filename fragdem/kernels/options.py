"""The one place that sets numba compilation flags for every kernel.

``fastmath`` stays off on purpose: NaN checks in the solver must see NaNs, and results
must not depend on reassociation chosen by the compiler. ``cache`` keeps compiled kernels on
disk so the test suite and repeated runs do not pay compilation again.
"""

JIT_FLAGS = {"cache": True, "fastmath": False, "error_model": "numpy"}
"""Flags for serial kernels."""

PARALLEL_JIT_FLAGS = {**JIT_FLAGS, "parallel": True}
"""Flags for kernels with ``prange`` loops. Every such loop writes only its own slots
(gather, never scatter-add), so results are bitwise identical for any thread count."""
