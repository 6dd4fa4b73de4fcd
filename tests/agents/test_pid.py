"""PID baseline: action map inverse, allocation, limits, gain files, closed loop on the envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tvc_gym  # noqa: F401  (registers the env ids)
from tvc_gym.agents.base import ControlContext
from tvc_gym.agents.gains import gains_for
from tvc_gym.agents.limits import ActuatorLimits, tilt_error
from tvc_gym.agents.pid import PIDController
from tvc_gym.agents.pid_gains import PIDGains
from tvc_gym.agents.schedule import design_points, interpolate
from tvc_gym.analysis.linearize import linearize
from tvc_gym.config.reading import ConfigError
from tvc_gym.envs import actions as act
from tvc_gym.envs.starts import cached_vehicle
from tvc_gym.evaluation import AgentSpec, run_suite
from tvc_gym.evaluation.scenarios import scenario_suite
from tvc_gym.physics import state as sx


@pytest.fixture(scope="module")
def tracking_env():
    env = gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=4)
    yield env
    env.close()


@pytest.fixture(scope="module")
def context(tracking_env):
    return ControlContext.from_env(tracking_env)


def test_to_actions_inverts_the_env_action_map(context):
    """Physical commands -> actions -> the env's own map gives the commands back (1e-12)."""
    rng = np.random.default_rng(0)
    n = 64
    c = context.center[0]
    gp = rng.uniform(context.low[0], context.high[0], n)
    gy = rng.uniform(context.low[1], context.high[1], n)
    roll = context.canard_roll_center_rad[0] + rng.uniform(-0.8, 0.8, n) * context.roll_range_rad
    thr = rng.uniform(0.0, 1.0, n)
    a = context.to_actions(gp, gy, roll, thr, np.zeros(n, dtype=np.int64))
    params = np.repeat(context.params, n)
    low, high, roll_range = act.command_limits(params)
    commands = np.zeros((n, sx.NU))
    clipped = np.zeros((n, 4))
    center = np.repeat(c[None], n, axis=0)
    assert act.map_actions(a, act.MODE_TVC, center, low, high, roll_range, params, commands,
                           clipped) == -1  # fmt: skip
    np.testing.assert_allclose(commands[:, sx.SERVO_GIMBAL_PITCH], gp, atol=1e-12)
    np.testing.assert_allclose(commands[:, sx.SERVO_GIMBAL_YAW], gy, atol=1e-12)
    np.testing.assert_allclose(commands[:, sx.CMD_THROTTLE], thr, atol=1e-12)
    mix = params["canard_mix"][0][:, 0]
    canards = commands[:, sx.SERVO_CANARD0 : sx.SERVO_CANARD0 + sx.NUM_CANARDS]
    expected = np.clip(c[sx.SERVO_CANARD0 : sx.SERVO_CANARD0 + 4] + np.outer(
        roll - context.canard_roll_center_rad[0], mix), low[0, 2:6], high[0, 2:6])  # fmt: skip
    np.testing.assert_allclose(canards, expected, atol=1e-12)
    # The center is action 0 exactly.
    one = np.ones(1)
    zero = context.to_actions(c[0] * one, c[1] * one, context.canard_roll_center_rad[0] * one,
                              c[sx.CMD_THROTTLE] * one, np.zeros(1, dtype=np.int64))  # fmt: skip
    np.testing.assert_array_equal(zero, np.zeros((1, 4)))


def test_effectiveness_is_the_rigid_body_control_derivative(context):
    """Steady effectiveness (servo states + command columns) equals the control derivatives of
    the model linearized without actuator states (another code path), to 1e-6 relative: at rest
    the rotor's gimbal-rate reaction cancels between the two columns."""
    vehicle = cached_vehicle(context.vehicle_name)
    for point in design_points(context.vehicle_name, context.trims, context.task_kind)[::3]:
        rigid = linearize(vehicle, point.trim, include_actuators=False, attitude="quaternion")
        rows = [rigid.state_names.index(s) for s in ("p_rad_s", "q_rad_s", "r_rad_s")]
        cols = [rigid.input_names.index(s) for s in
                ("gimbal_pitch_cmd_rad", "gimbal_yaw_cmd_rad", "canard_roll_cmd_rad")]  # fmt: skip
        expected = rigid.B[np.ix_(rows, cols)]
        scale = np.abs(expected).max()
        np.testing.assert_allclose(point.effectiveness, expected, atol=1e-6 * scale)


def test_schedule_interpolates_linearly_and_holds_the_ends():
    grid = np.array([10.0, 20.0])
    values = np.array([[1.0, 2.0], [3.0, 6.0]])
    out = interpolate(grid, values, np.array([5.0, 15.0, 25.0]))
    np.testing.assert_allclose(out, [[1.0, 2.0], [2.0, 4.0], [3.0, 6.0]])


def test_gimbal_cone_keeps_pitch_and_yaw_gets_the_rest(context):
    limits = ActuatorLimits(context.params, hover=False)
    cone = limits.cone_rad
    delta = np.array([[0.9 * cone, 0.9 * cone, 1.0], [-2.0 * cone, 0.1 * cone, -1.0]])
    out = limits.deflections(delta)
    assert out[0, 0] == pytest.approx(0.9 * cone)
    assert np.hypot(out[0, 0], out[0, 1]) == pytest.approx(cone, rel=1e-12)
    assert out[1, 0] == pytest.approx(-cone) and out[1, 1] == 0.0
    assert out[0, 2] == pytest.approx(limits.roll_rad) and out[1, 2] == pytest.approx(
        -limits.roll_rad
    )


def test_thrust_floor_keeps_the_tvc_authority(context):
    """A throttle command under the floor is raised to the throttle of 80 % of the trim's static
    thrust: the static map (1 - e) u + e u^2 evaluated by hand."""
    limits = ActuatorLimits(context.params, hover=False)
    trim = np.array([0.675])
    out = limits.throttle(np.array([0.1]), trim, 0.8)
    e = limits.expo
    fraction = lambda u: (1 - e) * u + e * u * u  # noqa: E731
    assert fraction(out[0]) == pytest.approx(0.8 * fraction(0.675), rel=1e-12)


def test_tilt_error_of_a_pure_tilt_and_of_a_rolled_tilt():
    """(0, t, 0) is its own tilt; rolled 90 deg about the body axis first, the same tilt of the
    body axis shows in the other component (the gimbal axes turned with the body)."""
    from scipy.spatial.transform import Rotation

    t = 0.05
    np.testing.assert_allclose(tilt_error(np.array([[0.0, t, 0.0]]))[0, 1:], [np.sin(t), 0.0],
                               atol=1e-12)  # fmt: skip
    q = Rotation.from_rotvec([0.0, t, 0.0]) * Rotation.from_rotvec([np.pi / 2, 0.0, 0.0])
    out = tilt_error(q.as_rotvec()[None])[0]
    np.testing.assert_allclose(out[1:], [0.0, -np.sin(t)], atol=1e-12)


def test_gain_file_errors_name_the_key(tmp_path):
    data = {"gains": {"hover": {"tvc_av": {"pitch": {"rate_rad_s": -1.0}}}}}
    with pytest.raises(ConfigError, match=r"gains\.hover\.tvc_av\.pitch\.rate_rad_s"):
        gains_for(PIDGains, data, "hover", "tvc_av")
    data = {"gains": {"hover": {"tvc_av": {"pitch": {"rate_gain": 1.0}}}}}
    with pytest.raises(ConfigError, match="rate_gain"):
        gains_for(PIDGains, data, "hover", "tvc_av")
    assert gains_for(PIDGains, {}, "hover", "other") == PIDGains()


def test_autoreset_mask_resets_only_the_finished_rows(tracking_env):
    controller = PIDController.from_env(tracking_env)
    obs, info = tracking_env.reset(seed=3)
    controller.reset(4, info)
    for _ in range(20):
        obs, *_, info = tracking_env.step(controller.act(obs, info))
    assert np.all(controller.integral != 0.0)
    before = controller.integral.copy()
    mask = np.array([False, True, False, False])
    controller.act(obs, {"_final_obs": mask, "final_obs": np.empty(4, dtype=object)})
    fresh = PIDController.from_env(tracking_env)
    fresh.reset(4)
    fresh.act(obs)
    np.testing.assert_array_equal(controller.integral[1], fresh.integral[1])
    assert np.all(np.abs(controller.integral[[0, 2, 3]] - before[[0, 2, 3]]) < 0.5)
    assert not np.array_equal(controller.integral[0], fresh.integral[0])


def test_pid_flies_the_nominal_suites():
    """Nominal vehicle, still air, the task's reference mix: every episode completes."""
    for task, n in (("attitude_tracking", 8), ("hover", 4)):
        suite = scenario_suite(task, "nominal", n, seed=100)
        row = run_suite(suite, [AgentSpec("pid", PIDController.from_env)]).rows[0]
        assert row["failure_rate"] == 0.0, (task, row["failure_reasons"])


def test_model_based_pid_pitch_step_response():
    """The model-based design (``PIDGains()``), true-state observations (the AHRS left out): a
    pitch step rises in under 1.2 s (the 3 rad/s critically damped prefilter alone takes 1.12 s
    from 10 to 90 %), overshoots under 25 % and ends within 0.5 deg (the servos' deadband and
    backlash are 0.2 deg each). The overshoot is not the attitude loop's (its linear closed loop
    has 42 deg of phase margin): a pitch step changes the speed the vehicle settles at, and the
    trim deflections scheduled on the filtered airspeed follow it with a lag (measured 19 %)."""
    suite = scenario_suite("attitude_tracking", "step_pitch", 6, seed=7,
                           overrides={"observation": {"source": "true"}})  # fmt: skip
    agent = AgentSpec("pid", lambda env: PIDController.from_env(env, gains=PIDGains()))
    row = run_suite(suite, [agent]).rows[0]
    assert row["failure_rate"] == 0.0
    assert row["rise_time_s_n"] >= 2
    assert row["rise_time_s"] < 1.2
    assert row["overshoot_pct"] < 25.0
    assert row["steady_state_error_deg"] < 0.5
