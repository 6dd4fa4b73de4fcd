"""Agents of the benchmark: factories registered by name, ``NAME=model.zip`` specs, two built-ins.

The engine takes controllers as *factories*, ``env -> controller`` (``AgentSpec``); it never
imports a controller package. Names used on the command line (``pid``, ``lqr``) are registered
by the package that owns the controllers::

    from tvc_gym.evaluation.registry import register_agent, register_model_loader
    register_agent("pid", build_pid, "cascaded PID, docs/baselines.md")
    register_model_loader(load_policy)  # (path, env) -> controller, for NAME=path/model.zip

``tvc_gym.agents.registry`` does this for PID, LQR and SB3 policies (``tvc-evaluate`` imports
it); any other package registers its controllers the same way. A Python caller can skip names
altogether: ``run_suite(suite, [AgentSpec("mine", MyController.from_env)])``.

``zero`` (hold the action center: the trim commands) and ``random`` (uniform actions, seeded)
are built in: reference points that need nothing else; tests use them.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "AgentError",
    "AgentSpec",
    "RandomAgent",
    "ZeroAgent",
    "agent_names",
    "parse_agent",
    "register_agent",
    "register_model_loader",
    "resolve_agents",
]

AgentFactory = Callable[[Any], Any]
"""``env -> controller``: builds the controller (``reset``, ``act``) for a scenario vector env."""

ModelLoader = Callable[[Path, Any], Any]
"""``(model path, env) -> controller``: loads a saved model for ``NAME=path`` specs."""

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_.\-]{0,63}$")


class AgentError(ValueError):
    """An agent that cannot be resolved or built (unknown name, missing module or model file)."""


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


@dataclass(frozen=True)
class _Registered:
    factory: AgentFactory
    description: str


_AGENTS: dict[str, _Registered] = {
    "zero": _Registered(
        lambda env: ZeroAgent(env.single_action_space.shape[0]), "action 0: hold the trim"
    ),
    "random": _Registered(
        lambda env: RandomAgent(env.single_action_space.shape[0]), "uniform actions, seeded"
    ),
}
_MODEL_LOADERS: list[ModelLoader] = []


def register_agent(name: str, factory: AgentFactory, description: str = "") -> None:
    """Make ``factory`` known as ``name`` to ``parse_agent`` (and so to ``tvc-evaluate``).

    Registering the same factory under the same name again does nothing.

    Args:
        name: A letter, then letters, digits, ``_ . -`` (at most 64).
        factory: ``env -> controller`` for a scenario vector env.
        description: One line for listings and error messages.

    Raises:
        ValueError: For a bad name, a factory that is not callable, or a name already
            registered with another factory.
    """
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(
            f"agent name {name!r}: allowed a letter then letters, digits, _ . - (<= 64)"
        )
    if not callable(factory):
        raise ValueError(f"agent {name!r}: factory must be callable (env -> controller)")
    known = _AGENTS.get(name)
    if known is not None:
        if known.factory is factory:
            return
        raise ValueError(f"agent name {name!r} is already registered ({known.description})")
    _AGENTS[name] = _Registered(factory, description)


def register_model_loader(loader: ModelLoader) -> None:
    """Set the loader of ``NAME=path/to/model`` specs: ``(path, env) -> controller``.

    Raises:
        ValueError: If ``loader`` is not callable or another loader is already registered.
    """
    if not callable(loader):
        raise ValueError("model loader must be callable ((path, env) -> controller)")
    if _MODEL_LOADERS and _MODEL_LOADERS[0] is not loader:
        raise ValueError(f"a model loader is already registered ({_MODEL_LOADERS[0]!r})")
    _MODEL_LOADERS[:] = [loader]


def agent_names() -> dict[str, str]:
    """Registered names and their descriptions, built-ins first."""
    return {name: entry.description for name, entry in _AGENTS.items()}


@dataclass(frozen=True)
class AgentSpec:
    """An agent of a benchmark run: its label and the factory of its controller.

    Attributes:
        name: Label in the tables and the JSON.
        factory: ``env -> controller`` (``reset(n, info)``, ``act(obs, info)``).
    """

    name: str
    factory: AgentFactory

    def build(self, env: Any) -> Any:
        """The controller for ``env`` (a scenario vector env).

        Raises:
            AgentError: If the controller's module cannot be imported (a factory that imports
                lazily) or a model file does not load; the message names the agent.
        """
        try:
            return self.factory(env)
        except ImportError as exc:
            raise AgentError(f"agent {self.name!r} cannot be built: {exc}") from exc


def _model_factory(path: Path) -> AgentFactory:
    loader = _MODEL_LOADERS[0]

    def build(env: Any) -> Any:
        return loader(path, env)

    return build


def parse_agent(spec: str) -> AgentSpec:
    """Parse one spec: a registered name (``zero``, ``pid``) or ``NAME=path``.

    ``path``: a model file (``model.zip``, an exported ``OUT.onnx``) or a C export directory
    (``tvc-export --c DIR``); the registered model loader tells them apart.

    Raises:
        AgentError: For an unknown name, a bad label, a missing model file, or a model spec with
            no model loader registered.
    """
    text = spec.strip()
    if "=" in text:
        name, _, path = text.partition("=")
        name, model = name.strip(), Path(path.strip())
        if not _NAME.match(name):
            raise AgentError(
                f"agent label {name!r}: allowed a letter then letters, digits, _ . - (<= 64)"
            )
        if name in _AGENTS:
            raise AgentError(f"agent label {name!r} is a registered agent name; choose another")
        if not model.exists():
            raise AgentError(f"agent {name!r}: model file {str(model)!r} not found")
        if not _MODEL_LOADERS:
            raise AgentError(
                f"agent {name!r}: no model loader registered for {str(model)!r} "
                "(tvc_gym.agents.registry registers the SB3 one)"
            )
        return AgentSpec(name=name, factory=_model_factory(model))
    if text in _AGENTS:
        return AgentSpec(name=text, factory=_AGENTS[text].factory)
    known = ", ".join(_AGENTS)
    raise AgentError(f"unknown agent {text!r}: allowed {known} or NAME=path/to/model.zip")


def resolve_agents(specs: Sequence[str | AgentSpec]) -> list[AgentSpec]:
    """Parse every spec (strings through ``parse_agent``; labels must be distinct).

    Raises:
        AgentError: Listing the first bad spec, or duplicate labels, or none given.
    """
    parsed = [s if isinstance(s, AgentSpec) else parse_agent(s) for s in specs]
    names = [a.name for a in parsed]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise AgentError(f"duplicate agent labels: {', '.join(dupes)}")
    if not parsed:
        raise AgentError("no agents given")
    return parsed
