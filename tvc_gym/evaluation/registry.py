"""Agent specs for the benchmark: ``pid``, ``lqr``, ``mpc``, ``zero``, ``random``, ``NAME=x.zip``.

``resolve_agents(["pid", "lqr", "ppo=models/ppo_attitude/model.zip"])`` parses the specs once;
``AgentSpec.build(env)`` makes the controller for a scenario env. The classical controllers live
in ``agents/`` (``tvc_gym.agents.pid.PIDController``, ``tvc_gym.agents.lqr.LQRController``) and SB3
models are
wrapped by ``tvc_gym.agents.policy.load_policy``; they are imported only when asked for, so this
package
itself never depends on ``agents`` (ARCHITECTURE: ``agents`` <- ``scripts``), and a missing
controller module gives an ``AgentError`` that says so.

``zero`` (hold the action center: the trim commands) and ``random`` (uniform actions, seeded)
are reference points that need nothing else; tests use them.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "BUILTIN_AGENTS",
    "AgentError",
    "AgentSpec",
    "RandomAgent",
    "ZeroAgent",
    "resolve_agents",
]

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_.\-]{0,63}$")


class AgentError(ValueError):
    """An agent spec that cannot be resolved (unknown name, missing module or model file)."""


class ZeroAgent:
    """Always action 0: the action center (``action.center: trim`` holds the start trim)."""

    def __init__(self, action_size: int) -> None:
        self.action_size = int(action_size)
        self.num_envs = 0

    def reset(self, num_envs: int, info: Mapping[str, Any] | None = None) -> None:
        """Record N."""
        self.num_envs = int(num_envs)

    def act(self, observation: np.ndarray, info: Mapping[str, Any] | None = None) -> np.ndarray:
        """(N, A) zeros."""
        return np.zeros((np.asarray(observation).shape[0], self.action_size))


class RandomAgent:
    """Uniform actions in [-1, 1] from a Generator seeded at every ``reset`` (reproducible)."""

    def __init__(self, action_size: int, seed: int = 0) -> None:
        self.action_size = int(action_size)
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)

    def reset(self, num_envs: int, info: Mapping[str, Any] | None = None) -> None:
        """Restart the generator."""
        self.rng = np.random.default_rng(self.seed)

    def act(self, observation: np.ndarray, info: Mapping[str, Any] | None = None) -> np.ndarray:
        """(N, A) uniform draws."""
        n = np.asarray(observation).shape[0]
        return self.rng.uniform(-1.0, 1.0, size=(n, self.action_size))


def _classical(module: str, class_name: str, issue: str) -> Callable[[Any], Any]:
    def build(env: Any) -> Any:
        try:
            mod = importlib.import_module(module)
        except ImportError as exc:
            raise AgentError(
                f"agent needs module {module} ({issue}), which cannot be imported: {exc}"
            ) from exc
        cls = getattr(mod, class_name, None)
        if cls is None:
            raise AgentError(f"{module} has no {class_name} ({issue})")
        return cls.from_env(env)

    return build


BUILTIN_AGENTS: dict[str, Callable[[Any], Any]] = {
    "pid": _classical("tvc_gym.agents.pid", "PIDController", "cascaded PID, docs/baselines.md"),
    "lqr": _classical("tvc_gym.agents.lqr", "LQRController", "LQR baseline, docs/baselines.md"),
    "mpc": _classical("tvc_gym.agents.mpc", "MPCController", "linear MPC, docs/baselines.md"),
    "zero": lambda env: ZeroAgent(env.single_action_space.shape[0]),
    "random": lambda env: RandomAgent(env.single_action_space.shape[0]),
}
"""Agents known by name: ``name -> build(env)``."""


@dataclass(frozen=True)
class AgentSpec:
    """A parsed agent: its label and either a built-in name or a model path."""

    name: str
    builtin: str | None = None
    model_path: Path | None = None

    def build(self, env: Any) -> Any:
        """The controller for ``env`` (a scenario vector env).

        Raises:
            AgentError: If the controller module or the model cannot be loaded.
        """
        if self.builtin is not None:
            return BUILTIN_AGENTS[self.builtin](env)
        try:
            policy = importlib.import_module("tvc_gym.agents.policy")
        except ImportError as exc:
            raise AgentError(
                f"loading {self.model_path} needs tvc_gym.agents.policy: {exc}"
            ) from exc
        return policy.load_policy(self.model_path, env)


def parse_agent(spec: str) -> AgentSpec:
    """Parse one spec: a built-in name (``pid``) or ``NAME=path/to/model.zip``.

    Raises:
        AgentError: For an unknown name, a bad label or a missing model file.
    """
    text = spec.strip()
    if "=" in text:
        name, _, path = text.partition("=")
        name, model = name.strip(), Path(path.strip())
        if not _NAME.match(name):
            raise AgentError(
                f"agent label {name!r}: allowed a letter then letters, digits, _ . - (<= 64)"
            )
        if name in BUILTIN_AGENTS:
            raise AgentError(f"agent label {name!r} is a built-in agent name; choose another")
        if not model.is_file():
            raise AgentError(f"agent {name!r}: model file {str(model)!r} not found")
        return AgentSpec(name=name, model_path=model)
    if text in BUILTIN_AGENTS:
        return AgentSpec(name=text, builtin=text)
    known = ", ".join(BUILTIN_AGENTS)
    raise AgentError(f"unknown agent {text!r}: allowed {known} or NAME=path/to/model.zip")


def resolve_agents(specs: Sequence[str]) -> list[AgentSpec]:
    """Parse every spec (labels must be distinct).

    Raises:
        AgentError: Listing the first bad spec, or duplicate labels.
    """
    parsed = [parse_agent(s) for s in specs]
    names = [a.name for a in parsed]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise AgentError(f"duplicate agent labels: {', '.join(dupes)}")
    if not parsed:
        raise AgentError("no agents given")
    return parsed
