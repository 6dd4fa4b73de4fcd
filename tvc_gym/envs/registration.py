"""Environment ids, registered with gymnasium on import of ``tvc_gym`` (STYLE rule 11).

Each id is one class configured by a preset (``tvc_gym.envs.config.PRESETS``); ``entry_point``
gives ``gym.make(id)`` the single env and ``vector_entry_point`` gives
``gym.make_vec(id, num_envs=N)`` the native vector env. Keyword arguments pass through:
``gym.make("TvcGym/Hover-v0", overrides={"randomization": "train"})``. No ``max_episode_steps``:
the time limit truncates inside the env (``termination.episode_s``), identically in both forms.
"""

from __future__ import annotations

import gymnasium as gym

ENV_IDS = {
    "TvcGym/AttitudeTracking-v0": "attitude_tracking",
    "TvcGym/Hover-v0": "hover",
}
"""Registered ids and their presets: the one table of env ids."""

PRESET_ENV_IDS = {preset: env_id for env_id, preset in ENV_IDS.items()}
"""The inverse of ``ENV_IDS``: preset (task) name -> registered id."""


def register_envs() -> None:
    """Register every id (idempotent: ids already registered are left alone)."""
    for env_id, preset in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="tvc_gym.envs.single:TvcEnv",
            vector_entry_point="tvc_gym.envs.vector:TvcVectorEnv",
            kwargs={"config": preset},
        )
