"""Off-policy recipe keys (n_steps, SAC target_entropy and gSDE) reach the SB3 model; the shipped
recipes parse."""

from __future__ import annotations

from pathlib import Path

import pytest
from stable_baselines3.common.buffers import NStepReplayBuffer

from tvc_gym.config.reading import ConfigError
from tvc_gym.training.config import load_train_config, parse_train_config
from tvc_gym.training.factory import make_model, make_training_env

RECIPES = sorted((Path(__file__).parents[2] / "configs" / "train").glob("*.yaml"))

SAC = {
    "algorithm": "sac",
    "total_steps": 256,
    "env": {"id": "TvcGym/AttitudeTracking-v0", "num_envs": 2},
    "policy": {"net_arch": [16]},
}


@pytest.mark.parametrize("path", RECIPES, ids=lambda p: p.name)
def test_shipped_recipes_parse(path):
    config = load_train_config(path)
    assert config.params is not None


def test_sac_exploration_keys_reach_the_model():
    params = {"target_entropy": -8.0, "use_sde": True, "sde_sample_freq": 16, "n_steps": 5,
              "buffer_size": 500}  # fmt: skip
    config = parse_train_config({**SAC, "hyperparameters": params})
    venv = make_training_env(config)
    try:
        model = make_model(config, venv)
    finally:
        venv.close()
    assert model.target_entropy == -8.0
    assert model.use_sde and model.sde_sample_freq == 16
    assert model.actor.use_sde  # the actor samples state-dependent noise
    assert isinstance(model.replay_buffer, NStepReplayBuffer) and model.replay_buffer.n_steps == 5
    assert model.replay_buffer.gamma == model.gamma  # the n-step return discounts by the recipe's


def test_sac_defaults_match_sb3():
    config = parse_train_config({**SAC, "hyperparameters": {"buffer_size": 500}})
    venv = make_training_env(config)
    try:
        model = make_model(config, venv)
    finally:
        venv.close()
    assert model.target_entropy == -4.0  # 'auto': -dim(action)
    assert not model.use_sde and model.sde_sample_freq == -1
    assert not isinstance(model.replay_buffer, NStepReplayBuffer)  # one-step targets


def test_bad_sac_exploration_keys():
    params = {"target_entropy": "low", "sde_sample_freq": -2, "use_sde": "maybe", "n_steps": 0}
    with pytest.raises(ConfigError) as info:
        parse_train_config({**SAC, "hyperparameters": params})
    text = str(info.value)
    assert "hyperparameters.target_entropy" in text and "'low'" in text
    assert "hyperparameters.sde_sample_freq: out of range" in text
    assert "hyperparameters.use_sde" in text
    assert "hyperparameters.n_steps: out of range" in text
