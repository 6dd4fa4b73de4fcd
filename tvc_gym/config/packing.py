"""Configurations into the plain records the physics takes (the one place that reads both).

``tvc_gym.physics`` never imports the configuration layer: its wind field, sensor suite and AHRS
take numpy records. This module reads the validated models by attribute (SI values: the ``*_rad``
conversions of the ``*_deg`` keys) and fills those records with the physics' own builders, so
every formula stays in physics:

- ``pack_wind(WindConfig | None) -> PackedWind`` for ``WindField`` (``physics.wind.params``);
- ``pack_sensors(SensorsConfig | None) -> SENSOR_SPEC_DTYPE`` record for ``SensorSuite``; the
  suite discretizes it for its control step (``physics.sensing.params.discretize_spec``);
- ``pack_estimator(EstimatorConfig | None) -> (1,) ESTIMATOR_PARAMS_DTYPE`` for
  ``AttitudeEstimator``.

None packs the default configuration.

The physics defaults (``still_air()``, ``default_sensor_spec()``, ``estimator_record()``) equal
the packing of the default configurations (``tests/config/test_packing.py``).

Example:
    >>> from tvc_gym.config.sensors import SensorsConfig
    >>> from tvc_gym.physics.sensing.suite import SensorSuite
    >>> suite = SensorSuite(pack_sensors(SensorsConfig.ideal()), num_vehicles=2,
    ...                     control_dt_s=0.01)
"""

from __future__ import annotations

import math

import numpy as np

from tvc_gym.config.sensors import EstimatorConfig, SensorsConfig
from tvc_gym.config.wind import WindConfig
from tvc_gym.physics.sensing.estimator import estimator_record
from tvc_gym.physics.sensing.params import SENSOR_SPEC_DTYPE, default_sensor_spec
from tvc_gym.physics.wind.mil import SHEAR_Z0_FT
from tvc_gym.physics.wind.params import (
    GUST_AMPLITUDE,
    GUST_COLUMNS,
    GUST_FRAME,
    GUST_FRAME_BODY,
    GUST_FRAME_NED,
    GUST_LENGTH,
    GUST_START,
    WIND_DTYPE,
    PackedWind,
    fill_turbulence,
    still_air,
    toward_from_direction,
)

__all__ = ["pack_estimator", "pack_sensors", "pack_wind"]


def _turbulence_axis(config: WindConfig) -> tuple[float, float]:
    """u_g direction: the turbulence's own, else the steady wind's, else the shear's, else south."""
    turbulence = config.turbulence
    if turbulence.direction_from_rad is not None:
        return toward_from_direction(turbulence.direction_from_rad)
    north, east, _ = config.steady.velocity_ned_m_s
    horizontal = math.hypot(north, east)
    if horizontal > 0.0:
        return north / horizontal, east / horizontal
    if config.shear is not None:
        return toward_from_direction(config.shear.direction_from_rad)
    return toward_from_direction(0.0)


def pack_wind(config: WindConfig | None) -> PackedWind:
    """One vehicle's ``PackedWind`` from a ``WindConfig`` (None: ``still_air()``).

    Returns:
        ``PackedWind(record, gusts)``: a ``WIND_DTYPE`` record and its (G, GUST_COLUMNS) float64
        gust rows, fresh arrays.
    """
    if config is None:
        return still_air()
    rec = np.zeros(1, dtype=WIND_DTYPE)[0]
    rec["ground_altitude_m"] = config.ground_altitude_m
    rec["steady_ned_m_s"] = config.steady.velocity_ned_m_s
    if config.shear is not None:
        rec["shear_w20_m_s"] = config.shear.w20_m_s
        rec["shear_z0_ft"] = SHEAR_Z0_FT[config.shear.flight_phase]
        rec["shear_toward_ned"] = toward_from_direction(config.shear.direction_from_rad)
    turbulence = config.turbulence
    fill_turbulence(
        rec, turbulence.model, turbulence.spec, turbulence.intensity, turbulence.severity_index,
        turbulence.sigma_m_s, turbulence.scale_length_m, turbulence.wingspan_m,
        turbulence.rates, turbulence.airspeed_min_m_s, _turbulence_axis(config),
    )  # fmt: skip
    gusts = np.zeros((len(config.gusts), GUST_COLUMNS))
    for row, gust in zip(gusts, config.gusts, strict=True):
        row[GUST_START] = gust.start_s
        row[GUST_AMPLITUDE : GUST_AMPLITUDE + 3] = gust.amplitude_m_s
        row[GUST_LENGTH : GUST_LENGTH + 3] = gust.length_m
        row[GUST_FRAME] = GUST_FRAME_NED if gust.frame == "ned" else GUST_FRAME_BODY
    rec["num_gusts"] = len(config.gusts)
    return PackedWind(rec, gusts)


def pack_sensors(config: SensorsConfig | None) -> np.void:
    """The ``SENSOR_SPEC_DTYPE`` record of a ``SensorsConfig`` (SI units; rate None -> 0).

    None gives ``default_sensor_spec()`` (the packing of ``SensorsConfig()``). The rates are
    checked against the control step where the suite discretizes the spec (``SensorSuite``),
    since the configuration does not know the control step.
    """
    if config is None:
        return default_sensor_spec()
    spec = np.zeros(1, dtype=SENSOR_SPEC_DTYPE)[0]
    gyro, accel = config.imu.gyro, config.imu.accel
    mag, baro, pitot = config.magnetometer, config.barometer, config.pitot
    for s, section in enumerate((gyro, accel, mag, baro, pitot)):  # SENSOR_NAMES order
        spec["rate_hz"][s] = 0.0 if section.rate_hz is None else section.rate_hz
        spec["latency_samples"][s] = section.latency_samples
    spec["imu_noise_density"] = (gyro.noise_density_rad_s_rthz, accel.noise_density_m_s2_rthz)
    spec["imu_bias_instability"] = (gyro.bias_instability_rad_s, accel.bias_instability_m_s2)
    spec["imu_bias_correlation_time_s"] = (
        gyro.bias_correlation_time_s, accel.bias_correlation_time_s,
    )  # fmt: skip
    spec["imu_bias_random_walk"] = (
        gyro.bias_random_walk_rad_s_rts, accel.bias_random_walk_m_s2_rts,
    )  # fmt: skip
    spec["imu_turn_on_bias_std"] = (gyro.turn_on_bias_std_rad_s, accel.turn_on_bias_std_m_s2)
    spec["imu_scale_factor_std"] = (gyro.scale_factor_std, accel.scale_factor_std)
    spec["imu_misalignment_std_rad"] = (gyro.misalignment_std_rad, accel.misalignment_std_rad)
    spec["imu_range"] = (gyro.range_rad_s, accel.range_m_s2)
    spec["imu_quantization"] = (gyro.quantization_rad_s, accel.quantization_m_s2)
    spec["lever_arm_m"] = config.imu.lever_arm_m
    spec["mag_field_ned_ut"] = mag.field_ned_ut
    spec["mag_hard_iron_ut"] = mag.hard_iron_ut
    spec["mag_soft_iron"] = mag.soft_iron
    spec["mag_noise_density_ut_rthz"] = mag.noise_density_ut_rthz
    spec["mag_range_ut"] = mag.range_ut
    spec["baro_noise_std_pa"] = baro.noise_std_pa
    spec["baro_turn_on_bias_std_pa"] = baro.turn_on_bias_std_pa
    spec["baro_bias_random_walk_pa_rts"] = baro.bias_random_walk_pa_rts
    spec["baro_time_constant_s"] = baro.time_constant_s
    spec["pitot_noise_std_pa"] = pitot.noise_std_pa
    spec["pitot_turn_on_bias_std_pa"] = pitot.turn_on_bias_std_pa
    spec["pitot_min_airspeed_m_s"] = pitot.min_airspeed_m_s
    spec["pitot_position_error_ratio"] = pitot.position_error_ratio
    return spec


def pack_estimator(config: EstimatorConfig | None) -> np.ndarray:
    """The (1,) ``ESTIMATOR_PARAMS_DTYPE`` record of an ``EstimatorConfig`` (SI values).

    None gives ``estimator_record()`` (the packing of ``EstimatorConfig()``).
    """
    if config is None:
        return estimator_record()
    return estimator_record(
        gyro_noise_density_rad_s_rthz=config.gyro_noise_density_rad_s_rthz,
        gyro_bias_random_walk_rad_s_rts=config.gyro_bias_random_walk_rad_s_rts,
        accel_noise_m_s2=config.accel_noise_m_s2,
        accel_airspeed_gain_per_s=config.accel_airspeed_gain_per_s,
        accel_residual_gain=config.accel_residual_gain,
        accel_gate_m_s2=config.accel_gate_m_s2,
        mag_vector=config.mag_update == "vector",
        mag_noise_rad=config.mag_noise_rad,
        heading_noise_rad=config.heading_noise_rad,
        mag_declination_rad=config.mag_declination_rad,
        mag_inclination_rad=config.mag_inclination_rad,
        mag_min_horizontal_fraction=config.mag_min_horizontal_fraction,
        initial_attitude_std_rad=config.initial_attitude_std_rad,
        initial_gyro_bias_std_rad_s=config.initial_gyro_bias_std_rad_s,
    )
