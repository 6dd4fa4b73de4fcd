"""The vehicle configuration schema: frozen pydantic models, parsed once from YAML.

The schema is documented field by field in ``docs/vehicle.md``. Conventions:

- SI units, the unit in the name (``mass_kg``, ``delay_s``). Angles are written in degrees in
  fields named ``*_deg`` and validated in degrees (so messages quote degrees); each model exposes
  the radian value, converted once, as a property named ``*_rad`` (``servo.min_rad``,
  ``tvc.limit_rad``, ``servo.rate_limit_rad_s``).
- Positions are *stations* in the structural frame: origin at the nose tip, x aft along the body
  axis, y right, z down (``tvc_gym.physics.params``).
- Every number may be plain or ``{value: ..., source: "..."}``; sources are kept in
  ``VehicleConfig.provenance`` by dotted key.
- Unknown keys are errors; every problem is reported at once in one ``ConfigError``, a line per
  problem: ``<dotted.key>: <what is wrong>, allowed <range>, got <value>``.
"""

from __future__ import annotations

import math
from functools import cached_property
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
from pydantic import (
    Discriminator,
    Field,
    Strict,
    Tag,
    model_validator,
)

from tvc_gym.config.base import FrozenModel, ProvenanceModel, parse_model
from tvc_gym.config.reading import (
    ConfigError,
    FieldProblems,
    Problem,
    load_yaml,
)
from tvc_gym.config.units import radians_of

__all__ = [
    "ActuatorsConfig",
    "AerodynamicsConfig",
    "BatteryConfig",
    "CanardConfig",
    "ConfigError",
    "GeometryConfig",
    "InertiaConfig",
    "MassConfig",
    "PropulsionConfig",
    "ServoConfig",
    "TvcConfig",
    "VehicleConfig",
    "load_yaml",
    "parse_vehicle",
]

Real = Annotated[float, Strict()]  # int accepted, str and bool rejected; inf/nan rejected below
Station = Annotated[float, Strict(), Field(ge=-10.0, le=10.0)]  # [m], structural frame
Offset = Annotated[float, Strict(), Field(ge=-0.1, le=0.1)]  # [m]
SmallAngleDeg = Annotated[float, Strict(), Field(ge=-5.0, le=5.0)]  # [deg]
MixGain = Annotated[float, Strict(), Field(ge=-10.0, le=10.0)]  # [-]
MixRow = tuple[MixGain, MixGain, MixGain]


def _check(*checks: tuple[bool, str, str, str, Any]) -> None:
    """Raise ``FieldProblems`` for every ``(ok, key, what, allowed, got)`` with ``ok`` false."""
    problems = [Problem(*rest) for ok, *rest in checks if not ok]
    if problems:
        raise FieldProblems(problems)


class CanardConfig(FrozenModel):
    """Four identical trapezoidal canards in a "+" layout (``tvc_gym.physics.actuators``)."""

    count: Literal[4] = Field(description="number of panels (the servo layout has 4)")
    root_chord_m: Real = Field(gt=0.0, le=1.0, description="[m] chord at the body surface")
    tip_chord_m: Real = Field(ge=0.0, le=1.0, description="[m] chord at the tip")
    semi_span_m: Real = Field(gt=0.0, le=1.0, description="[m] exposed span, body surface to tip")
    leading_edge_station_m: Real = Field(ge=0.0, le=10.0, description="[m] root LE from nose tip")
    leading_edge_sweep_deg: Real = Field(gt=-80.0, lt=80.0, description="[deg] LE sweep, aft +")
    thickness_ratio: Real = Field(gt=0.0, le=0.3, description="[-] max thickness / chord")
    airfoil: str = Field(min_length=1, description="section name, e.g. 'NACA 0006'")

    leading_edge_sweep_rad = radians_of("leading_edge_sweep_deg", "Leading-edge sweep [rad].")


class GeometryConfig(FrozenModel):
    """Body of revolution (nose + cylinder) and canards."""

    body_length_m: Real = Field(gt=0.0, le=10.0, description="[m] nose tip to base, nose included")
    body_diameter_m: Real = Field(gt=0.0, le=1.0, description="[m] cylinder diameter")
    nose_length_m: Real = Field(gt=0.0, le=10.0, description="[m] nose tip to shoulder")
    nose_shape: Literal["ogive", "cone", "ellipsoid"]
    canard: CanardConfig

    @model_validator(mode="after")
    def _fits(self) -> GeometryConfig:
        length, canard = self.body_length_m, self.canard
        below = f"< body_length_m = {length:g}"
        _check(
            (self.nose_length_m < length, "nose_length_m", "nose longer than the body", below,
             self.nose_length_m),
            (self.body_diameter_m < length, "body_diameter_m", "diameter not below the length",
             below, self.body_diameter_m),
            (canard.leading_edge_station_m + canard.root_chord_m <= length,
             "canard.leading_edge_station_m", "canard root runs off the body",
             f"<= body_length_m - root_chord_m = {length - canard.root_chord_m:g}",
             canard.leading_edge_station_m),
        )  # fmt: skip
        return self


class InertiaConfig(FrozenModel):
    """Inertia about the CG, body axes: ``J = [[ixx, -ixy, -ixz], [-ixy, iyy, -iyz], ...]``."""

    ixx: Real = Field(gt=0.0, le=1000.0, description="[kg m^2] roll")
    iyy: Real = Field(gt=0.0, le=1000.0, description="[kg m^2] pitch")
    izz: Real = Field(gt=0.0, le=1000.0, description="[kg m^2] yaw")
    ixy: Real = Field(default=0.0, ge=-1000.0, le=1000.0, description="[kg m^2] product")
    ixz: Real = Field(default=0.0, ge=-1000.0, le=1000.0, description="[kg m^2] product")
    iyz: Real = Field(default=0.0, ge=-1000.0, le=1000.0, description="[kg m^2] product")

    @property
    def tensor(self) -> np.ndarray:
        """(3, 3) symmetric inertia tensor [kg m^2] (a new array)."""
        return np.array(
            [
                [self.ixx, -self.ixy, -self.ixz],
                [-self.ixy, self.iyy, -self.iyz],
                [-self.ixz, -self.iyz, self.izz],
            ]
        )

    @model_validator(mode="after")
    def _physical(self) -> InertiaConfig:
        # Symmetric by construction. A rigid body's tensor is positive definite and its principal
        # moments obey the triangle inequalities (I1 + I2 >= I3: I1 + I2 - I3 = 2 sum m r3^2 >= 0).
        principal = tuple(round(float(v), 9) for v in np.linalg.eigvalsh(self.tensor))
        physical = "I1 + I2 >= I3 (triangle inequality, e.g. ixx + iyy >= izz)"
        _check((principal[0] > 0.0, "", "tensor not positive definite (got: its principal moments)",
                "principal moments > 0", principal))  # fmt: skip
        triangle = principal[0] + principal[1] >= principal[2] * (1.0 - 1e-9)
        what = "not a physical tensor (got: its principal moments)"
        _check((triangle, "", what, physical, principal))
        return self


class MassConfig(FrozenModel):
    """Mass properties (constant: the vehicle is electric)."""

    mass_kg: Real = Field(gt=0.0, le=100.0, description="[kg] total, flight-ready")
    cg_station_m: tuple[Station, Station, Station] = Field(description="[m] CG, structural frame")
    inertia_kg_m2: InertiaConfig = Field(
        json_schema_extra={"allowed": "a mapping with keys ixx, iyy, izz, ixy, ixz, iyz"}
    )


class TvcConfig(FrozenModel):
    """Two-axis ball-joint gimbal of the EDF thrust line (correct rotation, not eqs. 18-20)."""

    pivot_station_m: tuple[Station, Station, Station] = Field(description="[m] structural frame")
    order: Literal["pitch_yaw", "yaw_pitch"] = "pitch_yaw"
    limit_shape: Literal["box", "cone"] = "box"
    limit_deg: Real = Field(gt=0.0, le=30.0, description="[deg] cone half-angle")
    misalignment_deg: tuple[SmallAngleDeg, SmallAngleDeg] = Field(
        default=(0.0, 0.0), description="[deg] fixed thrust-line rotation about body y, z"
    )
    thrust_offset_m: tuple[Offset, Offset, Offset] = Field(
        default=(0.0, 0.0, 0.0), description="[m] thrust-line offset from the pivot, body axes"
    )

    limit_rad = radians_of("limit_deg", "Cone half-angle [rad].")

    misalignment_rad = radians_of(
        "misalignment_deg", "Fixed thrust-line rotation about body y, z [rad], a 2-tuple."
    )


class BatteryConfig(FrozenModel):
    """LiPo pack for the optional voltage-sag model."""

    enabled: Annotated[bool, Strict()] = False
    cells: Annotated[int, Strict()] = Field(ge=1, le=24, description="[-] cells in series")
    capacity_ah: Real = Field(gt=0.0, le=100.0, description="[A h]")
    resistance_ohm: Real = Field(ge=0.0, le=1.0, description="[ohm] pack internal resistance")
    electrical_power_max_w: Real = Field(gt=0.0, le=1e5, description="[W] at full static thrust")

    @property
    def capacity_c(self) -> float:
        """Capacity [C] (A h * 3600)."""
        return self.capacity_ah * 3600.0


class PropulsionConfig(FrozenModel):
    """EDF + ESC: static map ``T = T_max ((1 - e) u + e u^2)``, first-order spool (FIDELITY 4.4)."""

    thrust_max_n: Real = Field(gt=0.0, le=1000.0, description="[N] static, full throttle")
    thrust_expo: Real = Field(ge=0.0, le=1.0, description="[-] e of the throttle map")
    rotor_speed_max_rad_s: Real = Field(gt=0.0, le=1e5, description="[rad/s] at full throttle")
    spool_up_time_constant_s: Real = Field(gt=0.0, le=5.0, description="[s]")
    spool_down_time_constant_s: Real = Field(gt=0.0, le=5.0, description="[s]")
    rotor_inertia_kg_m2: Real = Field(ge=0.0, le=1.0, description="[kg m^2] about the rotor axis")
    rotor_direction: Literal[-1, 1]
    residual_torque_arm_m: Real = Field(ge=0.0, le=0.1, description="[m] residual torque / thrust")
    exit_area_m2: Real = Field(ge=0.0, le=1.0, description="[m^2] duct exit; 0 disables ram drag")
    density_ref_kg_m3: Real = Field(default=1.225, gt=0.0, le=2.0, description="[kg/m^3]")
    battery: BatteryConfig


class ServoConfig(FrozenModel):
    """One servo: lag or 2nd-order loop, rate and position limits, deadband, backlash, delay.

    Dynamics parameters not given for the unused order are derived so that both forms have the
    same mean delay, ``2 zeta / wn = tau``, with ``zeta = 0.7``: randomizing ``order`` then swaps
    like for like.
    """

    order: Literal[1, 2] = Field(description="1: first-order lag, 2: second-order position loop")
    time_constant_s: Real | None = Field(default=None, gt=0.0, le=1.0, description="[s] order 1")
    natural_frequency_rad_s: Real | None = Field(
        default=None, gt=0.0, le=2000.0, description="[rad/s] order 2"
    )
    damping_ratio: Real | None = Field(default=None, gt=0.0, le=5.0, description="[-] order 2")
    rate_limit_deg_s: Real | None = Field(gt=0.0, le=1e5, description="[deg/s]; null: no limit")
    min_deg: Real = Field(ge=-90.0, le=90.0, description="[deg] lower position limit")
    max_deg: Real = Field(ge=-90.0, le=90.0, description="[deg] upper position limit")
    deadband_deg: Real = Field(default=0.0, ge=0.0, le=10.0, description="[deg] full width")
    backlash_deg: Real = Field(default=0.0, ge=0.0, le=10.0, description="[deg] full width")
    delay_s: Real = Field(default=0.0, ge=0.0, le=0.5, description="[s] transport delay")
    quantization_deg: Real = Field(default=0.0, ge=0.0, le=10.0, description="[deg]; 0: none")
    bias_deg: Real = Field(default=0.0, ge=-10.0, le=10.0, description="[deg] added to output")

    @model_validator(mode="after")
    def _consistent(self) -> ServoConfig:
        low, high = self.min_deg, self.max_deg
        needed = (
            ("time_constant_s",)
            if self.order == 1
            else ("natural_frequency_rad_s", "damping_ratio")
        )
        _check(
            (low < high, "min_deg", "min not below max", f"< max_deg = {high:g}", low),
            (not low < high or low <= 0.0 <= high, "min_deg", "neutral (0) outside the range",
             "min_deg <= 0 <= max_deg", (low, high)),
            *((getattr(self, name) is not None, name, f"required for order {self.order}",
               "a number > 0", None) for name in needed),
        )  # fmt: skip
        return self

    @cached_property
    def lag_time_constant_s(self) -> float:
        """First-order time constant [s]: given, or ``2 zeta / wn`` from the 2nd-order loop."""
        if self.time_constant_s is not None:
            return self.time_constant_s
        return 2.0 * self.damping_ratio / self.natural_frequency_rad_s

    @cached_property
    def loop_damping_ratio(self) -> float:
        """Second-order damping ratio [-]: given, or 0.7."""
        return 0.7 if self.damping_ratio is None else self.damping_ratio

    @cached_property
    def loop_natural_frequency_rad_s(self) -> float:
        """Second-order natural frequency [rad/s]: given, or ``2 zeta / tau``."""
        if self.natural_frequency_rad_s is not None:
            return self.natural_frequency_rad_s
        return 2.0 * self.loop_damping_ratio / self.time_constant_s

    rate_limit_rad_s = radians_of(
        "rate_limit_deg_s", "Rate limit [rad/s]; inf when none.", none=math.inf
    )

    min_rad = radians_of("min_deg", "Lower position limit [rad].")
    max_rad = radians_of("max_deg", "Upper position limit [rad].")
    deadband_rad = radians_of("deadband_deg", "Deadband, full width [rad].")
    backlash_rad = radians_of("backlash_deg", "Backlash, full width [rad].")
    quantization_rad = radians_of("quantization_deg", "Command resolution [rad]; 0 disables.")
    bias_rad = radians_of("bias_deg", "Output offset [rad].")


def _canard_form(value: Any) -> str:
    return "per_canard" if isinstance(value, (list, tuple)) else "single"


CanardServos = Annotated[
    Union[  # noqa: UP007 (the tagged members need the Union spelling)
        Annotated[ServoConfig, Tag("single")],
        Annotated[tuple[ServoConfig, ServoConfig, ServoConfig, ServoConfig], Tag("per_canard")],
    ],
    Discriminator(_canard_form),
]


class ActuatorsConfig(FrozenModel):
    """The six servos: two gimbal axes and four canards (one spec for all, or a list of four)."""

    gimbal_pitch: ServoConfig
    gimbal_yaw: ServoConfig
    canards: CanardServos = Field(
        json_schema_extra={"allowed": "one servo mapping, or a list of four"}
    )

    @property
    def servos(self) -> tuple[ServoConfig, ...]:
        """The six specs in ``tvc_gym.physics.state.SERVO_*`` order."""
        canards = self.canards if isinstance(self.canards, tuple) else (self.canards,) * 4
        return (self.gimbal_pitch, self.gimbal_yaw, *canards)


class AerodynamicsConfig(FrozenModel):
    """Where the coefficient tables are (a file written by ``tvc_gym.data.aero_build``)."""

    table_file: str = Field(pattern=r"^.+\.ya?ml$", description="relative to the vehicle file")


class VehicleConfig(ProvenanceModel):
    """A whole vehicle; ``provenance`` maps dotted keys to the ``source`` the file gave."""

    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    geometry: GeometryConfig
    mass: MassConfig
    tvc: TvcConfig
    propulsion: PropulsionConfig
    actuators: ActuatorsConfig
    canard_mixer: tuple[MixRow, MixRow, MixRow, MixRow] | None = Field(
        default=None, description="rows canard 0..3, columns roll, pitch, yaw; null: default"
    )
    aerodynamics: AerodynamicsConfig

    @model_validator(mode="after")
    def _placement(self) -> VehicleConfig:
        length = self.geometry.body_length_m
        radius = 0.5 * self.geometry.body_diameter_m
        cg, pivot = self.mass.cg_station_m, self.tvc.pivot_station_m
        _check(
            (0.0 < cg[0] < length, "mass.cg_station_m[0]", "CG outside the body",
             f"(0, geometry.body_length_m = {length:g})", cg[0]),
            (cg[0] < pivot[0] <= length, "tvc.pivot_station_m[0]",
             "pivot not aft of the CG in the body",
             f"(mass.cg_station_m[0] = {cg[0]:g}, {length:g}]", pivot[0]),
            *((abs(point[axis]) <= radius, f"{key}[{axis}]", "outside the body radius",
               f"[{-radius:g}, {radius:g}]", point[axis])
              for key, point in (("mass.cg_station_m", cg), ("tvc.pivot_station_m", pivot))
              for axis in (1, 2)),
        )  # fmt: skip
        return self

    @classmethod
    def from_yaml(cls, path: str | Path) -> VehicleConfig:
        """Read and validate a vehicle file (see ``parse_vehicle``).

        Raises:
            FileNotFoundError: If ``path`` does not exist.
            ConfigError: Listing every problem, by dotted key.
        """
        return parse_vehicle(load_yaml(path), origin=path)


def parse_vehicle(data: Any, origin: str | Path | None = None) -> VehicleConfig:
    """Validate parsed YAML (numbers plain or ``{value, source}``) into a ``VehicleConfig``.

    Args:
        data: The document, a mapping.
        origin: Where it came from, for the error message.

    Returns:
        The frozen configuration, with ``provenance`` filled.

    Raises:
        ConfigError: Listing every problem, ``<dotted.key>: <what>, allowed <range>, got <value>``.
    """
    return parse_model(VehicleConfig, data, origin, expected="a vehicle mapping")
