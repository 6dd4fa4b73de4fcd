"""The closed-loop tables of ``docs/baselines.md``: ``python -m tvc_gym.agents.baselines``.

PID and LQR fly the named scenarios of the evaluation engine (``tvc_gym.evaluation.scenarios``:
nominal, turbulence, single-axis steps) through ``run_suite``, so the errors and metrics are the
benchmark's own (true attitude error, rise time, overshoot, settling, steady-state error;
``tvc_gym.evaluation.metrics``). Two markdown tables go to stdout: completion and RMS error per
task, scenario and AHRS alignment; step responses per axis and observation source.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from typing import Any

from tvc_gym.agents.registry import build_lqr, build_pid
from tvc_gym.config.reading import ConfigError
from tvc_gym.evaluation import AgentSpec, run_suite
from tvc_gym.evaluation.scenarios import STEP_AXES, scenario_suite

__all__ = ["ALIGNED_AHRS", "completion_table", "main", "step_table"]

ALIGNED_AHRS = {"estimator": {"initial_attitude_std_deg": 1.0}}
"""Override that aligns the AHRS at reset with a 1 deg sigma (the env's default is 30 deg)."""

CONTROLLERS: dict[str, Callable[[Any], Any]] = {"PID": build_pid, "LQR": build_lqr}
"""Table label -> ``env -> controller``."""


def _fmt(value: float | None, digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def completion_table(episodes: int, seed: int, vehicle: str | None) -> list[str]:
    """Completion, failure reasons, RMS and CVaR error per controller, task, scenario, AHRS."""
    lines = [
        "| controller | task | scenario | AHRS | completed | reasons | RMS error [deg] | "
        "CVaR error [deg] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, build in CONTROLLERS.items():
        for task in ("attitude_tracking", "hover"):
            for kind, ahrs in (("nominal", None), ("nominal", ALIGNED_AHRS),
                               ("turbulence", None), ("turbulence", ALIGNED_AHRS)):  # fmt: skip
                label = "env default" if ahrs is None else "aligned (1 deg)"
                try:
                    suite = scenario_suite(task, kind, episodes, seed, vehicle=vehicle,
                                           overrides=ahrs)  # fmt: skip
                    row = run_suite(suite, [AgentSpec(name, build)]).rows[0]
                except ConfigError as exc:  # e.g. a randomization the vehicle cannot take
                    lines.append(f"| {name} | {task} | {kind} | {label} | n/a | "
                                 f"{exc.problems[0][:60]} | - | - |")  # fmt: skip
                    continue
                failed = round(row["failure_rate"] * row["episodes"])
                reasons = ", ".join(row["failure_reasons"]) or "-"
                lines.append(
                    f"| {name} | {task} | {kind} | {label} | "
                    f"{row['episodes'] - failed}/{row['episodes']} | {reasons} | "
                    f"{_fmt(row['rms_attitude_error_deg'])} | "
                    f"{_fmt(row['cvar_attitude_error_deg'])} |"
                )
    return lines


def step_table(episodes: int, seed: int, vehicle: str | None) -> list[str]:
    """Step-response metrics per controller, axis and observation source."""
    lines = [
        "| controller | axis | observations | steps | rise [s] | overshoot [%] | settling [s] | "
        "steady-state error [deg] | RMS error [deg] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, build in CONTROLLERS.items():
        for kind in STEP_AXES:
            for source in ("estimated", "true"):
                suite = scenario_suite("attitude_tracking", kind, episodes, seed, vehicle=vehicle,
                                       overrides={"observation": {"source": source}})  # fmt: skip
                row = run_suite(suite, [AgentSpec(name, build)]).rows[0]
                lines.append(
                    f"| {name} | {kind.removeprefix('step_')} | {source} | "
                    f"{row['rise_time_s_n']} | {_fmt(row['rise_time_s'])} | "
                    f"{_fmt(row['overshoot_pct'], 1)} | {_fmt(row['settling_time_s'])} | "
                    f"{_fmt(row['steady_state_error_deg'])} | "
                    f"{_fmt(row['rms_attitude_error_deg'])} |"
                )
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Print the completion and step-response tables of ``docs/baselines.md``; the exit code."""
    parser = argparse.ArgumentParser(
        prog="python -m tvc_gym.agents.baselines", description=main.__doc__
    )
    parser.add_argument("--episodes", type=int, default=64)
    parser.add_argument("--step-episodes", type=int, default=24)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--vehicle", default=None, help="preset instead of the env's tvc_av")
    args = parser.parse_args(argv)
    print("\n".join(completion_table(args.episodes, args.seed, args.vehicle)))
    print()
    print("\n".join(step_table(args.step_episodes, args.seed, args.vehicle)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
