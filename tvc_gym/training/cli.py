"""The training command line: an SB3 agent (PPO, SAC, TD3) on a TVC-gym task from a recipe.

Usage (``tvc-train``, or ``python scripts/train.py``; ``docs/training.md``)::

    tvc-train --config configs/train/ppo_attitude.yaml [--seed S] [--total-steps N] [--out DIR]
        [--no-progress]
    tvc-train --resume --out DIR [--total-steps N]

Without ``--out`` the run goes to ``runs/<recipe>_s<seed>``. The run directory holds the resolved
recipe, versions, seed, ``metrics.csv``, checkpoints and the best and final models
(``tvc_gym.training.run``). Ctrl-C saves a checkpoint; ``--resume`` continues it. Exit codes: 0
done, 2 bad arguments or recipe, 130 interrupted (checkpoint saved).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path

from tvc_gym.config.reading import ConfigError

__all__ = ["build_parser", "main"]


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The argument parser (module docstring)."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", type=Path, help="training recipe (configs/train/*.yaml)")
    parser.add_argument("--seed", type=int, help="override the recipe's seed")
    parser.add_argument("--total-steps", type=int, help="override the recipe's total_steps")
    parser.add_argument("--out", type=Path, help="run directory (default runs/<recipe>_s<seed>)")
    parser.add_argument("--resume", action="store_true", help="continue the run in --out")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def main(argv: Sequence[str] | None = None, prog: str = "tvc-train") -> int:
    """Run the training command line; returns the exit code.

    0 done, 2 bad input, 130 Ctrl-C, 143 SIGTERM (both after saving a checkpoint).

    Args:
        argv: Arguments (default ``sys.argv[1:]``).
        prog: The command as typed (``"tvc-train"``, ``"python scripts/train.py"``): usage, and
            the command recorded in the run directory.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser(prog).parse_args(argv)
    from tvc_gym.training.config import load_train_config
    from tvc_gym.training.run import resume, train

    command = shlex.join([*shlex.split(prog), *argv])
    try:
        if args.resume:
            if args.out is None:
                print("error: --resume needs --out DIR (the run to continue)", file=sys.stderr)
                return 2
            if args.seed is not None or args.config is not None:
                print("note: --resume uses the run's own config.yaml (--config/--seed ignored)",
                      file=sys.stderr)  # fmt: skip
            summary = resume(args.out, total_steps=args.total_steps,
                             progress=not args.no_progress)  # fmt: skip
        else:
            if args.config is None:
                print("error: --config is required (or --resume --out DIR)", file=sys.stderr)
                return 2
            overrides = {}
            if args.seed is not None:
                overrides["seed"] = args.seed
            if args.total_steps is not None:
                overrides["total_steps"] = args.total_steps
            config = load_train_config(args.config, overrides)
            out = args.out or Path("runs") / f"{args.config.stem}_s{config.seed}"
            summary = train(config, out, command=command, progress=not args.no_progress)
            args.out = out
    except (ConfigError, FileNotFoundError, FileExistsError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # a checkpoint was saved (tvc_gym.training.run)
        from tvc_gym.training.run import Terminated

        return 143 if isinstance(exc, Terminated) else 130
    last = summary.get("last_evaluation") or {}
    print(
        f"trained {summary['timesteps']} steps in {summary['wall_s_this_session']:.0f} s "
        f"({summary['steps_per_s_this_session']:.0f} steps/s); run: {args.out}"
    )
    if last:
        print(
            f"last evaluation: return {last['eval_return_mean']:.1f}, failure rate "
            f"{last['eval_failure_rate']:.2f}, RMS attitude error "
            f"{last['eval_rms_attitude_error_deg']:.2f} deg; best model: {args.out / 'best'}"
        )
    return 0
