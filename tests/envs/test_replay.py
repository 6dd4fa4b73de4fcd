"""An episode replays exactly from its record (info["episode_record"]), in a fresh or vector env."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import tvc_gym  # noqa: F401
from tvc_gym.envs.single import TvcEnv

from .compare import assert_same

RANDOM = {"randomization": "train"}


def episode(env, actions, **reset):
    obs, info = env.reset(**reset)
    steps = [env.step(a) for a in actions]
    return (obs, info["state"]), steps, info["episode_record"]


def plain(record):
    """The record through JSON and back (what a log file keeps)."""

    def default(x):
        return x.tolist()

    return json.loads(json.dumps(record, default=default))


@pytest.mark.parametrize("task", ["attitude_tracking", "hover"])
def test_replay_from_the_record_reproduces_the_episode(task):
    actions = np.random.default_rng(3).uniform(-0.4, 0.4, (200, 4))
    start, steps, record = episode(TvcEnv(task, overrides=RANDOM), actions, seed=42)
    assert record["parameters"] and "wind" in record and "sensor_noise_scale" in record
    other = TvcEnv(task, overrides=RANDOM)
    other.reset(seed=999)  # a different stream: only the record decides the replay
    start2, steps2, record2 = episode(other, actions, options={"replay": plain(record)})
    assert_same(start, start2)
    assert_same(steps, steps2)
    assert_same(plain(record), plain(record2))


def test_replay_into_a_vector_env_row():
    actions = np.random.default_rng(4).uniform(-0.4, 0.4, (60, 4))
    _, steps, record = episode(TvcEnv("hover", overrides=RANDOM), actions, seed=7)
    envs = gym.make_vec("TvcGym/Hover-v0", num_envs=2, overrides=RANDOM)
    envs.reset(seed=0)
    mask = np.array([False, True])
    envs.reset(options={"reset_mask": mask, "replay": [record]})
    for k, a in enumerate(actions):
        obs, rewards, *_ = envs.step(np.stack([np.zeros(4), a]))
        assert np.array_equal(obs[1], steps[k][0]) and rewards[1] == steps[k][1]


def test_replay_record_must_match_the_randomization_set():
    _, _, record = episode(TvcEnv("hover", overrides=RANDOM), [], seed=1)
    with pytest.raises(ValueError, match="do not match the randomized parameters"):
        TvcEnv("hover").reset(options={"replay": record})
    with pytest.raises(ValueError, match="bad replay record"):
        TvcEnv("hover").reset(options={"replay": {"parameters": {}}})
