"""AHRS accuracy in closed-loop forward flight: recorded PID flights fed through the sensors.

The truth comes from the simulator, not from an analytic trajectory: ``TvcGym/AttitudeTracking-v0``
(trim at 17 m/s, angle of attack ~57 deg, pitch ~60 deg) flown by the PID baseline on true-state
observations, with the task's own reference mix (steps, doublets, 3211s and smooth signals on
roll, pitch and yaw, up to 20 / 8 / 8 deg). Every step records the true state, the specific force
and angular acceleration of ``sim.outputs()`` and the wind, which then go through ``SensorSuite``
(default noise, several power-on seeds per flight) and ``AttitudeEstimator`` with the env's own
estimator configuration, exactly as the env's ``estimated`` source would call them.

During these flights the specific force is not gravity: the vehicle porpoises and turns, and the
accelerometer's direction departs from gravity's by several degrees for seconds at a time (checked
below, so the test cannot quietly become a trim test).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import tvc_gym  # noqa: F401  (registers the env ids)
from tvc_gym.agents.pid import PIDController
from tvc_gym.config.packing import pack_estimator, pack_sensors
from tvc_gym.config.sensors import SensorsConfig
from tvc_gym.physics import state as sx
from tvc_gym.physics.atmosphere import G0
from tvc_gym.physics.sensing.estimator import AttitudeEstimator
from tvc_gym.physics.sensing.suite import SensorSuite

FLIGHTS = 8
SEEDS_PER_FLIGHT = 4
REST_S = 20.0


def attitude_error_deg(q_true: np.ndarray, q_est: np.ndarray) -> np.ndarray:
    """Angle of the rotation between two attitudes [deg], any leading shape."""
    a = Rotation.from_quat(q_true.reshape(-1, 4), scalar_first=True)
    b = Rotation.from_quat(q_est.reshape(-1, 4), scalar_first=True)
    return np.degrees((a.inv() * b).magnitude()).reshape(q_true.shape[:-1])


@pytest.fixture(scope="module")
def flights():
    """One 10 s episode on each of ``FLIGHTS`` sub-envs (seed 0); per step the true state, the
    specific force, the angular acceleration and the wind; plus the env's estimator config."""
    env = gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=FLIGHTS,
                       overrides={"observation": {"source": "true"}})  # fmt: skip
    controller = PIDController.from_env(env)
    obs, info = env.reset(seed=0)
    controller.reset(FLIGHTS, info)
    engine = env.unwrapped.engine
    sim = engine.sim
    record = {"state": [], "force": [], "angular_accel": [], "wind": [], "time": []}
    initial = sim.state.copy()
    for _ in range(engine.config.max_episode_steps - 1):  # the last step truncates (autoreset)
        obs, _, terminated, truncated, info = env.step(controller.act(obs, info))
        assert not np.any(terminated | truncated)
        out = sim.outputs()
        record["state"].append(sim.state.copy())
        record["force"].append(out.specific_force_body_m_s2.copy())
        record["angular_accel"].append(out.angular_accel_body_rad_s2.copy())
        record["wind"].append(sim.wind_ned_m_s.copy())
        record["time"].append(float(sim.time_s))
    data = {key: np.array(value) for key, value in record.items()}
    data.update(initial=initial, dt=engine.control_dt_s, estimator=engine.config.estimator)
    env.close()
    return data


def fly_ahrs(flights, rest_s: float, align_bias: bool = False):
    """Feed the recorded flights to ``SEEDS_PER_FLIGHT`` sensor suites each (power-on seeds 0..).

    The AHRS is aligned at the true initial attitude (as the env's reset does) and, with
    ``align_bias``, at the gyros' true bias with the env's estimator configuration (the env's
    default ``observation.ahrs_alignment``); else with the bias unknown (zero, the cold-start
    prior of 0.2 deg/s). Then it sees ``rest_s`` of samples at rest at that attitude (a ground
    alignment: the gyro bias is learnt), then the flight. Returns the true and estimated
    quaternions over the flight, (T, M, 4) each, and the sensor suite.
    """
    rows = np.repeat(np.arange(FLIGHTS), SEEDS_PER_FLIGHT)
    m, dt = rows.size, flights["dt"]
    suite = SensorSuite(pack_sensors(SensorsConfig()), m, dt)
    suite.reset(list(range(m)))
    config = flights["estimator"]
    if not align_bias:
        data = {**config.model_dump(), "initial_gyro_bias_std_deg_s": 0.2}
        config = type(config).model_validate(data)  # validated: derived fields follow
    ahrs = AttitudeEstimator(pack_estimator(config), m)
    x = np.ascontiguousarray(flights["initial"][rows])
    bias = suite.gyro_bias_rad_s() if align_bias else None
    ahrs.reset(x[:, sx.Q_BODY_TO_NED], gyro_bias_rad_s=bias)
    zeros = np.zeros((m, 3))
    if rest_s > 0.0:
        x[:, sx.VELOCITY_BODY] = 0.0
        x[:, sx.OMEGA_BODY] = 0.0
        rest = Rotation.from_quat(x[:, sx.Q_BODY_TO_NED], scalar_first=True)
        rest_force = rest.inv().apply([0.0, 0.0, -G0])
        for k in range(round(rest_s / dt)):
            ahrs.update(suite.measure(k * dt - rest_s, x, rest_force, zeros, zeros), dt)
    steps = flights["state"].shape[0]
    q_est = np.empty((steps, m, 4))
    for k in range(steps):
        readings = suite.measure(
            flights["time"][k], np.ascontiguousarray(flights["state"][k, rows]),
            np.ascontiguousarray(flights["force"][k, rows]),
            np.ascontiguousarray(flights["angular_accel"][k, rows]),
            np.ascontiguousarray(flights["wind"][k, rows]),
        )  # fmt: skip
        q_est[k] = ahrs.update(readings, dt).q_body_to_ned
    return flights["state"][:, rows, sx.Q0 : sx.Q3 + 1], q_est, suite


def test_the_flights_are_manoeuvres(flights):
    """The recorded flights manoeuvre: the attitude leaves the trim by > 5 deg in every flight
    (> 15 deg in some; measured 7.5-17.8), and the specific force's direction departs from
    gravity's by > 4 deg for > 1 s in every flight (measured 2-7.6 s, peaks 6-21 deg): the
    non-gravitational acceleration that misleads an accelerometer-levelled AHRS."""
    q = flights["state"][..., sx.Q0 : sx.Q3 + 1]
    excursion = attitude_error_deg(np.broadcast_to(q[0], q.shape), q).max(axis=0)
    assert excursion.min() > 5.0 and excursion.max() > 15.0, excursion
    rot = Rotation.from_quat(q.reshape(-1, 4), scalar_first=True)
    up = rot.inv().apply([0.0, 0.0, -1.0]).reshape(q.shape[:-1] + (3,))
    f = flights["force"]
    cosine = np.sum(f * up, axis=-1) / np.linalg.norm(f, axis=-1)
    tilt_deg = np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))
    assert np.all(np.sum(tilt_deg > 4.0, axis=0) * flights["dt"] > 1.0)


def test_forward_flight_manoeuvre_after_ground_alignment(flights):
    """The issue's acceptance case, as for the hover manoeuvre (sensing/test_estimator.py):
    after 20 s of alignment at rest (the gyro bias is learnt), the RMS attitude error over the
    10 s manoeuvre is below 1 deg for every one of the 32 runs (8 flights x 4 power-on seeds;
    measured 0.02-0.53 deg) and the error never exceeds 2 deg (measured 0.55). (The heading-only
    filter of before passes this too, 0.56 / 0.58: with the bias learnt it was accurate.)"""
    q_true, q_est, _ = fly_ahrs(flights, REST_S)
    err = attitude_error_deg(q_true, q_est)
    rms = np.sqrt(np.mean(err**2, axis=0))
    assert np.all(rms < 1.0), rms.round(2)
    assert err.max() < 2.0


def test_forward_flight_manoeuvre_from_the_envs_aligned_start(flights):
    """The env's default start (``observation.ahrs_alignment: attitude_and_bias``): aligned in
    flight at the true attitude and the gyros' true bias with the env's uncertainties (1 deg,
    0.01 deg/s), as after a ground alignment. Every one of the 32 runs stays below 1 deg RMS and
    2 deg at most, like the run after 20 s at rest above."""
    q_true, q_est, _ = fly_ahrs(flights, 0.0, align_bias=True)
    err = attitude_error_deg(q_true, q_est)
    rms = np.sqrt(np.mean(err**2, axis=0))
    assert np.all(rms < 1.0), rms.round(2)
    assert err.max() < 2.0, err.max()


def test_forward_flight_manoeuvre_from_an_in_flight_start(flights):
    """Aligned at the true attitude in flight with the gyro bias unknown (``ahrs_alignment:
    attitude``; 0.1 deg/s per axis at power-on, prior 0.2 deg/s). Gravity and the field observe
    every rotation except the one about the field direction, which gravity alone observes, and
    during manoeuvres the accelerometer cannot learn the bias about it. So, per run, with the error
    as a rotation vector in NED split along and across the field direction ``B``:

    - across ``B``: RMS below 0.3 deg and never above 1 deg (measured 0.05 and 0.35);
    - along ``B``: RMS below the drift of the gyro bias about ``B``, ``|b_B| t``, plus 0.5 deg
      (``b_B`` the drawn turn-on bias on the field direction in body axes at the start; the drift
      RMS over 10 s is ``|b_B| 10 s / sqrt(3)``, 0.58 deg for a 1-sigma bias; measured at most
      0.24 deg above it, often below: partly learnt);
    - overall: mean RMS over the 32 runs below 0.6 deg (measured 0.38), at least 90 % of the runs
      below 1 deg RMS (measured 94 %; the other two have |b_B| > 0.2 deg/s, 2 sigma), and the
      error below 3 deg throughout (measured 2.3).

    The heading-only filter of before fails every bound (mean RMS 3.1 deg, 11.9 deg at worst).
    """
    q_true, q_est, suite = fly_ahrs(flights, 0.0)
    err = attitude_error_deg(q_true, q_est)
    rms = np.sqrt(np.mean(err**2, axis=0))
    assert rms.mean() < 0.6, rms.round(2)
    assert np.mean(rms < 1.0) >= 0.9, rms.round(2)
    assert err.max() < 3.0
    truth = Rotation.from_quat(q_true.reshape(-1, 4), scalar_first=True)
    estimate = Rotation.from_quat(q_est.reshape(-1, 4), scalar_first=True)
    error_ned = np.degrees((estimate * truth.inv()).as_rotvec()).reshape(q_true.shape[:-1] + (3,))
    field = np.asarray(SensorsConfig().magnetometer.field_ned_ut)
    field /= np.linalg.norm(field)
    along = error_ned @ field
    across = np.linalg.norm(error_ned - along[..., None] * field, axis=-1)
    assert np.sqrt(np.mean(across**2, axis=0)).max() < 0.3
    assert across.max() < 1.0
    field_body = Rotation.from_quat(q_true[0], scalar_first=True).inv().apply(field)
    bias = np.array([suite.describe(i)["gyro_turn_on_bias_rad_s"] for i in range(rms.size)])
    t = np.arange(1, q_true.shape[0] + 1) * flights["dt"]
    drift_rms_deg = np.degrees(np.abs(np.sum(bias * field_body, axis=1))) * np.sqrt(np.mean(t**2))
    along_rms = np.sqrt(np.mean(along**2, axis=0))
    assert np.all(along_rms < drift_rms_deg + 0.5), (along_rms - drift_rms_deg).round(2)
