"""Benchmark suite configuration: frozen pydantic models, parsed once from YAML.

A suite is an env id, a list of scenarios and the statistics settings. Each scenario fixes the
episodes every agent faces: ``episodes`` vector-env rows seeded ``seed, seed + 1, ...`` (sub-env i
gets seed + i, ``tvc_gym.envs.vector``), so every agent meets the same start states, references,
sampled vehicles, wind and sensor noise. ``wind`` and ``randomization`` are shorthands for env
overrides; ``overrides`` adds any other env keys (deep-merged last).

Example (``configs/benchmark/default.yaml``)::

    env: TvcGym/AttitudeTracking-v0
    scenarios:
      - {name: nominal, episodes: 16, seed: 1000}
      - {name: eval_moderate, episodes: 16, seed: 2000, wind: moderate, randomization: eval}

Unknown keys are errors; every problem is reported at once in one ``ConfigError`` line
``<dotted.key>: <what is wrong>, allowed <range>, got <value>`` (``tvc_gym.config.reading``).
The env id is checked against gymnasium's registry and every scenario's env configuration (env
preset, shorthands and ``overrides`` merged) is validated when the suite is read, before any
episode runs: an unknown id or a typo in ``overrides`` names the file and the scenario.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, Strict, model_validator

from tvc_gym.config.base import FrozenModel, parse_model
from tvc_gym.config.merge import deep_merge
from tvc_gym.config.reading import (
    ConfigError,
    FieldProblems,
    Problem,
    load_yaml,
)
from tvc_gym.config.units import radians_of

__all__ = [
    "WIND_LEVELS",
    "MetricSettings",
    "Scenario",
    "SuiteConfig",
    "load_suite",
    "wind_overrides",
]

WIND_LEVELS = ("none", "light", "moderate", "severe")
"""Wind shorthands: still air, or Dryden turbulence (MIL-F-8785C) of that intensity plus a steady
wind (``WIND_STEADY_M_S``) from the north."""

WIND_STEADY_M_S = {"none": 0.0, "light": 2.0, "moderate": 4.0, "severe": 6.0}
"""Steady wind of each shorthand [m/s] (the 15/30/45 kt W20 intensities set the turbulence)."""

Name = Annotated[str, Strict(), Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.\-]+$")]


class Scenario(FrozenModel):
    """One set of seeded episodes."""

    name: Name = Field(description="label in the tables (letters, digits, _ . -)")
    episodes: Annotated[int, Strict()] = Field(default=16, ge=1, le=4096, description="rows")
    seed: Annotated[int, Strict()] = Field(default=0, ge=0, le=2**62, description="row 0's seed")
    wind: Literal["none", "light", "moderate", "severe"] = "none"
    randomization: Literal["none", "train", "eval"] = "none"
    overrides: dict[str, Any] = Field(
        default_factory=dict,
        json_schema_extra={"allowed": "a mapping of env keys (tvc_gym.envs.config)"},
    )

    def env_overrides(self) -> dict[str, Any]:
        """Env overrides of this scenario: wind, randomization, then ``overrides`` deep-merged."""
        out: dict[str, Any] = {"randomization": self.randomization}
        if self.wind != "none":
            out["wind"] = wind_overrides(self.wind)
        return deep_merge(out, self.overrides)


class MetricSettings(FrozenModel):
    """Settings of the metrics (``tvc_gym.evaluation.metrics``) and their confidence intervals."""

    cvar_alpha: Annotated[float, Strict()] = Field(
        default=0.9, gt=0.0, lt=1.0, description="[-] CVaR level: mean of the worst 1 - alpha"
    )
    settling_band: Annotated[float, Strict()] = Field(
        default=0.05, gt=0.0, lt=1.0, description="[-] settling band, fraction of the step"
    )
    settling_floor_deg: Annotated[float, Strict()] = Field(
        default=1.0, ge=0.0, le=10.0, description="[deg] smallest settling band (sensor noise)"
    )
    min_step_deg: Annotated[float, Strict()] = Field(
        default=2.0, gt=0.0, le=90.0, description="[deg] smaller steps give no step metrics"
    )
    steady_window_s: Annotated[float, Strict()] = Field(
        default=1.0, gt=0.0, le=60.0, description="[s] steady-state error: last seconds"
    )
    saturation_threshold: Annotated[float, Strict()] = Field(
        default=0.99, gt=0.0, le=1.0, description="[-] |action| counted as at the limit"
    )
    bootstrap_samples: Annotated[int, Strict()] = Field(default=2000, ge=0, le=100000)
    confidence: Annotated[float, Strict()] = Field(default=0.95, gt=0.0, lt=1.0)
    bootstrap_seed: Annotated[int, Strict()] = Field(default=0, ge=0, le=2**62)

    settling_floor_rad = radians_of("settling_floor_deg", "Smallest settling band [rad].")
    min_step_rad = radians_of("min_step_deg", "Smaller steps give no step metrics [rad].")


class SuiteConfig(FrozenModel):
    """A benchmark suite (module docstring)."""

    name: Name = "suite"
    env: str = Field(default="TvcGym/AttitudeTracking-v0", min_length=1, description="env id")
    env_config: str | None = Field(
        default=None, description="env preset name or YAML path (default: the id's preset)"
    )
    scenarios: tuple[Scenario, ...] = Field(min_length=1, max_length=64)
    metrics: MetricSettings = MetricSettings()
    step_plot_episodes: Annotated[int, Strict()] = Field(
        default=4, ge=0, le=64, description="episodes per step-response figure"
    )
    record_episodes: Annotated[int, Strict()] = Field(
        default=2, ge=1, le=64, description="episodes of the first scenario written by --rerun"
    )

    @model_validator(mode="after")
    def _unique(self) -> SuiteConfig:
        names = [s.name for s in self.scenarios]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise FieldProblems(
                [Problem("scenarios", "duplicate scenario names", "distinct names", dupes)]
            )
        return self


def wind_overrides(level: str) -> dict[str, Any]:
    """Env ``wind`` section of a shorthand (``WIND_LEVELS``); ``{}`` for ``"none"``."""
    if level not in WIND_LEVELS:
        raise ValueError(f"wind must be one of {', '.join(WIND_LEVELS)}, got {level!r}")
    if level == "none":
        return {}
    return {
        "steady": {"speed_m_s": WIND_STEADY_M_S[level], "direction_from_deg": 0.0},
        "turbulence": {"model": "dryden", "intensity": level},
    }


def parse_suite(data: Any, origin: str | Path | None = None) -> SuiteConfig:
    """Validate parsed YAML into a ``SuiteConfig``.

    Raises:
        ConfigError: Listing every problem by dotted key: the suite's own, an unregistered env
            id, and each scenario's invalid env configuration.
    """
    suite = parse_model(SuiteConfig, data, origin, expected="a suite mapping")
    problems = scenario_env_problems(suite)
    if problems:
        raise ConfigError(problems, origin)
    return suite


def scenario_env_problems(suite: SuiteConfig) -> list[str]:
    """Problem lines of the suite's env id and of each scenario's env configuration."""
    from tvc_gym.envs.checking import env_config_problems

    problems: list[str] = []
    for i, scenario in enumerate(suite.scenarios):
        layers = [(f"scenarios[{i}] ({scenario.name})", scenario.env_overrides()),
                  (f"scenarios[{i}].overrides", scenario.overrides)]  # fmt: skip
        found = env_config_problems(suite.env, suite.env_config, layers, label="env")
        problems += [line for line in found if line not in problems]
        if found and found[0].startswith("env: env id"):
            break
    return problems


def load_suite(path: str | Path) -> SuiteConfig:
    """Read and validate a suite YAML file (``configs/benchmark/*.yaml``).

    Raises:
        FileNotFoundError: If the file does not exist.
        ConfigError: For invalid YAML or an invalid suite.
    """
    return parse_suite(load_yaml(path), origin=path)


def flag_suite(
    env: str, episodes: int, seed: int, wind: str, randomization: str, name: str | None = None
) -> SuiteConfig:
    """A one-scenario suite from command-line flags (``scripts/evaluate.py``)."""
    scenario = {
        "name": name or f"{randomization}_{wind}",
        "episodes": episodes,
        "seed": seed,
        "wind": wind,
        "randomization": randomization,
    }
    return parse_suite({"name": "flags", "env": env, "scenarios": [scenario]}, origin="flags")
