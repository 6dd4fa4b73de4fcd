"""Environment throughput: the single env through ``gym.make``, the native vector env, resets.

Measured in one run, with gymnasium's ``Pendulum-v1`` as the yardstick (same protocol: actions
sampled beforehand, ``gym.make`` wrappers included, resets included where stated):

- single env, steps/s including resets (``reset()`` whenever an episode ends) and step only
  (the same loop, reset time excluded), for the default observation source (``estimated``:
  sensors + AHRS) and the privileged ``true`` source;
- native vector env (``gym.make_vec``) at N = 64, 1024, 4096: env-steps/s with same-step
  autoreset, default source and ``true``;
- reset cost [us]: ``reset()`` of the single env, nominal and with the ``train`` randomization.

Timings are the median of ``--runs`` repetitions; the machine may be shared, so they are noisy.

Usage:
    python benchmarks/bench_envs.py [--runs 3] [--quick]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

import tvc_gym  # noqa: F401 (registers the ids)

ID = "TvcGym/AttitudeTracking-v0"


def single_env_rate(env, steps: int, seed: int = 0) -> tuple[float, float]:
    """(steps/s including resets, steps/s step only) over pre-sampled random actions.

    One loop; only the (rare) reset calls are clocked, so "step only" is the same run with the
    reset time taken out.
    """
    space = env.action_space
    space.seed(seed)
    actions = [space.sample() for _ in range(steps)]
    env.reset(seed=seed)
    step, reset, clock = env.step, env.reset, time.perf_counter
    resets = 0.0
    t0 = clock()
    for a in actions:
        _, _, terminated, truncated, _ = step(a)
        if terminated or truncated:
            r0 = clock()
            reset()
            resets += clock() - r0
    total = clock() - t0
    return steps / total, steps / (total - resets)


def vector_env_rate(envs, steps: int, seed: int = 0) -> float:
    """Env-steps/s of a vector env (autoreset included)."""
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, (steps, *envs.action_space.shape)).astype(np.float32)
    envs.reset(seed=seed)
    envs.step(actions[0])
    t0 = time.perf_counter()
    for a in actions:
        envs.step(a)
    return steps * envs.num_envs / (time.perf_counter() - t0)


def _reset_us(env, count: int) -> float:
    env.reset(seed=0)
    t0 = time.perf_counter()
    for _ in range(count):
        env.reset()
    return (time.perf_counter() - t0) / count * 1e6


def row_reset_us(envs, count: int) -> float:
    """Cost of resetting one row of a vector env, as its same-step autoreset does [us per row].

    Through ``reset(options={"reset_mask": ...})``, one row at a time, round-robin over the rows
    (issue 27 row 11: with randomization this cost dominates training at ~7 resets per step).
    """
    n = envs.num_envs
    envs.reset(seed=0)
    masks = [np.arange(n) == i for i in range(n)]
    t0 = time.perf_counter()
    for k in range(count):
        envs.reset(options={"reset_mask": masks[k % n]})
    return (time.perf_counter() - t0) / count * 1e6


def _median(fn, runs: int):
    values = [fn() for _ in range(runs)]
    if isinstance(values[0], tuple):
        return tuple(statistics.median(v) for v in zip(*values, strict=True))
    return statistics.median(values)


def report(runs: int = 3, quick: bool = False) -> None:
    """Measure and print every figure (module docstring)."""
    scale = 0.1 if quick else 1.0
    single_steps = max(2000, int(50_000 * scale))
    print(f"tvc-gym env throughput (median of {runs} runs; shared machine: noisy)")
    print(f"single env via gym.make, {single_steps} random actions:")
    pendulum = gym.make("Pendulum-v1")
    with_resets, step_only = _median(lambda: single_env_rate(pendulum, single_steps), runs)
    print(f"  {'Pendulum-v1':<34} {with_resets:>10,.0f} steps/s incl. resets"
          f" {step_only:>10,.0f} step only")  # fmt: skip
    for source in ("estimated", "true"):
        env = gym.make(ID, overrides={"observation": {"source": source}})
        with_resets, step_only = _median(lambda env=env: single_env_rate(env, single_steps), runs)
        print(f"  {ID + ' (' + source + ')':<34} {with_resets:>10,.0f} steps/s incl. resets"
              f" {step_only:>10,.0f} step only")  # fmt: skip
    print("native vector env via gym.make_vec (same-step autoreset):")
    for n, steps in ((64, 1000), (1024, 150), (4096, 50)):
        steps = max(5, int(steps * scale))
        for source in ("estimated", "true"):
            envs = gym.make_vec(ID, num_envs=n, overrides={"observation": {"source": source}})
            rate = _median(lambda envs=envs, steps=steps: vector_env_rate(envs, steps), runs)
            print(f"  N = {n:>4} ({source:<9}) {rate:>12,.0f} env-steps/s")
    print("reset cost (single env, reset() without seed):")
    for label, overrides in (
        ("nominal, estimated", {}),
        ("nominal, true", {"observation": {"source": "true"}}),
        ("train randomization, estimated", {"randomization": "train"}),
        ("train randomization, true", {"randomization": "train",
                                       "observation": {"source": "true"}}),
    ):  # fmt: skip
        env = gym.make(ID, overrides=overrides)
        us = _median(lambda env=env: _reset_us(env, max(200, int(2000 * scale))), runs)
        print(f"  {label:<34} {us:>8.1f} us")
    pendulum_reset = _median(lambda: _reset_us(pendulum, max(200, int(2000 * scale))), runs)
    print(f"  {'Pendulum-v1':<34} {pendulum_reset:>8.1f} us")
    print("one-row reset of the vector env (N = 64, reset_mask), per row (target <= 100 us):")
    for label, overrides in (
        ("nominal, estimated", {}),
        ("train randomization, estimated", {"randomization": "train"}),
        ("train randomization, true", {"randomization": "train",
                                       "observation": {"source": "true"}}),
    ):  # fmt: skip
        envs = gym.make_vec(ID, num_envs=64, overrides=overrides)
        us = _median(lambda envs=envs: row_reset_us(envs, max(200, int(2000 * scale))), runs)
        print(f"  {label:<34} {us:>8.1f} us")


def main() -> None:
    """Command-line entry."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="fewer steps (smoke test)")
    args = parser.parse_args()
    report(runs=args.runs, quick=args.quick)


if __name__ == "__main__":
    main()
