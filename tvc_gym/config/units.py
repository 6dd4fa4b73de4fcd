"""Degrees at the configuration boundary, radians everywhere else: the one conversion.

Schemas validate angles in degrees, in fields named ``*_deg`` (so messages quote what the file
says), and expose the radian value as a property named ``*_rad`` built by ``radians_of``,
computed once per instance (``FrozenModel.model_copy`` recomputes it after an update).
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import Any

__all__ = ["deg_to_rad", "radians_of"]


def deg_to_rad(value: Any, divisor: float = 1.0) -> Any:
    """Degrees to radians: a number, or a tuple of numbers element by element.

    Args:
        value: Angle(s) [deg] (or a degree rate, [deg/s], [deg/h], ...).
        divisor: Divides the result (``3600.0`` turns deg/h into rad/s).

    Returns:
        ``math.radians(value) / divisor``, a float or a tuple of floats.
    """
    if isinstance(value, tuple):
        return tuple(math.radians(v) / divisor for v in value)
    return math.radians(value) / divisor


def radians_of(field: str, doc: str, *, divisor: float = 1.0, none: Any = None) -> cached_property:
    """A property holding the radian value of the degree field ``field``, computed once.

    Args:
        field: Name of the ``*_deg`` field (a number, a tuple of numbers, or ``None``).
        doc: The property's docstring, with its unit (``"Cone half-angle [rad]."``).
        divisor: Divides the result (``3600.0``: a ``*_deg_h`` field as rad/s).
        none: The value when the field is ``None`` (``math.inf`` for "no limit").

    Returns:
        A ``functools.cached_property`` to assign in the class body.
    """

    def convert(self: Any) -> Any:
        value = getattr(self, field)
        return none if value is None else deg_to_rad(value, divisor)

    convert.__doc__ = doc
    return cached_property(convert)
