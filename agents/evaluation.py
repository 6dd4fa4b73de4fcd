"""Seeded closed-loop suites for the baselines: completion, tracking error, step-response metrics.

Suites (``SUITES``), each run on a registered env id through its native vector env (one episode
per sub-env, sub-env i seeded ``seed + i``):

- ``nominal``: the env as registered (nominal vehicle, still air, the task's reference mix);
- ``turbulence``: the default ``eval`` randomization (mass, inertia, CG, pivot arm, thrust, spool
  and servo dynamics, misalignment, sensor noise, steady wind 0-3 m/s) with its turbulence forced
  to moderate MIL-F-8785C Dryden on every episode;
- ``step_roll``, ``step_pitch``, ``step_yaw`` (attitude tracking only): one step on one axis at
  t = 1 s, amplitude uniform in +-(20, 8, 8) deg (episodes under half the maximum are left out of
  the metrics), the other axes held; nominal vehicle, still air.

The errors are *true* attitude errors: the reference attitude is recovered exactly from the
observation (``q_ref = q_meas (x) exp(-e_meas)``, the env's definition of ``attitude_error_rad``)
and compared with the true attitude in ``info["state"]``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from scipy.spatial.transform import Rotation
from tvc_gym.agents.base import ControlContext

from tvc_gym.config.randomization import RANDOMIZATION_SETS
from tvc_gym.envs.termination import TERMINATION_REASONS
from tvc_gym.physics import state as sx

__all__ = [
    "SUITES",
    "EpisodeResults",
    "StepMetrics",
    "run_suite",
    "step_metrics",
    "suite_overrides",
]

ENV_IDS = {"attitude_tracking": "TvcGym/AttitudeTracking-v0", "hover": "TvcGym/Hover-v0"}
SUITES = ("nominal", "turbulence", "step_roll", "step_pitch", "step_yaw")
_STEP_AXES = {"step_roll": 0, "step_pitch": 1, "step_yaw": 2}
_MAX_DEG = (20.0, 8.0, 8.0)


def suite_overrides(suite: str, vehicle: str | None = None) -> dict[str, Any]:
    """Env overrides of a suite (``vehicle``: another preset than the env's)."""
    if suite not in SUITES:
        raise ValueError(f"unknown suite {suite!r}; suites: {', '.join(SUITES)}")
    out: dict[str, Any] = {}
    if vehicle is not None:
        out["vehicle"] = vehicle
    if suite == "turbulence":
        data = RANDOMIZATION_SETS["eval"].model_dump(exclude_none=True)
        data["wind"]["turbulence_models"] = {"dryden": 1.0}
        data["wind"]["intensities"] = {"moderate": 1.0}
        out["randomization"] = data
    elif suite in _STEP_AXES:
        amplitude = [0.0, 0.0, 0.0]
        axis = _STEP_AXES[suite]
        amplitude[axis] = _MAX_DEG[axis]
        out["task"] = {
            "kind": "attitude_tracking",
            "reference": {"kinds": {"step": 1.0}, "amplitude_deg": amplitude,
                          "start_s": [1.0, 1.0]},
        }  # fmt: skip
    return out


@dataclass
class EpisodeResults:
    """One episode per row.

    Attributes:
        completed: (E,) bool, reached the time limit without a termination.
        reason: (E,) termination reason names (``"none"`` when completed).
        end_time_s: (E,) time of the last step.
        rms_error_deg: (E, 3) RMS true attitude error per body axis over the episode.
        time_s: (T,) step times.
        error_deg: (T, E, 3) true attitude error (NaN after the end).
        reference_deg: (T, E, 3) reference offsets (roll, pitch, yaw).
        response_deg: (T, E, 3) true attitude as ZYX offsets from the base attitude.
        actions: (T, E, 4) actions.
        info: what the suite ran (env id, overrides, seed).
    """

    completed: np.ndarray
    reason: np.ndarray
    end_time_s: np.ndarray
    rms_error_deg: np.ndarray
    time_s: np.ndarray
    error_deg: np.ndarray
    reference_deg: np.ndarray
    response_deg: np.ndarray
    actions: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def completion_rate(self) -> float:
        """Fraction of completed episodes."""
        return float(np.mean(self.completed))


def true_attitude_error(ctx: ControlContext, obs: np.ndarray, state: np.ndarray) -> Rotation:
    """(N,) rotations from the reference to the true attitude (body axes).

    The reference is recovered exactly from the observation, ``q_ref = q_meas (x) exp(-e_meas)``
    (the env's definition of ``attitude_error_rad``); the truth is ``state`` (``info["state"]``).
    """
    e = ctx.field(obs, "attitude_error_rad")
    q = ctx.field(obs, "q_body_to_ned")
    q_ref = Rotation.from_quat(q, scalar_first=True) * Rotation.from_rotvec(-e)
    true = Rotation.from_quat(state[:, sx.Q_BODY_TO_NED], scalar_first=True)
    err = q_ref.inv() * true
    return err


def run_suite(
    make_controller: Callable[[Any], Any],
    task: str,
    suite: str = "nominal",
    num_episodes: int = 16,
    seed: int = 0,
    vehicle: str | None = None,
    overrides: dict[str, Any] | None = None,
    record: bool = True,
) -> EpisodeResults:
    """Fly one episode on each of ``num_episodes`` seeded sub-envs.

    Args:
        make_controller: ``env -> controller`` (e.g. ``PIDController.from_env``).
        task: ``"attitude_tracking"`` or ``"hover"`` (the registered env ids).
        suite: A name of ``SUITES``.
        num_episodes: Episodes (sub-envs).
        seed: Seed of sub-env 0.
        vehicle: Vehicle preset instead of the env's.
        overrides: More env overrides (merged over the suite's).
        record: Keep the time histories (``False``: only completion and RMS).
    """
    env_id = ENV_IDS[task]
    ov = suite_overrides(suite, vehicle)
    if overrides:
        ov = {**ov, **overrides}
    env = gym.make_vec(env_id, num_envs=num_episodes, overrides=ov)
    ctx = ControlContext.from_env(env)
    controller = make_controller(env)
    obs, info = env.reset(seed=seed)
    controller.reset(num_episodes, info)
    n, steps = num_episodes, env.unwrapped.engine.config.max_episode_steps
    done = np.zeros(n, dtype=bool)
    reason = np.zeros(n, dtype=np.int64)
    end = np.zeros(n)
    sq = np.zeros((n, 3))
    count = np.zeros(n)
    hist: dict[str, list] = {"t": [], "e": [], "r": [], "y": [], "a": []}
    for k in range(steps):
        action = controller.act(obs, info)
        obs, _, terminated, truncated, info = env.step(action)
        finished = terminated | truncated
        state = info["state"]
        last_obs = obs
        if finished.any():
            final = info["final_info"]
            state = state.copy()
            last_obs = obs.copy()
            for i in np.flatnonzero(finished):
                state[i] = final["state"][i]
                last_obs[i] = info["final_obs"][i]
        err = true_attitude_error(ctx, last_obs, state)
        e = err.as_rotvec()
        live = ~done
        sq[live] += e[live] ** 2
        count[live] += 1
        new = finished & live
        if new.any():
            reason[new] = info["final_info"]["termination_code"][new]
            end[new] = (k + 1) * ctx.control_dt_s
            done |= new
        if record:
            mask = np.where(live, 1.0, np.nan)[:, None]
            ref = ctx.field(last_obs, "reference_rad") if ctx.has("reference_rad") else 0 * e
            base_to_true = Rotation.from_euler("ZYX", ref[:, ::-1]) * err
            hist["t"].append((k + 1) * ctx.control_dt_s)
            hist["e"].append(np.degrees(e) * mask)
            hist["r"].append(np.degrees(ref) * mask)
            hist["y"].append(np.degrees(base_to_true.as_euler("ZYX")[:, ::-1]) * mask)
            hist["a"].append(action * mask)
        if done.all():
            break
    env.close()
    rms = np.degrees(np.sqrt(sq / np.maximum(count, 1)[:, None]))
    arrays = {key: np.array(v) if v else np.zeros((0, n, 3)) for key, v in hist.items()}
    return EpisodeResults(
        completed=reason == 0,
        reason=np.array([TERMINATION_REASONS[c] for c in reason]),
        end_time_s=end,
        rms_error_deg=rms,
        time_s=np.asarray(hist["t"]),
        error_deg=arrays["e"],
        reference_deg=arrays["r"],
        response_deg=arrays["y"],
        actions=arrays["a"],
        info={"env_id": env_id, "suite": suite, "overrides": ov, "seed": seed, "n": n},
    )


@dataclass(frozen=True)
class StepMetrics:
    """Step-response figures of one axis (means over the step episodes; NaN when undefined)."""

    axis: str
    episodes: int
    rise_time_s: float
    overshoot_pct: float
    settling_time_s: float
    steady_state_error_pct: float
    steady_state_error_deg: float
    rms_error_deg: float


def step_metrics(
    result: EpisodeResults, axis: int, start_s: float = 1.0, min_fraction: float = 0.5
) -> StepMetrics:
    """Step-response figures of one axis's step episodes.

    Rise time (10-90 %), overshoot, settling time, steady-state error (mean of the last second,
    in % of the step and in deg) and RMS error (deg, from the step on), over the episodes whose
    step is at least ``min_fraction`` of the largest (smaller steps are mostly the servo limit
    cycle).

    The settling band is 5 % of the step or 0.5 deg, whichever is larger: the servos' deadband
    and backlash (0.2 deg each) leave a limit cycle of a few tenths of a degree, and the attitude
    of an unstable airframe keeps wandering within it.
    """
    t = result.time_s
    rise, over, settle, sse, sse_deg, rms = [], [], [], [], [], []
    after = t >= start_s
    for i in range(result.completed.size):
        if not result.completed[i]:
            continue
        r = result.reference_deg[after, i, axis]
        y = result.response_deg[after, i, axis]
        y0 = y[0]
        step = r[-1]
        if abs(step) < min_fraction * _MAX_DEG[axis]:
            continue
        x = (y - y0) / (step - y0) if abs(step - y0) > 1e-9 else (y - y0) / step
        tt = t[after] - start_s
        i10 = np.flatnonzero(x >= 0.1)
        i90 = np.flatnonzero(x >= 0.9)
        rise.append(tt[i90[0]] - tt[i10[0]] if i10.size and i90.size else np.nan)
        over.append(max(0.0, 100.0 * (np.max(x) - 1.0)))
        band = max(0.05, 0.5 / abs(step - y0)) if abs(step - y0) > 1e-9 else 0.05
        outside = np.flatnonzero(np.abs(x - 1.0) > band)
        settle.append(tt[outside[-1] + 1] if outside.size and outside[-1] + 1 < tt.size else
                      (0.0 if not outside.size else np.nan))  # fmt: skip
        last = tt >= tt[-1] - 1.0
        sse.append(100.0 * abs(np.mean(x[last]) - 1.0))
        sse_deg.append(float(abs(np.mean(y[last] - r[last]))))
        rms.append(float(np.sqrt(np.mean((y - r) ** 2))))
    name = ("roll", "pitch", "yaw")[axis]

    def mean(v):
        return float(np.nanmean(v)) if len(v) and np.any(np.isfinite(v)) else float("nan")

    return StepMetrics(name, len(rise), mean(rise), mean(over), mean(settle), mean(sse),
                       mean(sse_deg), mean(rms))  # fmt: skip


ALIGNED_AHRS = {"estimator": {"initial_attitude_std_deg": 1.0}}
"""Override that aligns the AHRS at reset with a 1 deg sigma (the env's default is 30 deg)."""


def _controllers() -> dict[str, Callable[[Any], Any]]:
    from tvc_gym.agents.lqr import LQRController
    from tvc_gym.agents.pid import PIDController

    return {"PID": PIDController.from_env, "LQR": LQRController.from_env}


def main(argv: list[str] | None = None) -> None:
    """Print the completion and step-response tables of ``docs/baselines.md``."""
    import argparse

    from tvc_gym.config.reading import ConfigError

    parser = argparse.ArgumentParser(
        prog="python -m tvc_gym.agents.evaluation", description=main.__doc__
    )
    parser.add_argument("--episodes", type=int, default=64)
    parser.add_argument("--step-episodes", type=int, default=24)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--vehicle", default=None, help="preset instead of the env's tvc_av")
    args = parser.parse_args(argv)
    controllers = _controllers()
    print("| controller | task | suite | AHRS | completed | reasons | RMS error roll/pitch/yaw "
          "[deg] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for name, make in controllers.items():
        for task in ("attitude_tracking", "hover"):
            for suite, ahrs in (("nominal", None), ("nominal", ALIGNED_AHRS),
                                ("turbulence", None), ("turbulence", ALIGNED_AHRS)):  # fmt: skip
                label = "env default" if ahrs is None else "aligned (1 deg)"
                try:
                    r = run_suite(make, task, suite, args.episodes, args.seed, args.vehicle,
                                  overrides=ahrs, record=False)  # fmt: skip
                except ConfigError as exc:  # e.g. a randomization the vehicle cannot take
                    print(f"| {name} | {task} | {suite} | {label} | n/a | {exc.problems[0][:60]}"
                          " | - |")  # fmt: skip
                    continue
                reasons = ", ".join(sorted(set(r.reason[~r.completed]))) or "-"
                rms = r.rms_error_deg.mean(0)
                roll = "-" if task == "hover" else f"{rms[0]:.2f}"
                print(f"| {name} | {task} | {suite} | {label} | "
                      f"{int(r.completed.sum())}/{r.completed.size} | {reasons} | "
                      f"{roll} / {rms[1]:.2f} / {rms[2]:.2f} |")  # fmt: skip
    print()
    print("| controller | axis | observations | steps | rise [s] | overshoot [%] | settling [s] | "
          "steady-state error [%] / [deg] | RMS error [deg] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    for name, make in controllers.items():
        for axis, suite in enumerate(("step_roll", "step_pitch", "step_yaw")):
            for source in ("estimated", "true"):
                r = run_suite(
                    make, "attitude_tracking", suite, args.step_episodes, args.seed,
                    args.vehicle, overrides={"observation": {"source": source}},
                )  # fmt: skip
                m = step_metrics(r, axis)
                print(f"| {name} | {m.axis} | {source} | {m.episodes} | {m.rise_time_s:.2f} | "
                      f"{m.overshoot_pct:.1f} | {m.settling_time_s:.2f} | "
                      f"{m.steady_state_error_pct:.1f} / {m.steady_state_error_deg:.2f} | "
                      f"{m.rms_error_deg:.2f} |")  # fmt: skip


if __name__ == "__main__":
    main()
