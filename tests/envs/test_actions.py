"""The action map: trim-centred piecewise-linear channels, mixer, clipping, signs, bad actions."""

from __future__ import annotations

import numpy as np
import pytest

from tvc_gym.envs.single import TvcEnv
from tvc_gym.physics import state as sx

TRUE = {"observation": {"source": "true"}}


@pytest.fixture(scope="module")
def tracking():
    return TvcEnv("attitude_tracking", overrides=TRUE)


def commands(env, action):
    env.reset(seed=0)
    env.step(np.asarray(action, dtype=np.float32))
    engine = env.engine
    return (
        engine.kernel_arrays()["commands"][0].copy(),
        engine.kernel_arrays()["center"][0].copy(),
        engine.clipped[0].copy(),
    )


def test_zero_action_is_the_trim_and_extremes_are_the_limits(tracking):
    p = tracking.engine.sim.params[0]
    trim = tracking.engine.trims[0].commands
    cmd, center, _ = commands(tracking, [0, 0, 0, 0])
    assert np.allclose(center, trim, atol=1e-12)
    # Servo commands reach the trim exactly (the limits do not bind at this trim).
    assert np.array_equal(cmd, center)
    hi, _, _ = commands(tracking, [1, 1, 0, 1])
    lo, _, _ = commands(tracking, [-1, -1, 0, -1])
    g = [sx.SERVO_GIMBAL_PITCH, sx.SERVO_GIMBAL_YAW]
    assert np.array_equal(hi[g], p["servo_max_rad"][g])
    assert np.array_equal(lo[g], p["servo_min_rad"][g])
    assert hi[sx.CMD_THROTTLE] == 1.0 and lo[sx.CMD_THROTTLE] == 0.0
    # Half way: halfway between the trim and the limit (piecewise linear).
    half, _, _ = commands(tracking, [0.5, 0, 0, -0.5])
    t = sx.SERVO_GIMBAL_PITCH
    assert half[t] == pytest.approx(0.5 * (center[t] + p["servo_max_rad"][t]), abs=1e-15)
    assert half[sx.CMD_THROTTLE] == pytest.approx(0.5 * center[sx.CMD_THROTTLE], abs=1e-15)


def test_roll_goes_through_the_mixer(tracking):
    cmd, center, _ = commands(tracking, [0, 0, 0.25, 0])
    canards = slice(sx.SERVO_CANARD0, sx.SERVO_CANARD0 + sx.NUM_CANARDS)
    # Default mixer: every canard gets +roll (rolls right wing down, actuators docstring);
    # R = half the canard span (20 deg limits) = 20 deg.
    assert np.allclose(cmd[canards] - center[canards], 0.25 * np.radians(20.0), atol=1e-12)


def test_out_of_range_actions_are_clipped(tracking):
    cmd_big, _, clipped = commands(tracking, [3.0, -7.0, 2.0, 1.5])
    cmd_one, _, _ = commands(tracking, [1.0, -1.0, 1.0, 1.0])
    assert np.array_equal(cmd_big, cmd_one)
    assert np.array_equal(clipped, [1.0, -1.0, 1.0, 1.0])
    obs, *_ = tracking.step(np.array([3.0, -7.0, 2.0, 1.5], dtype=np.float32))
    assert np.array_equal(obs[tracking.observation_layout["previous_action"]], [1, -1, 1, 1])


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_raises_and_advances_nothing(tracking, bad):
    tracking.reset(seed=0)
    before = tracking.engine.sim.state.copy()
    with pytest.raises(ValueError, match=r"action 'roll' \(index 2\) is .*must be finite"):
        tracking.step(np.array([0.0, 0.0, bad, 0.0]))
    assert np.array_equal(tracking.engine.sim.state, before)
    assert tracking.engine.steps[0] == 0


def test_wrong_action_shape_names_the_layout(tracking):
    tracking.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(4,\) \(gimbal_pitch, gimbal_yaw, roll, thr"):
        tracking.step(np.zeros(3))


def response(env, action, steps=8):
    """Body rates after a few steps of one action from a calm start."""
    env.reset(seed=0)
    env.engine.sim.state[0, sx.OMEGA_BODY] = 0.0
    for _ in range(steps):
        _, _, _, _, info = env.step(np.asarray(action, dtype=np.float32))
    return info["state"][sx.OMEGA_BODY]


@pytest.mark.parametrize(
    ("index", "axis"),
    [(0, sx.OMEGA_Q - sx.OMEGA_P), (1, sx.OMEGA_R - sx.OMEGA_P), (2, 0)],
)
def test_signs_pitch_up_yaw_right_roll_right(index, axis):
    """ARCHITECTURE 4: +pitch gimbal -> nose up (q), +yaw -> nose right (r), +roll -> p."""
    env = TvcEnv(
        "attitude_tracking",
        overrides={**TRUE, "task": {"initial": {"attitude_deg": 0.0, "rate_deg_s": 0.0,
                                                "velocity_m_s": 0.0}}},
    )  # fmt: skip
    push = np.zeros(4)
    push[index] = 0.5
    delta = response(env, push) - response(env, np.zeros(4))
    assert delta[axis] > 0.0
    # The commanded axis responds most (at alpha ~ 60 deg yaw couples into roll, hence no ratio).
    assert np.argmax(np.abs(delta)) == axis


def test_direct_mode_maps_each_servo():
    env = TvcEnv("hover", overrides={**TRUE, "action": {"mode": "direct", "center": "zero"}})
    p = env.engine.sim.params[0]
    a = np.array([1.0, -1.0, 0.5, 0.0, -0.5, 1.0, 0.0])
    cmd, center, _ = commands(env, a)
    assert np.array_equal(center, [0, 0, 0, 0, 0, 0, 0.5])
    expect = np.where(a[:6] >= 0, a[:6] * p["servo_max_rad"], -a[:6] * p["servo_min_rad"])
    assert np.allclose(cmd[:6], expect, atol=1e-15)
    assert cmd[sx.CMD_THROTTLE] == 0.5
