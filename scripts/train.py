"""Train an SB3 agent (PPO, SAC, TD3) on a TVC-gym task from a recipe (``docs/training.md``).

A thin wrapper of ``tvc-train`` (``tvc_gym.agents.cli.train``: the project's controllers registered
as ``pretrain`` teachers, then ``tvc_gym.training.cli``, where the options are documented)::

    python scripts/train.py --config configs/train/ppo_attitude.yaml [--seed S] [--out DIR]
"""

from __future__ import annotations

import sys

from tvc_gym.agents.cli import train as _main


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    return _main(argv, prog="python scripts/train.py")


if __name__ == "__main__":
    sys.exit(main())
