"""Sensor and on-board estimator configuration: frozen pydantic models, parsed once from YAML.

Documented field by field, with the datasheet source of every default, in ``docs/sensors.md``.
Conventions follow ``tvc_gym.config.vehicle``: SI units with the unit in the name, angles in
``*_deg`` fields exposed as ``*_rad`` properties, unknown keys rejected, every number plain or
``{value, source}``, all problems reported at once in one ``ConfigError``.

Noise densities are written ``*_rthz`` (per root hertz) and random walks ``*_rts`` (per root
second). Every field is a plain number, so a randomizer can draw a different ``SensorsConfig`` per
vehicle (packed by ``tvc_gym.config.packing.pack_sensors`` for
``SensorSuite.reset(seeds, specs)``).

>>> cfg = SensorsConfig()                                  # UM7 / VN-100-class defaults
>>> cfg.imu.gyro.noise_density_rad_s_rthz                   # 6.1e-5 rad/s/sqrt(Hz)
>>> ideal = SensorsConfig.ideal()                          # every error off: true values
>>> cfg = parse_sensors({"barometer": {"noise_std_pa": 2.0}})
"""

from __future__ import annotations

from functools import cached_property
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, Strict

from tvc_gym.config.base import FrozenModel, ProvenanceModel, parse_model
from tvc_gym.config.reading import ConfigError, load_yaml
from tvc_gym.config.units import deg_to_rad, radians_of
from tvc_gym.physics.sensing.params import G0_MG, earth_field_ned_ut

__all__ = [
    "G0_MG",
    "AccelConfig",
    "BarometerConfig",
    "ConfigError",
    "EstimatorConfig",
    "GyroConfig",
    "ImuConfig",
    "MagnetometerConfig",
    "PitotConfig",
    "SensorsConfig",
    "parse_estimator",
    "parse_sensors",
]

Real = Annotated[float, Strict()]
Samples = Annotated[int, Strict(), Field(ge=0, le=100)]
RateHz = Annotated[float, Strict(), Field(gt=0.0, le=10_000.0)]
LeverArm = Annotated[float, Strict(), Field(ge=-5.0, le=5.0)]  # [m]
HardIron = Annotated[float, Strict(), Field(ge=-1000.0, le=1000.0)]  # [uT]
SoftIron = Annotated[float, Strict(), Field(ge=-2.0, le=2.0)]  # [-]
SoftIronRow = tuple[SoftIron, SoftIron, SoftIron]

_RATE_DOC = "[Hz] sample rate; null: every control step. control rate / rate must be an integer"
_LATENCY_DOC = "[samples] transport delay, in samples of this sensor"


class GyroConfig(FrozenModel):
    """Three-axis rate gyro (VN-100 datasheet figures; see docs/sensors.md section 2)."""

    rate_hz: RateHz | None = Field(default=None, description=_RATE_DOC)
    latency_samples: Samples = Field(default=0, description=_LATENCY_DOC)
    noise_density_deg_s_rthz: Real = Field(
        default=0.0035, ge=0.0, le=10.0, description="[deg/s/sqrt(Hz)] white noise (ARW)"
    )
    bias_instability_deg_h: Real = Field(
        default=10.0, ge=0.0, le=36_000.0, description="[deg/h] Allan-deviation floor"
    )
    bias_correlation_time_s: Real = Field(
        default=100.0, gt=0.0, le=1e6, description="[s] Gauss-Markov correlation time"
    )
    bias_random_walk_deg_s_rts: Real = Field(
        default=0.0, ge=0.0, le=1.0, description="[deg/s/sqrt(s)] rate random walk"
    )
    turn_on_bias_std_deg_s: Real = Field(
        default=0.1, ge=0.0, le=100.0, description="[deg/s] per-axis bias drawn at reset"
    )
    scale_factor_std: Real = Field(default=1e-3, ge=0.0, le=0.1, description="[-] per axis")
    misalignment_std_deg: Real = Field(
        default=0.05, ge=0.0, le=5.0, description="[deg] per off-diagonal element"
    )
    range_deg_s: Real = Field(default=2000.0, gt=0.0, le=1e5, description="[deg/s] saturation")
    quantization_deg_s: Real = Field(default=0.0, ge=0.0, le=10.0, description="[deg/s]; 0 off")

    noise_density_rad_s_rthz = radians_of("noise_density_deg_s_rthz", "[rad/s/sqrt(Hz)]")
    bias_instability_rad_s = radians_of("bias_instability_deg_h", "[rad/s]", divisor=3600.0)
    bias_random_walk_rad_s_rts = radians_of("bias_random_walk_deg_s_rts", "[rad/s/sqrt(s)]")
    turn_on_bias_std_rad_s = radians_of("turn_on_bias_std_deg_s", "[rad/s]")
    misalignment_std_rad = radians_of("misalignment_std_deg", "[rad]")
    range_rad_s = radians_of("range_deg_s", "[rad/s]")
    quantization_rad_s = radians_of("quantization_deg_s", "[rad/s]")


class AccelConfig(FrozenModel):
    """Three-axis accelerometer measuring specific force (VN-100 datasheet figures)."""

    rate_hz: RateHz | None = Field(default=None, description=_RATE_DOC)
    latency_samples: Samples = Field(default=0, description=_LATENCY_DOC)
    noise_density_m_s2_rthz: Real = Field(
        default=0.14 * G0_MG, ge=0.0, le=10.0, description="[m/s^2/sqrt(Hz)] (0.14 mg/sqrt(Hz))"
    )
    bias_instability_m_s2: Real = Field(
        default=0.04 * G0_MG, ge=0.0, le=10.0, description="[m/s^2] Allan floor (0.04 mg)"
    )
    bias_correlation_time_s: Real = Field(
        default=100.0, gt=0.0, le=1e6, description="[s] Gauss-Markov correlation time"
    )
    bias_random_walk_m_s2_rts: Real = Field(
        default=0.0, ge=0.0, le=1.0, description="[m/s^2/sqrt(s)] acceleration random walk"
    )
    turn_on_bias_std_m_s2: Real = Field(
        default=2.0 * G0_MG, ge=0.0, le=10.0, description="[m/s^2] per-axis bias drawn at reset"
    )
    scale_factor_std: Real = Field(default=1e-3, ge=0.0, le=0.1, description="[-] per axis")
    misalignment_std_deg: Real = Field(
        default=0.05, ge=0.0, le=5.0, description="[deg] per off-diagonal element"
    )
    range_m_s2: Real = Field(
        default=16_000.0 * G0_MG, gt=0.0, le=1e4, description="[m/s^2] saturation (16 g)"
    )
    quantization_m_s2: Real = Field(default=0.0, ge=0.0, le=10.0, description="[m/s^2]; 0 off")

    misalignment_std_rad = radians_of("misalignment_std_deg", "[rad]")


class ImuConfig(FrozenModel):
    """Gyro and accelerometer in one package, mounted at ``lever_arm_m`` from the CG."""

    lever_arm_m: tuple[LeverArm, LeverArm, LeverArm] = Field(
        default=(0.0, 0.0, 0.0), description="[m] IMU position relative to the CG, body FRD axes"
    )
    gyro: GyroConfig = GyroConfig()
    accel: AccelConfig = AccelConfig()


class MagnetometerConfig(FrozenModel):
    """Three-axis magnetometer in microtesla, with hard- and soft-iron errors of the airframe.

    Measured ``m = soft_iron @ C_bn^T field_ned + hard_iron + noise``, saturated at ``range_ut``.
    """

    rate_hz: RateHz | None = Field(default=None, description=_RATE_DOC)
    latency_samples: Samples = Field(default=0, description=_LATENCY_DOC)
    field_intensity_ut: Real = Field(
        default=50.0, gt=0.0, le=100.0, description="[uT] total intensity of the earth's field"
    )
    field_inclination_deg: Real = Field(
        default=60.0, ge=-90.0, le=90.0, description="[deg] dip, positive pointing down"
    )
    field_declination_deg: Real = Field(
        default=0.0, ge=-180.0, le=180.0, description="[deg] magnetic north east of true north"
    )
    noise_density_ut_rthz: Real = Field(
        default=0.014, ge=0.0, le=10.0, description="[uT/sqrt(Hz)] (140 uGauss/sqrt(Hz))"
    )
    hard_iron_ut: tuple[HardIron, HardIron, HardIron] = Field(
        default=(0.0, 0.0, 0.0), description="[uT] constant offset, body axes"
    )
    soft_iron: tuple[SoftIronRow, SoftIronRow, SoftIronRow] = Field(
        default=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
        description="[-] 3x3 matrix (rows) applied to the body-axis field",
    )
    range_ut: Real = Field(default=250.0, gt=0.0, le=1e4, description="[uT] saturation (2.5 G)")

    @cached_property
    def field_ned_ut(self) -> tuple[float, float, float]:
        """Earth field in NED [uT] from intensity, inclination and declination."""
        inc = deg_to_rad(self.field_inclination_deg)
        dec = deg_to_rad(self.field_declination_deg)
        return earth_field_ned_ut(self.field_intensity_ut, inc, dec)


class BarometerConfig(FrozenModel):
    """Static-pressure sensor; altitude is the ISA (US76) pressure altitude of its reading."""

    rate_hz: RateHz | None = Field(default=None, description=_RATE_DOC)
    latency_samples: Samples = Field(default=0, description=_LATENCY_DOC)
    noise_std_pa: Real = Field(default=1.2, ge=0.0, le=1e4, description="[Pa] white, per sample")
    turn_on_bias_std_pa: Real = Field(
        default=0.0, ge=0.0, le=1e4, description="[Pa] offset drawn at reset (0: zeroed)"
    )
    bias_random_walk_pa_rts: Real = Field(
        default=0.05, ge=0.0, le=100.0, description="[Pa/sqrt(s)] in-flight drift"
    )
    time_constant_s: Real = Field(
        default=0.02, ge=0.0, le=10.0, description="[s] first-order (pneumatic) lag; 0 off"
    )


class PitotConfig(FrozenModel):
    """Pitot-static probe along body +x: impact pressure to indicated and calibrated airspeed."""

    rate_hz: RateHz | None = Field(default=None, description=_RATE_DOC)
    latency_samples: Samples = Field(default=0, description=_LATENCY_DOC)
    noise_std_pa: Real = Field(default=1.0, ge=0.0, le=1e4, description="[Pa] white, per sample")
    turn_on_bias_std_pa: Real = Field(
        default=0.0, ge=0.0, le=1e4, description="[Pa] offset drawn at reset (0: zeroed)"
    )
    min_airspeed_m_s: Real = Field(
        default=3.0, ge=0.0, le=100.0, description="[m/s] IAS below this reads 0"
    )
    position_error_ratio: Real = Field(
        default=0.0, gt=-0.5, lt=0.5, description="[-] installation error dqc/qc (IAS vs CAS)"
    )


class SensorsConfig(ProvenanceModel):
    """The flight computer's sensors: IMU, magnetometer, barometer, pitot-static airspeed."""

    imu: ImuConfig = ImuConfig()
    magnetometer: MagnetometerConfig = MagnetometerConfig()
    barometer: BarometerConfig = BarometerConfig()
    pitot: PitotConfig = PitotConfig()

    @classmethod
    def ideal(cls) -> SensorsConfig:
        """Every noise, bias, scale, misalignment, iron, lag, latency and threshold off.

        The readings are then the true values (``docs/sensors.md`` section 6 says which are
        bit-exact). Saturation ranges and the field model are kept.
        """
        return cls(
            imu=ImuConfig(
                gyro=GyroConfig(
                    noise_density_deg_s_rthz=0.0, bias_instability_deg_h=0.0,
                    turn_on_bias_std_deg_s=0.0, scale_factor_std=0.0, misalignment_std_deg=0.0,
                ),
                accel=AccelConfig(
                    noise_density_m_s2_rthz=0.0, bias_instability_m_s2=0.0,
                    turn_on_bias_std_m_s2=0.0, scale_factor_std=0.0, misalignment_std_deg=0.0,
                ),
            ),
            magnetometer=MagnetometerConfig(noise_density_ut_rthz=0.0),
            barometer=BarometerConfig(
                noise_std_pa=0.0, bias_random_walk_pa_rts=0.0, time_constant_s=0.0
            ),
            pitot=PitotConfig(noise_std_pa=0.0, min_airspeed_m_s=0.0),
        )  # fmt: skip

    @classmethod
    def from_yaml(cls, path: str | Path) -> SensorsConfig:
        """Read and validate a sensors file (see ``parse_sensors``)."""
        return parse_sensors(load_yaml(path), origin=path)


class EstimatorConfig(ProvenanceModel):
    """Tuning of the multiplicative EKF (``tvc_gym.physics.sensing.estimator``; docs/sensors.md 7).

    ``mag_declination_deg`` and (for ``mag_update: vector``) ``mag_inclination_deg`` are the
    reference field and must match the site's (``SensorsConfig.magnetometer``'s in simulation).
    """

    gyro_noise_density_deg_s_rthz: Real = Field(
        default=0.01, gt=0.0, le=10.0, description="[deg/s/sqrt(Hz)] attitude process noise"
    )
    gyro_bias_random_walk_deg_s_rts: Real = Field(
        default=1e-3, ge=0.0, le=1.0, description="[deg/s/sqrt(s)] bias process noise"
    )
    accel_noise_m_s2: Real = Field(
        default=0.3, gt=0.0, le=100.0, description="[m/s^2] per-sample gravity-reference noise"
    )
    accel_airspeed_gain_per_s: Real = Field(
        default=1.0, ge=0.0, le=100.0, description="[1/s] added noise per m/s of airspeed (CAS)"
    )
    accel_residual_gain: Real = Field(
        default=8.0, ge=0.0, le=100.0, description="[-] noise inflation per rad of residual"
    )
    accel_gate_m_s2: Real = Field(
        default=3.0, gt=0.0, le=100.0, description="[m/s^2] skip the update if |(|f| - g)| above"
    )
    mag_update: Literal["vector", "heading"] = Field(
        default="vector", description="fuse the field's direction, or only its heading"
    )
    mag_noise_deg: Real = Field(
        default=0.5, gt=0.0, le=90.0, description="[deg] per-sample field-direction noise"
    )
    heading_noise_deg: Real = Field(
        default=3.0, gt=0.0, le=90.0, description="[deg] per-sample heading noise (heading)"
    )
    mag_declination_deg: Real = Field(
        default=0.0, ge=-180.0, le=180.0, description="[deg] reference declination"
    )
    mag_inclination_deg: Real = Field(
        default=60.0, ge=-90.0, le=90.0, description="[deg] reference dip, down positive (vector)"
    )
    mag_min_horizontal_fraction: Real = Field(
        default=0.1, ge=0.0, lt=1.0, description="[-] skip heading if |m_horizontal| / |m| below"
    )
    initial_attitude_std_deg: Real = Field(
        default=30.0, gt=0.0, le=180.0, description="[deg] initial 1-sigma per axis"
    )
    initial_gyro_bias_std_deg_s: Real = Field(
        default=0.2, gt=0.0, le=100.0, description="[deg/s] initial 1-sigma per axis"
    )

    gyro_noise_density_rad_s_rthz = radians_of("gyro_noise_density_deg_s_rthz", "[rad/s/sqrt(Hz)]")
    gyro_bias_random_walk_rad_s_rts = radians_of(
        "gyro_bias_random_walk_deg_s_rts", "[rad/s/sqrt(s)]"
    )
    heading_noise_rad = radians_of("heading_noise_deg", "[rad]")
    mag_declination_rad = radians_of("mag_declination_deg", "[rad]")
    mag_inclination_rad = radians_of("mag_inclination_deg", "[rad]")
    mag_noise_rad = radians_of("mag_noise_deg", "[rad]")
    initial_attitude_std_rad = radians_of("initial_attitude_std_deg", "[rad]")
    initial_gyro_bias_std_rad_s = radians_of("initial_gyro_bias_std_deg_s", "[rad/s]")

    @classmethod
    def from_yaml(cls, path: str | Path) -> EstimatorConfig:
        """Read and validate an estimator file (see ``parse_estimator``)."""
        return parse_estimator(load_yaml(path), origin=path)


def parse_sensors(data: Any, origin: str | Path | None = None, prefix: str = "") -> SensorsConfig:
    """Validate parsed YAML (numbers plain or ``{value, source}``) into a ``SensorsConfig``.

    Args:
        data: A mapping (missing keys take their defaults; ``None`` means all defaults).
        origin: Where it came from, for the error message.
        prefix: Dotted key of ``data`` inside a larger file (e.g. ``"sensors"``), for messages.

    Raises:
        ConfigError: Listing every problem, ``<dotted.key>: <what>, allowed <range>, got <value>``.
    """
    return parse_model(SensorsConfig, data, origin, prefix=prefix, none_is_empty=True)


def parse_estimator(
    data: Any, origin: str | Path | None = None, prefix: str = ""
) -> EstimatorConfig:
    """Validate parsed YAML into an ``EstimatorConfig`` (see ``parse_sensors``)."""
    return parse_model(EstimatorConfig, data, origin, prefix=prefix, none_is_empty=True)
