"""Per-episode domain randomization, declared in configuration and replayable from its values.

A randomization set names the vehicle parameters to perturb and a distribution for each:

.. code-block:: yaml

    parameters:
      mass_kg: {distribution: truncated_normal, mode: scale, mean: 1.0, std: 0.05,
                low: 0.85, high: 1.15}
      inertia_xx_kg_m2: {distribution: normal, mode: scale, mean: 1.0, std: 0.116}
      cg_x_m: {distribution: uniform, mode: offset, low: -0.01, high: 0.01}

Distributions: ``uniform`` (low, high), ``log_uniform`` (low, high > 0), ``normal`` (mean, std),
``truncated_normal`` (mean, std, low, high; bounds in the distribution's own units). Modes:
``scale`` (value = nominal x draw), ``absolute`` (value = draw, SI units), ``offset``
(value = nominal + draw). Each parameter consumes exactly one uniform draw of the vehicle's
"parameters" stream per reset (normal draws by the inverse CDF), so adding a parameter never
shifts the others' draws, and a batch of N equals N single samplings.

The *applied* values (absolute, SI) are what the env reports in
``info["episode_record"]["parameters"]``; ``tvc_gym.envs.sampling.ParameterSampler.apply`` takes
them back, so an episode replays from its record.
The shipped sets ``train`` and ``eval`` use the paper's inertia standard deviations (Table 3:
0.04, 0.0545, 0.025 kg m^2 on 0.345, 0.746, 0.876) as relative spreads, truncated at 1.5 sigma;
``eval`` is 1.5 times wider on the other parameters, to test generalization (``docs/envs.md``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, Strict, model_validator

from tvc_gym.config.base import FrozenModel
from tvc_gym.config.reading import FieldProblems, Problem
from tvc_gym.config.units import deg_to_rad
from tvc_gym.config.wind import SteadyWindConfig, TurbulenceConfig, WindConfig
from tvc_gym.physics import state as sx
from tvc_gym.physics.params import AERO_SCALE_NAMES

__all__ = [
    "INTENSITIES",
    "PARAMETERS",
    "TURBULENCE_MODELS",
    "WindRandomization",
    "RANDOMIZATION_SETS",
    "Distribution",
    "RandomizationConfig",
    "randomization_set",
]

Real = Annotated[float, Strict()]
_GIMBAL = (sx.SERVO_GIMBAL_PITCH, sx.SERVO_GIMBAL_YAW)
_CANARDS = tuple(range(sx.SERVO_CANARD0, sx.SERVO_CANARD0 + sx.NUM_CANARDS))


_NEEDS = {
    "uniform": ("low", "high"),
    "log_uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "truncated_normal": ("mean", "std", "low", "high"),
}


class Distribution(FrozenModel):
    """One parameter's distribution (see the module docstring)."""

    distribution: Literal["uniform", "log_uniform", "normal", "truncated_normal"]
    mode: Literal["scale", "absolute", "offset"] = "scale"
    low: Real | None = Field(default=None, description="lower bound (uniform, truncated)")
    high: Real | None = Field(default=None, description="upper bound (uniform, truncated)")
    mean: Real | None = Field(default=None, description="mean (normal, truncated_normal)")
    std: Real | None = Field(default=None, gt=0.0, description="std > 0 (normal, truncated)")

    @model_validator(mode="after")
    def _complete(self) -> Distribution:
        needed = _NEEDS[self.distribution]
        problems = [
            Problem(name, f"required for {self.distribution}", "a number", None)
            for name in needed
            if getattr(self, name) is None
        ]
        problems += [
            Problem(name, f"not used by {self.distribution}", f"only {', '.join(needed)}", value)
            for name in ("low", "high", "mean", "std")
            if name not in needed and (value := getattr(self, name)) is not None
        ]
        if not problems and "low" in needed and not self.low < self.high:
            problems.append(Problem("low", "not below high", f"< high = {self.high:g}", self.low))
        if not problems and self.distribution == "log_uniform" and not self.low > 0.0:
            problems.append(Problem("low", "log_uniform needs low > 0", "> 0", self.low))
        if problems:
            raise FieldProblems(problems)
        return self

    def support(self) -> tuple[float, float]:
        """(min, max) of the draw (infinite for ``normal``)."""
        if self.distribution == "normal":
            return -math.inf, math.inf
        return float(self.low), float(self.high)


@dataclass(frozen=True)
class _Parameter:
    """A randomizable vehicle parameter: how to read its nominal and write a value."""

    unit: str
    positive: bool  # the applied value must be > 0
    description: str
    get: Callable[[np.ndarray], np.ndarray]  # (k,) records -> (k,) values
    put: Callable[[np.ndarray, np.ndarray], None]  # write (k,) values into (k,) records
    servo_dynamics: bool = False  # the simulator must re-discretize the servos


def _field(name: str, *index: int) -> tuple[Callable, Callable]:
    def get(p: np.ndarray) -> np.ndarray:
        return p[name][(slice(None), *index)].astype(np.float64)

    def put(p: np.ndarray, v: np.ndarray) -> None:
        p[name][(slice(None), *index)] = v

    return get, put


def _servo_time_constant(servos: tuple[int, ...]) -> tuple[Callable, Callable]:
    def get(p: np.ndarray) -> np.ndarray:
        return p["servo_time_constant_s"][:, servos[0]].astype(np.float64)

    def put(p: np.ndarray, v: np.ndarray) -> None:
        # Both servo forms keep the same mean delay 2 zeta / wn = tau
        # (tvc_gym.config.vehicle.ServoConfig).
        for s in servos:
            p["servo_time_constant_s"][:, s] = v
            p["servo_natural_frequency_rad_s"][:, s] = 2.0 * p["servo_damping_ratio"][:, s] / v

    return get, put


def _servo_group(field: str, servos: tuple[int, ...]) -> tuple[Callable, Callable]:
    def get(p: np.ndarray) -> np.ndarray:
        return p[field][:, servos[0]].astype(np.float64)

    def put(p: np.ndarray, v: np.ndarray) -> None:
        for s in servos:
            p[field][:, s] = v

    return get, put


def _pivot_arm() -> tuple[Callable, Callable]:
    def get(p: np.ndarray) -> np.ndarray:
        return p["pivot_station_m"][:, 0] - p["cg_station_m"][:, 0]

    def put(p: np.ndarray, v: np.ndarray) -> None:
        p["pivot_station_m"][:, 0] = p["cg_station_m"][:, 0] + v

    return get, put


PARAMETERS: dict[str, _Parameter] = {
    "mass_kg": _Parameter("kg", True, "total mass", *_field("mass_kg")),
    "inertia_xx_kg_m2": _Parameter("kg m^2", True, "roll inertia", *_field("inertia_kg_m2", 0, 0)),
    "inertia_yy_kg_m2": _Parameter("kg m^2", True, "pitch inertia", *_field("inertia_kg_m2", 1, 1)),
    "inertia_zz_kg_m2": _Parameter("kg m^2", True, "yaw inertia", *_field("inertia_kg_m2", 2, 2)),
    "cg_x_m": _Parameter("m", True, "CG station (from the nose)", *_field("cg_station_m", 0)),
    "pivot_arm_m": _Parameter("m", True, "gimbal pivot aft of the CG", *_pivot_arm()),
    "thrust_scale": _Parameter("-", True, "thrust multiplier", *_field("thrust_scale")),
    **{
        f"aero_{name}_scale": _Parameter(
            "-", True, f"multiplier of the {what}", *_field("aero_scale", k)
        )
        for k, (name, what) in enumerate(
            zip(
                AERO_SCALE_NAMES,
                (
                    "axial force coefficient C_A",
                    "body normal force coefficient C_N",
                    "static pitching moment coefficient C_m",
                    "damping derivatives C_lp, C_mq",
                    "canard control derivatives C_N_delta, C_m_delta, C_l_delta",
                ),
                strict=True,
            )
        )
    },
    "spool_up_time_constant_s": _Parameter(
        "s", True, "EDF spool-up lag", *_field("spool_up_time_constant_s")
    ),
    "spool_down_time_constant_s": _Parameter(
        "s", True, "EDF spool-down lag", *_field("spool_down_time_constant_s")
    ),
    "gimbal_servo_time_constant_s": _Parameter(
        "s", True, "both gimbal servos' lag", *_servo_time_constant(_GIMBAL), servo_dynamics=True
    ),
    "canard_servo_time_constant_s": _Parameter(
        "s", True, "all canard servos' lag", *_servo_time_constant(_CANARDS), servo_dynamics=True
    ),
    "gimbal_servo_rate_limit_rad_s": _Parameter(
        "rad/s",
        True,
        "both gimbal servos' rate limit",
        *_servo_group("servo_rate_limit_rad_s", _GIMBAL),
        servo_dynamics=True,
    ),  # fmt: skip
    "canard_servo_rate_limit_rad_s": _Parameter(
        "rad/s",
        True,
        "all canard servos' rate limit",
        *_servo_group("servo_rate_limit_rad_s", _CANARDS),
        servo_dynamics=True,
    ),  # fmt: skip
    "thrust_misalignment_pitch_rad": _Parameter(
        "rad", False, "thrust line rotation about body y", *_field("thrust_misalignment_rad", 0)
    ),
    "thrust_misalignment_yaw_rad": _Parameter(
        "rad", False, "thrust line rotation about body z", *_field("thrust_misalignment_rad", 1)
    ),
    "gimbal_pitch_bias_rad": _Parameter(
        "rad", False, "gimbal pitch servo output offset", *_field("servo_bias_rad", 0)
    ),
    "gimbal_yaw_bias_rad": _Parameter(
        "rad", False, "gimbal yaw servo output offset", *_field("servo_bias_rad", 1)
    ),
}
"""Randomizable parameters, in the order they are applied (``pivot_arm_m`` after ``cg_x_m``).

Not randomizable yet: aerodynamic coefficient scales (``PARAMS_DTYPE`` has no per-vehicle aero
field; the tables are shared by the batch) and servo delays (they size the simulator's delay
lines)."""


TURBULENCE_MODELS = ("none", "dryden", "dryden_discrete", "von_karman")
"""Turbulence models a randomized wind chooses from (``tvc_gym.config.wind``), by index."""
INTENSITIES = ("light", "moderate", "severe")
"""MIL-F-8785C intensities, by index."""
Weight = Annotated[float, Strict(), Field(ge=0.0, le=1000.0)]


class WindRandomization(FrozenModel):
    """Per-episode wind on top of the env's ``wind`` section.

    Turbulence model and intensity are drawn by weight; a steady wind of drawn speed blows from a
    uniform direction (0-360 deg).
    """

    turbulence_models: dict[Literal["none", "dryden", "dryden_discrete", "von_karman"], Weight] = (
        Field(default_factory=lambda: {"none": 1.0})
    )
    intensities: dict[Literal["light", "moderate", "severe"], Weight] = Field(
        default_factory=lambda: {"light": 1.0}
    )
    steady_speed_m_s: Distribution | None = Field(
        default=None, description="[m/s] steady wind speed (absolute mode, >= 0); null: keep"
    )

    @model_validator(mode="after")
    def _check(self) -> WindRandomization:
        problems = [
            Problem(key, "no positive weight", "at least one weight > 0", dict(value))
            for key, value in (
                ("turbulence_models", self.turbulence_models),
                ("intensities", self.intensities),
            )
            if not sum(value.values()) > 0.0
        ]
        speed = self.steady_speed_m_s
        if speed is not None and (speed.mode != "absolute" or not speed.support()[0] >= 0.0):
            what, allowed = "must be an absolute speed >= 0", "mode absolute, support >= 0 m/s"
            got = speed.model_dump(exclude_none=True)
            problems.append(Problem("steady_speed_m_s", what, allowed, got))
        if problems:
            raise FieldProblems(problems)
        return self


@lru_cache(maxsize=64)
def _turbulence(base: TurbulenceConfig, model: int, intensity: int) -> TurbulenceConfig:
    data = base.model_dump()
    data["model"] = TURBULENCE_MODELS[model]
    data["intensity"] = INTENSITIES[intensity]
    return TurbulenceConfig.model_validate(data)


def applied_wind_choices(base: WindConfig, choices: np.ndarray) -> np.ndarray:
    """The precedence of an env's own wind over a set's draw: the choices actually applied.

    An env configuration that gives ``wind.turbulence`` keeps it (model, intensity and the rest:
    model index -1 in the choice), one that gives ``wind.steady`` keeps its steady wind (speed
    NaN); the set's draw applies to what the env leaves at its default. So ``wind: moderate`` in a
    suite with ``randomization: eval`` flies moderate Dryden turbulence and the 4 m/s wind, with
    the set's other parameters drawn (before, the draw silently replaced both).

    Args:
        base: The env's wind configuration.
        choices: (k, 4) draws of ``ParameterSampler.draw`` (modified in place and returned).
    """
    if "turbulence" in base.model_fields_set:
        choices[:, 0:2] = -1.0
    if "steady" in base.model_fields_set:
        choices[:, 2:4] = np.nan
    return choices


def wind_config(base: WindConfig, choice: np.ndarray) -> WindConfig:
    """``base`` with one wind choice applied (a row of ``applied_wind_choices``).

    Args:
        base: The env's wind configuration.
        choice: (4,) turbulence model index (-1: keep the base's turbulence), intensity index,
            steady speed [m/s] (NaN: keep the base's steady wind), direction it blows from [deg].
    """
    update = {}
    if choice[0] >= 0:
        update["turbulence"] = _turbulence(base.turbulence, int(choice[0]), int(choice[1]))
    if not np.isnan(choice[2]):
        update["steady"] = SteadyWindConfig(
            speed_m_s=float(choice[2]), direction_from_deg=float(choice[3])
        )
    if not update:
        return base
    return base.model_copy(update=update)  # validated anew (config.base.FrozenModel)


class RandomizationConfig(FrozenModel):
    """A named set of parameter distributions (empty: the nominal vehicle)."""

    parameters: dict[str, Distribution] = Field(
        default_factory=dict,
        json_schema_extra={"allowed": "a mapping of " + ", ".join(PARAMETERS)},
    )

    sensor_noise_scale: Distribution | None = Field(
        default=None, description="multiplier of every sensor white-noise level (scale mode)"
    )
    wind: WindRandomization | None = Field(default=None, description="per-episode wind")

    @model_validator(mode="after")
    def _known(self) -> RandomizationConfig:
        unknown = [name for name in self.parameters if name not in PARAMETERS]
        problems = [
            Problem(f"parameters.{n}", "unknown parameter", ", ".join(PARAMETERS), n)
            for n in unknown
        ]
        noise = self.sensor_noise_scale
        if noise is not None and (noise.mode != "scale" or not noise.support()[0] > 0.0):
            problems.append(
                Problem("sensor_noise_scale", "must be a positive scale",
                        "mode scale with support > 0 (uniform, log_uniform, truncated_normal)",
                        noise.model_dump(exclude_none=True))
            )  # fmt: skip
        if problems:
            raise FieldProblems(problems)
        return self


def _trunc(mean: float, std: float, low: float, high: float) -> Distribution:
    return Distribution(
        distribution="truncated_normal", mean=mean, std=std, low=low, high=high, mode="scale"
    )


def _uniform(low: float, high: float, mode: str = "scale") -> Distribution:
    return Distribution(distribution="uniform", low=low, high=high, mode=mode)


def _log_uniform(low: float, high: float) -> Distribution:
    return Distribution(distribution="log_uniform", low=low, high=high)


# Paper Table 3: std 0.04, 0.0545, 0.025 kg m^2 about 0.345, 0.746, 0.876 -> relative spreads.
_INERTIA_REL_STD = {"xx": 0.04 / 0.345, "yy": 0.0545 / 0.746, "zz": 0.025 / 0.876}


def _set(spread: float) -> RandomizationConfig:
    """A shipped set: the paper's inertia spreads, the rest scaled by ``spread``.

    Inertia is truncated at 1.5 sigma: at 2 sigma the corner Ixx + Iyy < Izz breaks the triangle
    inequality (as the paper's CAD tensor itself does: 0.265 + 0.637 < 0.926).
    """
    s = spread
    params = {
        f"inertia_{axis}_kg_m2": _trunc(1.0, rel, 1.0 - 1.5 * rel, 1.0 + 1.5 * rel)
        for axis, rel in _INERTIA_REL_STD.items()
    }
    params.update(
        {
            "mass_kg": _trunc(1.0, 0.03 * s, 1.0 - 0.1 * s, 1.0 + 0.1 * s),
            "cg_x_m": _uniform(-0.01 * s, 0.01 * s, mode="offset"),
            "pivot_arm_m": _uniform(1.0 - 0.03 * s, 1.0 + 0.03 * s),
            "thrust_scale": _uniform(1.0 - 0.05 * s, 1.0 + 0.05 * s),
            "spool_up_time_constant_s": _log_uniform(1.0 / (1.0 + 0.5 * s), 1.0 + 0.5 * s),
            "spool_down_time_constant_s": _log_uniform(1.0 / (1.0 + 0.5 * s), 1.0 + 0.5 * s),
            "gimbal_servo_time_constant_s": _log_uniform(1.0 / (1.0 + 0.4 * s), 1.0 + 0.4 * s),
            "canard_servo_time_constant_s": _log_uniform(1.0 / (1.0 + 0.4 * s), 1.0 + 0.4 * s),
            "gimbal_servo_rate_limit_rad_s": _uniform(1.0 - 0.2 * s, 1.0 + 0.2 * s),
            "canard_servo_rate_limit_rad_s": _uniform(1.0 - 0.2 * s, 1.0 + 0.2 * s),
            # FIDELITY 4.2: misalignment 0.1-0.5 deg.
            "thrust_misalignment_pitch_rad": _uniform(
                -deg_to_rad(0.3 * s), deg_to_rad(0.3 * s), "offset"
            ),
            "thrust_misalignment_yaw_rad": _uniform(
                -deg_to_rad(0.3 * s), deg_to_rad(0.3 * s), "offset"
            ),
        }
    )
    return RandomizationConfig(
        parameters={k: params[k] for k in PARAMETERS if k in params},
        sensor_noise_scale=_log_uniform(1.0 / (1.0 + 0.5 * s), 1.0 + 0.5 * s),
        wind=WindRandomization(
            turbulence_models={"none": 1.0, "dryden": 1.0},
            intensities={"light": 1.0} if s <= 1.0 else {"light": 1.0, "moderate": 1.0},
            steady_speed_m_s=_uniform(0.0, 2.0 * s, mode="absolute"),
        ),
    )


RANDOMIZATION_SETS: dict[str, RandomizationConfig] = {
    "none": RandomizationConfig(),
    "train": _set(1.0),
    "eval": _set(1.5),
}
"""Shipped sets (mirrored by ``configs/env/randomization_*.yaml``)."""


def randomization_set(name: str) -> RandomizationConfig:
    """A shipped randomization set by name (``none``, ``train``, ``eval``)."""
    try:
        return RANDOMIZATION_SETS[name]
    except KeyError:
        raise ValueError(
            f"unknown randomization set {name!r}; sets: {', '.join(RANDOMIZATION_SETS)}"
        ) from None
