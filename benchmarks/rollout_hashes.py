"""Bit-for-bit fingerprint of the envs: hashes of seeded random-action rollouts.

For each configuration, 64 sub-envs of the native vector env are reset with seed 0 and stepped
400 times with uniform random actions drawn from ``np.random.default_rng(1)`` (same-step
autoreset included). The SHA-256 of the observations, rewards, termination and truncation flags
and the true states of every step is printed, first 16 hex digits. A refactor that claims to
change nothing must print the same three lines before and after.

Usage:
    python benchmarks/rollout_hashes.py
"""

from __future__ import annotations

import hashlib

import gymnasium as gym
import numpy as np

import tvc_gym  # noqa: F401  (registers the ids)

CONFIGURATIONS = {
    "attitude_estimated": ("TvcGym/AttitudeTracking-v0", {}),
    "attitude_true_train_moderate": (
        "TvcGym/AttitudeTracking-v0",
        {
            "observation": {"source": "true"},
            "randomization": "train",
            "wind": {"turbulence": {"model": "dryden", "intensity": "moderate"}},
        },
    ),
    "hover_estimated_eval": ("TvcGym/Hover-v0", {"randomization": "eval"}),
}
NUM_ENVS = 64
STEPS = 400


def rollout_hash(env_id: str, overrides: dict) -> str:
    """SHA-256 (16 hex digits) of one seeded random-action rollout of the vector env."""
    envs = gym.make_vec(env_id, num_envs=NUM_ENVS, overrides=overrides)
    rng = np.random.default_rng(1)
    digest = hashlib.sha256()
    obs, infos = envs.reset(seed=0)
    digest.update(np.ascontiguousarray(obs).tobytes())
    shape = (NUM_ENVS, *envs.single_action_space.shape)
    for _ in range(STEPS):
        actions = rng.uniform(-1.0, 1.0, shape).astype(np.float32)
        obs, rewards, terminated, truncated, infos = envs.step(actions)
        for array in (obs, rewards, terminated, truncated, infos["state"]):
            digest.update(np.ascontiguousarray(array).tobytes())
    envs.close()
    return digest.hexdigest()[:16]


def main() -> None:
    for name, (env_id, overrides) in CONFIGURATIONS.items():
        print(f"{name:32s} {rollout_hash(env_id, overrides)}")


if __name__ == "__main__":
    main()
