"""Seeding: same seed -> same bits; different seeds differ; the vector env is N single envs."""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import tvc_gym  # noqa: F401
from tvc_gym.envs.rewards import REWARD_KEYS
from tvc_gym.envs.single import TvcEnv
from tvc_gym.physics.jit import PARALLEL_MIN_VEHICLES

from .compare import assert_same

# Short episodes and full-scale random actions: terminations and truncations both happen.
SHORT = {"termination": {"episode_s": 1.0}, "randomization": "train"}


def rollout(env, seed: int, actions: np.ndarray) -> list:
    out = [env.reset(seed=seed)]
    for a in actions:
        step = env.step(a)
        out.append(step)
        if step[2] or step[3]:
            out.append(env.reset())
    return out


@pytest.mark.parametrize("task", ["attitude_tracking", "hover"])
def test_same_seed_same_bits_different_seed_differs(task):
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, (250, 4)).astype(np.float32)
    a = rollout(TvcEnv(task, overrides=SHORT), 7, actions)
    b = rollout(TvcEnv(task, overrides=SHORT), 7, actions)
    assert_same(a, b)
    c = rollout(TvcEnv(task, overrides=SHORT), 8, actions)
    assert not np.array_equal(a[0][0], c[0][0])
    assert a[0][1]["episode_record"]["parameters"] != c[0][1]["episode_record"]["parameters"]


def test_reset_without_seed_continues_the_episode_stream():
    env = TvcEnv("hover", overrides=SHORT)
    first = [env.reset(seed=3)[0]] + [env.reset()[0] for _ in range(3)]
    again = [env.reset(seed=3)[0]] + [env.reset()[0] for _ in range(3)]
    assert_same(first, again)
    assert len({o.tobytes() for o in first}) == 4  # each episode differs


def run_pair(
    task: str, n: int, source: str, steps: int, mode: AutoresetMode = AutoresetMode.SAME_STEP
) -> int:
    """Step the native vector env and SyncVectorEnv(single envs) together; assert every bit.

    With ``DISABLED`` both reset their ended sub-envs with ``reset_mask`` after each step (the
    resets compared too)."""
    overrides = {**SHORT, "observation": {"source": source}}
    native = gym.make_vec(f"TvcGym/{task}-v0", num_envs=n, overrides=overrides, autoreset_mode=mode)
    sync = gym.make_vec(
        f"TvcGym/{task}-v0", num_envs=n, vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode}, overrides=overrides,
    )  # fmt: skip
    assert native.metadata["autoreset_mode"] is mode
    assert_same(native.reset(seed=100), sync.reset(seed=100), "reset")
    rng = np.random.default_rng(1)
    ends = 0
    for k in range(steps):
        actions = rng.uniform(-1.0, 1.0, (n, 4)).astype(np.float32)
        got, want = native.step(actions), sync.step(actions)
        assert_same(got, want, f"step {k}")
        done = got[2] | got[3]
        ends += int(np.sum(done))
        if mode is AutoresetMode.DISABLED and done.any():
            got = native.reset(options={"reset_mask": done.copy()})
            want = sync.reset(options={"reset_mask": done.copy()})
            assert_same(got, want, f"reset after step {k}")
    return ends


@pytest.mark.parametrize("task", ["AttitudeTracking", "Hover"])
def test_vector_env_equals_single_envs_with_autoreset(task):
    """Same-step autoreset, final_obs/final_info and the episode records, vs gymnasium's own."""
    ends = run_pair(task, 3, "estimated", 260)
    assert ends >= 6  # several autoresets, terminations or truncations


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.DISABLED])
@pytest.mark.parametrize("task", ["AttitudeTracking", "Hover"])
def test_next_step_and_disabled_autoreset_equal_single_envs(task, mode):
    """The other two autoreset modes, bit for bit against SyncVectorEnv in the same mode, over
    at least 10 episode ends (terminations and truncations; NEXT_STEP's reset steps included)."""
    ends = run_pair(task, 4, "estimated", 400, mode)
    assert ends >= 10


def test_disabled_autoreset_refuses_to_step_an_ended_sub_env():
    envs = gym.make_vec(
        "TvcGym/Hover-v0", num_envs=2, overrides=SHORT, autoreset_mode=AutoresetMode.DISABLED
    )
    envs.reset(seed=0)
    for _ in range(200):
        _, _, terminated, truncated, _ = envs.step(np.ones((2, 4), np.float32))
        if np.any(terminated | truncated):
            break
    ended = np.flatnonzero(terminated | truncated).tolist()
    with pytest.raises(RuntimeError, match=re.escape(f"sub-envs {ended} ended")):
        envs.step(np.zeros((2, 4), np.float32))
    envs.reset(options={"reset_mask": terminated | truncated})
    envs.step(np.zeros((2, 4), np.float32))  # accepted again


def test_next_step_ignores_the_action_of_a_resetting_sub_env():
    """On NEXT_STEP's reset step a sub-env's action is ignored (as SyncVectorEnv ignores it):
    a NaN there neither raises nor changes any output."""
    outs = []
    for bad in (0.0, np.nan):
        envs = gym.make_vec(
            "TvcGym/Hover-v0", num_envs=2, overrides=SHORT, autoreset_mode=AutoresetMode.NEXT_STEP
        )
        envs.reset(seed=0)
        actions = np.zeros((2, 4), np.float32)
        actions[0] = 1.0
        for _ in range(200):
            _, _, terminated, truncated, _ = envs.step(actions)
            if terminated[0] or truncated[0]:
                break
        assert terminated[0] or truncated[0]
        actions[0] = bad
        outs.append(envs.step(actions))
    assert_same(outs[0], outs[1])
    assert outs[1][1][0] == 0.0 and not outs[1][2][0]  # the reset step's reward and flag


def test_autoreset_mode_by_name_and_bad_mode():
    envs = gym.make_vec("TvcGym/Hover-v0", num_envs=2, autoreset_mode="NextStep")
    assert envs.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    with pytest.raises(ValueError, match="autoreset_mode must be an AutoresetMode or one of"):
        gym.make_vec("TvcGym/Hover-v0", num_envs=2, autoreset_mode="later")


def test_vector_env_equals_single_envs_threaded_kernels():
    """N >= PARALLEL_MIN_VEHICLES runs the prange physics, wind, sensor and AHRS kernels; still
    equal to single envs."""
    n = PARALLEL_MIN_VEHICLES + 2
    ends = run_pair("Hover", n, "estimated", 110)
    assert ends >= n


def test_reward_terms_sum_exactly_to_the_reward():
    env = TvcEnv("attitude_tracking", overrides=SHORT)
    env.reset(seed=5)
    rng = np.random.default_rng(2)
    seen = set()
    for _ in range(300):
        _, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 4))
        assert reward == sum(info[key] for key in REWARD_KEYS)  # exact: same order of addition
        seen.add(info["termination_reason"])
        if terminated or truncated:
            env.reset()
    envs = gym.make_vec("TvcGym/Hover-v0", num_envs=8, overrides=SHORT)
    envs.reset(seed=0)
    for _ in range(150):
        _, rewards, _, _, infos = envs.step(rng.uniform(-1, 1, (8, 4)))
        for i in range(8):
            src = infos if infos.get("_reward_alive", np.zeros(8, bool))[i] else infos["final_info"]
            assert rewards[i] == sum(src[key][i] for key in REWARD_KEYS)
    assert "none" in seen


def test_vector_step_returns_fresh_arrays_and_read_only_masks():
    """What a step returns is never rewritten by later steps (autoresets included), and the
    ``_key`` masks, shared by the keys of one infos dict (and the termination reasons of a step
    where nothing ended, shared by such steps), refuse writes instead of changing others."""
    envs = gym.make_vec("TvcGym/Hover-v0", num_envs=4, overrides=SHORT)
    envs.reset(seed=0)
    rng = np.random.default_rng(5)
    held = []
    ends = 0
    for _ in range(150):
        obs, rewards, terminated, truncated, infos = envs.step(rng.uniform(-1, 1, (4, 4)))
        ends += int(np.sum(terminated | truncated))
        arrays = [obs, rewards, terminated, truncated, infos["state"]]
        if "termination_reason" in infos:  # (absent when every sub-env ended at once)
            arrays.append(infos["termination_reason"])
        held.append((arrays, [a.copy() for a in arrays]))
        mask = infos["_state"]
        with pytest.raises(ValueError, match="read-only"):
            mask[0] = False
        if not np.any(terminated | truncated):  # the shared array of "none" refuses writes too
            assert list(infos["termination_reason"]) == ["none"] * 4
            with pytest.raises(ValueError, match="read-only"):
                infos["termination_reason"][0] = "x"
    assert ends >= 4  # autoresets happened in between
    for arrays, copies in held:
        for a, b in zip(arrays, copies, strict=True):
            np.testing.assert_array_equal(a, b)
