"""Export a saved SB3 model to ONNX and to dependency-free C99 (``docs/deployment.md``).

A thin wrapper of ``tvc-export`` (``tvc_gym.agents.export.main``, where the options are
documented)::

    python scripts/export.py models/ppo_attitude_track/model.zip --onnx out/policy.onnx --c out/c
"""

from __future__ import annotations

import sys

from tvc_gym.agents.export import main as _main


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    return _main(argv, prog="python scripts/export.py")


if __name__ == "__main__":
    sys.exit(main())
