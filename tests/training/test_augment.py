"""The policy-side integral augmentation: training wrapper, evaluation and load_policy agree."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import yaml

import tvc_gym  # noqa: F401  (registers the ids)
from tests.scripts._scripts import load_script
from tvc_gym.training.augment import IntegralSpec, IntegralVecEnv, Integrator, augment_columns

train = load_script("train").main
evaluate = load_script("evaluate").main


def test_integrator_sums_clips_and_restarts():
    spec = IntegralSpec(fields=("x",), clip=0.05, dt=0.01)
    integ = Integrator(spec, np.array([1]))
    obs = np.array([[9.0, 2.0], [9.0, -1.0]])
    out = integ.update(obs)
    assert out.shape == (2, 3) and out.dtype == np.float32
    np.testing.assert_allclose(out[:, 2], [0.02, -0.01])
    for _ in range(5):
        out = integ.update(obs)
    assert out[0, 2] == pytest.approx(0.05)  # 6 x 0.02, clipped
    assert out[1, 2] == pytest.approx(-0.05)  # 6 x -0.01 = -0.06, clipped
    out = integ.update(obs, restart=np.array([True, False]))
    assert out[0, 2] == pytest.approx(0.02)  # restarted: e_0 dt
    assert out[1, 2] == pytest.approx(-0.05)


def test_gated_integrator_integrates_only_small_errors():
    # conditional integration: |e| <= gate integrates, a larger error adds nothing
    spec = IntegralSpec(fields=("x",), clip=1.0, dt=0.01, gate=0.05)
    integ = Integrator(spec, np.array([0, 1]))
    obs = np.array([[0.04, 0.2], [-0.05, -0.06]])
    out = integ.update(obs)
    np.testing.assert_allclose(out[:, 2:], [[0.0004, 0.0], [-0.0005, 0.0]], rtol=1e-6)
    out = integ.update(obs)
    np.testing.assert_allclose(out[:, 2:], [[0.0008, 0.0], [-0.001, 0.0]], rtol=1e-6)
    assert IntegralSpec.from_json(spec.to_json()) == spec
    with pytest.raises(ValueError, match="augment.integral.gate"):
        IntegralSpec.from_json({"integral": {"fields": ["a"], "clip": 1.0, "dt": 0.01, "gate": 0}})


def test_spec_json_round_trip_and_errors():
    spec = IntegralSpec(fields=("attitude_error_rad",), clip=0.3, dt=0.01)
    assert IntegralSpec.from_json(spec.to_json()) == spec
    assert "gate" not in spec.to_json()["integral"]  # the shipped models' records are unchanged
    assert IntegralSpec.from_json(None) is None
    with pytest.raises(ValueError, match="augment.integral.clip"):
        IntegralSpec.from_json({"integral": {"fields": ["a"], "dt": 0.01}})
    with pytest.raises(ValueError, match="augment.integral.fields"):
        IntegralSpec.from_json({"integral": {"fields": [], "clip": 1.0, "dt": 0.01}})


def test_wrapper_matches_the_integral_of_the_observations():
    from stable_baselines3.common.vec_env import VecMonitor

    from tvc_gym.training.sb3_vecenv import Sb3VecEnv

    env = gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=3)
    layout = env.unwrapped.observation_layout
    with pytest.raises(ValueError, match="augment.integral.fields"):
        augment_columns(layout, ["nope"])
    spec = IntegralSpec(fields=("attitude_error_rad",), clip=10.0, dt=env.unwrapped.control_dt_s)
    venv = IntegralVecEnv(VecMonitor(Sb3VecEnv(env)), spec, layout)
    assert venv.observation_space.shape == (layout.size + 3,)
    venv.seed(5)
    obs = venv.reset()
    cols = layout["attitude_error_rad"]
    total = obs[:, cols].astype(np.float64) * spec.dt
    np.testing.assert_allclose(obs[:, layout.size :], total, rtol=1e-5)
    rng = np.random.default_rng(0)
    for _ in range(20):
        obs, _, dones, _ = venv.step(rng.uniform(-0.2, 0.2, (3, 4)).astype(np.float32))
        assert not dones.any()
        total += obs[:, cols].astype(np.float64) * spec.dt
    np.testing.assert_allclose(obs[:, layout.size :], total, rtol=1e-4, atol=1e-7)
    venv.close()


def test_augmented_run_trains_saves_reloads_and_flies(tmp_path):
    recipe = {
        "algorithm": "ppo", "total_steps": 1024, "seed": 1,
        "env": {"id": "TvcGym/AttitudeTracking-v0", "num_envs": 8},
        "policy": {"net_arch": [16]},
        "augment": {"integral_fields": ["attitude_error_rad"], "integral_clip": 0.2},
        "hyperparameters": {"n_steps": 64, "batch_size": 256, "n_epochs": 1,
                            "learning_rate_schedule": "linear"},
        "evaluation": {"every_steps": 512, "episodes": 2, "seed": 9},
        "checkpoints": {"every_steps": 0},
    }  # fmt: skip
    path = tmp_path / "aug.yaml"
    path.write_text(yaml.safe_dump(recipe))
    out = tmp_path / "run"
    assert train(["--config", str(path), "--out", str(out), "--no-progress"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    split = summary["time_split_s"]  # where the wall-clock went
    assert split["learner_s"] > 0 and split["env_step_s"] > 0 and split["evaluation_s"] > 0
    assert split["rollout_s"] >= split["env_step_s"]
    assert summary["cpu_s_this_session"] > 0
    meta = json.loads((out / "best" / "model.json").read_text())
    assert meta["augment"]["integral"]["fields"] == ["attitude_error_rad"]
    assert meta["library"] == "stable-baselines3" and meta["normalization"]["observations"]
    assert meta["observation"]["source"] == "estimated"
    assert meta["observation_shape"] == [19 + 3]

    from tvc_gym.agents.policy import load_policy

    env = gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=2)
    policy = load_policy(out / "best" / "model.zip", env)
    assert policy.integrator is not None and policy.integrator.size == 3
    obs, info = env.reset(seed=3)
    policy.reset(2, info)
    action = policy.act(obs, info)
    assert action.shape == (2, 4) and np.all(np.abs(action) <= 1.0)
    # the integral is part of what the model sees: another integral, another action
    policy.integrator.value[:] = 0.2
    changed = policy.act(obs, info)
    assert not np.allclose(changed, action)
    doc = tmp_path / "r.json"
    args = ["--agents", "zero", f"aug={out / 'best' / 'model.zip'}", "--episodes", "2",
            "--json", str(doc), "--quiet"]  # fmt: skip
    assert evaluate(args) == 0
    rows = json.loads(doc.read_text())["results"]
    assert {r["agent"] for r in rows} == {"zero", "aug"}
