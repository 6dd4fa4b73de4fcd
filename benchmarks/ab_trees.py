"""Compare the env speed of two or more checkouts of tvc-gym: several processes each, in turn.

Why not one timing per tree: on this shared, virtual 2-core machine the speed drifts by up to
~40 % within minutes, and the same build runs up to ~5-10 % faster or slower from one process to
the next (where code and arrays land in memory: two processes of one tree, timed in turn, once
gave a ratio of 0.90). So every tree gets ``--processes`` worker processes, all timed in turn,
one short run at a time (round robin, the order reversed every other round); a process is
summarized by its best run (the drift only ever slows a run down) and a tree by the mean of its
processes' bests, with its standard error.

Each worker imports ``tvc_gym`` from its checkout (``PYTHONPATH``; the packages come from this
interpreter), so build each checkout's numba cache once beforehand (any env step does it), or
the first round waits for the compilation. Measured:

- ``vector``: ``gym.make_vec`` with ``--num-envs`` vehicles, 50 steps of pre-sampled random
  actions after a reset (``bench_envs.vector_env_rate``); time per env-step;
- ``single``: ``gym.make``, 2000 random-action steps, resets included
  (``bench_envs.single_env_rate``).

``--threads 1`` runs the vector env's threaded loop on one thread: the per-vehicle cost.

Usage:
    python benchmarks/ab_trees.py CHECKOUT_A CHECKOUT_B [...] [--what vector|single]
        [--source estimated] [--num-envs 4096] [--processes 4] [--rounds 20] [--threads N]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import numpy as np


def _worker(what: str, source: str, num_envs: int) -> None:
    """Answer every line on stdin with the time [s] per env-step of one run (one line each)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_envs  # its protocols; it imports the checkout's tvc_gym (PYTHONPATH)
    import gymnasium as gym

    overrides = {"observation": {"source": source}}
    if what == "vector":
        env = gym.make_vec(bench_envs.ID, num_envs=num_envs, overrides=overrides)
        run = lambda: bench_envs.vector_env_rate(env, 50)  # noqa: E731
    else:
        env = gym.make(bench_envs.ID, overrides=overrides)
        run = lambda: bench_envs.single_env_rate(env, 2000)[0]  # noqa: E731 (steps/s incl. resets)
    run()
    print("ready", flush=True)
    for _ in sys.stdin:
        print(1.0 / run(), flush=True)


def compare(trees: list[Path], what: str, source: str, num_envs: int, processes: int,
            rounds: int, threads: int | None) -> list[np.ndarray]:  # fmt: skip
    """Per tree (in order; a tree given twice counts twice), its processes' best times per
    env-step [s]."""
    workers = []
    trees = [tree.resolve() for tree in trees]
    for _ in range(processes):
        for index, tree in enumerate(trees):
            env = dict(os.environ, PYTHONPATH=str(tree))
            if threads is not None:
                env["NUMBA_NUM_THREADS"] = str(threads)
            command = [sys.executable, str(Path(__file__).resolve()), "--worker", "--what", what,
                       "--source", source, "--num-envs", str(num_envs)]  # fmt: skip
            process = subprocess.Popen(command, cwd=tree, env=env, text=True,
                                       stdin=subprocess.PIPE, stdout=subprocess.PIPE)  # fmt: skip
            workers.append((index, process))
    for index, process in workers:
        if process.stdout.readline().strip() != "ready":
            raise RuntimeError(f"a worker of {trees[index]} did not start (exit {process.wait()})")
    times: list[list[float]] = [[] for _ in workers]
    for r in range(rounds):
        order = range(len(workers)) if r % 2 == 0 else reversed(range(len(workers)))
        for k in order:
            process = workers[k][1]
            process.stdin.write("go\n")
            process.stdin.flush()
            times[k].append(float(process.stdout.readline()))
    for _, process in workers:
        process.stdin.close()
        process.wait()
    bests = [min(t) for t in times]
    return [np.array([b for (owner, _), b in zip(workers, bests, strict=True) if owner == index])
            for index in range(len(trees))]  # fmt: skip


def main() -> None:
    """Command-line entry."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trees", nargs="*", type=Path, help="checkouts (the first: reference)")
    parser.add_argument("--what", choices=("vector", "single"), default="vector")
    parser.add_argument("--source", choices=("estimated", "sensors", "true"), default="estimated")
    parser.add_argument("--num-envs", type=int, default=4096)
    parser.add_argument("--processes", type=int, default=4)
    parser.add_argument("--rounds", type=int, default=20)
    parser.add_argument("--threads", type=int, default=None, help="NUMBA_NUM_THREADS of workers")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    num_envs = args.num_envs if args.what == "vector" else 1
    if args.worker:
        _worker(args.what, args.source, num_envs)
        return
    if len(args.trees) < 2:
        parser.error("give two or more checkouts")
    if min(args.processes, args.rounds, num_envs, args.threads or 1) < 1:
        parser.error("--processes, --rounds, --num-envs and --threads must be >= 1")
    for tree in args.trees:
        if not (tree / "tvc_gym" / "__init__.py").is_file():
            parser.error(f"{tree} is not a tvc-gym checkout (no tvc_gym/__init__.py)")
    bests = compare(args.trees, args.what, args.source, num_envs, args.processes, args.rounds,
                    args.threads)  # fmt: skip
    reference = bests[0].mean()
    print(f"{args.what}, source {args.source}, N = {num_envs}, {args.processes} processes per "
          f"tree x {args.rounds} rounds; per process its best run, us per env-step:")  # fmt: skip
    for tree, best in zip(args.trees, bests, strict=True):
        mean = best.mean()
        sem = best.std(ddof=1) / np.sqrt(best.size) if best.size > 1 else 0.0
        print(f"  {str(tree):<28} {' '.join(f'{b * 1e6:.3f}' for b in best)} | mean "
              f"{mean * 1e6:.3f} +- {sem * 1e6:.3f} ({1e-6 / mean:.3f} M env-steps/s, "
              f"x{reference / mean:.3f} the first's speed)")  # fmt: skip


if __name__ == "__main__":
    main()
