"""Keep the numba cache of the env kernels honest.

The env kernels inline physics kernels (``@jit`` is ``inline="always"``), and numba keys a cached
function on its own source file only. ``tvc_gym.physics`` guards its own modules; this guard drops
the cached env kernels whenever any physics or env source changes (a coarse but safe rule: the env
kernels are small and recompile in seconds).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

_STAMP = "tvc_gym_env_kernels.sha256"


def invalidate_stale_env_cache(envs_dir: Path | None = None) -> bool:
    """Delete ``envs/__pycache__/*.nbi|*.nbc`` if a physics or env source changed; True if so."""
    envs = Path(__file__).parent if envs_dir is None else envs_dir
    digest = hashlib.sha256()
    for directory in (envs.parent / "physics", envs):
        for path in sorted(directory.rglob("*.py")):  # subpackages included (physics/wind/...)
            digest.update(path.relative_to(directory).as_posix().encode())
            digest.update(path.read_bytes())
    current = digest.hexdigest()
    cache = envs / "__pycache__"
    stamp = cache / _STAMP
    try:
        if stamp.is_file() and stamp.read_text() == current:
            return False
        removed = False
        if cache.is_dir():
            for cached in (*cache.glob("*.nbi"), *cache.glob("*.nbc")):
                cached.unlink(missing_ok=True)
                removed = True
        cache.mkdir(exist_ok=True)
        stamp.write_text(current)
        return removed
    except OSError:
        return False
