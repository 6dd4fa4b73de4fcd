"""Benchmark controllers on identical seeded episodes: table, JSON, CSV, plots, rerun recording.

A thin wrapper of ``tvc-evaluate`` (``tvc_gym.agents.cli.evaluate``; the options are documented
in ``tvc_gym.evaluation.cli`` and ``docs/benchmark.md``)::

    python scripts/evaluate.py --suite configs/benchmark/default.yaml --agents pid lqr \
        ppo=models/ppo_attitude/model.zip --json results/benchmark.json
"""

from __future__ import annotations

import sys

from tvc_gym.agents.cli import evaluate


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    return evaluate(argv, prog="scripts/evaluate.py")


if __name__ == "__main__":
    sys.exit(main())
