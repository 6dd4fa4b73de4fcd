"""Termination reasons, each against the condition it names; truncation at the time limit."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from tvc_gym.data import vehicles_dir
from tvc_gym.envs.rewards import REWARD_KEYS
from tvc_gym.envs.single import TvcEnv
from tvc_gym.envs.termination import DIVERGED_RATE_RAD_S
from tvc_gym.physics import state as sx
from tvc_gym.physics.atmosphere import G0

CALM = {
    "observation": {"source": "true"},
    "task": {"initial": {"attitude_deg": 0.0, "rate_deg_s": 0.0, "velocity_m_s": 0.0}},
}


def run(env, action, steps=2000):
    env.reset(seed=0)
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(np.asarray(action, np.float32))
        if terminated or truncated:
            return obs, reward, terminated, truncated, info
    raise AssertionError("episode did not end")


def test_ground_contact_after_free_fall():
    """Throttle 0 from a 50 m hover: ground contact no earlier than free fall, sqrt(2 h / g).

    Upper bound: the rotor spools down with tau = 0.15 s (thrust ~ omega^2 halves the lag to
    tau / 2: about g tau / 2 * t = 2.3 m of height kept, +0.08 s) and axial drag at <= 31 m/s
    slows the fall by a few per cent: 0.35 s margin.
    """
    overrides = {
        **CALM,
        "task": {**CALM["task"], "disturbance": {"rate_deg_s": 0.0}},
        "termination": {"max_airspeed_m_s": 100.0},  # the hover default (30 m/s) ends it first
    }
    env = TvcEnv("hover", overrides=overrides)
    _, _, terminated, truncated, info = run(env, [0.0, 0.0, 0.0, -1.0])
    assert terminated and not truncated and info["termination_reason"] == "ground_contact"
    assert -info["state"][sx.POS_D] <= 0.0
    fall = math.sqrt(2.0 * 50.0 / G0)
    assert fall <= info["time_s"] <= fall + 0.35


def test_divergence_terminates_with_finite_observation_and_reward():
    env = TvcEnv("hover", overrides=CALM)
    env.reset(seed=0)
    env.engine.sim.state[0, sx.VEL_U] = np.nan
    obs, reward, terminated, _, info = env.step(np.zeros(4, np.float32))
    assert terminated and info["termination_reason"] == "diverged"
    assert np.all(np.isfinite(obs)) and obs in env.observation_space
    assert reward == -10.0 and info["reward_termination"] == -10.0
    assert all(info[key] == 0.0 for key in REWARD_KEYS if key != "reward_termination")


def test_physically_impossible_state_is_diverged_before_any_other_reason(tmp_path):
    # Regression (issue 27 row 8): a legal but absurd vehicle (inertia 1e-6 kg m^2) spun to
    # ~1e14 rad/s in one step and the episode ended as ground_contact.
    for name in ("tvc_av.yaml", "tvc_av_aero.yaml"):
        (tmp_path / name).write_text((vehicles_dir() / name).read_text())
    path = tmp_path / "tvc_av.yaml"
    text = path.read_text()
    for axis in ("ixx", "iyy", "izz"):
        text = re.sub(rf"{axis}: {{value: [0-9.]+,", f"{axis}: {{value: 1.0e-6,", text)
    path.write_text(text)
    env = TvcEnv("hover", overrides={"observation": {"source": "true"}, "vehicle": str(path)})
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(np.array([0.5, -0.5, 0.5, 0.0], np.float32))
    rate = np.linalg.norm(info["state"][sx.OMEGA_BODY])
    assert rate > DIVERGED_RATE_RAD_S and -info["state"][sx.POS_D] <= 0.0  # both conditions hold
    assert terminated and info["termination_reason"] == "diverged" and reward == -10.0
    # The bound sits far above any configurable limit (max_rate_deg_s <= 5000).
    assert DIVERGED_RATE_RAD_S > 100.0 * math.radians(5000.0)


def test_attitude_limit_fires_at_the_limit():
    env = TvcEnv("attitude_tracking", overrides={**CALM, "termination": {
        "max_attitude_error_deg": 5.0}})  # fmt: skip
    layout = env.observation_layout
    env.reset(seed=0)
    previous = 0.0
    for _ in range(500):
        obs, _, terminated, _, info = env.step(np.array([1.0, 0.0, 0.0, 0.0], np.float32))
        error = math.degrees(np.linalg.norm(obs[layout["attitude_error_rad"]]))  # true source
        if terminated:
            break
        previous = error
    assert info["termination_reason"] == "attitude_limit"
    assert previous <= 5.0 + 1e-4 < error


def test_rate_and_airspeed_limits():
    env = TvcEnv("hover", overrides={**CALM, "termination": {"max_rate_deg_s": 10.0}})
    *_, info = run(env, [0.0, 1.0, 0.0, 0.0])
    assert info["termination_reason"] == "rate_limit"
    assert math.degrees(np.linalg.norm(info["state"][sx.OMEGA_BODY])) > 10.0
    env = TvcEnv("attitude_tracking", overrides={**CALM, "termination": {"min_airspeed_m_s": 16.5}})
    *_, info = run(env, [0.0, 0.0, 0.0, -1.0])
    assert info["termination_reason"] == "airspeed_limit"


@pytest.mark.parametrize("task", ["attitude_tracking", "hover"])
def test_time_limit_truncates_exactly(task):
    env = TvcEnv(task, overrides={**CALM, "termination": {"episode_s": 0.05}})
    env.reset(seed=0)
    for k in range(1, 6):
        _, _, terminated, truncated, info = env.step(np.zeros(4, np.float32))
        assert not terminated and truncated == (k == 5)
    assert info["termination_reason"] == "none" and info["time_s"] == pytest.approx(0.05)
