"""The one numba decorator every physics kernel uses, and the guard that keeps its cache honest.

- ``cache=True`` keeps compile time out of every run after the first.
- ``inline="always"`` inlines every kernel into its caller at numba-IR level, so the composed
  per-substep kernel is optimized as one function (measured: 1.6x faster control steps than
  relying on LLVM's own inlining).
- ``error_model="numpy"`` lets a division by zero give inf/NaN (caught by the simulator's
  divergence checks) instead of raising inside a kernel, and avoids the checks' cost.
- ``fastmath`` stays off: results are bit-for-bit reproducible and NaN checks keep working.
- ``NUMBA_DISABLE_JIT=1`` turns every kernel into plain Python.

numba keys each cached function on its own source file only, so a cached caller that inlined an
edited callee would run stale code. ``invalidate_stale_cache`` (called on import of
``tvc_gym.physics``) hashes all physics sources and drops this package's numba cache when the
hash changes.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numba

jit = numba.njit(cache=True, error_model="numpy", inline="always")
"""Decorator for scalar and batched kernels (``@jit``)."""

jit_outlined = numba.njit(cache=True, error_model="numpy")
"""For a large kernel called from several drivers: compiled once, called (not inlined)."""

jit_parallel = numba.njit(cache=True, error_model="numpy", parallel=True)
"""Decorator for batched drivers that loop over vehicles with ``numba.prange``."""

_STAMP = "tvc_gym_kernels.sha256"


def invalidate_stale_cache(package_dir: Path | None = None) -> bool:
    """Delete this package's numba cache files if any physics source changed since they were made.

    Args:
        package_dir: the ``tvc_gym/physics`` directory (default: this module's directory).

    Returns:
        True if stale cache files were removed. Unwritable install directories are left alone
        (numba then falls back to its user-wide cache location).
    """
    directory = Path(__file__).parent if package_dir is None else package_dir
    digest = hashlib.sha256()
    for source in sorted(directory.glob("*.py")):
        digest.update(source.name.encode())
        digest.update(source.read_bytes())
    cache_dir = directory / "__pycache__"
    stamp = cache_dir / _STAMP
    current = digest.hexdigest()
    try:
        if stamp.is_file() and stamp.read_text() == current:
            return False
        removed = False
        if cache_dir.is_dir():
            for cached in (*cache_dir.glob("*.nbi"), *cache_dir.glob("*.nbc")):
                cached.unlink(missing_ok=True)
                removed = True
        cache_dir.mkdir(exist_ok=True)
        stamp.write_text(current)
        return removed
    except OSError:
        return False
