"""Physics core of tvc-gym: batched numba kernels; never imports gymnasium, torch or SB3."""

from tvc_gym.physics.compile_notice import install as _install_compile_notice
from tvc_gym.physics.jit import invalidate_stale_cache

invalidate_stale_cache()
_install_compile_notice()
