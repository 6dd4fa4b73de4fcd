"""Gain files of the classical controllers: ``configs/agents/{pid,lqr}.yaml``.

A gain file holds the tuned values per task and vehicle, and the command and seed that produced
them (``tvc_gym.agents.tuning`` writes it)::

    provenance: {command: "python -m tvc_gym.agents.tuning ...", seed: 0, ...}
    gains:
      attitude_tracking:
        tvc_av: {...}          # a controller's gain model (PIDGains, LQRWeights)
        default: {...}         # any other vehicle
      hover: {...}

A missing task or vehicle falls back to ``default``, then to the model's defaults (the untuned,
model-based design). Values are validated by the controller's frozen pydantic model (unknown keys
rejected, ranges checked, ``ConfigError`` naming the dotted key).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

from tvc_gym.config.reading import ConfigError, load_yaml, validation_problems

__all__ = ["CONFIG_DIR", "Frozen", "gains_for", "load_gain_file", "write_gain_file"]

CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs" / "agents"
"""Where the gain files live."""

M = TypeVar("M", bound=BaseModel)


class Frozen(BaseModel):
    """Base of the gain models: frozen, unknown keys rejected, no NaN or inf."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


def load_gain_file(path: str | Path) -> dict[str, Any]:
    """Parse a gain file (``{}`` if it does not exist: the controllers then use their defaults)."""
    path = Path(path)
    if not path.exists():
        return {}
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
    try:
        return model.model_validate(entry)
    except ValidationError as exc:
        raise ConfigError(validation_problems(exc, model, f"gains.{task}.{key}"), origin) from None


def write_gain_file(
    path: str | Path, header: str, provenance: dict[str, Any], gains: dict[str, Any]
) -> None:
    """Write a gain file: ``header`` lines as comments, then provenance and gains."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    body = yaml.safe_dump({"provenance": provenance, "gains": gains}, sort_keys=False, width=100)
    comments = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
    path.write_text(comments + body, encoding="utf-8")
