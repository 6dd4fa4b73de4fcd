"""On-board AHRS: a batched multiplicative EKF estimating attitude and gyro bias.

The flight computer's attitude estimate from the gyro, accelerometer and magnetometer samples of
``tvc_gym.physics.sensing.suite.SensorSuite`` (or any recorded data with the same fields), N
vehicles
in one compiled call; the pitot's calibrated airspeed tells it how far to trust gravity's
direction (in forward flight the specific force includes the flight path's acceleration).

Why a multiplicative EKF rather than a Mahony/Madgwick filter: it is the filter class of the
paper's hardware (the UM7 and the VN-100 both run an EKF), it estimates the gyro bias with a
covariance that sets its own gains (fast convergence from a large initial error, then low gain;
no hand-tuned proportional/integral pair), and its 3-parameter error state on top of a
quaternion has no singularity anywhere, pitch = +-90 deg included (the vehicle hovers nose up).
Equations and references: ``tvc_gym.physics.sensing.mekf``; tuning:
``tvc_gym.config.sensors.EstimatorConfig`` and docs/sensors.md section 7.

Example:
    >>> estimator = AttitudeEstimator(None, num_vehicles=2)
    >>> estimator.reset()                 # initialise from the first accel + mag sample
    >>> est = estimator.update(readings, dt_s=0.01)
    >>> est.euler_rad.shape
    (2, 3)
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numba
import numpy as np

from tvc_gym.physics._jit import PARALLEL_MIN_VEHICLES, jit, jit_outlined, jit_parallel
from tvc_gym.physics.frames import euler_zyx_from_quaternion_scalar, normalize_quaternion_scalar
from tvc_gym.physics.sensing.mekf import (
    E_B,
    E_GYRO,
    E_Q,
    NE,
    initialize_from_vectors,
    update_vehicle,
)
from tvc_gym.physics.sensing.params import (
    ACCEL,
    MAG,
    NOUT,
    NUM_SENSORS,
    O_ACCEL,
    O_CAS,
    O_GYRO,
    O_MAG,
    O_NEW,
    vehicle_rows,
)

if TYPE_CHECKING:
    from tvc_gym.config.sensors import EstimatorConfig

__all__ = ["ESTIMATOR_PARAMS_DTYPE", "AttitudeEstimator", "EstimatorOutput"]


ESTIMATOR_PARAMS_DTYPE = np.dtype(
    [
        ("gyro_var", np.float64),  # [rad^2/s] gyro noise density squared (attitude process)
        ("bias_var", np.float64),  # [rad^2/s^3] bias random walk squared
        ("accel_var", np.float64),  # [m^2/s^4] per sample
        ("accel_residual_gain", np.float64),
        ("accel_gate_m_s2", np.float64),
        ("heading_var", np.float64),  # [rad^2] per sample
        ("declination_rad", np.float64),
        ("mag_min_horizontal_fraction", np.float64),
        ("initial_attitude_var", np.float64),  # [rad^2]
        ("initial_bias_var", np.float64),  # [rad^2/s^2]
        ("accel_airspeed_gain_per_s", np.float64),  # [1/s] gravity noise per m/s of CAS
        ("mag_vector", np.int64),  # 1: field-direction update, 0: heading only
        ("mag_reference", np.float64, (3,)),  # unit reference field, NED
        ("mag_var", np.float64),  # [rad^2] per sample and component
    ]
)


NOUT_ESTIMATE = 16
"""Width of the update's output row: q (4), Euler (3), omega (3), gyro bias (3), std (3)."""


class EstimatorOutput(NamedTuple):
    """The estimate after one update, arrays of N rows (float64, fresh copies).

    Attributes:
        q_body_to_ned: (N, 4) attitude, scalar first.
        euler_rad: (N, 3) ZYX roll, pitch, yaw of it (see ``frames`` for pitch = +-90 deg).
        omega_body_rad_s: (N, 3) gyro sample minus the estimated bias.
        gyro_bias_rad_s: (N, 3) estimated gyro bias.
        attitude_std_rad: (N, 3) 1-sigma of the attitude error (body axes) from the covariance.
    """

    q_body_to_ned: np.ndarray
    euler_rad: np.ndarray
    omega_body_rad_s: np.ndarray
    gyro_bias_rad_s: np.ndarray
    attitude_std_rad: np.ndarray


def pack_estimator_params(config) -> np.ndarray:
    """One ``ESTIMATOR_PARAMS_DTYPE`` record (as a (1,) array) from an ``EstimatorConfig``."""
    p = np.zeros(1, dtype=ESTIMATOR_PARAMS_DTYPE)
    p["gyro_var"] = config.gyro_noise_density_rad_s_rthz**2
    p["bias_var"] = config.gyro_bias_random_walk_rad_s_rts**2
    p["accel_var"] = config.accel_noise_m_s2**2
    p["accel_residual_gain"] = config.accel_residual_gain
    p["accel_gate_m_s2"] = config.accel_gate_m_s2
    p["heading_var"] = config.heading_noise_rad**2
    p["declination_rad"] = config.mag_declination_rad
    p["mag_min_horizontal_fraction"] = config.mag_min_horizontal_fraction
    p["initial_attitude_var"] = config.initial_attitude_std_rad**2
    p["initial_bias_var"] = config.initial_gyro_bias_std_rad_s**2
    p["accel_airspeed_gain_per_s"] = config.accel_airspeed_gain_per_s
    p["mag_vector"] = config.mag_update == "vector"
    inc, dec = config.mag_inclination_rad, config.mag_declination_rad
    p["mag_reference"][0] = (math.cos(inc) * math.cos(dec), math.cos(inc) * math.sin(dec),
                             math.sin(inc))  # fmt: skip
    p["mag_var"] = config.mag_noise_rad**2
    return p


@jit
def _initial_covariance(p, cov, i):
    for a in range(6):
        for b in range(6):
            cov[i, a, b] = 0.0
    for a in range(3):
        cov[i, a, a] = p["initial_attitude_var"]
        cov[i, 3 + a, 3 + a] = p["initial_bias_var"]


@jit
def _reset_rows(p, est, cov, ready, rows, q, bias, given):
    """``AttitudeEstimator.reset`` of ``rows``; returns the first bad input row (else -1)."""
    if given:
        for j in range(rows.shape[0]):
            norm = math.sqrt(q[j, 0] ** 2 + q[j, 1] ** 2 + q[j, 2] ** 2 + q[j, 3] ** 2)
            if not (norm >= 1e-9 and math.isfinite(norm)):
                return j
            for k in range(3):
                if not math.isfinite(bias[j, k]):
                    return j
    for j in range(rows.shape[0]):
        i = rows[j]
        est[i, :] = 0.0
        if given:
            q0, q1, q2, q3 = normalize_quaternion_scalar(q[j, 0], q[j, 1], q[j, 2], q[j, 3])
            est[i, E_Q], est[i, E_Q + 1], est[i, E_Q + 2], est[i, E_Q + 3] = q0, q1, q2, q3
            for k in range(3):
                est[i, E_B + k] = bias[j, k]
            _initial_covariance(p, cov, i)
            ready[i] = 1
        else:
            est[i, E_Q] = 1.0
            cov[i, :, :] = 0.0
            ready[i] = 0
    return -1


@jit_outlined
def estimate_vehicle(i, p, est, cov, work, vec, ready, raw, dt, out, with_euler):
    """Vehicle ``i``'s update (or its initialisation) and its output row (whole-batch arrays).

    ``with_euler`` False leaves the Euler columns (4:7) of ``out`` alone (the env reads q).
    """
    if ready[i] == 0:  # waiting for a first accelerometer + magnetometer sample
        if initialize_from_vectors(est, i, raw, p["declination_rad"]):
            _initial_covariance(p, cov, i)
            for j in range(3):
                est[i, E_GYRO + j] = raw[i, O_GYRO + j]
            ready[i] = 2
    else:
        step = dt
        if ready[i] == 1:  # given an initial attitude: no propagation into this first sample
            for j in range(3):
                est[i, E_GYRO + j] = raw[i, O_GYRO + j]
            step = 0.0
            ready[i] = 2
        use_accel = raw[i, O_NEW + ACCEL] != 0.0
        use_mag = raw[i, O_NEW + MAG] != 0.0
        update_vehicle(p, est, cov, work, vec, i, raw, use_accel, use_mag, step)
    q0, q1, q2, q3 = est[i, E_Q], est[i, E_Q + 1], est[i, E_Q + 2], est[i, E_Q + 3]
    out[i, 0], out[i, 1], out[i, 2], out[i, 3] = q0, q1, q2, q3
    if with_euler:
        out[i, 4], out[i, 5], out[i, 6] = euler_zyx_from_quaternion_scalar(q0, q1, q2, q3)
    for j in range(3):
        out[i, 7 + j] = raw[i, O_GYRO + j] - est[i, E_B + j]
        out[i, 10 + j] = est[i, E_B + j]
        out[i, 13 + j] = math.sqrt(max(cov[i, j, j], 0.0))


@jit
def estimate_serial(params, est, cov, work, vec, ready, raw, dt, out):
    """``estimate_vehicle`` for every vehicle (the arrays of ``AttitudeEstimator``)."""
    p = params[0]
    for i in range(est.shape[0]):
        estimate_vehicle(i, p, est, cov, work, vec, ready, raw, dt, out, True)


@jit_parallel
def estimate_parallel(params, est, cov, work, vec, ready, raw, dt, out):
    """``estimate_serial``, threaded (same results, vehicle by vehicle)."""
    for k in numba.prange(est.shape[0]):
        i = np.int64(k)  # prange's index is unsigned: one specialisation for both drivers
        estimate_vehicle(i, params[0], est, cov, work, vec, ready, raw, dt, out, True)


def _default_config():
    from tvc_gym.config.sensors import EstimatorConfig  # the config layer sits above physics

    return EstimatorConfig()


def _assemble(readings, n: int) -> np.ndarray:
    """The (N, NOUT) sample array from an object with gyro, accelerometer and magnetometer.

    The calibrated airspeed is optional (absent: 0, no in-flight de-weighting of gravity).
    """
    raw = np.zeros((n, NOUT))
    for name, column in (("gyro_rad_s", O_GYRO), ("accel_m_s2", O_ACCEL), ("mag", O_MAG)):
        value = np.asarray(getattr(readings, name), dtype=np.float64)
        if value.shape != (n, 3):
            raise ValueError(f"{name} must have shape ({n}, 3), got {value.shape}")
        raw[:, column : column + 3] = value
    airspeed = getattr(readings, "calibrated_airspeed_m_s", None)
    if airspeed is not None:
        airspeed = np.asarray(airspeed, dtype=np.float64)
        if airspeed.shape != (n,):
            raise ValueError(
                f"calibrated_airspeed_m_s must have shape ({n},), got {airspeed.shape}"
            )
        raw[:, O_CAS] = airspeed
    fresh = getattr(readings, "new_sample", None)
    if fresh is None:
        raw[:, O_NEW : O_NEW + NUM_SENSORS] = 1.0
    else:
        fresh = np.asarray(fresh)
        if fresh.shape != (n, NUM_SENSORS):
            raise ValueError(f"new_sample must have shape ({n}, {NUM_SENSORS}), got {fresh.shape}")
        raw[:, O_NEW : O_NEW + NUM_SENSORS] = fresh != 0
    return raw


class AttitudeEstimator:
    """The AHRS of N vehicles (one tuning for all; see the module docstring).

    Args:
        config: a ``tvc_gym.config.sensors.EstimatorConfig`` (None: the documented defaults).
        num_vehicles: batch size N >= 1.
    """

    def __init__(self, config: EstimatorConfig | None, num_vehicles: int) -> None:
        if int(num_vehicles) != num_vehicles or num_vehicles < 1:
            raise ValueError(f"num_vehicles must be an integer >= 1, got {num_vehicles}")
        self.num_vehicles = n = int(num_vehicles)
        self.config = _default_config() if config is None else config
        self._params = pack_estimator_params(self.config)
        self._est = np.zeros((n, NE))
        self._est[:, E_Q] = 1.0
        self._cov = np.zeros((n, 6, 6))
        self._work = np.zeros((n, 3, 3, 3))
        self._vec = np.zeros((n, 2, 6))
        self._ready = np.zeros(n, dtype=np.int64)
        self._kernel = estimate_parallel if n >= PARALLEL_MIN_VEHICLES else estimate_serial

    def reset(
        self,
        q_body_to_ned: np.ndarray | None = None,
        indices=None,
        gyro_bias_rad_s: np.ndarray | None = None,
    ) -> None:
        """Restart the filter: initial covariance from the configuration.

        Args:
            q_body_to_ned: (N, 4) (or (len(indices), 4), or (4,) for all) initial guess;
                None: initialise each vehicle from its first accelerometer + magnetometer
                sample (TRIAD) at the next ``update``, which then only initialises.
            indices: which vehicles to reset (default all).
            gyro_bias_rad_s: with ``q_body_to_ned``: (k, 3) or (3,) initial bias estimates, e.g.
                what a ground alignment learnt (``initial_gyro_bias_std_deg_s`` is then their
                uncertainty); default zero.
        """
        rows = vehicle_rows(indices, self.num_vehicles)
        k = rows.size
        given = q_body_to_ned is not None
        q = np.zeros((k, 4))
        if given:
            q = np.asarray(q_body_to_ned, dtype=np.float64)
            q = np.broadcast_to(q, (k, 4)) if q.shape == (4,) else q
            if q.shape != (k, 4):
                raise ValueError(f"q_body_to_ned must have shape ({k}, 4), got {q.shape}")
        bias = np.zeros((k, 3))
        if gyro_bias_rad_s is not None:
            if not given:
                raise ValueError("gyro_bias_rad_s needs q_body_to_ned (an aligned start)")
            bias = np.asarray(gyro_bias_rad_s, dtype=np.float64)
            bias = np.broadcast_to(bias, (k, 3)) if bias.shape == (3,) else bias
            if bias.shape != (k, 3):
                raise ValueError(f"gyro_bias_rad_s must have shape ({k}, 3), got {bias.shape}")
        bad = _reset_rows(self._params[0], self._est, self._cov, self._ready, rows, q, bias, given)
        if bad >= 0:
            raise ValueError(
                f"q_body_to_ned and gyro_bias_rad_s must be finite and q nonzero; row {bad}: "
                f"q = {q[bad].tolist()}, bias = {bias[bad].tolist()}"
            )

    def update(self, readings, dt_s: float) -> EstimatorOutput:
        """Advance by ``dt_s`` with one step of sensor readings.

        Args:
            readings: a ``SensorReadings`` (its ``raw`` array is read directly), or any object
                with ``gyro_rad_s``, ``accel_m_s2``, ``mag`` (N, 3) arrays and optionally
                ``calibrated_airspeed_m_s`` (N,) (default 0) and ``new_sample`` (N, 5) bool:
                accelerometer and magnetometer are fused only where their sample is new;
                default all new.
            dt_s: time since the previous update [s] (the control step).
        """
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be finite and > 0, got {dt_s}")
        n = self.num_vehicles
        raw = getattr(readings, "raw", None)
        if not (
            type(raw) is np.ndarray
            and raw.shape == (n, NOUT)
            and raw.dtype == np.float64
            and raw.flags.c_contiguous
        ):
            raw = _assemble(readings, n)
        out = np.empty((n, NOUT_ESTIMATE))
        self._kernel(
            self._params, self._est, self._cov, self._work, self._vec, self._ready, raw,
            float(dt_s), out,
        )  # fmt: skip
        return EstimatorOutput(
            q_body_to_ned=out[:, 0:4],
            euler_rad=out[:, 4:7],
            omega_body_rad_s=out[:, 7:10],
            gyro_bias_rad_s=out[:, 10:13],
            attitude_std_rad=out[:, 13:16],
        )

    @property
    def covariance(self) -> np.ndarray:
        """(N, 6, 6) error covariance (attitude [rad], bias [rad/s]), a copy."""
        return self._cov.copy()
