"""CAPS smoothness regularizers of ``SmoothSAC``: off means plain SAC, on they reach the actor;
recipe keys validated; saved models load with plain ``SAC`` too."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.utils import set_random_seed

from tvc_gym.config.reading import ConfigError
from tvc_gym.training.config import parse_train_config
from tvc_gym.training.factory import load_model, make_model, make_training_env
from tvc_gym.training.smooth_sac import SmoothSAC, spatial_smoothness

RECIPE = {
    "algorithm": "sac",
    "total_steps": 256,
    "env": {"id": "TvcGym/AttitudeTracking-v0", "num_envs": 2},
    "policy": {"net_arch": [16]},
}
SB3_ARGS = {"policy_kwargs": {"net_arch": [16]}, "buffer_size": 200, "learning_starts": 0,
            "n_steps": 4, "seed": 3, "device": "cpu"}  # fmt: skip
FILL = 64  # vector steps stored in the replay buffer


@pytest.fixture(scope="module")
def venv():
    env = make_training_env(parse_train_config(RECIPE))
    yield env
    env.close()


def _fill(model) -> None:
    """Store ``FILL`` synthetic transitions: observation i is i / 100, its next (i + 1) / 100."""
    rng = np.random.default_rng(7)
    n_envs, size = model.n_envs, model.observation_space.shape[0]
    for i in range(FILL):
        obs = np.full((n_envs, size), i / 100.0, np.float32)
        action = rng.uniform(-1.0, 1.0, (n_envs, model.action_space.shape[0])).astype(np.float32)
        reward = rng.normal(size=n_envs).astype(np.float32)
        done = np.zeros(n_envs, bool)
        model.replay_buffer.add(obs, obs + 0.01, action, reward, done, [{}] * n_envs)


def _trained(cls, venv, **caps):
    """A model of ``cls`` after 3 gradient steps on the synthetic buffer (same seeds each time)."""
    model = cls("MlpPolicy", venv, **SB3_ARGS, **caps)
    _fill(model)
    model.set_logger(Logger(folder=None, output_formats=[]))
    set_random_seed(11)
    model.train(gradient_steps=3, batch_size=32)
    return model


def _actor_params(model) -> list[th.Tensor]:
    return [p.detach().clone() for p in model.actor.parameters()]


def test_off_trains_exactly_like_plain_sac(venv):
    plain = _trained(SAC, venv)
    smooth = _trained(SmoothSAC, venv)  # both weights 0 by default
    for a, b in zip(plain.policy.parameters(), smooth.policy.parameters(), strict=True):
        assert th.equal(a, b)  # actor, critic and target: bit-identical
    assert "train/caps_spatial" not in smooth.logger.name_to_value


def test_spatial_term_is_positive_and_changes_the_actor_updates(venv):
    plain = _trained(SAC, venv)
    smooth = _trained(SmoothSAC, venv, caps_spatial=1.0, caps_sigma=0.5)
    value = smooth.logger.name_to_value["train/caps_spatial"]
    assert value > 0.0  # a random MLP is not constant under 0.5-sigma perturbations
    pairs = zip(_actor_params(plain), _actor_params(smooth), strict=True)
    assert all(not th.equal(a, b) for a, b in pairs)  # the actor's updates differ


def test_spatial_gradient_reaches_the_actor_not_the_critic(venv):
    model = SmoothSAC("MlpPolicy", venv, **SB3_ARGS, caps_spatial=1.0)
    obs = th.randn(32, model.observation_space.shape[0], generator=th.Generator().manual_seed(0))
    model.policy.zero_grad(set_to_none=True)
    th.manual_seed(0)
    value = spatial_smoothness(model.actor, obs, 0.05)
    value.backward()
    assert value.item() > 0.0
    mean_path = [*model.actor.latent_pi.parameters(), *model.actor.mu.parameters()]
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in mean_path)
    assert all(p.grad is None for p in model.actor.log_std.parameters())  # mu ignores the std
    assert all(p.grad is None for p in model.critic.parameters())
    # zero noise: zero distance (the term measures only the perturbation's effect)
    assert spatial_smoothness(model.actor, obs, 1e-30).item() == pytest.approx(0.0, abs=1e-6)


def test_temporal_pairs_are_one_step_apart_while_n_step_batches_are_not(venv):
    model = _trained(SmoothSAC, venv, caps_temporal=1.0)
    assert model.logger.name_to_value["train/caps_temporal"] > 0.0
    obs, next_obs = model._consecutive_pairs(100)
    unnorm = venv.unnormalize_obs
    step = unnorm(next_obs.numpy()) - unnorm(obs.numpy())
    np.testing.assert_allclose(step, 0.01, atol=1e-5)  # float32 rounding of i / 100 values
    # the n-step batch's next observation is n_steps (4) rows ahead: not usable for the term
    data = model.replay_buffer.sample(100, env=venv)
    ahead = unnorm(data.next_observations.numpy()) - unnorm(data.observations.numpy())
    assert np.median(ahead) == pytest.approx(0.04, abs=1e-5)


def test_recipe_keys_reach_the_model_and_loading_works(venv, tmp_path):
    params = {"buffer_size": 500, "caps_spatial": 0.5, "caps_sigma": 0.1, "caps_temporal": 0.2}
    config = parse_train_config({**RECIPE, "hyperparameters": params})
    model = make_model(config, venv)
    assert isinstance(model, SmoothSAC)
    assert (model.caps_spatial, model.caps_sigma, model.caps_temporal) == (0.5, 0.1, 0.2)
    model.save(tmp_path / "model.zip")
    obs = np.zeros((2, model.observation_space.shape[0]), np.float32)
    action = model.predict(obs, deterministic=True)[0]
    resumed = load_model(config, str(tmp_path / "model.zip"), venv)
    assert isinstance(resumed, SmoothSAC) and resumed.caps_spatial == 0.5
    plain = SAC.load(tmp_path / "model.zip", device="cpu")  # what tvc_gym.agents.policy does
    np.testing.assert_array_equal(plain.predict(obs, deterministic=True)[0], action)


def test_defaults_are_off():
    model = parse_train_config({**RECIPE, "hyperparameters": {}}).params
    assert (model.caps_spatial, model.caps_sigma, model.caps_temporal) == (0.0, 0.05, 0.0)


def test_bad_caps_keys():
    params = {"caps_spatial": -0.1, "caps_sigma": 0.0, "caps_temporal": "high"}
    with pytest.raises(ConfigError) as info:
        parse_train_config({**RECIPE, "hyperparameters": params})
    text = str(info.value)
    assert "hyperparameters.caps_spatial: out of range" in text and "-0.1" in text
    assert "hyperparameters.caps_sigma: out of range" in text
    assert "hyperparameters.caps_temporal" in text and "'high'" in text
    with pytest.raises(ValueError, match="caps_sigma: must be > 0"):
        SmoothSAC("MlpPolicy", "Pendulum-v1", caps_sigma=-1.0)
