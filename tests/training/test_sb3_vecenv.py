"""The SB3 adapter: terminal observations, time-limit flags, the VecEnv API, a short PPO run."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecMonitor

import tvc_gym  # noqa: F401
from tvc_gym.training.sb3_vecenv import Sb3VecEnv

SHORT = {"termination": {"episode_s": 0.3}, "observation": {"source": "true"}}


def test_terminal_observation_and_time_limit_flags():
    venv = gym.make_vec("TvcGym/Hover-v0", num_envs=4, overrides=SHORT)
    adapter = Sb3VecEnv(venv)
    adapter.seed(3)
    obs = adapter.reset()
    assert obs.shape == (4, venv.single_observation_space.shape[0])
    rng = np.random.default_rng(0)
    truncations = terminations = 0
    for _ in range(80):
        actions = rng.uniform(-1, 1, (4, 4)).astype(np.float32)
        adapter.step_async(actions)
        obs, rewards, dones, infos = adapter.step_wait()
        assert rewards.dtype == np.float32 and dones.dtype == np.bool_ and len(infos) == 4
        for i in np.flatnonzero(dones):
            terminal = infos[i]["terminal_observation"]
            assert terminal.shape == obs[i].shape and not np.array_equal(terminal, obs[i])
            truncations += infos[i]["TimeLimit.truncated"]
            terminations += not infos[i]["TimeLimit.truncated"]
        for i in np.flatnonzero(~dones):
            assert "terminal_observation" not in infos[i]
    assert truncations >= 4  # 30-step episodes over 80 steps


def test_adapter_matches_the_vector_env_and_its_api():
    a = Sb3VecEnv(gym.make_vec("TvcGym/Hover-v0", num_envs=3, overrides=SHORT))
    b = gym.make_vec("TvcGym/Hover-v0", num_envs=3, overrides=SHORT)
    a.seed(9)
    assert np.array_equal(a.reset(), b.reset(seed=9)[0])
    actions = np.full((3, 4), 0.1, np.float32)
    a.step_async(actions)
    assert np.array_equal(a.step_wait()[0], b.step(actions)[0])
    assert a.get_attr("control_dt_s") == [0.01] * 3
    assert a.env_is_wrapped(gym.Wrapper) == [False] * 3
    with pytest.raises(ValueError, match="SAME_STEP"):
        Sb3VecEnv(gym.make_vec("TvcGym/Hover-v0", num_envs=2, vectorization_mode="sync"))


def test_short_ppo_run_completes(tmp_path, monkeypatch):
    monkeypatch.setenv("SB3_LOGDIR", str(tmp_path))  # SB3's logger makes its folder even unused
    torch.set_num_threads(1)
    overrides = {"termination": {"episode_s": 2.0}}
    venv = VecMonitor(Sb3VecEnv(gym.make_vec("TvcGym/Hover-v0", num_envs=8, overrides=overrides)))
    model = PPO("MlpPolicy", venv, n_steps=128, batch_size=256, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=2048)
    assert model.num_timesteps >= 2048
    assert len(model.ep_info_buffer) > 0  # episodes finished and were logged through the adapter
