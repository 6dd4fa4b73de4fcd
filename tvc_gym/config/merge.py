"""The one deep merge of configuration mappings (env overrides, suite scenarios, recipes)."""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

__all__ = ["deep_merge"]


def deep_merge(base: Mapping[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    """A new mapping: ``update`` merged onto ``base``, key by key, at every depth.

    Where both hold a mapping under a key, the two merge recursively; anything else in ``update``
    (a number, a list, ``None``, a mapping over a non-mapping) replaces ``base``'s value. Every
    value of the result is a deep copy, so mutating the result, at any depth, never changes
    ``base`` or ``update`` (and a later change of either never shows in the result).

    Args:
        base: The defaults (parsed YAML, a preset).
        update: The overrides.

    Returns:
        A plain ``dict`` (nested merged mappings are ``dict`` too).
    """
    out = copy.deepcopy(dict(base))
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out
