"""Gymnasium environments of the TVC-AV: one batched engine, the single env and the vector env.

``TvcEnv`` (``single.py``) is ``gymnasium.Env``; ``TvcVectorEnv`` (``vector.py``) is a native
``gymnasium.vector.VectorEnv``; both are the same ``engine.Engine`` (N = 1 and N). Importing
``tvc_gym`` registers ``TvcGym/AttitudeTracking-v0`` and ``TvcGym/Hover-v0``. See docs/envs.md.
"""

from tvc_gym.envs._cache import invalidate_stale_env_cache

invalidate_stale_env_cache()
