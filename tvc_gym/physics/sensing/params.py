"""Packed per-vehicle sensor parameters and the layout of the sensors' per-vehicle state.

``pack_sensor_params`` turns one sensors configuration per vehicle (a
``tvc_gym.config.sensors.SensorsConfig``, read by attribute: this module does not import the
config layer) into an (N,) record array of ``SENSOR_PARAMS_DTYPE`` for the kernels, with every
discrete-time coefficient derived once from the configured rates and the control step:

- white noise of density ``N`` sampled every ``T_s``: per-sample std ``N / sqrt(T_s)`` (so the
  Allan deviation at tau is ``N / sqrt(tau)``; IEEE Std 952-1997 annex C);
- first-order Gauss-Markov bias ``b_k+1 = phi b_k + sigma sqrt(1 - phi^2) w_k``,
  ``phi = exp(-T_s / T_c)`` (exact discretisation), with ``sigma`` set so that the peak of its
  Allan deviation equals the configured bias-instability floor (``GM_ADEV_PEAK``);
- random walk ``r_k+1 = r_k + K sqrt(T_s) w_k``;
- first-order lag ``y_k = alpha y_k-1 + (1 - alpha) u_k``, ``alpha = exp(-T_s / tau)``.

Sensor indices (``GYRO`` ... ``PITOT``) order every per-sensor array, and the random streams
(one per vehicle and sensor, plus ``TURN_ON`` for the draws made at reset).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

GYRO = 0
ACCEL = 1
MAG = 2
BARO = 3
PITOT = 4
NUM_SENSORS = 5
TURN_ON = 5  # random stream of the reset-time draws
NUM_STREAMS = 6
SENSOR_NAMES = ("gyro", "accel", "magnetometer", "barometer", "pitot")
_CONFIG_KEYS = ("imu.gyro", "imu.accel", "magnetometer", "barometer", "pitot")

# Per-vehicle float state (N, ND): IMU index k = GYRO or ACCEL, axis j.
D_GM = 0  # + 3 k + j: Gauss-Markov bias
D_RW = 6  # + 3 k + j: random-walk bias
D_TURN_ON = 12  # + 3 k + j: turn-on bias
D_MATRIX = 18  # + 9 k + 3 row + col: (I + scale) diagonal plus misalignment
D_BARO_BIAS = 36
D_BARO_RW = 37
D_BARO_LAG = 38
D_PITOT_BIAS = 39
ND = 40

# Columns of the measurement's output row (N, NOUT): ``SensorReadings.raw``.
O_GYRO = 0  # 3
O_ACCEL = 3  # 3
O_MAG = 6  # 3
O_PRESSURE = 9
O_BARO_ALTITUDE = 10
O_IMPACT = 11
O_IAS = 12
O_CAS = 13
O_NEW = 14  # + sensor index: 1.0 where that sensor took a new sample this step
NOUT = O_NEW + NUM_SENSORS

# Per-vehicle integer clock (N, 2).
C_COUNT = 0  # control steps since reset
C_STARTED = 1  # 0 until the first measurement (which fills the delay lines)

F8 = np.float64
I8 = np.int64

SENSOR_PARAMS_DTYPE = np.dtype(
    [
        ("hold_steps", I8, (NUM_SENSORS,)),  # control steps per sample (zero-order hold)
        ("delay_samples", I8, (NUM_SENSORS,)),  # latency, in samples of that sensor
        ("sample_period_s", F8, (NUM_SENSORS,)),
        # IMU, index GYRO (rad/s) or ACCEL (m/s^2).
        ("imu_white_std", F8, (2,)),  # per sample
        ("imu_gm_sigma", F8, (2,)),  # stationary std of the Gauss-Markov bias
        ("imu_gm_phi", F8, (2,)),
        ("imu_gm_drive", F8, (2,)),  # sigma sqrt(1 - phi^2)
        ("imu_rw_step", F8, (2,)),  # K sqrt(T_s)
        ("imu_turn_on_std", F8, (2,)),
        ("imu_scale_std", F8, (2,)),
        ("imu_misalignment_std", F8, (2,)),  # [rad]
        ("imu_range", F8, (2,)),
        ("imu_quantization", F8, (2,)),  # 0: none
        ("lever_arm_m", F8, (3,)),  # IMU position from the CG, body axes
        # Magnetometer [uT].
        ("mag_field_ned_ut", F8, (3,)),
        ("mag_hard_iron_ut", F8, (3,)),
        ("mag_soft_iron", F8, (3, 3)),
        ("mag_white_std_ut", F8),
        ("mag_range_ut", F8),
        # Barometer [Pa].
        ("baro_white_std_pa", F8),
        ("baro_turn_on_std_pa", F8),
        ("baro_rw_step_pa", F8),
        ("baro_lag_alpha", F8),
        # Pitot [Pa].
        ("pitot_white_std_pa", F8),
        ("pitot_turn_on_std_pa", F8),
        ("pitot_min_airspeed_m_s", F8),
        ("pitot_position_error", F8),
    ]
)


def gauss_markov_allan_variance(tau_s, sigma, correlation_time_s):
    """Allan variance of a first-order Gauss-Markov process (continuous time).

    ``AVAR(tau) = sigma^2 (2x - 3 + 4 e^-x - e^-2x) / x^2`` with ``x = tau / T_c`` (IEEE Std
    952-1997 annex C; it tends to the rate-random-walk line ``(2/3) sigma^2 tau / T_c`` for
    ``tau << T_c`` and to white noise ``2 sigma^2 T_c / tau`` for ``tau >> T_c``). A series
    replaces the cancelling exponentials for ``x < 1e-2``.

    Args:
        tau_s: averaging time(s) [s], > 0 (scalar or array).
        sigma: stationary standard deviation of the process (any unit).
        correlation_time_s: T_c [s].

    Returns:
        The Allan variance [unit^2], shaped like ``tau_s``.
    """
    x = np.asarray(tau_s, dtype=np.float64) / correlation_time_s
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        exact = (2.0 * x - 3.0 + 4.0 * np.exp(-x) - np.exp(-2.0 * x)) / (x * x)
    series = x * (2.0 / 3.0 - x * (0.5 - x * (7.0 / 30.0 - x * (1.0 / 12.0))))
    return sigma * sigma * np.where(x < 1e-2, series, exact)


def _gm_peak() -> tuple[float, float]:
    """``(x*, sqrt(AVAR(x*)) / sigma)`` at the peak of the GM Allan deviation (golden section)."""
    lo, hi = 1.0, 3.0
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(80):
        a = hi - ratio * (hi - lo)
        b = lo + ratio * (hi - lo)
        if gauss_markov_allan_variance(a, 1.0, 1.0) > gauss_markov_allan_variance(b, 1.0, 1.0):
            hi = b
        else:
            lo = a
    x = 0.5 * (lo + hi)
    return x, math.sqrt(float(gauss_markov_allan_variance(x, 1.0, 1.0)))


GM_ADEV_PEAK_TAU, GM_ADEV_PEAK = _gm_peak()
"""The GM Allan deviation peaks at ``tau = 1.8926 T_c`` with ``0.61736 sigma``."""

FLICKER_ADEV_FLOOR = math.sqrt(2.0 * math.log(2.0) / math.pi)
"""0.6643: Allan floor of flicker (1/f) noise per unit IEEE-952 bias-instability coefficient B."""


def _hold_steps(rate_hz: float | None, control_dt_s: float, key: str) -> int:
    """Control steps per sample; the rate must divide the control rate."""
    if rate_hz is None:
        return 1
    ratio = 1.0 / (rate_hz * control_dt_s)
    steps = round(ratio)
    if steps < 1 or abs(ratio - steps) > 1e-9 * steps:
        control_rate = 1.0 / control_dt_s
        raise ValueError(
            f"{key}.rate_hz: not compatible with the control rate {control_rate:g} Hz (sensors "
            "are sampled once per control step and held), allowed the control rate divided by "
            f"an integer ({control_rate:g}, {control_rate / 2:g}, {control_rate / 3:g}, ... Hz), "
            f"got {rate_hz:g}"
        )
    return steps


def _sensor_sections(config) -> tuple:
    return (
        config.imu.gyro,
        config.imu.accel,
        config.magnetometer,
        config.barometer,
        config.pitot,
    )


WHITE_NOISE_FIELDS = (
    "imu_white_std",
    "mag_white_std_ut",
    "baro_white_std_pa",
    "pitot_white_std_pa",
)
"""Record fields of the white-noise standard deviations (linear in the configured levels)."""


def pack_one(record: np.void | np.ndarray, config, control_dt_s: float) -> None:
    """Fill one ``SENSOR_PARAMS_DTYPE`` record from a sensors configuration (see module doc)."""
    sections = _sensor_sections(config)
    for s, (section, key) in enumerate(zip(sections, _CONFIG_KEYS, strict=True)):
        steps = _hold_steps(section.rate_hz, control_dt_s, key)
        record["hold_steps"][s] = steps
        record["delay_samples"][s] = section.latency_samples
        record["sample_period_s"][s] = steps * control_dt_s
    gyro, accel, mag, baro, pitot = sections
    imu = (
        (gyro.noise_density_rad_s_rthz, gyro.bias_instability_rad_s,
         gyro.bias_correlation_time_s, gyro.bias_random_walk_rad_s_rts,
         gyro.turn_on_bias_std_rad_s, gyro.scale_factor_std, gyro.misalignment_std_rad,
         gyro.range_rad_s, gyro.quantization_rad_s),
        (accel.noise_density_m_s2_rthz, accel.bias_instability_m_s2,
         accel.bias_correlation_time_s, accel.bias_random_walk_m_s2_rts,
         accel.turn_on_bias_std_m_s2, accel.scale_factor_std, accel.misalignment_std_rad,
         accel.range_m_s2, accel.quantization_m_s2),
    )  # fmt: skip
    for k, (density, floor, tc, walk, turn_on, scale, misalign, limit, quantum) in enumerate(imu):
        period = record["sample_period_s"][k]
        sigma = floor / GM_ADEV_PEAK
        record["imu_white_std"][k] = density / math.sqrt(period)
        record["imu_gm_sigma"][k] = sigma
        record["imu_gm_phi"][k] = math.exp(-period / tc)
        record["imu_gm_drive"][k] = sigma * math.sqrt(-math.expm1(-2.0 * period / tc))
        record["imu_rw_step"][k] = walk * math.sqrt(period)
        record["imu_turn_on_std"][k] = turn_on
        record["imu_scale_std"][k] = scale
        record["imu_misalignment_std"][k] = misalign
        record["imu_range"][k] = limit
        record["imu_quantization"][k] = quantum
    record["lever_arm_m"][:] = config.imu.lever_arm_m
    record["mag_field_ned_ut"][:] = mag.field_ned_ut
    record["mag_hard_iron_ut"][:] = mag.hard_iron_ut
    record["mag_soft_iron"][:] = mag.soft_iron
    record["mag_white_std_ut"] = mag.noise_density_ut_rthz / math.sqrt(
        record["sample_period_s"][MAG]
    )
    record["mag_range_ut"] = mag.range_ut
    baro_period = record["sample_period_s"][BARO]
    record["baro_white_std_pa"] = baro.noise_std_pa
    record["baro_turn_on_std_pa"] = baro.turn_on_bias_std_pa
    record["baro_rw_step_pa"] = baro.bias_random_walk_pa_rts * math.sqrt(baro_period)
    tau = baro.time_constant_s
    record["baro_lag_alpha"] = math.exp(-baro_period / tau) if tau > 0.0 else 0.0
    record["pitot_white_std_pa"] = pitot.noise_std_pa
    record["pitot_turn_on_std_pa"] = pitot.turn_on_bias_std_pa
    record["pitot_min_airspeed_m_s"] = pitot.min_airspeed_m_s
    record["pitot_position_error"] = pitot.position_error_ratio


def pack_sensor_params(configs: Sequence, control_dt_s: float) -> np.ndarray:
    """Pack one record per vehicle.

    Args:
        configs: one ``SensorsConfig`` per vehicle.
        control_dt_s: the control step [s] at which ``SensorSuite.measure`` is called.

    Returns:
        (N,) array of ``SENSOR_PARAMS_DTYPE``.

    Raises:
        ValueError: a sensor rate that does not divide the control rate.
    """
    params = np.zeros(len(configs), dtype=SENSOR_PARAMS_DTYPE)
    for i, config in enumerate(configs):
        pack_one(params[i], config, control_dt_s)
    return params


def vehicle_rows(indices, num_vehicles: int) -> np.ndarray:
    """Validated (K,) int64 vehicle indices (all vehicles for None)."""
    if indices is None:
        return np.arange(num_vehicles, dtype=np.int64)
    rows = np.asarray(indices)
    if rows.size == 0:
        return np.zeros(0, dtype=np.int64)
    if rows.ndim != 1 or rows.dtype.kind not in "iu":
        raise ValueError(f"indices must be distinct integers, got {indices!r}")
    if rows.size == 1:  # one row (every single-env reset): no reductions
        if not 0 <= int(rows[0]) < num_vehicles:
            raise ValueError(f"indices must be in [0, {num_vehicles}), got {indices!r}")
        return rows.astype(np.int64, copy=False)
    if len(np.unique(rows)) != len(rows):
        raise ValueError(f"indices must be distinct integers, got {indices!r}")
    if rows.min() < 0 or rows.max() >= num_vehicles:
        raise ValueError(f"indices must be in [0, {num_vehicles}), got {indices!r}")
    return rows.astype(np.int64, copy=False)
