"""``tvc-evaluate`` and ``tvc-train``: the command lines with the project's controllers registered.

``tvc_gym.evaluation.cli.main`` runs the benchmark with whatever agent names are registered, and
``tvc_gym.training.cli.main`` takes the teacher of a recipe's ``pretrain`` by its registered
name; these entry points first import ``tvc_gym.agents.registry`` (``pid``, ``lqr``, ``mpc``,
``NAME=model.zip``), so the dependency stays agents -> evaluation / training
(``docs/architecture.md``).
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["evaluate", "train"]


def evaluate(argv: Sequence[str] | None = None, prog: str | None = "tvc-evaluate") -> int:
    """Register the controllers, then run ``tvc_gym.evaluation.cli.main``; the exit code."""
    import tvc_gym.agents.registry  # noqa: F401  (registers pid, lqr and the model loader)
    from tvc_gym.evaluation.cli import main

    return main(argv, prog=prog)


def train(argv: Sequence[str] | None = None, prog: str | None = "tvc-train") -> int:
    """Register the controllers (teachers of ``pretrain``), then ``tvc_gym.training.cli.main``."""
    import tvc_gym.agents.registry  # noqa: F401  (registers pid, lqr and the model loader)
    from tvc_gym.training.cli import main

    return main(argv, prog=prog)
