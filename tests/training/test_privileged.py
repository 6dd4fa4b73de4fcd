"""The asymmetric (privileged) critic: what the critic sees, and that the actor never does."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import torch
import yaml

import tvc_gym  # noqa: F401  (registers the ids)
from tests.scripts._scripts import load_script
from tvc_gym.config.reading import ConfigError
from tvc_gym.physics import state as sx
from tvc_gym.training.config import parse_train_config
from tvc_gym.training.privileged import (
    PRIVILEGED_STATE_NAMES,
    PrivilegedSpec,
    PrivilegedVecEnv,
    privileged_state,
)

train = load_script("train").main
evaluate = load_script("evaluate").main

ID = "TvcGym/AttitudeTracking-v0"


def _chain(num_envs: int, overrides: dict):
    from stable_baselines3.common.vec_env import VecMonitor

    from tvc_gym.training.sb3_vecenv import Sb3VecEnv

    env = gym.make_vec(ID, num_envs=num_envs, overrides=overrides)
    sb3 = Sb3VecEnv(env)
    spec = PrivilegedSpec.for_env(env)
    return env, PrivilegedVecEnv(VecMonitor(sb3), sb3, spec), spec


def test_state_block_is_the_true_state_in_its_named_order():
    state = np.arange(2 * sx.NX, dtype=np.float64).reshape(2, sx.NX)
    block = privileged_state(state)
    assert block.shape == (2, len(PRIVILEGED_STATE_NAMES))
    named = dict(zip(PRIVILEGED_STATE_NAMES, block[1], strict=True))
    row = state[1]
    assert named["altitude_m"] == -row[sx.POS_D]
    assert named["velocity_body_w_m_s"] == row[sx.VEL_W]
    assert named["q0"] == row[sx.Q0] and named["q3"] == row[sx.Q3]
    assert named["omega_r_rad_s"] == row[sx.OMEGA_R]
    assert named["rotor_speed_rad_s"] == row[sx.ROTOR_SPEED]
    assert named["servo_output_5_rad"] == row[sx.SERVO_OUTPUT0 + 5]


def test_block_follows_states_parameters_and_terminal_states():
    # 0.05 s episodes: every row ends (truncated) on its 5th step, many episode ends.
    overrides = {"randomization": "eval", "termination": {"episode_s": 0.05}}
    env, venv, spec = _chain(3, overrides)
    names = env.unwrapped.engine.sampler.names
    assert len(names) > 0 and spec.names[-len(names) :] == tuple(f"parameter:{n}" for n in names)
    width = env.single_observation_space.shape[0]
    assert venv.observation_space.shape == (width + spec.size,)
    venv.seed(4)
    obs = venv.reset()
    raw = venv.source.last_infos
    np.testing.assert_allclose(
        obs[:, width : width + len(PRIVILEGED_STATE_NAMES)],
        privileged_state(raw["state"]).astype(np.float32),
    )
    params = np.stack([raw["episode_record"]["parameters"][n] for n in names], axis=1)
    np.testing.assert_allclose(obs[:, width + len(PRIVILEGED_STATE_NAMES) :], params, rtol=1e-6)
    ends = 0
    rng = np.random.default_rng(0)
    for _ in range(25):
        previous_params = obs[:, width + len(PRIVILEGED_STATE_NAMES) :].copy()
        obs, _, dones, infos = venv.step(rng.uniform(-0.3, 0.3, (3, 4)).astype(np.float32))
        raw = venv.source.last_infos
        np.testing.assert_allclose(
            obs[:, width : width + len(PRIVILEGED_STATE_NAMES)],
            privileged_state(raw["state"]).astype(np.float32),
        )
        for i in np.flatnonzero(dones):
            ends += 1
            terminal = infos[i]["terminal_observation"]
            final_state = raw["final_info"]["state"][i][None, :]
            np.testing.assert_allclose(
                terminal[width : width + len(PRIVILEGED_STATE_NAMES)],
                privileged_state(final_state)[0].astype(np.float32),
            )
            # the ended episode's parameters, not the new one's
            np.testing.assert_array_equal(
                terminal[width + len(PRIVILEGED_STATE_NAMES) :], previous_params[i]
            )
            new = np.array([raw["episode_record"]["parameters"][n][i] for n in names])
            np.testing.assert_allclose(obs[i, width + len(PRIVILEGED_STATE_NAMES) :], new,
                                       rtol=1e-6)  # fmt: skip
            assert not np.allclose(new, previous_params[i])  # a new vehicle was drawn
    assert ends >= 10
    venv.close()


def test_spec_json_round_trip_and_errors():
    spec = PrivilegedSpec(names=("a", "parameter:b"))
    assert PrivilegedSpec.from_json(spec.to_json()) == spec
    assert PrivilegedSpec.from_json(None) is None
    with pytest.raises(ValueError, match="critic.privileged"):
        PrivilegedSpec.from_json({"privileged": []})
    with pytest.raises(ValueError, match="critic.privileged"):
        PrivilegedSpec.from_json({"fields": ["a"]})
    padded = spec.pad(np.ones((3, 4)))
    assert padded.shape == (3, 6) and not padded[:, 4:].any()


def test_only_ppo_takes_a_privileged_critic():
    recipe = {"algorithm": "sac", "total_steps": 10, "policy": {"critic": "privileged"}}
    with pytest.raises(ConfigError, match="policy.critic"):
        parse_train_config(recipe)


def test_privileged_run_trains_saves_reloads_and_flies_on_the_actor_alone(tmp_path):
    recipe = {
        "algorithm": "ppo", "total_steps": 1024, "seed": 1,
        "env": {"id": ID, "num_envs": 8, "overrides": {"randomization": "eval"}},
        "policy": {"net_arch": [16], "critic": "privileged"},
        "augment": {"integral_fields": ["attitude_error_rad"], "integral_clip": 0.2},
        "hyperparameters": {"n_steps": 64, "batch_size": 256, "n_epochs": 1},
        "evaluation": {"every_steps": 512, "episodes": 2, "seed": 9},
        "checkpoints": {"every_steps": 0},
    }  # fmt: skip
    path = tmp_path / "priv.yaml"
    path.write_text(yaml.safe_dump(recipe))
    out = tmp_path / "run"
    assert train(["--config", str(path), "--out", str(out), "--no-progress"]) == 0
    meta = json.loads((out / "best" / "model.json").read_text())
    names = meta["critic"]["privileged"]
    assert names[: len(PRIVILEGED_STATE_NAMES)] == list(PRIVILEGED_STATE_NAMES)
    assert meta["observation_shape"] == [19 + 3 + len(names)]

    from stable_baselines3 import PPO

    from tvc_gym.agents.policy import load_policy

    model = PPO.load(out / "best" / "model.zip", device="cpu")
    actor = model.policy.actor_size
    assert actor == 19 + 3
    obs = torch.as_tensor(np.random.default_rng(2).normal(size=(5, actor + len(names))),
                          dtype=torch.float32)  # fmt: skip
    other = obs.clone()
    other[:, actor:] += 3.0
    with torch.no_grad():
        same_mean = torch.equal(model.policy.get_distribution(obs).distribution.mean,
                                model.policy.get_distribution(other).distribution.mean)  # fmt: skip
        values_differ = not torch.equal(model.policy.predict_values(obs),
                                        model.policy.predict_values(other))  # fmt: skip
    assert same_mean  # the actor never reads the privileged block
    assert values_differ  # the critic does

    env = gym.make_vec(ID, num_envs=2)  # the benchmark's env: no privileged data anywhere
    policy = load_policy(out / "best" / "model.zip", env)
    assert policy.privileged is not None and policy.privileged.size == len(names)
    obs, info = env.reset(seed=3)
    policy.reset(2, info)
    action = policy.act(obs, info)
    assert action.shape == (2, 4) and np.all(np.abs(action) <= 1.0)
    doc = tmp_path / "r.json"
    args = ["--agents", f"priv={out / 'best' / 'model.zip'}", "--episodes", "2",
            "--json", str(doc), "--quiet"]  # fmt: skip
    assert evaluate(args) == 0
    assert {r["agent"] for r in json.loads(doc.read_text())["results"]} == {"priv"}
