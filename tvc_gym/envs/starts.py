"""Start points of the tasks: the nominal vehicle trimmed once per operating point, cached.

Trimming costs tens of milliseconds (``tvc_gym.analysis.trim``), so it happens when an env is
built, never at reset: every episode of an operating point starts from the same trim of the
*nominal* vehicle, randomized vehicles included (their residual accelerations are part of the
disturbance the controller must reject; ``docs/envs.md``). Trims are cached per (vehicle, point)
for the process, so N single envs (e.g. gymnasium's ``SyncVectorEnv``) trim once.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from tvc_gym.analysis.trim import TrimResult, trim_hover, trim_level
from tvc_gym.config.reading import ConfigError, format_problem
from tvc_gym.physics import state as sx
from tvc_gym.vehicle import Vehicle, load_vehicle


@lru_cache(maxsize=16)
def cached_vehicle(name_or_path: str) -> Vehicle:
    """``load_vehicle``, once per name or path for the process."""
    return load_vehicle(name_or_path)


@lru_cache(maxsize=64)
def _trim(name_or_path: str, kind: str, airspeed_m_s: float, altitude_m: float) -> TrimResult:
    vehicle = cached_vehicle(name_or_path)
    if kind == "hover":
        return trim_hover(vehicle, altitude_m)
    return trim_level(vehicle, airspeed_m_s, altitude_m)


def start_points(config) -> tuple[np.ndarray, np.ndarray, tuple[TrimResult, ...]]:
    """Trimmed start states and commands of an ``EnvConfig``'s task.

    Returns:
        (starts (P, NX), commands (P, NU), trims): one row per operating point (hover: P = 1).

    Raises:
        ConfigError: If an operating point has no trim (a bound active, or the residual too
            large), naming the point. A hover trim whose only unbalanced acceleration is the roll
            moment (no canard authority at zero airspeed) is accepted.
    """
    task = config.task
    if task.kind == "hover":
        points = [("hover", 0.0, task.altitude_m, "task.altitude_m")]
    else:
        points = [
            ("level", op.airspeed_m_s, op.altitude_m, f"task.operating_points[{k}]")
            for k, op in enumerate(task.operating_points)
        ]
    trims, problems = [], []
    for kind, airspeed, altitude, key in points:
        trim = _trim(config.vehicle, kind, float(airspeed), float(altitude))
        accepted = trim.converged or (
            kind == "hover" and tuple(trim.active_constraints) == ("roll_moment",)
        )
        if not accepted:
            problems.append(
                format_problem(
                    key, f"no trim of vehicle {config.vehicle!r} ({trim.message})",
                    "an operating point inside the trim envelope (tvc_gym.analysis.trim)",
                    {"airspeed_m_s": airspeed, "altitude_m": altitude},
                )
            )  # fmt: skip
        trims.append(trim)
    if problems:
        raise ConfigError(problems)
    starts = np.array([t.state for t in trims], dtype=np.float64).reshape(len(trims), sx.NX)
    commands = np.array([t.commands for t in trims], dtype=np.float64).reshape(len(trims), sx.NU)
    return starts, commands, tuple(trims)
