"""The benchmark command line: controllers on identical seeded episodes, table, JSON, CSV, plots.

Usage (``tvc-evaluate``, or ``python scripts/evaluate.py``)::

    tvc-evaluate --agents pid lqr ppo=models/ppo_attitude/model.zip
        [--suite configs/benchmark/default.yaml]
        [--env TvcGym/AttitudeTracking-v0 --episodes 16 --seed 0 --wind none --randomization none]
        [--json FILE] [--csv FILE] [--plots DIR] [--rerun FILE.rrd] [--quiet]

With ``--suite`` the scenarios come from the file (``--env`` etc. are then errors); otherwise the
flags define one scenario of the registered env (nominal by default: still air, no
randomization). The markdown table goes to stdout; progress to stderr. Agents: the registered
names (``zero``, ``random`` built in; ``pid``, ``lqr`` once ``tvc_gym.agents.registry`` is
imported, as ``tvc-evaluate`` does) or ``NAME=path/to/model.zip`` (an SB3 model saved by
``tvc-train``). Every agent meets the same episodes (``docs/benchmark.md``). Exit codes: 0 done,
2 bad arguments, suite or agent.

This module never imports a controller package: ``main`` sees whatever names are registered
when it runs (``tvc_gym.evaluation.registry``); ``tvc_gym.agents.cli.evaluate`` registers the
project's controllers, then calls it.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from tvc_gym.config.reading import ConfigError
from tvc_gym.evaluation.suite import WIND_LEVELS

__all__ = ["FLAG_DEFAULTS", "build_parser", "main"]

FLAG_DEFAULTS = {
    "env": "TvcGym/AttitudeTracking-v0",
    "episodes": 16,
    "seed": 0,
    "wind": "none",
    "randomization": "none",
}
"""Defaults of the one-scenario flags (used when no ``--suite`` is given)."""


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The argument parser (module docstring)."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    parser.add_argument("--agents", nargs="+", required=True, help="pid, lqr, NAME=model.zip ...")
    parser.add_argument("--suite", type=Path, help="suite file (configs/benchmark/*.yaml)")
    parser.add_argument("--env", help=f"env id (default {FLAG_DEFAULTS['env']})")
    parser.add_argument("--episodes", type=int, help="episodes (default 16)")
    parser.add_argument("--seed", type=int, help="seed of episode 0 (default 0)")
    parser.add_argument("--wind", choices=WIND_LEVELS, help="wind (default none)")
    parser.add_argument("--randomization", choices=("none", "train", "eval"),
                        help="randomization set (default none)")  # fmt: skip
    parser.add_argument("--json", type=Path, help="write the results JSON")
    parser.add_argument("--csv", type=Path, help="write the results CSV")
    parser.add_argument("--plots", type=Path, help="write step-response and metric figures here")
    parser.add_argument("--rerun", type=Path, help="write a rerun recording (.rrd)")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return parser


def main(argv: Sequence[str] | None = None, prog: str | None = None) -> int:
    """Run the benchmark command line; returns the exit code (0 done, 2 bad input).

    Args:
        argv: Arguments (default ``sys.argv[1:]``).
        prog: Program name in usage and help (default: argparse's, from ``sys.argv[0]``).
    """
    args = build_parser(prog).parse_args(argv)
    from tvc_gym.evaluation import AgentError, flag_suite, load_suite, resolve_agents, run_suite

    def log(text: str) -> None:
        if not args.quiet:
            print(text, file=sys.stderr)

    flags = {k: getattr(args, k) for k in FLAG_DEFAULTS if getattr(args, k) is not None}
    try:
        if args.suite is not None:
            if flags:
                raise ConfigError(
                    [f"--{k}: not allowed with --suite (the suite sets it)" for k in flags]
                )
            suite = load_suite(args.suite)
        else:
            values = {**FLAG_DEFAULTS, **flags}
            suite = flag_suite(values["env"], values["episodes"], values["seed"], values["wind"],
                               values["randomization"])  # fmt: skip
        agents = resolve_agents(args.agents)
        start = time.perf_counter()
        result = run_suite(suite, agents, record=args.rerun is not None, log=log)
    except (ConfigError, AgentError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:  # e.g. a model that does not fit the env, an unknown env id
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(result.table())
    written = result.write(args.json, args.csv, args.plots, args.rerun)
    for path in written:
        log(f"wrote {path}")
    log(f"evaluated {len(agents)} agents x {len(suite.scenarios)} scenarios in "
        f"{time.perf_counter() - start:.1f} s")  # fmt: skip
    return 0
