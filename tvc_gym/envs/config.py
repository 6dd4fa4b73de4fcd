"""Environment configuration: task, actions, observations, rewards, termination, randomization.

Frozen pydantic models, parsed once (``load_env_config``). Conventions follow
``tvc_gym.config.vehicle``: SI units in the names, degrees only in ``*_deg`` fields (exposed as
``*_rad`` properties), unknown keys rejected, every problem reported at once in a ``ConfigError``
line ``<dotted.key>: <what is wrong>, allowed <range>, got <value>``.

A configuration names its task by ``task.kind``; sections left out (or partly given) take that
task's defaults (``TASK_DEFAULTS``), so ``{"task": {"kind": "hover"}}`` is the whole Hover preset.
``configs/env/*.yaml`` hold the presets written out in full.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import (
    Discriminator,
    Field,
    Strict,
    Tag,
    model_validator,
)

from tvc_gym.config.base import FrozenModel, parse_model
from tvc_gym.config.merge import deep_merge
from tvc_gym.config.randomization import RANDOMIZATION_SETS, RandomizationConfig
from tvc_gym.config.reading import (
    ConfigError,
    FieldProblems,
    Problem,
    load_yaml,
)
from tvc_gym.config.sensors import EstimatorConfig, SensorsConfig
from tvc_gym.config.units import radians_of
from tvc_gym.config.wind import WindConfig
from tvc_gym.envs.layout import SOURCES, feature_names
from tvc_gym.envs.presets import PRESETS, TASK_DEFAULTS

__all__ = [
    "PRESETS",
    "TASK_DEFAULTS",
    "ActionConfig",
    "AttitudeTrackingTask",
    "EnvConfig",
    "HoverTask",
    "ObservationConfig",
    "RewardConfig",
    "TerminationConfig",
    "load_env_config",
]

Real = Annotated[float, Strict()]
Positive = Annotated[float, Strict(), Field(gt=0.0)]
NonNegative = Annotated[float, Strict(), Field(ge=0.0)]
Weight = Annotated[float, Strict(), Field(ge=0.0, le=1000.0)]
Range = tuple[NonNegative, NonNegative]


def _ordered(low: float, high: float, key: str) -> None:
    if not low <= high:
        raise FieldProblems([Problem(key, "low above high", f"[low, high] with low <= {high:g}",
                                     (low, high))])  # fmt: skip


class OperatingPoint(FrozenModel):
    """A forward-flight trim point (still air)."""

    airspeed_m_s: Real = Field(gt=0.0, le=100.0, description="[m/s] true airspeed")
    altitude_m: Real = Field(ge=0.0, le=10000.0, description="[m] above the datum")


class ReferenceConfig(FrozenModel):
    """Attitude reference signals, offsets (roll, pitch, yaw) from the trim attitude."""

    kinds: dict[Literal["hold", "step", "doublet", "3211", "smooth"], Weight] = Field(
        default_factory=lambda: {"step": 1.0, "doublet": 1.0, "3211": 1.0, "smooth": 1.0},
        description="relative probability of each signal kind, drawn per axis and episode",
    )
    amplitude_deg: tuple[Weight, Weight, Weight] = Field(
        default=(20.0, 8.0, 8.0), description="[deg] max |offset| per axis (roll, pitch, yaw)"
    )
    start_s: Range = Field(default=(0.5, 3.0), description="[s] uniform start time of a pulse")
    pulse_s: Range = Field(default=(0.5, 1.5), description="[s] uniform unit duration T")
    smooth_max_frequency_hz: Real = Field(
        default=0.5, gt=0.0, le=10.0, description="[Hz] highest sine of the smooth signal"
    )

    @model_validator(mode="after")
    def _check(self) -> ReferenceConfig:
        _ordered(*self.start_s, "start_s")
        _ordered(*self.pulse_s, "pulse_s")
        if not sum(self.kinds.values()) > 0.0:
            raise FieldProblems([Problem("kinds", "no kind has a positive weight",
                                         "at least one weight > 0", dict(self.kinds))])  # fmt: skip
        return self

    amplitude_rad = radians_of("amplitude_deg", "Max offsets [rad].")


class InitialConfig(FrozenModel):
    """Uniform perturbations of the start state (per axis, within +-value)."""

    attitude_deg: Real = Field(ge=0.0, le=90.0, description="[deg] max rotation from the start")
    rate_deg_s: Real = Field(ge=0.0, le=360.0, description="[deg/s] per axis")
    velocity_m_s: Real = Field(ge=0.0, le=20.0, description="[m/s] per axis, body")

    attitude_rad = radians_of("attitude_deg", "Max rotation from the start [rad].")

    rate_rad_s = radians_of("rate_deg_s", "Max body rate per axis [rad/s].")


class DisturbanceConfig(FrozenModel):
    """One body-rate kick per episode, random direction, at a uniform time (0 disables)."""

    rate_deg_s: Real = Field(ge=0.0, le=360.0, description="[deg/s] kick magnitude")
    time_s: Range = Field(description="[s] uniform time window")

    @model_validator(mode="after")
    def _check(self) -> DisturbanceConfig:
        _ordered(*self.time_s, "time_s")
        return self

    rate_rad_s = radians_of("rate_deg_s", "Kick magnitude [rad/s].")


class AttitudeTrackingTask(FrozenModel):
    """Forward flight from a trim point, tracking roll/pitch/yaw references."""

    kind: Literal["attitude_tracking"]
    operating_points: tuple[OperatingPoint, ...] = Field(min_length=1, max_length=32)
    reference: ReferenceConfig
    initial: InitialConfig


class HoverTask(FrozenModel):
    """Nose-up TVC hover: hold attitude (and optionally position), recover from disturbances."""

    kind: Literal["hover"]
    altitude_m: Real = Field(ge=0.0, le=10000.0, description="[m] start and target altitude")
    hold_position: Annotated[bool, Strict()] = False
    heading_deg: Real | None = Field(
        ge=-180.0, le=180.0, description="[deg] belly heading; null: uniform random"
    )
    initial: InitialConfig
    disturbance: DisturbanceConfig

    heading_rad = radians_of(
        "heading_deg", "Belly heading [rad]; nan: uniform random.", none=math.nan
    )


MAX_CONTROL_STEP_S = 0.05
"""Longest control step ``substeps * dt_s`` [s]: the env integrates the rigid body over the whole
control step, which ``tvc_gym.physics.simulator.Simulator`` limits to 0.05 s."""


class PhysicsConfig(FrozenModel):
    """Integration: control step = ``substeps * dt_s`` (at most ``MAX_CONTROL_STEP_S``)."""

    dt_s: Real = Field(gt=0.0, le=MAX_CONTROL_STEP_S, description="[s] physics step")
    substeps: Annotated[int, Strict()] = Field(ge=1, le=100)
    integrator: Literal["rk4", "euler"]

    @model_validator(mode="after")
    def _check(self) -> PhysicsConfig:
        step = self.substeps * self.dt_s
        if step > MAX_CONTROL_STEP_S + 1e-12:
            allowed = f"substeps * dt_s <= {MAX_CONTROL_STEP_S:g} s (substeps <= "
            allowed += f"{math.floor(MAX_CONTROL_STEP_S / self.dt_s + 1e-9)} at this dt_s)"
            got = f"{self.substeps} * {self.dt_s:g} s = {step:g} s"
            raise FieldProblems([Problem("substeps", "control step too long", allowed, got)])
        return self


class ActionConfig(FrozenModel):
    """``tvc``: 4 actions (gimbal pitch, yaw, roll, throttle); ``direct``: 6 servos + throttle.

    ``center``: ``trim`` maps action 0 to the start trim's commands (piecewise linear onto each
    servo's range), ``zero`` maps it to the neutral servos and half throttle.
    """

    mode: Literal["tvc", "direct"]
    center: Literal["trim", "zero"]


class ObservationConfig(FrozenModel):
    """Observation source and fields (null: the task's default fields for the source)."""

    source: Literal["estimated", "sensors", "true"]
    fields: tuple[str, ...] | None = None
    ahrs_alignment: Literal["attitude_and_bias", "attitude"] = Field(
        default="attitude_and_bias",
        description="what a reset's ground alignment gives the AHRS: the true attitude and gyro "
        "bias (uncertainties: the estimator's initial std), or the attitude only (bias zero)",
    )

    @model_validator(mode="after")
    def _check(self) -> ObservationConfig:
        if self.fields is not None and not self.fields:
            what, allowed = "empty: the env would observe nothing", "null (the task's defaults)"
            raise FieldProblems([Problem("fields", what, allowed + " or field names", [])])
        if self.fields is not None:
            names = feature_names()
            bad = [f for f in self.fields if f not in names]
            if bad:
                raise FieldProblems([Problem("fields", "unknown field", ", ".join(names), bad)])
        return self


class RewardConfig(FrozenModel):
    """Weights and scales of the named reward terms (``docs/envs.md`` gives the formulas)."""

    alive: Weight
    attitude: Weight
    attitude_scale_deg: Real = Field(gt=0.0, le=180.0)
    attitude_axis_weights: tuple[Weight, Weight, Weight]
    attitude_exponent: Real = Field(
        default=2.0, ge=0.5, le=4.0,
        description="p in q = (sum c_k e_k^2 / s^2)^(p/2); 2: Gaussian (default), 1: Laplacian",
    )  # fmt: skip
    rate: Weight
    rate_scale_deg_s: Real = Field(gt=0.0, le=3600.0)
    airspeed: Weight
    airspeed_scale_m_s: Real = Field(gt=0.0, le=100.0)
    altitude: Weight
    altitude_scale_m: Real = Field(gt=0.0, le=1000.0)
    position: Weight
    position_scale_m: Real = Field(gt=0.0, le=1000.0)
    velocity: Weight
    velocity_scale_m_s: Real = Field(gt=0.0, le=100.0)
    effort: Weight
    smoothness: Weight
    termination: Weight

    attitude_scale_rad = radians_of("attitude_scale_deg", "Attitude error scale [rad].")
    rate_scale_rad_s = radians_of("rate_scale_deg_s", "Body rate scale [rad/s].")


class TerminationConfig(FrozenModel):
    """Episode ends: limits (terminated, with a reason) and the time limit (truncated)."""

    episode_s: Real = Field(gt=0.0, le=3600.0, description="[s] time limit (truncation)")
    ground_altitude_m: Real = Field(ge=-100.0, le=10000.0, description="[m] ground contact")
    max_altitude_m: Real = Field(gt=0.0, le=20000.0)
    max_attitude_error_deg: Real = Field(gt=0.0, le=180.0)
    attitude_error_axes: tuple[bool, bool, bool] = Field(
        description="roll, pitch, yaw components counted in the attitude limit"
    )
    max_rate_deg_s: Real = Field(gt=0.0, le=5000.0)
    min_airspeed_m_s: Real = Field(ge=0.0, le=200.0)
    max_airspeed_m_s: Real = Field(gt=0.0, le=200.0)
    max_distance_m: Real = Field(gt=0.0, le=1e5, description="[m] from the start/target point")

    @model_validator(mode="after")
    def _check(self) -> TerminationConfig:
        problems = []
        if not self.min_airspeed_m_s < self.max_airspeed_m_s:
            problems.append(
                Problem(
                    "min_airspeed_m_s",
                    "not below max_airspeed_m_s",
                    f"< {self.max_airspeed_m_s:g}",
                    self.min_airspeed_m_s,
                )
            )
        if not self.ground_altitude_m < self.max_altitude_m:
            problems.append(
                Problem(
                    "ground_altitude_m",
                    "not below max_altitude_m",
                    f"< {self.max_altitude_m:g}",
                    self.ground_altitude_m,
                )
            )
        if problems:
            raise FieldProblems(problems)  # fmt: skip
        return self

    max_attitude_error_rad = radians_of("max_attitude_error_deg", "Attitude error limit [rad].")

    max_rate_rad_s = radians_of("max_rate_deg_s", "Body rate limit [rad/s].")


def _task_kind(value: Any) -> str | None:
    return value.get("kind") if isinstance(value, Mapping) else getattr(value, "kind", None)


Task = Annotated[
    Union[  # noqa: UP007 (the tagged members need the Union spelling)
        Annotated[AttitudeTrackingTask, Tag("attitude_tracking")],
        Annotated[HoverTask, Tag("hover")],
    ],
    Discriminator(_task_kind),
]


def _randomization_form(value: Any) -> str:
    return "name" if isinstance(value, str) else "set"


Randomization = Annotated[
    Union[  # noqa: UP007 (the tagged members need the Union spelling)
        Annotated[str, Tag("name")],
        Annotated[RandomizationConfig, Tag("set")],
    ],
    Discriminator(_randomization_form),
]


ALIGNED_AHRS = {"initial_attitude_std_deg": 1.0, "initial_gyro_bias_std_deg_s": 0.01}
"""Estimator defaults of an env: every reset aligns the AHRS at the true attitude and, by default
(``observation.ahrs_alignment``), the gyros' true bias, as a ground alignment at rest would, so
its initial uncertainties are an alignment's ~1 deg and ~0.01 deg/s (a 30 s alignment at rest
learns the bias to ~0.003 deg/s, tests/physics/sensing/test_estimator.py), not a cold start's
30 deg and 0.2 deg/s (``EstimatorConfig``'s defaults). With 30 deg the first accelerometer update
rotated the aligned estimate by > 10 deg in 40 of 64 turbulent episodes (issue 7's baseline study);
started in flight with the bias unknown, manoeuvre accelerations leak into the bias estimate and
6 % of forward-flight runs exceed 1 deg RMS (tests/physics/sensing/test_estimator_flight.py). With
``ahrs_alignment: attitude``, raise ``estimator.initial_gyro_bias_std_deg_s`` to the sensors'
turn-on spread."""


class EnvConfig(FrozenModel):
    """A whole environment (task defaults fill what is not given)."""

    vehicle: str = Field(default="tvc_av", min_length=1, description="preset name or YAML path")
    task: Task
    physics: PhysicsConfig
    action: ActionConfig
    observation: ObservationConfig
    reward: RewardConfig
    termination: TerminationConfig
    randomization: Randomization = Field(
        default="none", json_schema_extra={"allowed": "a set name or a randomization mapping"}
    )
    sensors: SensorsConfig = Field(default_factory=SensorsConfig)
    wind: WindConfig = Field(default_factory=WindConfig)
    estimator: EstimatorConfig = Field(default_factory=lambda: EstimatorConfig(**ALIGNED_AHRS))

    @model_validator(mode="before")
    @classmethod
    def _task_defaults(cls, data: Any) -> Any:
        if not isinstance(data, Mapping) or not isinstance(data.get("task"), Mapping):
            return data
        kind = data["task"].get("kind")
        if kind not in TASK_DEFAULTS:
            return data
        return deep_merge(TASK_DEFAULTS[kind], data)

    @model_validator(mode="after")
    def _check(self) -> EnvConfig:
        if isinstance(self.randomization, str) and self.randomization not in RANDOMIZATION_SETS:
            sets = ", ".join(RANDOMIZATION_SETS)
            what = "unknown randomization set"
            raise FieldProblems([Problem("randomization", what, sets, self.randomization)])
        return self

    @property
    def randomization_config(self) -> RandomizationConfig:
        """The randomization set (a name resolved)."""
        if isinstance(self.randomization, str):
            return RANDOMIZATION_SETS[self.randomization]
        return self.randomization

    @property
    def control_dt_s(self) -> float:
        """Control step [s]."""
        return self.physics.dt_s * self.physics.substeps

    @property
    def max_episode_steps(self) -> int:
        """Steps before truncation: ``round(episode_s / control_dt_s)``."""
        return max(1, round(self.termination.episode_s / self.control_dt_s))


def load_env_config(
    config: EnvConfig | str | Path | Mapping[str, Any] | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> EnvConfig:
    """Parse an environment configuration.

    Args:
        config: An ``EnvConfig``; a preset name (``"attitude_tracking"``, ``"hover"``); a YAML
            path; or a mapping (parsed YAML). ``None``: ``"attitude_tracking"``.
        overrides: A mapping deep-merged onto it (``{"observation": {"source": "true"}}``).

    Returns:
        The frozen configuration.

    Raises:
        ConfigError: Listing every problem by dotted key.
        FileNotFoundError: For a missing YAML file.
    """
    origin = None
    if isinstance(config, EnvConfig):
        data: Any = config.model_dump(exclude_unset=True)  # what was given (wind precedence)
    elif config is None:
        data = PRESETS["attitude_tracking"]
    elif isinstance(config, str) and config in PRESETS:
        data = PRESETS[config]
    elif isinstance(config, (str, Path)):
        path = Path(config)
        if path.suffix.lower() not in (".yaml", ".yml"):
            raise ValueError(
                f"unknown env preset {str(config)!r}; presets: {', '.join(PRESETS)} "
                "(or pass the path of an env YAML file)"
            )
        data, origin = load_yaml(path), path
    elif isinstance(config, Mapping):
        data = config
    else:
        raise TypeError(f"config must be an EnvConfig, name, path or mapping, got {type(config)}")
    if not isinstance(data, Mapping):
        raise ConfigError([f"(root): not a mapping, allowed an env mapping, got {data!r:.80}"],
                          origin)  # fmt: skip
    if overrides:
        if not isinstance(overrides, Mapping):
            raise TypeError(f"overrides must be a mapping, got {type(overrides)}")
        data = deep_merge(data, overrides)
    if not isinstance(data.get("task"), Mapping) or data["task"].get("kind") not in TASK_DEFAULTS:
        got = data.get("task", {}).get("kind") if isinstance(data.get("task"), Mapping) else None
        raise ConfigError(
            [f"task.kind: required, allowed one of {', '.join(TASK_DEFAULTS)}, got {got!r}"],
            origin,
        )
    return parse_model(EnvConfig, data, origin, expected="an env mapping")


def default_fields(config: EnvConfig) -> tuple[str, ...]:
    """The task's default observation fields for the configured source."""
    source = config.observation.source
    if source not in SOURCES:  # pragma: no cover - the model validates it
        raise ValueError(source)
    if source == "sensors":
        attitude = ("gyro_rad_s", "accel_m_s2", "mag")
    else:
        attitude = ("attitude_error_rad", "omega_body_rad_s", "q_body_to_ned")
    if config.task.kind == "attitude_tracking":
        rest = ("reference_rad", "airspeed_error_m_s", "altitude_error_m")
    else:
        rest = ("altitude_error_m", "velocity_ned_m_s")
        if config.task.hold_position:
            rest = (*rest, "position_error_ned_m")
    return (*attitude, *rest, "previous_action")
