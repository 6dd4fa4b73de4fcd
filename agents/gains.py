"""Gain files of the classical controllers: ``configs/agents/{pid,lqr}.yaml`` (package data).

A gain file holds the tuned values per task and vehicle, and the command and seed that produced
them (``tvc_gym.agents.tuning`` writes it)::

    provenance: {command: "python -m tvc_gym.agents.tuning ...", seed: 0, ...}
    gains:
      attitude_tracking:
        tvc_av: {...}          # a controller's gain model (PIDGains, LQRWeights)
        default: {...}         # any other vehicle
      hover: {...}

A missing task or vehicle falls back to ``default``, then to the model's defaults (the untuned,
model-based design). Values are validated by the controller's gain model, a
``tvc_gym.config.base.FrozenModel`` (unknown keys rejected, ranges checked, ``ConfigError`` naming
the file and the dotted key). The shipped files are package data (``GAIN_DIR``); a gain file that
does not exist is an error naming its path, never an empty table.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import yaml

from tvc_gym.config.base import FrozenModel, parse_model
from tvc_gym.config.reading import ConfigError, load_yaml
from tvc_gym.config.shipped import shipped_config, shipped_config_dir

__all__ = ["GAIN_DIR", "gains_for", "load_gain_file", "shipped_gain_file", "write_gain_file"]

GAIN_DIR = shipped_config_dir("agents")
"""Where the shipped gain files live: ``configs/agents`` of the repository, installed as the
package data ``tvc_gym/configs/agents`` of the wheel (``tvc_gym.config.shipped``)."""

M = TypeVar("M", bound=FrozenModel)


def shipped_gain_file(name: str) -> Path:
    """The shipped gain file ``name`` (``"pid.yaml"``, ``"lqr.yaml"``) in ``GAIN_DIR``.

    Raises:
        FileNotFoundError: If the package does not ship it (a broken install), naming the path.
    """
    return shipped_config(f"agents/{name}")


def load_gain_file(path: str | Path) -> dict[str, Any]:
    """Parse a gain file (``{}`` for an empty one: every task and vehicle takes the defaults).

    Raises:
        FileNotFoundError: If ``path`` does not exist (naming it): a mistyped or missing gain file
            is never read as "no gains", which would fly the untuned defaults without a word.
        ConfigError: If it is not a gain file (``{provenance, gains}``).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"gain file not found: {path}")
    data = load_yaml(path)
    if data is None:
        return {}
    if not isinstance(data, dict) or not isinstance(data.get("gains", {}), dict):
        raise ConfigError(["(root): not a gain file, allowed {provenance, gains}"], path)
    unknown = sorted(set(data) - {"provenance", "gains"})
    if unknown:
        raise ConfigError([f"{unknown[0]}: unknown key, allowed provenance, gains"], path)
    return data


def gains_for(
    model: type[M], data: dict[str, Any], task: str, vehicle: str, origin: Path | None = None
) -> M:
    """The validated gains of ``task`` and ``vehicle`` from parsed gain-file ``data``.

    Raises:
        ConfigError: If the entry does not validate (dotted key ``gains.<task>.<vehicle>...``).
    """
    table = (data.get("gains") or {}).get(task) or {}
    key = vehicle if vehicle in table else "default"
    entry = table.get(key, {})
    return parse_model(
        model, entry, origin, prefix=f"gains.{task}.{key}", expected="a gain mapping"
    )


def write_gain_file(
    path: str | Path, header: str, provenance: dict[str, Any], gains: dict[str, Any]
) -> None:
    """Write a gain file: ``header`` lines as comments, then provenance and gains."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    body = yaml.safe_dump({"provenance": provenance, "gains": gains}, sort_keys=False, width=100)
    comments = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
    path.write_text(comments + body, encoding="utf-8")
