"""Cost of the baselines' ``act()`` per control step, beside the env step it drives.

Prints, per task, controller and batch size N, the wall time of one ``act`` call and of one vector
env step (``gym.make_vec``), in microseconds, and the controller's share of a closed-loop step.
Also the one-off construction cost (trims, linearizations, LQR designs; the trims are cached per
process after the first controller).

    python benchmarks/bench_agents.py [--sizes 1 64 1024] [--steps 200]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import tvc_gym  # noqa: F401  (registers the env ids)
from tvc_gym.agents.lqr import LQRController
from tvc_gym.agents.mpc import MPCController
from tvc_gym.agents.pid import PIDController

IDS = {"attitude_tracking": "TvcGym/AttitudeTracking-v0", "hover": "TvcGym/Hover-v0"}


def _time(fn, steps: int) -> float:
    fn()
    start = time.perf_counter()
    for _ in range(steps):
        fn()
    return (time.perf_counter() - start) / steps


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 64, 1024])
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args()
    print("| task | controller | N | build [ms] | act [us] | act per env [us] | env step [us] | "
          "act share |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|")
    for task, env_id in IDS.items():
        for n in args.sizes:
            env = gym.make_vec(env_id, num_envs=n)
            obs, info = env.reset(seed=0)
            zero = np.zeros((n, 4))
            step_s = _time(lambda env=env, zero=zero: env.step(zero), args.steps)
            for cls in (PIDController, LQRController, MPCController):
                t0 = time.perf_counter()
                controller = cls.from_env(env)
                build_ms = 1e3 * (time.perf_counter() - t0)
                controller.reset(n, info)
                act_s = _time(lambda c=controller, o=obs: c.act(o), args.steps)
                share = act_s / (act_s + step_s)
                print(f"| {task} | {cls.__name__[:-10]} | {n} | {build_ms:.0f} | {1e6 * act_s:.0f} "
                      f"| {1e6 * act_s / n:.2f} | {1e6 * step_s:.0f} | {share:.0%} |")  # fmt: skip
            env.close()


if __name__ == "__main__":
    main()
