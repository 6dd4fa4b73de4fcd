"""Wire the controllers of ``tvc_gym.agents`` into the evaluation engine by name.

Importing this module registers ``pid``, ``lqr`` and ``mpc`` (``register_agent``) and the SB3
model loader for ``NAME=path/to/model.zip`` specs (and ``NAME=OUT.onnx`` / ``NAME=DIR``, the
exports of ``tvc-export``) (``register_model_loader``) with
``tvc_gym.evaluation.registry``. The dependency points one way, agents -> evaluation: the engine
never imports this package, and ``tvc-evaluate`` (``tvc_gym.agents.cli``) imports this module
before it parses ``--agents``.

The factories import their controller module when called, not here: ``tvc-evaluate --agents
zero`` does not pay for python-control and torch, and a controller whose module cannot be
imported fails as an ``AgentError`` naming it, before any episode is flown.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from tvc_gym.evaluation.registry import register_agent, register_model_loader

__all__ = ["build_lqr", "build_mpc", "build_pid", "load_model"]


def build_pid(env: Any) -> Any:
    """The cascaded PID (``tvc_gym.agents.pid.PIDController``) with the tuned gains of ``env``."""
    from tvc_gym.agents.pid import PIDController

    return PIDController.from_env(env)


def build_lqr(env: Any) -> Any:
    """The scheduled LQR (``tvc_gym.agents.lqr.LQRController``), the tuned weights of ``env``."""
    from tvc_gym.agents.lqr import LQRController

    return LQRController.from_env(env)


def build_mpc(env: Any) -> Any:
    """The linear MPC (``tvc_gym.agents.mpc.MPCController``) on the LQR's design of ``env``."""
    from tvc_gym.agents.mpc import MPCController

    return MPCController.from_env(env)


def load_model(path: Path, env: Any) -> Any:
    """A saved model as a controller, by its path.

    ``OUT.onnx`` or a C export directory (``tvc-export``): ``tvc_gym.agents.exported``; anything
    else: an SB3 ``.zip`` (``tvc_gym.agents.policy.load_policy``).
    """
    path = Path(path)
    if path.is_dir() or path.suffix == ".onnx":
        from tvc_gym.agents.exported import load_exported

        return load_exported(path, env)
    from tvc_gym.agents.policy import load_policy

    return load_policy(path, env)


register_agent("pid", build_pid, "cascaded PID, docs/baselines.md")
register_agent("lqr", build_lqr, "gain-scheduled LQR, docs/baselines.md")
register_agent("mpc", build_mpc, "linear MPC (OSQP) on the LQR's design, docs/baselines.md")
register_model_loader(load_model)
