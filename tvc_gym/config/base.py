"""The base of every configuration model: frozen, strict about keys, and honest when copied.

pydantic's ``model_copy(update=...)`` neither validates the updated values nor drops what a copy
should not keep: a ``functools.cached_property`` computed from the old values (the ``*_rad``
conversions of the sensor and estimator configs) is copied with the instance's ``__dict__``, so
``cfg.model_copy(update={"mag_noise_deg": 5.0}).mag_noise_rad`` gave the old noise, and an
out-of-range or mistyped update was accepted. ``FrozenModel.model_copy`` with an update builds
the model anew through validation instead.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from pydantic import BaseModel, ConfigDict

__all__ = ["FrozenModel"]


class FrozenModel(BaseModel):
    """Frozen, unknown keys rejected, no inf/NaN; ``model_copy(update=...)`` validates.

    A copy with an update keeps the fields that were set on the original (the rest keep their
    defaults, as ``model_fields_set`` says), applies the update and validates the result: model
    validators run, the derived properties are recomputed, a bad value raises
    ``pydantic.ValidationError`` naming it. Private attributes are carried over; a ``_provenance``
    mapping (``{dotted key: source}`` of a parsed file) loses the entries that name an updated
    field, whose source no longer applies.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    def model_copy(self, *, update: Mapping[str, Any] | None = None, deep: bool = False) -> Any:
        """A copy of the model, validated anew when ``update`` is given (class docstring)."""
        if not update:
            return super().model_copy(deep=deep)
        values = {name: getattr(self, name) for name in self.model_fields_set}
        values.update(update)
        if deep:
            values = copy.deepcopy(values)
        result = type(self).model_validate(values)
        private = dict(self.__pydantic_private__ or {})
        provenance = private.get("_provenance")
        if isinstance(provenance, Mapping):
            updated = set(update)
            kept = {k: v for k, v in provenance.items() if not updated & set(k.split("."))}
            private["_provenance"] = MappingProxyType(kept)
        for name, value in private.items():
            setattr(result, name, copy.deepcopy(value) if deep else value)
        return result
