"""Checking an env configuration before anything runs: recipes and suites (issue 27).

``env_config_problems`` validates a registered env id and its configuration with override layers
merged on, naming each problem by the dotted key of the layer that set it. A module of its own:
it reads gymnasium's registry (``tvc_gym.envs.registration``), which names the env classes that
import ``tvc_gym.envs.config``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from tvc_gym.config.merge import deep_merge
from tvc_gym.config.reading import ConfigError
from tvc_gym.envs.config import load_env_config

__all__ = ["env_config_problems"]


def env_config_problems(
    env_id: str,
    config: str | Path | None,
    layers: Sequence[tuple[str, Mapping[str, Any]]],
    label: str = "env",
) -> list[str]:
    """Problem lines of a registered env's configuration with override layers merged on.

    For recipes and suites, checked before anything runs or is written: ``env_id`` must be
    registered; ``config`` (None: the id's preset) with the ``layers`` deep-merged in order must
    validate. A problem under a key an override layer sets is named by that layer's dotted key
    (``env.overrides.wind.turbulence.intensty``); others by ``label`` and the env key.

    Returns:
        One line per problem (``ConfigError.problems`` form); empty when valid.
    """
    import gymnasium as gym

    from tvc_gym.envs.registration import register_envs

    register_envs()
    if env_id not in gym.registry:
        known = ", ".join(sorted(k for k in gym.registry if k.startswith("TvcGym/")))
        return [f"{label}: env id {env_id!r} not registered, allowed {known}"]
    merged: dict[str, Any] = {}
    for _, layer in layers:
        merged = deep_merge(merged, layer)
    try:
        load_env_config(config or gym.registry[env_id].kwargs.get("config"), merged)
    except ConfigError as exc:
        where = f" ({exc.origin})" if exc.origin else ""
        return [_attribute(line, layers, f"{label}{where}") for line in exc.problems]
    except (ValueError, FileNotFoundError) as exc:  # an unknown preset name, a missing file
        return [f"{label}: {exc}"]
    return []


def _attribute(line: str, layers: Sequence[tuple[str, Mapping[str, Any]]], label: str) -> str:
    """``line`` under the dotted key of the last layer that sets its key, else under ``label``."""
    key = line.split(":", 1)[0]
    parts = key.replace("[", ".[").split(".")
    for name, layer in reversed(layers):
        if parts[0] in layer:
            return f"{name}.{line}"
    return f"{label}: {line}"
