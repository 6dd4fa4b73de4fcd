"""Open-loop manoeuvres from a trim: the paper's TVC pitch doublet in still air and in Dryden wind.

A thin wrapper of ``tvc-simulate`` (``tvc_gym.analysis.simulate``, where the options are
documented)::

    python scripts/simulate.py --vehicle tvc_av --airspeed 18 --out results
"""

from __future__ import annotations

import sys

from tvc_gym.analysis.simulate import main as _main


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    return _main(argv, prog="python scripts/simulate.py")


if __name__ == "__main__":
    sys.exit(main())
