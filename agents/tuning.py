"""Tune the baselines on the batched nonlinear simulator: ``python -m tvc_gym.agents.tuning``.

The model-based designs (``PIDGains`` and ``LQRWeights`` defaults) are the starting point; a
few log-scale multipliers on their bandwidths or Bryson maxima (``PID_KNOBS``, ``LQR_KNOBS``) are
tuned by Nelder-Mead (``scipy.optimize.minimize``) on two fixed batches of seeded episodes of the
registered env (common random numbers, so the cost is a deterministic function of the gains):

- robustness: the task's reference mix with the ``train`` randomization (randomized vehicles,
  light turbulence, steady wind), observations as the env gives them;
- tracking (half as many episodes): nominal vehicle, still air, true-state observations, steps on
  every axis at t = 1 s (hover: the task's tilt, rate and kick recoveries), so that the step
  response the controller can achieve counts beside what the AHRS lets it achieve.

The cost of a batch is the mean over episodes of

    RMS of the true attitude error [deg] (norm over the task's counted axes; tracking batch:
    scaled per axis, below)
    + 50 x the fraction of the episode lost to a termination
    + 100 x the RMS change of the actions per step (chatter of the servos)

Each knob is bounded to a factor 2 either way of the model-based value (a refinement of the
design, not a search for a different one). In the tracking batch each axis's error is scored
relative to the task's largest reference (20, 8, 8 deg: ten cost units for an RMS error that
large), so that the slow roll of tvc_av (small canards against its large roll inertia) does not
drown the pitch and yaw responses.

The AHRS is initialized with a 1 deg attitude sigma during tuning (``--estimator-std-deg``;
``0`` keeps the env's value): the env aligns the estimator at the true attitude but leaves the
estimator's default 30 deg sigma, so its first accelerometer update, taken while the vehicle
accelerates, rotates the estimate by up to tens of degrees for seconds (``docs/baselines.md``);
gains tuned against that artefact trade step-response quality for it. The result is written to
``configs/agents/{pid,lqr}.yaml`` with the command, seed, cost before and after, and the number of
evaluations; a file is updated entry by entry (other tasks and vehicles are kept).

The defaults (16 + 8 episodes, 24 evaluations per controller and task, tvc_av) take about
2.5 minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from scipy.optimize import minimize

from tvc_gym.agents.base import ControlContext
from tvc_gym.agents.gains import GAIN_DIR, load_gain_file, write_gain_file
from tvc_gym.agents.limits import tilt_error
from tvc_gym.agents.lqr import LQRConfig, LQRController
from tvc_gym.agents.pid import PIDController
from tvc_gym.agents.pid_gains import PIDGains
from tvc_gym.envs.registration import PRESET_ENV_IDS
from tvc_gym.evaluation.rollouts import attitude_error, reference_attitudes
from tvc_gym.physics import state as sx

__all__ = ["LQR_KNOBS", "PID_KNOBS", "BatchCost", "apply_knobs", "tune"]

PID_KNOBS: dict[str, tuple[str, ...]] = {
    "tilt_bandwidth": ("pitch.attitude_rad_s", "yaw.attitude_rad_s"),
    "tilt_rate_bandwidth": ("pitch.rate_rad_s", "yaw.rate_rad_s"),
    "roll_bandwidth": ("roll.attitude_rad_s", "roll.rate_rad_s"),
    "integral": ("roll.integral_rad_s", "pitch.integral_rad_s", "yaw.integral_rad_s"),
    "derivative": ("roll.derivative_s", "pitch.derivative_s", "yaw.derivative_s"),
    "reference_bandwidth": (
        "roll.reference_bandwidth_rad_s", "pitch.reference_bandwidth_rad_s",
        "yaw.reference_bandwidth_rad_s",
    ),
}  # fmt: skip
"""PID knobs: each multiplies the listed gains."""

LQR_KNOBS: dict[str, tuple[str, ...]] = {
    "attitude_max": ("weights.attitude_deg",),
    "rate_max": ("weights.rate_deg_s",),
    "integral_max": ("weights.integral_deg_s",),
    "deflection_max": ("weights.gimbal_deg", "weights.canard_deg"),
    "throttle_max": ("weights.throttle",),
}
"""LQR knobs: each multiplies the listed Bryson maxima (larger maximum: lighter weight)."""

KNOB_RANGE = 2.0
STEP_SCALE_DEG = (20.0, 8.0, 8.0)
"""The tracking batch's errors are scored per axis relative to the largest reference offset."""
ALIGNED_ESTIMATOR_STD_DEG = 1.0
"""AHRS initial attitude sigma during tuning (module docstring)."""


def _set(data: dict, path: str, factor: float) -> None:
    keys = path.split(".")
    node = data
    for key in keys[:-1]:
        node = node[key]
    value = node[keys[-1]]
    node[keys[-1]] = (
        [v * factor for v in value] if isinstance(value, (list, tuple)) else value * factor
    )


def apply_knobs(base: dict, knobs: dict[str, tuple[str, ...]], log_factors) -> dict:
    """A copy of ``base`` (a model dump) with each knob's gains multiplied by ``exp(x)``."""
    import copy

    data = copy.deepcopy(base)
    for (_, paths), x in zip(knobs.items(), log_factors, strict=True):
        for path in paths:
            _set(data, path, float(np.exp(x)))
    return data


@dataclass
class BatchCost:
    """The tuning cost on one fixed batch of episodes (module docstring).

    Args:
        task: ``"attitude_tracking"`` or ``"hover"``.
        vehicle: Vehicle preset.
        episodes: Episodes (sub-envs).
        seed: Seed of the batch.
        overrides: Env overrides (randomization, estimator, observation, task).
        axis_scale_deg: Divide each axis's error by this and multiply by 10 (None: degrees).
    """

    task: str
    vehicle: str
    episodes: int = 16
    seed: int = 0
    overrides: dict[str, Any] | None = None
    axis_scale_deg: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        overrides = {"vehicle": self.vehicle, **(self.overrides or {})}
        self.env = gym.make_vec(
            PRESET_ENV_IDS[self.task], num_envs=self.episodes, overrides=overrides
        )
        self.context = ControlContext.from_env(self.env)
        axes = self.env.unwrapped.config.termination.attitude_error_axes
        self.axes = np.array([float(a) for a in axes])
        if self.axis_scale_deg is not None:
            self.axes = self.axes * (10.0 / np.asarray(self.axis_scale_deg)) ** 2
        self.steps = self.env.unwrapped.config.max_episode_steps
        self.evaluations = 0

    def __call__(self, make_controller: Callable[[ControlContext], Any]) -> float:
        """Cost of the controller ``make_controller(context)`` on the batch."""
        self.evaluations += 1
        env, n = self.env, self.episodes
        controller = make_controller(self.context)
        obs, info = env.reset(seed=self.seed)
        controller.reset(n, info)
        engine = env.unwrapped.engine
        rows, task = engine.reference.copy(), engine.task.copy()  # the first episodes' references
        dt = float(env.unwrapped.control_dt_s)
        live = np.ones(n, dtype=bool)
        sq = np.zeros(n)
        count = np.zeros(n)
        chatter = np.zeros(n)
        last = None
        for k in range(self.steps):
            action = controller.act(obs, info)
            if last is not None:
                chatter[live] += np.sum((action - last) ** 2, axis=1)[live]
            last = action
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated | truncated
            state = info["state"]
            if done.any():
                state = state.copy()
                for i in np.flatnonzero(done):
                    state[i] = info["final_info"]["state"][i]
            # The benchmark's true attitude error (tvc_gym.evaluation.rollouts).
            q_ref = reference_attitudes(rows, task, (k + 1) * dt)[0]
            e = attitude_error(q_ref, state[:, sx.Q_BODY_TO_NED])
            if self.task == "hover":  # the tilt: the roll angle grows freely at zero airspeed
                e = tilt_error(e)
            e = np.degrees(e)
            sq[live] += np.sum(self.axes * e * e, axis=1)[live]
            count[live] += 1
            live &= ~done
            if not live.any():
                break
        lost = 1.0 - count / self.steps
        rms = np.sqrt(sq / np.maximum(count, 1))
        return float(np.mean(rms + 50.0 * lost + 100.0 * np.sqrt(chatter / np.maximum(count, 1))))


def _pid_factory(data: dict) -> Callable[[ControlContext], Any]:
    gains = PIDGains.model_validate(data)
    return lambda ctx: PIDController(ctx, gains=gains)


def _lqr_factory(data: dict) -> Callable[[ControlContext], Any]:
    config = LQRConfig.model_validate(data)
    return lambda ctx: LQRController(ctx, config=config)


CONTROLLERS = {
    "pid": (PIDGains, PID_KNOBS, _pid_factory, "pid.yaml"),
    "lqr": (LQRConfig, LQR_KNOBS, _lqr_factory, "lqr.yaml"),
}


def batches(
    task: str,
    vehicle: str,
    episodes: int,
    seed: int,
    randomization: str,
    estimator_std_deg: float | None,
) -> tuple[BatchCost, BatchCost]:
    """The two batches of the cost (module docstring): robustness and tracking."""
    robust: dict[str, Any] = {"randomization": randomization}
    if estimator_std_deg is not None:
        robust["estimator"] = {"initial_attitude_std_deg": estimator_std_deg}
    tracking: dict[str, Any] = {"observation": {"source": "true"}}
    if task == "attitude_tracking":
        tracking["task"] = {"kind": task, "reference": {"kinds": {"step": 1.0},
                                                        "start_s": [1.0, 1.0]}}  # fmt: skip
    return (
        BatchCost(task, vehicle, episodes, seed, robust),
        BatchCost(task, vehicle, max(episodes // 2, 1), seed + 1000, tracking, STEP_SCALE_DEG),
    )


def tune(
    controller: str,
    task: str,
    vehicle: str,
    budget: int,
    episodes: int = 16,
    seed: int = 0,
    randomization: str = "train",
    estimator_std_deg: float | None = ALIGNED_ESTIMATOR_STD_DEG,
) -> dict[str, Any]:
    """Tune one controller for one task and vehicle; returns the gains and the record."""
    model, knobs, factory, _ = CONTROLLERS[controller]
    base = model().model_dump(mode="json")
    robust, tracking = batches(task, vehicle, episodes, seed, randomization, estimator_std_deg)
    bound = np.log(KNOB_RANGE)

    def objective(x):
        x = np.clip(x, -bound, bound)
        try:
            make = factory(apply_knobs(base, knobs, x))
            return robust(make) + tracking(make)
        except (ValueError, np.linalg.LinAlgError):  # an infeasible design (DARE, validation)
            return 1e3

    x0 = np.zeros(len(knobs))
    start = objective(x0)
    simplex = np.vstack([x0] + [0.4 * np.eye(len(knobs))[i] for i in range(len(knobs))])
    result = minimize(
        objective, x0, method="Nelder-Mead",
        options={"maxfev": max(budget - 1, 1), "initial_simplex": simplex, "xatol": 0.02,
                 "fatol": 0.01},
    )  # fmt: skip
    x = np.clip(result.x, -bound, bound)
    best = float(result.fun)
    if best > start:  # never worse than the model-based design
        x, best = x0, start
    gains = model.model_validate(apply_knobs(base, knobs, x)).model_dump(mode="json")
    record = {
        "cost_model_based": round(start, 4),
        "cost_tuned": round(best, 4),
        "evaluations": robust.evaluations,
        "knobs": {name: round(float(np.exp(v)), 4) for name, v in zip(knobs, x, strict=True)},
    }
    return {"gains": gains, "record": record}


def _round(value: Any) -> Any:
    if isinstance(value, float):
        return float(f"{value:.6g}")
    if isinstance(value, dict):
        return {k: _round(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_round(v) for v in value]
    return value


def main(argv: list[str] | None = None) -> None:
    """Command line (module docstring)."""
    parser = argparse.ArgumentParser(
        prog="python -m tvc_gym.agents.tuning", description=__doc__.split("\n")[0]
    )
    parser.add_argument(
        "--controller", nargs="+", choices=sorted(CONTROLLERS), default=["pid", "lqr"]
    )
    parser.add_argument("--task", nargs="+", choices=sorted(PRESET_ENV_IDS),
                        default=sorted(PRESET_ENV_IDS))  # fmt: skip
    parser.add_argument("--vehicle", nargs="+", default=["tvc_av"])
    parser.add_argument("--episodes", type=int, default=16)
    parser.add_argument("--budget", type=int, default=24, help="cost evaluations per tuning")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--randomization", default="train")
    parser.add_argument(
        "--estimator-std-deg",
        type=float,
        default=ALIGNED_ESTIMATOR_STD_DEG,
        help="AHRS initial attitude sigma [deg] (0: the env's default)",
    )
    parser.add_argument("--out", default=str(GAIN_DIR))
    args = parser.parse_args(argv)
    args_text = " ".join(shlex.quote(a) for a in (argv or sys.argv[1:]))
    command = f"python -m tvc_gym.agents.tuning {args_text}".strip()
    from pathlib import Path

    for name in args.controller:
        model, knobs, _, filename = CONTROLLERS[name]
        path = Path(args.out) / filename
        data = load_gain_file(path) if path.exists() else {}  # a new file in --out
        gains = data.get("gains") or {}
        provenance = data.get("provenance") or {}
        runs = provenance.get("runs") or {}
        for task in args.task:
            for vehicle in args.vehicle:
                t0 = time.perf_counter()
                std = args.estimator_std_deg if args.estimator_std_deg > 0 else None
                out = tune(name, task, vehicle, args.budget, episodes=args.episodes,
                           seed=args.seed, randomization=args.randomization,
                           estimator_std_deg=std)  # fmt: skip
                seconds = time.perf_counter() - t0
                gains.setdefault(task, {})[vehicle] = _round(out["gains"])
                runs[f"{task}/{vehicle}"] = {
                    "command": command, "seed": args.seed, "episodes": args.episodes,
                    "randomization": args.randomization, "optimizer": "Nelder-Mead",
                    "estimator_initial_attitude_std_deg": std,
                    "budget": args.budget, **out["record"], "seconds": round(seconds, 1),
                }  # fmt: skip
                print(f"{name} {task} {vehicle}: cost {out['record']['cost_model_based']} -> "
                      f"{out['record']['cost_tuned']} in {out['record']['evaluations']} "
                      f"evaluations, {seconds:.0f} s; knobs {out['record']['knobs']}")  # fmt: skip
        header = (
            f"Tuned {name.upper()} gains of the tvc-gym baselines (agents/{name}.py).\n"
            "Written by tvc_gym.agents.tuning: regenerate with the command under provenance.runs.\n"
            "A task or vehicle without an entry uses the model-based defaults."
        )
        provenance = {
            "tool": "tvc_gym.agents.tuning",
            "knobs": {k: list(v) for k, v in knobs.items()},
            "runs": runs,
        }
        write_gain_file(path, header, provenance, gains)
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
