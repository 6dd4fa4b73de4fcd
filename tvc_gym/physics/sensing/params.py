"""Sensor specifications, their discretization for the kernels, and the sensors' state layout.

Two record types, both plain numpy structured arrays (this package never imports the
configuration layer; ``config/packing.py``'s ``pack_sensors`` fills a spec from a
``SensorsConfig``):

- ``SENSOR_SPEC_DTYPE``: one sensor suite as specified, continuous-time, SI units (noise
  densities, bias instabilities, rates, ...); ``default_sensor_spec()`` is the documented default
  suite (docs/sensors.md; equal to the config layer's packing of its default configuration);
- ``SENSOR_PARAMS_DTYPE``: what the kernels read, ``discretize_spec(record, spec, control_dt_s)``
  of a spec for the control step, with every discrete-time coefficient derived once:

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


SENSOR_SPEC_DTYPE = np.dtype(
    [
        # Per sensor (``SENSOR_NAMES`` order).
        ("rate_hz", F8, (NUM_SENSORS,)),  # [Hz] sample rate; 0: every control step
        ("latency_samples", I8, (NUM_SENSORS,)),  # transport delay, in samples of that sensor
        # IMU, index GYRO (rad/s) or ACCEL (m/s^2).
        ("imu_noise_density", F8, (2,)),  # [rad/s/sqrt(Hz) | m/s^2/sqrt(Hz)] white noise
        ("imu_bias_instability", F8, (2,)),  # [rad/s | m/s^2] Allan-deviation floor
        ("imu_bias_correlation_time_s", F8, (2,)),  # Gauss-Markov correlation time
        ("imu_bias_random_walk", F8, (2,)),  # [rad/s/sqrt(s) | m/s^2/sqrt(s)]
        ("imu_turn_on_bias_std", F8, (2,)),  # [rad/s | m/s^2] per-axis bias drawn at reset
        ("imu_scale_factor_std", F8, (2,)),  # [-] per axis
        ("imu_misalignment_std_rad", F8, (2,)),  # per off-diagonal element
        ("imu_range", F8, (2,)),  # [rad/s | m/s^2] saturation
        ("imu_quantization", F8, (2,)),  # [rad/s | m/s^2]; 0: none
        ("lever_arm_m", F8, (3,)),  # IMU position from the CG, body FRD axes
        # Magnetometer [uT].
        ("mag_field_ned_ut", F8, (3,)),  # earth field, NED (``earth_field_ned_ut``)
        ("mag_hard_iron_ut", F8, (3,)),  # constant offset, body axes
        ("mag_soft_iron", F8, (3, 3)),  # [-] applied to the body-axis field
        ("mag_noise_density_ut_rthz", F8),
        ("mag_range_ut", F8),  # saturation
        # Barometer [Pa].
        ("baro_noise_std_pa", F8),  # white, per sample
        ("baro_turn_on_bias_std_pa", F8),
        ("baro_bias_random_walk_pa_rts", F8),
        ("baro_time_constant_s", F8),  # first-order (pneumatic) lag; 0: none
        # Pitot [Pa].
        ("pitot_noise_std_pa", F8),  # white, per sample
        ("pitot_turn_on_bias_std_pa", F8),
        ("pitot_min_airspeed_m_s", F8),  # IAS below this reads 0
        ("pitot_position_error_ratio", F8),  # [-] installation error dqc/qc (IAS vs CAS)
    ]
)
"""One sensor suite as specified (continuous time, SI units): see the field comments."""

G0_MG = 9.80665e-3
"""[m/s^2] one milli-g (standard gravity / 1000), for datasheet conversions."""


def earth_field_ned_ut(
    intensity_ut: float, inclination_rad: float, declination_rad: float
) -> tuple[float, float, float]:
    """The earth's magnetic field in NED [uT] from its intensity, dip (down +) and declination."""
    horizontal = intensity_ut * math.cos(inclination_rad)
    return (
        horizontal * math.cos(declination_rad),
        horizontal * math.sin(declination_rad),
        intensity_ut * math.sin(inclination_rad),
    )


def default_sensor_spec() -> np.void:
    """The documented default suite (UM7 / VN-100-class figures; docs/sensors.md sections 2-5).

    A fresh ``SENSOR_SPEC_DTYPE`` record: gyro 0.0035 deg/s/sqrt(Hz), 10 deg/h bias instability
    (T_c 100 s), 0.1 deg/s turn-on bias; accelerometer 0.14 mg/sqrt(Hz), 0.04 mg, 2 mg turn-on;
    both 1e-3 scale factor, 0.05 deg misalignment, 2000 deg/s and 16 g ranges; magnetometer in a
    50 uT field dipping 60 deg, 0.014 uT/sqrt(Hz), 250 uT range; barometer 1.2 Pa, 0.05
    Pa/sqrt(s) drift, 20 ms lag; pitot 1 Pa, 3 m/s threshold; every sensor at the control rate
    without latency. The same values as the config layer's default ``SensorsConfig()`` (tested).
    """
    spec = np.zeros(1, dtype=SENSOR_SPEC_DTYPE)[0]
    spec["imu_noise_density"] = (math.radians(0.0035), 0.14 * G0_MG)
    spec["imu_bias_instability"] = (math.radians(10.0) / 3600.0, 0.04 * G0_MG)
    spec["imu_bias_correlation_time_s"] = (100.0, 100.0)
    spec["imu_turn_on_bias_std"] = (math.radians(0.1), 2.0 * G0_MG)
    spec["imu_scale_factor_std"] = (1e-3, 1e-3)
    spec["imu_misalignment_std_rad"] = (math.radians(0.05), math.radians(0.05))
    spec["imu_range"] = (math.radians(2000.0), 16_000.0 * G0_MG)
    spec["mag_field_ned_ut"] = earth_field_ned_ut(50.0, math.radians(60.0), math.radians(0.0))
    spec["mag_soft_iron"] = np.eye(3)
    spec["mag_noise_density_ut_rthz"] = 0.014
    spec["mag_range_ut"] = 250.0
    spec["baro_noise_std_pa"] = 1.2
    spec["baro_bias_random_walk_pa_rts"] = 0.05
    spec["baro_time_constant_s"] = 0.02
    spec["pitot_noise_std_pa"] = 1.0
    spec["pitot_min_airspeed_m_s"] = 3.0
    return spec


def as_sensor_spec(value, name: str = "spec") -> np.void:
    """``value`` as one ``SENSOR_SPEC_DTYPE`` record (a record, or a (1,) or () array of one).

    Raises:
        ValueError: anything else, naming ``name``.
    """
    if isinstance(value, np.void | np.ndarray) and value.dtype == SENSOR_SPEC_DTYPE:
        if isinstance(value, np.void):
            return value
        if value.shape in ((), (1,)):
            return value.reshape(1)[0]
    raise ValueError(
        f"{name} must be one SENSOR_SPEC_DTYPE record (default_sensor_spec(), or the config "
        f"layer's pack_sensors), got {type(value).__name__} {getattr(value, 'dtype', '')}"
    )


def spec_to_dict(spec: np.void) -> dict:
    """A spec record as plain Python values (JSON-serialisable; ``spec_from_dict`` inverts it)."""
    return {name: spec[name].tolist() for name in SENSOR_SPEC_DTYPE.names}


def spec_from_dict(values) -> np.void:
    """The ``SENSOR_SPEC_DTYPE`` record of ``spec_to_dict``'s mapping (every field, no other).

    Raises:
        ValueError: missing or unknown fields, naming them.
    """
    names = set(SENSOR_SPEC_DTYPE.names)
    missing, extra = sorted(names - set(values)), sorted(set(values) - names)
    if missing or extra:
        raise ValueError(f"sensor spec fields: missing {missing}, unknown {extra}")
    spec = np.zeros(1, dtype=SENSOR_SPEC_DTYPE)[0]
    for name in SENSOR_SPEC_DTYPE.names:
        spec[name] = values[name]
    return spec


def _hold_steps(rate_hz: float, control_dt_s: float, name: str) -> int:
    """Control steps per sample (rate 0: every step, 1); the rate must divide the control rate."""
    if rate_hz == 0.0:
        return 1
    ratio = 1.0 / (rate_hz * control_dt_s)
    steps = round(ratio) if math.isfinite(ratio) else 0
    if rate_hz < 0.0 or steps < 1 or abs(ratio - steps) > 1e-9 * steps:
        control_rate = 1.0 / control_dt_s
        raise ValueError(
            f"{name}.rate_hz: not compatible with the control rate {control_rate:g} Hz (sensors "
            "are sampled once per control step and held), allowed the control rate divided by "
            f"an integer ({control_rate:g}, {control_rate / 2:g}, {control_rate / 3:g}, ... Hz), "
            f"got {rate_hz:g}"
        )
    return steps


WHITE_NOISE_FIELDS = (
    "imu_white_std",
    "mag_white_std_ut",
    "baro_white_std_pa",
    "pitot_white_std_pa",
)
"""Record fields of the white-noise standard deviations (linear in the configured levels)."""


def discretize_spec(record: np.void | np.ndarray, spec: np.void, control_dt_s: float) -> None:
    """Fill one ``SENSOR_PARAMS_DTYPE`` record from a ``SENSOR_SPEC_DTYPE`` spec (module doc).

    Raises:
        ValueError: a sensor rate that does not divide the control rate, naming the sensor.
    """
    for s, name in enumerate(SENSOR_NAMES):
        steps = _hold_steps(float(spec["rate_hz"][s]), control_dt_s, name)
        record["hold_steps"][s] = steps
        record["delay_samples"][s] = spec["latency_samples"][s]
        record["sample_period_s"][s] = steps * control_dt_s
    for k in (GYRO, ACCEL):
        period = record["sample_period_s"][k]
        tc = spec["imu_bias_correlation_time_s"][k]
        sigma = spec["imu_bias_instability"][k] / GM_ADEV_PEAK
        record["imu_white_std"][k] = spec["imu_noise_density"][k] / math.sqrt(period)
        record["imu_gm_sigma"][k] = sigma
        record["imu_gm_phi"][k] = math.exp(-period / tc)
        record["imu_gm_drive"][k] = sigma * math.sqrt(-math.expm1(-2.0 * period / tc))
        record["imu_rw_step"][k] = spec["imu_bias_random_walk"][k] * math.sqrt(period)
        record["imu_turn_on_std"][k] = spec["imu_turn_on_bias_std"][k]
        record["imu_scale_std"][k] = spec["imu_scale_factor_std"][k]
        record["imu_misalignment_std"][k] = spec["imu_misalignment_std_rad"][k]
        record["imu_range"][k] = spec["imu_range"][k]
        record["imu_quantization"][k] = spec["imu_quantization"][k]
    record["lever_arm_m"][:] = spec["lever_arm_m"]
    record["mag_field_ned_ut"][:] = spec["mag_field_ned_ut"]
    record["mag_hard_iron_ut"][:] = spec["mag_hard_iron_ut"]
    record["mag_soft_iron"][:] = spec["mag_soft_iron"]
    record["mag_white_std_ut"] = spec["mag_noise_density_ut_rthz"] / math.sqrt(
        record["sample_period_s"][MAG]
    )
    record["mag_range_ut"] = spec["mag_range_ut"]
    baro_period = record["sample_period_s"][BARO]
    record["baro_white_std_pa"] = spec["baro_noise_std_pa"]
    record["baro_turn_on_std_pa"] = spec["baro_turn_on_bias_std_pa"]
    record["baro_rw_step_pa"] = spec["baro_bias_random_walk_pa_rts"] * math.sqrt(baro_period)
    tau = spec["baro_time_constant_s"]
    record["baro_lag_alpha"] = math.exp(-baro_period / tau) if tau > 0.0 else 0.0
    record["pitot_white_std_pa"] = spec["pitot_noise_std_pa"]
    record["pitot_turn_on_std_pa"] = spec["pitot_turn_on_bias_std_pa"]
    record["pitot_min_airspeed_m_s"] = spec["pitot_min_airspeed_m_s"]
    record["pitot_position_error"] = spec["pitot_position_error_ratio"]


def discretize_specs(specs: Sequence[np.void], control_dt_s: float) -> np.ndarray:
    """One ``SENSOR_PARAMS_DTYPE`` record per spec.

    Args:
        specs: one ``SENSOR_SPEC_DTYPE`` record per vehicle.
        control_dt_s: the control step [s] at which ``SensorSuite.measure`` is called.

    Returns:
        (N,) array of ``SENSOR_PARAMS_DTYPE``.

    Raises:
        ValueError: a sensor rate that does not divide the control rate.
    """
    params = np.zeros(len(specs), dtype=SENSOR_PARAMS_DTYPE)
    for i, spec in enumerate(specs):
        discretize_spec(params[i], as_sensor_spec(spec, f"specs[{i}]"), control_dt_s)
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
