"""Named scenarios of the baselines (nominal, turbulence, single-axis steps) as one-scenario suites.

``scenario_suite(task, kind, episodes, seed)`` builds a ``SuiteConfig`` that ``run_suite`` flies
like any suite file, on the registered env of ``task`` (``tvc_gym.envs.registration``):

- ``nominal``: the env as registered (nominal vehicle, still air, the task's reference mix);
- ``turbulence``: the default ``eval`` randomization (mass, inertia, CG, pivot arm, thrust, spool
  and servo dynamics, misalignment, sensor noise, steady wind 0-3 m/s) with its turbulence forced
  to moderate MIL-F-8785C Dryden on every episode;
- ``step_roll``, ``step_pitch``, ``step_yaw`` (attitude tracking only): one step on one axis at
  t = 1 s, amplitude uniform in +-(20, 8, 8) deg, the other axes held; nominal vehicle, still air.
  Their metric settings leave out steps under half the largest amplitude (``min_step_deg``; the
  smaller ones are mostly the servos' limit cycle) and use a 0.5 deg settling floor (the servos'
  deadband and backlash are 0.2 deg each).

Errors, metrics and their definitions are the engine's (``tvc_gym.evaluation.metrics``): the
true attitude error against the episode's reference, rise time, overshoot, settling time and
steady-state error of the step axes.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from tvc_gym.config.randomization import RANDOMIZATION_SETS
from tvc_gym.envs.registration import PRESET_ENV_IDS
from tvc_gym.evaluation.suite import MetricSettings, SuiteConfig, parse_suite

__all__ = ["SCENARIO_KINDS", "STEP_AXES", "scenario_overrides", "scenario_suite"]

SCENARIO_KINDS = ("nominal", "turbulence", "step_roll", "step_pitch", "step_yaw")
"""Names ``scenario_suite`` knows (module docstring)."""

STEP_AXES = {"step_roll": 0, "step_pitch": 1, "step_yaw": 2}
"""Body axis (roll, pitch, yaw) of each step scenario."""

STEP_MAX_DEG = (20.0, 8.0, 8.0)
"""Largest step amplitude per axis (roll, pitch, yaw) [deg]."""

STEP_START_S = 1.0
"""Time of the step [s]."""

STEP_SETTLING_FLOOR_DEG = 0.5
"""Smallest settling band of the step scenarios [deg] (servo deadband and backlash 0.2 deg each)."""


def scenario_overrides(kind: str, vehicle: str | None = None) -> dict[str, Any]:
    """Env overrides of a scenario kind (``vehicle``: another preset than the env's).

    Raises:
        ValueError: For an unknown kind.
    """
    if kind not in SCENARIO_KINDS:
        raise ValueError(f"scenario kind must be one of {', '.join(SCENARIO_KINDS)}, got {kind!r}")
    out: dict[str, Any] = {}
    if vehicle is not None:
        out["vehicle"] = vehicle
    if kind == "turbulence":
        data = RANDOMIZATION_SETS["eval"].model_dump(exclude_none=True)
        data["wind"]["turbulence_models"] = {"dryden": 1.0}
        data["wind"]["intensities"] = {"moderate": 1.0}
        out["randomization"] = data
    elif kind in STEP_AXES:
        amplitude = [0.0, 0.0, 0.0]
        axis = STEP_AXES[kind]
        amplitude[axis] = STEP_MAX_DEG[axis]
        out["task"] = {
            "kind": "attitude_tracking",
            "reference": {"kinds": {"step": 1.0}, "amplitude_deg": amplitude,
                          "start_s": [STEP_START_S, STEP_START_S]},
        }  # fmt: skip
    return out


def scenario_suite(
    task: str,
    kind: str = "nominal",
    episodes: int = 16,
    seed: int = 0,
    *,
    vehicle: str | None = None,
    overrides: Mapping[str, Any] | None = None,
    metrics: MetricSettings | None = None,
) -> SuiteConfig:
    """A one-scenario suite of ``kind`` on the registered env of ``task``.

    Args:
        task: Env preset (``"attitude_tracking"``, ``"hover"``), mapped to its registered id.
        kind: A name of ``SCENARIO_KINDS``.
        episodes: Episodes (vector-env rows, row i seeded ``seed + i``).
        seed: Seed of row 0.
        vehicle: Vehicle preset instead of the env's.
        overrides: More env overrides: top-level env keys the scenario does not set itself
            (``observation``, ``estimator``, ...).
        metrics: Metric settings (default: the engine's, with the step scenarios' minimum step
            and settling floor of the module docstring).

    Raises:
        ValueError: For an unknown task or kind, or overrides of the scenario's own keys.
        ConfigError: If the suite does not validate.
    """
    if task not in PRESET_ENV_IDS:
        raise ValueError(f"task must be one of {', '.join(PRESET_ENV_IDS)}, got {task!r}")
    if metrics is None:
        metrics = MetricSettings()
        if kind in STEP_AXES:
            metrics = metrics.model_copy(update={
                "min_step_deg": 0.5 * STEP_MAX_DEG[STEP_AXES[kind]],
                "settling_floor_deg": STEP_SETTLING_FLOOR_DEG,
            })  # fmt: skip
    own = scenario_overrides(kind, vehicle)
    clash = sorted(set(own) & set(overrides or {}))
    if clash:
        raise ValueError(
            f"overrides: {', '.join(clash)} set by the {kind!r} scenario; allowed other env keys"
        )
    scenario = {
        "name": kind,
        "episodes": episodes,
        "seed": seed,
        "overrides": {**own, **(overrides or {})},
    }
    data = {
        "name": f"{task}_{kind}",
        "env": PRESET_ENV_IDS[task],
        "scenarios": [scenario],
        "metrics": metrics.model_dump(),
    }
    return parse_suite(data, origin=f"scenario {kind!r}")
