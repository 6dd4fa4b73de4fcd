"""Warm start: demonstrations, the behaviour-cloning fit, the critic warm-up, the recipe path."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import torch
import yaml

import tvc_gym  # noqa: F401  (registers the ids)
from tests.scripts._scripts import load_script
from tvc_gym.evaluation.registry import ZeroAgent
from tvc_gym.training.augment import IntegralSpec, Integrator, augment_columns
from tvc_gym.training.config import parse_train_config
from tvc_gym.training.factory import make_model, make_training_env
from tvc_gym.training.pretrain import (
    CriticWarmup,
    Demonstrations,
    behaviour_clone,
    collect_demonstrations,
)

train = load_script("train").main
evaluate = load_script("evaluate").main

ID = "TvcGym/AttitudeTracking-v0"


def _recipe(**extra):
    recipe = {
        "algorithm": "ppo", "total_steps": 1024, "seed": 1,
        "env": {"id": ID, "num_envs": 8},
        "policy": {"net_arch": [32]},
        "hyperparameters": {"n_steps": 64, "batch_size": 256, "n_epochs": 2},
        "evaluation": {"every_steps": 0},
        "checkpoints": {"every_steps": 0},
    }  # fmt: skip
    recipe.update(extra)
    return recipe


class _Scripted:
    """A teacher with known actions: a fixed linear map of the observation, clipped."""

    def __init__(self, weights: np.ndarray) -> None:
        self.weights = weights

    def reset(self, num_envs, info=None):
        pass

    def act(self, obs, info=None):
        return np.clip(np.asarray(obs, np.float64) @ self.weights, -1.0, 1.0)


def test_demonstrations_are_the_teachers_actions_on_the_students_inputs():
    # 0.1 s episodes of 10 steps; the zero teacher labels every step 0
    env = gym.make_vec(ID, num_envs=4, overrides={"termination": {"episode_s": 0.1}})
    layout = env.unwrapped.observation_layout
    spec = IntegralSpec(fields=("attitude_error_rad",), clip=1.0, dt=env.unwrapped.control_dt_s)
    integ = Integrator(spec, augment_columns(layout, spec.fields))
    demos = collect_demonstrations(env, ZeroAgent(4), seed=3, noise_std=0.0, integrator=integ)
    assert demos.x.shape == (40, layout.size + 3) and demos.y.shape == (40, 4)
    assert not demos.y.any() and demos.failed == 0 and demos.episodes == 4
    # the integral block is the running sum of the observed error of each row's episode
    first = demos.x[:4]
    np.testing.assert_allclose(first[:, layout.size :], first[:, layout["attitude_error_rad"]]
                               * spec.dt, rtol=1e-6)  # fmt: skip
    # same seed, same data; the noise changes the flown states, not the labels' source
    again = collect_demonstrations(env, ZeroAgent(4), seed=3, noise_std=0.0,
                                   integrator=Integrator(spec, integ.columns))  # fmt: skip
    np.testing.assert_array_equal(demos.x, again.x)
    noisy = collect_demonstrations(env, ZeroAgent(4), seed=3, noise_std=0.3,
                                   integrator=Integrator(spec, integ.columns))  # fmt: skip
    assert not np.array_equal(noisy.x[4:], demos.x[4:])
    env.close()


def test_behaviour_clone_fits_a_known_teacher():
    torch.manual_seed(0)
    config = parse_train_config(_recipe())
    venv = make_training_env(config)
    model = make_model(config, venv)
    rng = np.random.default_rng(0)
    width = venv.observation_space.shape[0]
    x = rng.normal(size=(20000, width)).astype(np.float32) * 0.3 + 0.1
    weights = rng.normal(size=(width, 4)) * 0.3
    demos = Demonstrations(x, np.clip(x @ weights, -1, 1).astype(np.float32), 1, 0)
    losses = behaviour_clone(model, demos, epochs=30, batch_size=512, learning_rate=3e-3, seed=0)
    # the normalization now describes the data
    np.testing.assert_allclose(venv.obs_rms.mean, x.mean(axis=0), atol=1e-6)
    np.testing.assert_allclose(venv.obs_rms.var, x.var(axis=0), rtol=1e-5)
    target_var = float(np.var(demos.y))
    assert losses[-1] < 0.02 * target_var < losses[0]  # >98 % of the action variance explained
    test = rng.normal(size=(500, width)).astype(np.float32) * 0.3 + 0.1
    predicted, _ = model.predict(venv.normalize_obs(test), deterministic=True)
    assert np.sqrt(np.mean((predicted - np.clip(test @ weights, -1, 1)) ** 2)) < 0.05
    venv.close()


def test_critic_warmup_freezes_the_actor_then_lets_it_learn():
    config = parse_train_config(_recipe(total_steps=512 * 4))
    venv = make_training_env(config)
    model = make_model(config, venv)

    critic_names = ("mlp_extractor.value_net", "value_net")

    def params(of_critic: bool):
        named = model.policy.named_parameters()
        return torch.cat([p.detach().flatten().clone() for n, p in named
                          if n.startswith(critic_names) == of_critic])  # fmt: skip

    def actor():
        return params(False)

    def critic():
        return params(True)

    a0, c0 = actor(), critic()
    model.learn(512 * 2, callback=CriticWarmup(2))  # 2 updates, both in the warm-up
    assert torch.equal(actor(), a0) and not torch.equal(critic(), c0)
    model.learn(512 * 2, callback=CriticWarmup(0), reset_num_timesteps=False)
    assert not torch.equal(actor(), a0)
    venv.close()


def test_warm_started_run_trains_saves_reloads_and_flies(tmp_path):
    recipe = _recipe(
        augment={"integral_fields": ["attitude_error_rad"], "integral_clip": 0.3},
        pretrain={"teacher": "pid", "rows": 16, "epochs": 3, "critic_warmup_updates": 1},
        evaluation={"every_steps": 512, "episodes": 2, "seed": 9},
    )
    path = tmp_path / "warm.yaml"
    path.write_text(yaml.safe_dump(recipe))
    out = tmp_path / "run"
    assert train(["--config", str(path), "--out", str(out), "--no-progress"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    record = summary["pretrain"]
    assert record["teacher"] == "pid" and record["episodes"] == 16
    assert record["samples"] > 16 * 100 and record["loss_last_epoch"] < record["loss_first_epoch"]
    assert summary["time_split_s"]["pretrain_s"] > 0
    doc = tmp_path / "r.json"
    args = ["--agents", f"warm={out / 'best' / 'model.zip'}", "--episodes", "2",
            "--json", str(doc), "--quiet"]  # fmt: skip
    assert evaluate(args) == 0


def test_an_unknown_teacher_is_refused_before_anything_is_written(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(_recipe(pretrain={"teacher": "nope"})))
    out = tmp_path / "run"
    assert train(["--config", str(path), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "pretrain.teacher" in err and "nope" in err and "pid" in err
    assert not out.exists()


def test_a_warm_start_needs_ppo():
    from tvc_gym.config.reading import ConfigError

    with pytest.raises(ConfigError, match="pretrain.teacher"):
        parse_train_config({"algorithm": "td3", "total_steps": 10, "pretrain": {"teacher": "pid"}})


def test_held_statistics_keep_the_actors_columns_and_pickle():
    import pickle

    from tvc_gym.training.pretrain import HeldRunningMeanStd

    rms = HeldRunningMeanStd(2, shape=(3,))
    rms.mean[:] = [1.0, 2.0, 3.0]
    rms.var[:] = [4.0, 5.0, 6.0]
    rms.count = 10.0
    data = np.random.default_rng(0).normal(size=(1000, 3)) * 3.0 + 7.0
    rms.update(data)
    np.testing.assert_array_equal(rms.mean[:2], [1.0, 2.0])
    np.testing.assert_array_equal(rms.var[:2], [4.0, 5.0])
    # the running column: the pooled moments of the two samples (closed form)
    n0, n1 = 10.0, 1000.0
    pooled = (n0 * 3.0 + n1 * data[:, 2].mean()) / (n0 + n1)
    assert rms.mean[2] == pytest.approx(pooled)
    again = pickle.loads(pickle.dumps(rms.copy()))
    assert isinstance(again, HeldRunningMeanStd) and again.held == 2
    np.testing.assert_array_equal(again.mean, rms.mean)
