"""Gymnasium and SB3 API contracts of both ids: checkers, spaces, layouts, registration."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import tvc_gym  # noqa: F401 (registers the ids)
from tvc_gym.config.reading import ConfigError
from tvc_gym.envs.layout import feature_names
from tvc_gym.envs.registration import ENV_IDS
from tvc_gym.envs.single import TvcEnv
from tvc_gym.envs.vector import TvcVectorEnv

IDS = tuple(ENV_IDS)
TRUE = {"observation": {"source": "true"}}


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("source", ["estimated", "sensors", "true"])
def test_gymnasium_check_env_passes_without_warnings(env_id, source):
    """gymnasium's checker (determinism, spaces, reset seeding, data not reused) on every source.

    Run on the unwrapped env: on the ``gym.make`` wrapper the checker itself warns that it is
    "different from the unwrapped version" (that is the only warning it gives there). Its render
    check is skipped here because it would open every declared mode, and ``"human"`` spawns a
    rerun viewer; ``test_render_passes_gymnasium_render_checker`` runs the render checker on
    ``"rgb_array"``.
    """
    overrides = {"observation": {"source": source}, "randomization": "train"}
    env = gym.make(env_id, overrides=overrides)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", IDS)
def test_render_passes_gymnasium_render_checker(env_id):
    from gymnasium.utils.passive_env_checker import env_render_passive_checker

    env = gym.make(env_id, render_mode="rgb_array").unwrapped
    env.reset(seed=0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env_render_passive_checker(env)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env_passes_without_warnings(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", IDS)
def test_make_and_make_vec_give_the_two_classes(env_id):
    env = gym.make(env_id)
    assert isinstance(env.unwrapped, TvcEnv)
    envs = gym.make_vec(env_id, num_envs=3)
    assert isinstance(envs, TvcVectorEnv)
    assert envs.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    assert envs.observation_space.shape == (3, *env.observation_space.shape)
    assert envs.action_space.shape == (3, 4)


def test_spaces_and_observation_layout():
    env = TvcEnv("attitude_tracking", overrides=TRUE)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
    assert env.action_names == ("gimbal_pitch", "gimbal_yaw", "roll", "throttle")
    layout = env.observation_layout
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs in env.observation_space
    # The named slices tile the observation exactly, in order.
    covered = np.concatenate([np.arange(obs.size)[layout[name]] for name in layout])
    assert np.array_equal(covered, np.arange(obs.size))
    assert len(layout.element_names()) == obs.size
    parts = layout.unpack(obs)
    assert np.array_equal(parts["q_body_to_ned"], obs[layout["q_body_to_ned"]])
    # Reset observation of the true source: the reference is zero, the previous action zero.
    assert np.all(parts["reference_rad"] == 0.0)
    assert np.all(parts["previous_action"] == 0.0)
    assert abs(np.linalg.norm(parts["q_body_to_ned"]) - 1.0) < 1e-6  # float32 rounding


def test_direct_mode_has_seven_actions():
    env = TvcEnv("hover", overrides={"action": {"mode": "direct"}, **TRUE})
    assert env.action_space.shape == (7,)
    assert env.action_names[-1] == "throttle"
    layout = env.observation_layout
    assert layout.sizes[layout.names.index("previous_action")] == 7


def test_every_field_is_observable_from_some_source():
    for name in feature_names():
        fields = ("previous_action",) if name == "previous_action" else (name, "previous_action")
        ok = 0
        for source in ("estimated", "sensors", "true"):
            try:
                TvcEnv("hover", overrides={"observation": {"source": source, "fields": fields}})
                ok += 1
            except ValueError:
                pass
        assert ok >= 1, name


def test_bad_render_mode():
    with pytest.raises(ValueError, match="render_mode must be None, 'rgb_array' or 'human'"):
        TvcEnv("hover", render_mode="ansi")


def test_rgb_array_render_headless():
    """render() returns the documented (480, 640, 3) uint8 frame, and it follows the vehicle."""
    env = TvcEnv("attitude_tracking", render_mode="rgb_array")
    env.reset(seed=2)
    first = env.render()
    assert first.shape == (480, 640, 3) and first.dtype == np.uint8
    for _ in range(60):
        env.step(np.array([1.0, 0.0, 0.0, 0.0], dtype=np.float32))
    assert np.abs(env.render().astype(int) - first).sum() > 0
    assert TvcEnv("hover").render() is None


def test_human_render_streams_every_step(tmp_path):
    """render_mode="human" streams reset + each step; read back with rerun's own reader."""
    import rerun as rr

    from tests.viz._rrd import read_rrd

    path = tmp_path / "live.rrd"
    recording = rr.RecordingStream("tvc_gym_test", recording_id="human")
    recording.save(path)
    env = TvcEnv("hover", render_mode="human", rerun_recording=recording)
    env.reset(seed=4)
    steps = 25
    for _ in range(steps):
        env.step(np.zeros(4, dtype=np.float32))
    env.close()
    temporal, _, _ = read_rrd(path)
    attitude = temporal["/agents/env/series/attitude_deg/vehicle_0"]
    assert attitude["step"].size == steps + 1  # reset + every step
    assert "/agents/env/series/attitude_estimated_deg/vehicle_0" in temporal
    assert any("reward" in e for e in temporal), sorted(temporal)


def test_step_needs_a_live_episode():
    # Regression (issue 27 row 10): step() after terminated (without reset) and after close()
    # were accepted silently, stepping a finished episode.
    env = TvcEnv("attitude_tracking", overrides={"termination": {"episode_s": 0.02}})
    with pytest.raises(RuntimeError, match=r"step\(\) before the first reset\(\)"):
        env.step(np.zeros(4, np.float32))
    env.reset(seed=0)
    env.step(np.zeros(4, np.float32))
    _, _, terminated, truncated, _ = env.step(np.zeros(4, np.float32))
    assert truncated and not terminated  # 2 steps of 0.01 s
    with pytest.raises(RuntimeError, match="after the episode ended.*call reset"):
        env.step(np.zeros(4, np.float32))
    env.reset()
    env.step(np.zeros(4, np.float32))  # a reset starts the next one
    fall = TvcEnv("attitude_tracking")
    fall.reset(seed=0)
    for _ in range(2000):  # full thrust down, limits hit long before the time limit
        _, _, terminated, truncated, _ = fall.step(np.array([1.0, 1.0, 1.0, -1.0], np.float32))
        if terminated:
            break
    assert terminated and not truncated
    with pytest.raises(RuntimeError, match="after the episode ended"):
        fall.step(np.zeros(4, np.float32))
    env.close()
    with pytest.raises(RuntimeError, match=r"step\(\) after close\(\)"):
        env.step(np.zeros(4, np.float32))
    with pytest.raises(RuntimeError, match=r"reset\(\) after close\(\)"):
        env.reset()


def test_empty_observation_fields_are_a_config_error():
    with pytest.raises(ConfigError, match="observation.fields: empty: the env would observe"):
        TvcEnv("hover", overrides={"observation": {"fields": []}})


@pytest.mark.parametrize("seed", [np.int64(5), np.uint32(5), 5])
def test_one_seed_rule_for_single_and_vector_envs(seed):
    # numpy integers were rejected by the single env and accepted by the vector env.
    single, vector = TvcEnv("hover"), TvcVectorEnv(2, "hover")
    obs, _ = single.reset(seed=seed)
    obs_vec, _ = vector.reset(seed=seed)
    np.testing.assert_array_equal(obs, obs_vec[0])  # sub-env 0 is the single env, seed 5
    obs_list, _ = vector.reset(seed=[seed, np.int64(6)])
    np.testing.assert_array_equal(obs_list[0], obs)
    for bad, error in ((True, TypeError), (5.0, TypeError), ("5", TypeError), (-1, ValueError),
                       (2**64, ValueError)):  # fmt: skip
        with pytest.raises(error, match="seed must be"):
            single.reset(seed=bad)
        with pytest.raises(error, match="seed must be"):
            vector.reset(seed=bad if not isinstance(bad, float | str) else [bad, 1])
