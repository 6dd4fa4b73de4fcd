"""The one numba decorator every physics kernel uses.

``cache=True`` keeps compile time out of every run after the first; ``error_model="numpy"`` lets a
division by zero give inf/NaN (caught by the simulator's divergence checks) instead of raising from
inside a kernel, and avoids the checks' cost. ``fastmath`` stays off: results are bit-for-bit
reproducible and NaN tests keep working. ``NUMBA_DISABLE_JIT=1`` turns every kernel into plain Python.
"""

from __future__ import annotations

import numba

jit = numba.njit(cache=True, error_model="numpy")
"""Decorator for scalar and batched kernels (``@jit``)."""

jit_parallel = numba.njit(cache=True, error_model="numpy", parallel=True)
"""Decorator for batched drivers that loop over vehicles with ``numba.prange``."""
