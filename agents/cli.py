"""``tvc-evaluate``: the benchmark command line with the project's controllers registered.

``tvc_gym.evaluation.cli.main`` runs the benchmark with whatever agent names are registered; this
entry point first imports ``tvc_gym.agents.registry`` (``pid``, ``lqr``, ``NAME=model.zip``), so
the dependency stays agents -> evaluation (``docs/architecture.md``).
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["evaluate"]


def evaluate(argv: Sequence[str] | None = None, prog: str | None = "tvc-evaluate") -> int:
    """Register the controllers, then run ``tvc_gym.evaluation.cli.main``; the exit code."""
    import tvc_gym.agents.registry  # noqa: F401  (registers pid, lqr and the model loader)
    from tvc_gym.evaluation.cli import main

    return main(argv, prog=prog)
