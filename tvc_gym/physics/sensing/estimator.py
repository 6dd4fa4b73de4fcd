"""On-board AHRS: a batched multiplicative EKF estimating attitude and gyro bias.

The flight computer's attitude estimate from the gyro, accelerometer and magnetometer samples of
``tvc_gym.physics.sensing.suite.SensorSuite`` (or any recorded data with the same fields), N
vehicles in one compiled call; the pitot's calibrated airspeed tells it how far to trust gravity's
direction (in forward flight the specific force includes the flight path's acceleration).

Why a multiplicative EKF rather than a Mahony/Madgwick filter: it is the filter class of the
paper's hardware (the UM7 and the VN-100 both run an EKF), it estimates the gyro bias with a
covariance that sets its own gains (fast convergence from a large initial error, then low gain;
no hand-tuned proportional/integral pair), and its 3-parameter error state on top of a
quaternion has no singularity anywhere, pitch = +-90 deg included (the vehicle hovers nose up).
Equations and references: ``tvc_gym.physics.sensing.mekf``; tuning: ``estimator_record`` (SI
values; a configuration's: ``pack_estimator`` of the config layer, ``config/packing.py``) and
docs/sensors.md section 7.

Example:
    >>> estimator = AttitudeEstimator(None, num_vehicles=2)
    >>> estimator.reset()                 # initialise from the first accel + mag sample
    >>> est = estimator.update(readings, dt_s=0.01)
    >>> est.euler_rad.shape
    (2, 3)
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from tvc_gym.physics.frames import euler_zyx_from_quaternion_scalar, normalize_quaternion_scalar
from tvc_gym.physics.jit import PARALLEL_MIN_VEHICLES, jit, jit_outlined, jit_parallel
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

__all__ = [
    "ESTIMATOR_PARAMS_DTYPE",
    "AttitudeEstimator",
    "EstimatorArrays",
    "EstimatorOutput",
    "estimator_record",
]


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


def estimator_record(
    *,
    gyro_noise_density_rad_s_rthz: float = math.radians(0.01),
    gyro_bias_random_walk_rad_s_rts: float = math.radians(1e-3),
    accel_noise_m_s2: float = 0.3,
    accel_airspeed_gain_per_s: float = 1.0,
    accel_residual_gain: float = 8.0,
    accel_gate_m_s2: float = 3.0,
    mag_vector: bool = True,
    mag_noise_rad: float = math.radians(0.5),
    heading_noise_rad: float = math.radians(3.0),
    mag_declination_rad: float = 0.0,
    mag_inclination_rad: float = math.radians(60.0),
    mag_min_horizontal_fraction: float = 0.1,
    initial_attitude_std_rad: float = math.radians(30.0),
    initial_gyro_bias_std_rad_s: float = math.radians(0.2),
) -> np.ndarray:
    """One ``ESTIMATOR_PARAMS_DTYPE`` record (a (1,) array) from the filter's tuning, SI units.

    The defaults are the documented tuning (docs/sensors.md section 7; the same values as
    the config layer's default ``EstimatorConfig()``, packed by ``pack_estimator`` in
    ``config/packing.py``; tested equal).

    Args:
        gyro_noise_density_rad_s_rthz: attitude process noise [rad/s/sqrt(Hz)].
        gyro_bias_random_walk_rad_s_rts: bias process noise [rad/s/sqrt(s)].
        accel_noise_m_s2: per-sample gravity-reference noise [m/s^2].
        accel_airspeed_gain_per_s: added gravity noise per m/s of calibrated airspeed [1/s].
        accel_residual_gain: noise inflation per rad of residual [-].
        accel_gate_m_s2: skip the update where ``| |f| - g |`` exceeds this [m/s^2].
        mag_vector: fuse the field's direction (True) or only its heading (False).
        mag_noise_rad: per-sample field-direction noise [rad] (vector update).
        heading_noise_rad: per-sample heading noise [rad] (heading update).
        mag_declination_rad: reference declination, east of true north [rad].
        mag_inclination_rad: reference dip, down positive [rad] (vector update).
        mag_min_horizontal_fraction: skip the heading where ``|m_h| / |m|`` is below [-].
        initial_attitude_std_rad: initial 1-sigma per axis [rad].
        initial_gyro_bias_std_rad_s: initial bias 1-sigma per axis [rad/s].
    """
    p = np.zeros(1, dtype=ESTIMATOR_PARAMS_DTYPE)
    p["gyro_var"] = gyro_noise_density_rad_s_rthz**2
    p["bias_var"] = gyro_bias_random_walk_rad_s_rts**2
    p["accel_var"] = accel_noise_m_s2**2
    p["accel_residual_gain"] = accel_residual_gain
    p["accel_gate_m_s2"] = accel_gate_m_s2
    p["heading_var"] = heading_noise_rad**2
    p["declination_rad"] = mag_declination_rad
    p["mag_min_horizontal_fraction"] = mag_min_horizontal_fraction
    p["initial_attitude_var"] = initial_attitude_std_rad**2
    p["initial_bias_var"] = initial_gyro_bias_std_rad_s**2
    p["accel_airspeed_gain_per_s"] = accel_airspeed_gain_per_s
    p["mag_vector"] = bool(mag_vector)
    inc, dec = mag_inclination_rad, mag_declination_rad
    p["mag_reference"][0] = (math.cos(inc) * math.cos(dec), math.cos(inc) * math.sin(dec),
                             math.sin(inc))  # fmt: skip
    p["mag_var"] = mag_noise_rad**2
    return p


class EstimatorArrays(NamedTuple):
    """The arrays ``AttitudeEstimator.update``'s kernel takes (``kernel_arrays``), its own.

    Attributes:
        params: (1,) ``ESTIMATOR_PARAMS_DTYPE``, the tuning of every vehicle.
        est: (N, NE) filter state: attitude quaternion, gyro bias, last gyro sample
            (``mekf.E_*``).
        cov: (N, 6, 6) error covariance (attitude [rad], bias [rad/s]).
        work: (N, 3, 3, 3) per-vehicle scratch of the update.
        vec: (N, 2, 6) per-vehicle scratch vectors of the update.
        ready: (N,) int64: 0 waiting for a first sample, 1 given an attitude, 2 running.
    """

    params: np.ndarray
    est: np.ndarray
    cov: np.ndarray
    work: np.ndarray
    vec: np.ndarray
    ready: np.ndarray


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
        params: the tuning, a (1,) ``ESTIMATOR_PARAMS_DTYPE`` array (``estimator_record``;
            from a configuration: ``pack_estimator`` in ``config/packing.py``); None: the
            documented defaults, ``estimator_record()``. Copied.
        num_vehicles: batch size N >= 1.
        parallel: run the threaded (``prange``) driver; default (None) from N
            (``N >= PARALLEL_MIN_VEHICLES``). Both give identical results.
    """

    def __init__(
        self, params: np.ndarray | None, num_vehicles: int, *, parallel: bool | None = None
    ) -> None:
        if int(num_vehicles) != num_vehicles or num_vehicles < 1:
            raise ValueError(f"num_vehicles must be an integer >= 1, got {num_vehicles}")
        self.num_vehicles = n = int(num_vehicles)
        if params is None:
            params = estimator_record()
        if not (isinstance(params, np.ndarray) and params.dtype == ESTIMATOR_PARAMS_DTYPE
                and params.shape == (1,)):  # fmt: skip
            raise ValueError(
                "params must be a (1,) array of ESTIMATOR_PARAMS_DTYPE (estimator_record), "
                f"got {type(params).__name__} {getattr(params, 'shape', '')} "
                f"{getattr(params, 'dtype', '')}"
            )
        self.params = params.copy()
        self._est = np.zeros((n, NE))
        self._est[:, E_Q] = 1.0
        self._cov = np.zeros((n, 6, 6))
        self._work = np.zeros((n, 3, 3, 3))
        self._vec = np.zeros((n, 2, 6))
        self._ready = np.zeros(n, dtype=np.int64)
        threaded = n >= PARALLEL_MIN_VEHICLES if parallel is None else bool(parallel)
        self._kernel = estimate_parallel if threaded else estimate_serial

    def kernel_arrays(self) -> EstimatorArrays:
        """The estimator's own arrays, as its update kernel takes them (not copies).

        For a caller that runs ``estimate_vehicle`` itself (the env engine's one-call step).
        """
        return EstimatorArrays(
            self.params, self._est, self._cov, self._work, self._vec, self._ready
        )

    def reset(
        self,
        q_body_to_ned: np.ndarray | None = None,
        indices=None,
        gyro_bias_rad_s: np.ndarray | None = None,
    ) -> None:
        """Restart the filter: initial covariance from the tuning record.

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
        bad = _reset_rows(self.params[0], self._est, self._cov, self._ready, rows, q, bias, given)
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
            self.params, self._est, self._cov, self._work, self._vec, self._ready, raw,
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
