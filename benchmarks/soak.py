"""Soak test of the envs: many randomized steps, counting what must never happen.

Every configuration (both tasks x both vehicle presets, ``train`` randomization with severe
Dryden turbulence on top: an explicit ``wind.turbulence`` wins over the set's draw; for the
slender ``tvc_av_estimated`` the set without its inertia spread, which the configuration check
refuses there: Ixx + Iyy >= Izz can fail at its extremes) runs the
native vector env for its share of ``--steps`` env steps, cycling the action schedules a new user
throws at an env: uniform random, bang-bang (every action at -1 or +1, switching every 0.2 s)
and constant extremes (all +1, all -1). Same-step autoreset keeps every row flying. Printed per
configuration and in total: env steps, steps/s, non-finite observations / rewards / true states
(must be 0), the termination reasons, and the process's resident memory at the start and the
end (flat: nothing grows per episode).

Faulted configurations join once the faults issue lands (``FAULTS`` below is empty until then).

Usage:
    python benchmarks/soak.py [--steps 10000000] [--num-envs 1024] [--seed 0]

Not part of the test suite (1e7 steps took ~1 min on the shared 2-core machine, nice 19);
docs/envs.md states the size and figures of the last run.
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import tvc_gym  # noqa: F401  (registers the ids)
from tvc_gym.config.randomization import RANDOMIZATION_SETS
from tvc_gym.envs.termination import TERMINATION_REASONS

TASKS = ("TvcGym/AttitudeTracking-v0", "TvcGym/Hover-v0")
VEHICLES = ("tvc_av", "tvc_av_estimated")
FAULTS: tuple[dict, ...] = ()  # fault-injection overrides, once the faults issue lands
SCHEDULES = ("uniform", "bang_bang", "max", "min")
SEVERE = {"turbulence": {"model": "dryden", "intensity": "severe"}}


def randomization(vehicle: str) -> str | dict:
    """The ``train`` set, without the inertia spread for ``tvc_av_estimated`` (docstring)."""
    if vehicle != "tvc_av_estimated":
        return "train"
    data = RANDOMIZATION_SETS["train"].model_dump(exclude_none=True)
    data["parameters"] = {k: v for k, v in data["parameters"].items() if "inertia" not in k}
    return data


def rss_mb() -> float:
    """Resident set size of this process [MB] (Linux ``/proc``; NaN elsewhere)."""
    status = Path("/proc/self/status")
    if not status.is_file():
        return float("nan")
    for line in status.read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def actions_for(schedule: str, step: int, shape: tuple[int, ...], rng, steps_per_switch: int):
    """(N, A) float32 actions of one schedule at one step."""
    if schedule == "uniform":
        return rng.uniform(-1.0, 1.0, shape).astype(np.float32)
    if schedule == "bang_bang":
        sign = 1.0 if (step // steps_per_switch) % 2 == 0 else -1.0
        flips = np.where(rng.random(shape) < 0.5, 1.0, -1.0)  # per row and axis, fixed per phase
        return (sign * flips).astype(np.float32)
    return np.full(shape, 1.0 if schedule == "max" else -1.0, np.float32)


def soak(env_id: str, overrides: dict, steps: int, num_envs: int, seed: int) -> dict:
    """Run one configuration for ``steps`` env steps; its counts."""
    envs = gym.make_vec(env_id, num_envs=num_envs, overrides=overrides)
    obs, _ = envs.reset(seed=seed)
    rng = np.random.default_rng(seed)
    shape = (num_envs, *envs.single_action_space.shape)
    switch = max(1, round(0.2 / envs.unwrapped.control_dt_s))
    vector_steps = max(1, steps // num_envs)
    per_schedule = max(1, vector_steps // len(SCHEDULES))
    reasons: collections.Counter = collections.Counter()
    bad = {"observations": 0, "rewards": 0, "states": 0}
    start = time.perf_counter()
    for k in range(vector_steps):
        schedule = SCHEDULES[min(k // per_schedule, len(SCHEDULES) - 1)]
        action = actions_for(schedule, k, shape, rng, switch)
        obs, reward, terminated, truncated, info = envs.step(action)
        bad["observations"] += int(np.count_nonzero(~np.isfinite(obs).all(axis=1)))
        bad["rewards"] += int(np.count_nonzero(~np.isfinite(reward)))
        bad["states"] += int(np.count_nonzero(~np.isfinite(info["state"]).all(axis=1)))
        if "final_info" in info:  # rows that ended: their last step (same-step autoreset)
            final, ended = info["final_info"], info["_final_info"]
            last_obs = np.stack(list(info["final_obs"][ended]))
            bad["observations"] += int(np.count_nonzero(~np.isfinite(last_obs).all(axis=1)))
            bad["states"] += int(np.count_nonzero(~np.isfinite(final["state"][ended]).all(axis=1)))
            codes = final["termination_code"][terminated]
            reasons.update(TERMINATION_REASONS[int(c)] for c in codes)
        reasons["truncated"] += int(np.count_nonzero(truncated))
    wall = time.perf_counter() - start
    envs.close()
    return {"steps": vector_steps * num_envs, "wall_s": wall, "nonfinite": bad, "ends": reasons}


def main(argv: list[str] | None = None) -> int:
    """Command-line entry; exit 1 if anything non-finite was seen."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=float, default=1e7, help="env steps in all (1e7)")
    parser.add_argument("--num-envs", type=int, default=1024)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    configs = [
        (
            env_id,
            {"vehicle": vehicle, "randomization": randomization(vehicle), "wind": SEVERE, **fault},
        )  # fmt: skip
        for env_id in TASKS
        for vehicle in VEHICLES
        for fault in (({},) + FAULTS)
    ]
    share = int(args.steps) // len(configs)
    rss_start = rss_mb()
    print(f"soak: {len(configs)} configurations x {share:,} env steps, N = {args.num_envs}, "
          f"schedules {', '.join(SCHEDULES)}; RSS at start {rss_start:.0f} MB")  # fmt: skip
    total_steps, total_wall, total_bad = 0, 0.0, collections.Counter()
    total_ends: collections.Counter = collections.Counter()
    for i, (env_id, overrides) in enumerate(configs):
        out = soak(env_id, overrides, share, args.num_envs, args.seed + 1000 * i)
        total_steps += out["steps"]
        total_wall += out["wall_s"]
        total_bad.update(out["nonfinite"])
        total_ends.update(out["ends"])
        ends = ", ".join(f"{k} {v}" for k, v in sorted(out["ends"].items()))
        print(f"  {env_id} {overrides['vehicle']}: {out['steps']:,} steps, "
              f"{out['steps'] / out['wall_s']:,.0f} steps/s, non-finite {out['nonfinite']}, "
              f"ends: {ends}; RSS {rss_mb():.0f} MB")  # fmt: skip
    print(
        f"total: {total_steps:,} steps in {total_wall:.0f} s ({total_steps / total_wall:,.0f} "
        f"steps/s), non-finite {dict(total_bad)}, RSS {rss_start:.0f} -> {rss_mb():.0f} MB"
    )
    print("ends: " + ", ".join(f"{k} {v}" for k, v in sorted(total_ends.items())))
    return 1 if sum(total_bad.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
