"""The reward curriculum: its schedule, and that it reaches the training env's compiled step."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import tvc_gym  # noqa: F401  (registers the ids)
from tvc_gym.training.curriculum import RewardCurriculum, scheduled_scale_deg


def test_schedule_is_linear_then_holds():
    assert scheduled_scale_deg(0, 20.0, 5.0, 1000) == 20.0
    assert scheduled_scale_deg(500, 20.0, 5.0, 1000) == pytest.approx(12.5)
    assert scheduled_scale_deg(1000, 20.0, 5.0, 1000) == 5.0
    assert scheduled_scale_deg(10**9, 20.0, 5.0, 1000) == 5.0
    assert scheduled_scale_deg(3, 20.0, 5.0, 0) == 5.0  # off


def test_curriculum_changes_the_training_reward():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    from tvc_gym.training.sb3_vecenv import Sb3VecEnv

    overrides = {"reward": {"attitude": 1.0, "attitude_scale_deg": 5.0}}
    env = gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=4, overrides=overrides)
    venv = VecMonitor(Sb3VecEnv(env))
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0,
                policy_kwargs={"net_arch": [8]})  # fmt: skip
    curriculum = RewardCurriculum(20.0, steps=1024)
    model.learn(256, callback=curriculum)
    assert curriculum.end_deg == 5.0  # the env's own scale
    engine = env.unwrapped.engine
    expected = scheduled_scale_deg(128, 20.0, 5.0, 1024)  # set at the last rollout's start
    assert engine.attitude_reward_scale_rad() == pytest.approx(math.radians(expected))
    # the compiled step reads it: a broad scale costs less for the same state
    env.reset(seed=3)
    _, _, _, _, broad = env.step(np.zeros((4, 4), np.float32))
    engine.set_attitude_reward_scale(math.radians(5.0))
    env.reset(seed=3)
    _, _, _, _, sharp = env.step(np.zeros((4, 4), np.float32))
    assert np.all(sharp["reward_attitude"] < broad["reward_attitude"])
    with pytest.raises(ValueError, match="attitude reward scale"):
        engine.set_attitude_reward_scale(0.0)
    venv.close()
