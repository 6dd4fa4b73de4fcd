"""Attitude estimator (MEKF): initialisation, convergence, manoeuvre accuracy, pitch +-90 deg.

Truth trajectories are analytic (attitude as a closed-form function of time, body rates from its
central difference, specific force from the attitude), fed through ``SensorSuite``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from ahrs.filters import EKF
from scipy.spatial.transform import Rotation

from tvc_gym.config.packing import pack_estimator, pack_sensors
from tvc_gym.config.sensors import (
    AccelConfig,
    ConfigError,
    EstimatorConfig,
    GyroConfig,
    ImuConfig,
    MagnetometerConfig,
    SensorsConfig,
    parse_estimator,
)
from tvc_gym.physics import state as sx
from tvc_gym.physics.atmosphere import G0
from tvc_gym.physics.frames import euler_from_quaternion, quaternion_from_dcm_scalar
from tvc_gym.physics.sensing.estimator import PARALLEL_MIN_VEHICLES, AttitudeEstimator
from tvc_gym.physics.sensing.suite import SensorSuite

DT = 0.01
NOSE_UP = Rotation.from_euler("ZYX", [0.0, 90.0, 0.0], degrees=True)


def attitude_error_deg(q_true: np.ndarray, q_est: np.ndarray) -> np.ndarray:
    """Angle of the rotation between two attitudes [deg] (broadcast, any leading shape)."""
    q_true, q_est = np.broadcast_arrays(q_true, q_est)
    shape = q_true.shape[:-1]
    a = Rotation.from_quat(q_true.reshape(-1, 4), scalar_first=True)
    b = Rotation.from_quat(q_est.reshape(-1, 4), scalar_first=True)
    return np.degrees((a.inv() * b).magnitude()).reshape(shape)


def rates_from_attitude(attitude, t: np.ndarray, h: float = 1e-5) -> np.ndarray:
    """Body rates of an analytic ``attitude(t) -> Rotation``: R(t-h)^-1 R(t+h) = exp(2 h w)."""
    return (attitude(t - h).inv() * attitude(t + h)).as_rotvec() / (2.0 * h)


def gravity_force(rot: Rotation) -> np.ndarray:
    """Specific force at rest (or rotating about the CG on a rig): -g NED-down, body axes."""
    return rot.inv().apply([0.0, 0.0, -G0])


def thrust_force(rot: Rotation) -> np.ndarray:
    """A thrust-only vehicle holding altitude: specific force along body x, T/m = g / cos(tilt)."""
    c = rot.as_matrix()
    force = np.zeros((len(rot), 3))
    force[:, 0] = -G0 / c[:, 2, 0]
    return force


def run(attitude, force_of, duration_s, seeds, sensors=None, estimator=None, q_init=None):
    """Feed an analytic trajectory to N = len(seeds) vehicles; return truth and estimates."""
    t = np.arange(round(duration_s / DT) + 1) * DT
    rot = attitude(t)
    q_true = rot.as_quat(scalar_first=True)
    omega = rates_from_attitude(attitude, t)
    force = force_of(rot)
    n = len(seeds)
    suite = SensorSuite(pack_sensors(sensors), n, DT)
    suite.reset(seeds)
    est = AttitudeEstimator(pack_estimator(estimator), n)
    est.reset(None if q_init is None else np.broadcast_to(q_init, (n, 4)))
    x = np.zeros((n, sx.NX))
    x[:, sx.POS_D] = -100.0
    zeros = np.zeros((n, 3))
    q_est = np.empty((len(t), n, 4))
    for k in range(len(t)):
        x[:, sx.Q_BODY_TO_NED] = q_true[k]
        x[:, sx.OMEGA_BODY] = omega[k]
        readings = suite.measure(t[k], x, np.broadcast_to(force[k], (n, 3)), zeros, zeros)
        q_est[k] = est.update(readings, DT).q_body_to_ned
    return t, q_true, q_est


def hover_manoeuvre(rest_s: float):
    """Nose-up hover, then tilts of 15 and 12 deg (0.3, 0.23 Hz) about north and east, and an
    86 deg heading swing (roll about the vertical body x), eased in over 2 s after ``rest_s``."""

    def attitude(t):
        s = np.clip((np.asarray(t) - rest_s) / 2.0, 0.0, 1.0)
        ramp = s * s * (3.0 - 2.0 * s)
        tau = np.asarray(t) - rest_s
        tilt_n = math.radians(15.0) * np.sin(2 * math.pi * 0.3 * tau) * ramp
        tilt_e = math.radians(12.0) * np.sin(2 * math.pi * 0.23 * tau + 0.5) * ramp
        yaw = 1.5 * np.sin(0.2 * tau) * ramp
        zeros = np.zeros_like(tilt_n)
        tilt = Rotation.from_rotvec(np.column_stack([tilt_n, tilt_e, zeros]))
        heading = Rotation.from_rotvec(np.column_stack([zeros, zeros, yaw]))
        return tilt * heading * NOSE_UP  # NED-frame rotations applied to the hover attitude

    return attitude


def constant(rot: Rotation):
    return lambda t: Rotation.from_quat(np.tile(rot.as_quat(), (np.size(t), 1)))


# --- building blocks --------------------------------------------------------------------------


def test_quaternion_from_dcm_matches_scipy():
    """Shepperd's method against SciPy, random rotations plus the 180-degree branches (1e-12)."""
    rots = Rotation.concatenate([
        Rotation.random(500, random_state=1),
        Rotation.from_rotvec(np.pi * np.eye(3)),
        Rotation.from_rotvec([[np.pi / np.sqrt(2), np.pi / np.sqrt(2), 0.0], [0.0, 0.0, 0.0]]),
    ])  # fmt: skip
    for rot in rots:
        q = np.array(quaternion_from_dcm_scalar(*rot.as_matrix().ravel()))
        expected = rot.as_quat(scalar_first=True)
        assert min(np.abs(q - expected).max(), np.abs(q + expected).max()) < 1e-12


def test_first_sample_initialisation_is_exact_with_ideal_sensors():
    """TRIAD from one accelerometer + magnetometer sample recovers any attitude, nose-up and
    inverted included, with a 12 deg declination (to rounding: 1e-9 deg)."""
    mag = MagnetometerConfig(noise_density_ut_rthz=0.0, field_declination_deg=12.0)
    sensors = SensorsConfig.ideal().model_copy(update={"magnetometer": mag})
    rots = Rotation.concatenate([Rotation.random(40, random_state=5), NOSE_UP,
                                 Rotation.from_euler("ZYX", [30.0, -90.0, 10.0], degrees=True),
                                 Rotation.from_euler("X", [180.0], degrees=True)])  # fmt: skip
    n = len(rots)
    suite = SensorSuite(pack_sensors(sensors), n, DT)
    suite.reset(list(range(n)))
    est = AttitudeEstimator(pack_estimator(EstimatorConfig(mag_declination_deg=12.0)), n)
    est.reset()
    x = np.zeros((n, sx.NX))
    x[:, sx.Q_BODY_TO_NED] = rots.as_quat(scalar_first=True)
    readings = suite.measure(0.0, x, gravity_force(rots), np.zeros((n, 3)), np.zeros((n, 3)))
    out = est.update(readings, DT)
    assert attitude_error_deg(x[:, sx.Q_BODY_TO_NED], out.q_body_to_ned).max() < 1e-9
    np.testing.assert_allclose(out.euler_rad, euler_from_quaternion(out.q_body_to_ned), atol=1e-12)
    np.testing.assert_array_equal(out.gyro_bias_rad_s, 0.0)


def test_propagation_alone_integrates_the_gyro():
    """With no new accelerometer or magnetometer sample, the filter integrates the (ideal) gyro:
    a constant 1 rad/s about a fixed axis for 2 s gives q0 exp(w t) to 1e-9 deg."""
    omega = np.array([0.3, -0.8, 0.52])
    n = 1
    est = AttitudeEstimator(None, n)
    q0 = Rotation.from_euler("ZYX", [10.0, 80.0, -5.0], degrees=True)
    est.reset(q0.as_quat(scalar_first=True)[None])

    class Readings:  # a recorded-data stand-in: only the fields the estimator reads
        gyro_rad_s = omega[None]
        accel_m_s2 = np.array([[0.0, 0.0, -G0]])
        mag = np.array([[20.0, 0.0, 40.0]])
        new_sample = np.zeros((1, 5), dtype=bool)

    for _ in range(201):
        out = est.update(Readings, DT)
    truth = (q0 * Rotation.from_rotvec(omega * 2.0)).as_quat(scalar_first=True)
    assert attitude_error_deg(truth, out.q_body_to_ned[0]) < 1e-9
    np.testing.assert_array_equal(out.omega_body_rad_s[0], omega)


# --- acceptance: convergence, manoeuvre, pitch +-90 deg ---------------------------------------


@pytest.mark.parametrize("hover", [True, False], ids=["nose-up", "level"])
def test_converges_from_30_deg_within_5_s_at_rest(hover):
    """Default noise, initial guess 30 deg off about six axes (body x, y, z, and mixed): error
    below 1 deg throughout 5-10 s (measured: below 1 deg after the first 0.1 s; the floor is
    about 0.2 deg, the accelerometer turn-on bias seen as tilt)."""
    base = NOSE_UP if hover else Rotation.identity()
    axes = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [1, -1, 0], [0, 1, -1]], float)
    errors = Rotation.from_rotvec(math.radians(30.0) * axes / np.linalg.norm(axes, axis=1)[:, None])
    q_init = (base * errors).as_quat(scalar_first=True)
    t, q_true, q_est = run(constant(base), gravity_force, 10.0, seeds=list(range(6)),
                           q_init=q_init)  # fmt: skip
    assert attitude_error_deg(base.as_quat(scalar_first=True), q_init) == pytest.approx(30.0)
    err = attitude_error_deg(q_true[:, None], q_est)
    assert err[t >= 5.0].max() < 1.0


def test_rms_error_below_1_deg_during_hover_manoeuvre():
    """Nose-up TVC hover manoeuvre (tilts 15 / 12 deg at 0.3 / 0.23 Hz, +-86 deg heading swing,
    rates up to 33 deg/s), specific force along the thrust axis only (so the accelerometer never
    sees gravity's direction while tilted), default noise, 8 seeds: after 20 s of alignment at
    rest the RMS attitude error over the 60 s manoeuvre is below 1 deg for every vehicle
    (measured 0.15-0.50 deg) and never exceeds 2 deg (measured 0.70)."""
    rest = 20.0
    t, q_true, q_est = run(hover_manoeuvre(rest), thrust_force, rest + 60.0, seeds=list(range(8)))
    err = attitude_error_deg(q_true[:, None], q_est)[t >= rest]
    rms = np.sqrt(np.mean(err**2, axis=0))
    assert np.all(rms < 1.0), rms
    assert err.max() < 2.0


@pytest.mark.parametrize("rate_rad_s", [0.5, 2.0])
def test_no_divergence_through_pitch_90(rate_rad_s):
    """Continuous pitch loops on a rig (rotation about the CG, specific force = -g): the attitude
    passes pitch +90 and -90 deg repeatedly; the error stays below 2 deg (measured max 1.0, of
    the TRIAD start) and below 1 deg RMS, default noise, 4 seeds."""

    def attitude(t):
        angle = rate_rad_s * np.clip(np.asarray(t) - 2.0, 0.0, None)
        return Rotation.from_euler("ZY", np.column_stack([np.full_like(angle, 0.4), angle]))

    t, q_true, q_est = run(attitude, gravity_force, 27.0, seeds=[1, 2, 3, 4])
    pitch = np.degrees(euler_from_quaternion(q_true)[:, 1])
    assert pitch.max() > 89.9 and pitch.min() < -89.9
    err = attitude_error_deg(q_true[:, None], q_est)
    assert err.max() < 2.0
    assert np.sqrt(np.mean(err[t > 2.0] ** 2, axis=0)).max() < 1.0


def test_gyro_bias_is_estimated_at_rest():
    """30 s at rest, nose up: the estimated bias matches the drawn turn-on bias within 0.01 deg/s
    per axis (from 0.1 deg/s; measured within 0.0013). The Gauss-Markov part is off here so the
    true bias is exactly the turn-on draw."""
    sensors = SensorsConfig(imu=ImuConfig(gyro=GyroConfig(bias_instability_deg_h=0.0)))
    seeds = [1, 2, 3, 4]
    suite = SensorSuite(pack_sensors(sensors), len(seeds), DT)
    suite.reset(seeds)
    est = AttitudeEstimator(None, len(seeds))
    est.reset()
    x = np.zeros((len(seeds), sx.NX))
    x[:, sx.Q_BODY_TO_NED] = NOSE_UP.as_quat(scalar_first=True)
    force = np.tile([G0, 0.0, 0.0], (len(seeds), 1))
    for _ in range(3000):
        readings = suite.measure(0.0, x, force, 0 * force, 0 * force)
        out = est.update(readings, DT)
    true_bias = np.array([suite.describe(i)["gyro_turn_on_bias_rad_s"] for i in range(4)])
    assert np.abs(np.degrees(out.gyro_bias_rad_s - true_bias)).max() < 0.01
    np.testing.assert_array_equal(out.omega_body_rad_s, readings.gyro_rad_s - out.gyro_bias_rad_s)
    assert np.all(np.degrees(out.attitude_std_rad) < 1.0)


def test_agrees_with_the_ahrs_package_at_rest():
    """An independent EKF (``ahrs.filters.EKF``, NED frame) on the same noisy samples of eight
    static attitudes: both within 1 deg of the truth and of each other after 10 s. ``ahrs`` takes
    the gravity vector as its accelerometer input (the negative of specific force) and no bias,
    so the gyro turn-on bias is off here."""
    imu = ImuConfig(gyro=GyroConfig(turn_on_bias_std_deg_s=0.0),
                    accel=AccelConfig(turn_on_bias_std_m_s2=0.0))  # fmt: skip
    sensors = SensorsConfig(imu=imu)
    rots = Rotation.from_euler("ZYX", [[40, 25, -30], [0, 90, 0], [120, -60, 45], [-150, 10, 170],
                                       [75, -89, 0], [10, 5, 5], [-60, 45, -120], [200, 0, 90]],
                               degrees=True)  # fmt: skip
    n = len(rots)
    suite = SensorSuite(pack_sensors(sensors), n, DT)
    suite.reset(list(range(n)))
    est = AttitudeEstimator(None, n)
    est.reset()
    x = np.zeros((n, sx.NX))
    x[:, sx.Q_BODY_TO_NED] = rots.as_quat(scalar_first=True)
    samples = []
    for _ in range(1000):
        r = suite.measure(0.0, x, gravity_force(rots), np.zeros((n, 3)), np.zeros((n, 3)))
        ours = est.update(r, DT).q_body_to_ned
        samples.append((r.gyro_rad_s.copy(), r.accel_m_s2.copy(), r.mag.copy()))
    gyro, accel, mag = (np.array([s[j] for s in samples]) for j in range(3))
    for i in range(n):
        theirs = EKF(gyr=gyro[:, i], acc=-accel[:, i], mag=mag[:, i], frequency=1 / DT,
                     frame="NED", magnetic_ref=60.0).Q[-1]  # fmt: skip
        truth = x[i, sx.Q_BODY_TO_NED]
        assert attitude_error_deg(truth, ours[i]) < 1.0
        assert attitude_error_deg(truth, theirs) < 1.0
        assert attitude_error_deg(ours[i], theirs) < 1.0


def test_slower_accelerometer_and_magnetometer_are_fused_when_fresh():
    """25 Hz accelerometer and magnetometer at a 100 Hz control rate: still converges from 30 deg
    within 5 s (held samples are not fused again)."""
    imu = ImuConfig(accel=AccelConfig(rate_hz=25.0))
    sensors = SensorsConfig(imu=imu, magnetometer=MagnetometerConfig(rate_hz=25.0))
    q_init = (NOSE_UP * Rotation.from_rotvec([0.3, 0.3, 0.3])).as_quat(scalar_first=True)
    t, q_true, q_est = run(constant(NOSE_UP), gravity_force, 8.0, seeds=[1, 2], sensors=sensors,
                           q_init=q_init)  # fmt: skip
    assert attitude_error_deg(q_true[:, None], q_est)[t >= 5.0].max() < 1.0


@pytest.mark.parametrize("mode", ["vector", "heading"])
def test_magnetometer_alone_observes_what_the_field_direction_can(mode):
    """Accelerometer never fused, level at rest, no gyro bias, initial errors of 3 deg about NED
    east (normal to the 60 deg-dip field B), about B itself and about down. The vector update
    removes every rotation that moves the field (east, and down's part normal to B) to below
    0.1 deg in 5 s and leaves the one about B where it was (within 0.1 deg, the second-order
    terms of composing 3 deg rotations: one vector cannot observe it); the heading update never
    tilts (within 0.1 deg) and turns the estimate about down until the field's horizontal part
    reads north: a north tilt e_N leaves e_N tan(dip) about down, so it too keeps the rotation
    about B. (Without the covariance reset of every fold, the vector case drifted 0.8 deg about
    B on magnetometer noise alone.)"""
    field = np.array([0.5, 0.0, math.sqrt(3.0) / 2.0])
    axes = np.array([[0.0, 1.0, 0.0], field, [0.0, 0.0, 1.0]])
    errors = Rotation.from_rotvec(math.radians(3.0) * axes)  # NED-frame errors
    n = len(axes)
    gyro = GyroConfig(turn_on_bias_std_deg_s=0.0, bias_instability_deg_h=0.0)
    suite = SensorSuite(
        pack_sensors(SensorsConfig(imu=ImuConfig(gyro=gyro))), n, DT
    )  # no bias to drift on
    suite.reset(list(range(n)))
    est = AttitudeEstimator(
        pack_estimator(EstimatorConfig(mag_update=mode, initial_attitude_std_deg=10.0)), n
    )
    est.reset(errors.as_quat(scalar_first=True))
    x = np.zeros((n, sx.NX))
    x[:, sx.Q0] = 1.0
    force = np.tile([0.0, 0.0, -G0], (n, 1))

    class MagOnly:  # the suite's samples with the accelerometer marked as not new
        pass

    for _ in range(500):
        r = suite.measure(0.0, x, force, 0 * force, 0 * force)
        MagOnly.gyro_rad_s, MagOnly.accel_m_s2, MagOnly.mag = r.gyro_rad_s, r.accel_m_s2, r.mag
        MagOnly.new_sample = r.new_sample.copy()
        MagOnly.new_sample[:, 1] = False
        out = est.update(MagOnly, DT)
    residual = Rotation.from_quat(out.q_body_to_ned, scalar_first=True).as_rotvec()  # NED frame
    along = residual @ field
    across = np.linalg.norm(residual - along[:, None] * field, axis=1)
    if mode == "vector":
        assert np.degrees(across).max() < 0.1
        np.testing.assert_allclose(np.degrees(along), [0.0, 3.0, 3.0 * field[2]], atol=0.1)
    else:
        tilt = np.degrees(errors.as_rotvec()[:, :2])
        np.testing.assert_allclose(np.degrees(residual[:, :2]), tilt, atol=0.1)
        down = tilt[:, 0] * field[2] / field[0]  # where the field's heading reads north
        np.testing.assert_allclose(np.degrees(residual[:, 2]), down, atol=0.1)


# --- batching and bad input -------------------------------------------------------------------


def test_batch_equals_single_bit_for_bit():
    """Different vehicles, small and parallel-size batches: each row equals its own single run."""
    n = PARALLEL_MIN_VEHICLES + 1
    rots = Rotation.random(n, random_state=8)
    suite = SensorSuite(None, n, DT)
    suite.reset(list(range(n)))
    x = np.zeros((n, sx.NX))
    x[:, sx.Q_BODY_TO_NED] = rots.as_quat(scalar_first=True)
    readings = []
    for k in range(30):
        x[:, sx.OMEGA_BODY] = 0.2 * np.sin(0.1 * k + np.arange(n))[:, None]
        readings.append(suite.measure(0.0, x, gravity_force(rots), 0 * x[:, :3], 0 * x[:, :3]))
    batch = AttitudeEstimator(None, n)
    batch.reset()
    outs = [batch.update(r, DT).q_body_to_ned for r in readings]
    for i in (0, 5, n - 1):
        single = AttitudeEstimator(None, 1)
        single.reset()
        for r, out in zip(readings, outs, strict=True):
            row = type(r)(r.time_s, *(np.asarray(f)[i : i + 1] for f in r[1:]))
            np.testing.assert_array_equal(single.update(row, DT).q_body_to_ned[0], out[i])


def test_bad_input_is_reported():
    est = AttitudeEstimator(None, 2)
    with pytest.raises(ValueError, match="q_body_to_ned"):
        est.reset(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="nonzero"):
        est.reset(np.zeros((2, 4)))
    with pytest.raises(ValueError, match="indices"):
        est.reset(indices=[0, 0])

    class Bad:
        gyro_rad_s = np.zeros((3, 3))
        accel_m_s2 = np.zeros((2, 3))
        mag = np.zeros((2, 3))

    with pytest.raises(ValueError, match=r"gyro_rad_s must have shape \(2, 3\)"):
        est.update(Bad, DT)
    with pytest.raises(ValueError, match="dt_s"):
        est.update(Bad, 0.0)
    Bad.gyro_rad_s = np.zeros((2, 3))
    Bad.calibrated_airspeed_m_s = np.zeros(3)
    with pytest.raises(ValueError, match=r"calibrated_airspeed_m_s must have shape \(2,\)"):
        est.update(Bad, DT)


def test_estimator_config_names_bad_keys():
    """The new estimator fields validate like the others: dotted key, allowed range, value."""
    with pytest.raises(ConfigError) as info:
        parse_estimator({"mag_update": "both", "mag_inclination_deg": 95.0,
                         "accel_airspeed_gain_per_s": -1.0}, prefix="estimator")  # fmt: skip
    assert sorted(info.value.problems) == [
        "estimator.accel_airspeed_gain_per_s: out of range, allowed [0, 100], got -1.0",
        "estimator.mag_inclination_deg: out of range, allowed [-90, 90], got 95.0",
        "estimator.mag_update: not an allowed value, allowed one of 'vector', 'heading', "
        "got 'both'",
    ]
    config = parse_estimator({"mag_inclination_deg": {"value": 64.5, "source": "WMM"}})
    assert config.mag_inclination_rad == pytest.approx(math.radians(64.5))
    assert config.provenance == {"mag_inclination_deg": "WMM"}
