"""The docs/clients.md recipes, each run for a few hundred steps: CleanRL, sb3-contrib, RLlib.

CleanRL is a script, not a package: ``cleanrl/ppo_continuous_action.py`` is its
``ppo_continuous_action.py`` (MIT, ``cleanrl/LICENSE``) with the diff docs/clients.md shows, run
here as a user runs it, in a subprocess with only ``--env-id`` and sizes on the command line.
RLlib (``ray[rllib]``, the ``rllib`` extra) is not in the dev install; its test skips without it.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import tvc_gym  # noqa: F401
from tvc_gym.training.sb3_vecenv import Sb3VecEnv

CLEANRL = Path(__file__).parent / "cleanrl" / "ppo_continuous_action.py"
SHORT = {"termination": {"episode_s": 0.3}, "observation": {"source": "true"}}


def test_cleanrl_ppo_continuous_action_runs_on_the_native_vector_env(tmp_path):
    """CleanRL's PPO, its env id the only argument about the env: 2 iterations x 4 envs x 512
    steps (every episode ends by 1000 steps); the returns it logs come from gymnasium's vector
    RecordEpisodeStatistics, i.e. from ``info["episode"]``."""
    pytest.importorskip("tyro", reason="CleanRL's script parses its arguments with tyro")
    command = [
        sys.executable, str(CLEANRL), "--env-id", "TvcGym/Hover-v0",
        "--num-envs", "4", "--num-steps", "512", "--total-timesteps", "4096",
        "--num-minibatches", "4", "--update-epochs", "2", "--no-cuda",
    ]  # fmt: skip
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    done = subprocess.run(
        command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr[-3000:]
    sps = re.findall(r"^SPS: (\d+)$", done.stdout, flags=re.MULTILINE)
    assert len(sps) == 2, done.stdout[-2000:]  # one line per iteration
    returns = re.findall(r"episodic_return=(-?[\d.]+)", done.stdout)
    assert len(returns) >= 4, done.stdout[-2000:]
    assert list((tmp_path / "runs").rglob("events.out.tfevents.*"))  # its tensorboard log


@pytest.mark.parametrize("algorithm", ["RecurrentPPO", "TQC"])
def test_sb3_contrib_runs_on_the_adapter(algorithm):
    """sb3-contrib's RecurrentPPO and TQC learn on ``Sb3VecEnv`` unchanged (a few hundred steps)."""
    sb3_contrib = pytest.importorskip("sb3_contrib", reason="the dev extra installs sb3-contrib")
    import torch

    torch.set_num_threads(1)
    venv = Sb3VecEnv(gym.make_vec("TvcGym/Hover-v0", num_envs=4, overrides=SHORT))
    from stable_baselines3.common.vec_env import VecMonitor

    venv = VecMonitor(venv)
    if algorithm == "RecurrentPPO":
        model = sb3_contrib.RecurrentPPO(
            "MlpLstmPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu"
        )
    else:
        model = sb3_contrib.TQC(
            "MlpPolicy", venv, learning_starts=64, batch_size=64, seed=0, device="cpu"
        )
    model.learn(256)
    assert model.num_timesteps >= 256
    assert len(model.ep_info_buffer) > 0  # VecMonitor's info["episode"]: 30-step episodes ended


def rllib_episodes(mode: AutoresetMode):
    """(PPO training result, sampled episodes) of RLlib's PPO on the native vector env."""
    import ray
    from ray.rllib.algorithms.ppo import PPOConfig

    ray.init(num_cpus=1, include_dashboard=False)
    try:
        config = (
            PPOConfig()
            .environment(
                "TvcGym/Hover-v0",
                env_config={"autoreset_mode": mode, "overrides": SHORT},
            )
            .env_runners(
                num_env_runners=0, num_envs_per_env_runner=4,
                gym_env_vectorize_mode=gym.VectorizeMode.VECTOR_ENTRY_POINT,
            )
            .training(train_batch_size_per_learner=256, minibatch_size=64, num_epochs=1)
        )  # fmt: skip
        algo = config.build_algo()
        result = algo.train()
        runner = algo.env_runner_group.local_env_runner
        episodes = runner.sample(num_timesteps=240, force_reset=True)
        algo.stop()
    finally:
        ray.shutdown()
    return result, episodes


def misrecorded_steps(episodes) -> int:
    """Steps whose stored next observation is not the one the stored action led to.

    The reference is the env's own ``previous_action`` field: the clipped action of the step
    that produced the observation (zero in a reset observation), so each episode's observation
    t + 1 must carry its action t, and an episode that starts with a reset a zero.
    """
    from tvc_gym.envs.single import TvcEnv

    columns = TvcEnv("hover", overrides=SHORT).observation_layout["previous_action"]
    bad = 0
    for e in episodes:
        obs, actions = e.get_observations(), e.get_actions()
        if e.t_started == 0:
            bad += int(np.any(obs[0][columns] != 0.0))
        want = np.clip(actions, -1.0, 1.0).astype(np.float32)
        bad += int(np.sum(np.any(np.abs(obs[1:, columns] - want) > 1e-6, axis=1)))
    return bad


def test_rllib_ppo_on_the_native_vector_env():
    """Row 3: RLlib's PPO (new API stack, ``gym_env_vectorize_mode=VECTOR_ENTRY_POINT``) on the
    native vector env in NEXT_STEP mode: one training iteration (30-step episodes, the env's
    truncation), then sampled episodes whose every stored transition is the env's own. With
    SAME_STEP RLlib would store each next episode's reset observation as the terminal one
    (``misrecorded_steps`` counts those)."""
    if os.environ.get("TVC_GYM_REQUIRE_RLLIB") == "1":  # make test-rllib: must run, never skip
        import ray.rllib  # noqa: F401
    pytest.importorskip("ray.rllib", reason="ray[rllib] is not installed (make test-rllib runs it)")
    result, episodes = rllib_episodes(AutoresetMode.NEXT_STEP)
    runners = result["env_runners"]
    assert runners["num_env_steps_sampled_lifetime"] >= 256
    assert runners["episode_len_min"] == runners["episode_len_max"] == 30
    assert sum(e.is_done for e in episodes) >= 4
    assert misrecorded_steps(episodes) == 0
