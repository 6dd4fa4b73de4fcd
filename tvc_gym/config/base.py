"""The schema machinery: one frozen base, one provenance-carrying base, one parse.

Every configuration model of the project derives from ``FrozenModel`` (tested by walking the
package): frozen, unknown keys rejected, no inf/NaN, and honest when copied. pydantic's own
``model_copy(update=...)`` neither validates the updated values nor drops what a copy should not
keep: a ``functools.cached_property`` computed from the old values (the ``*_rad`` conversions of
``tvc_gym.config.units``) is copied with the instance's ``__dict__``, so
``cfg.model_copy(update={"mag_noise_deg": 5.0}).mag_noise_rad`` gave the old noise, and an
out-of-range or mistyped update was accepted. ``FrozenModel.model_copy`` with an update builds
the model anew through validation instead.

``ProvenanceModel`` is the base of the schemas whose numbers may be written
``{value: x, source: "..."}`` (vehicle, wind, sensors, estimator); its ``provenance`` keeps the
sources by dotted key. ``parse_model`` is the one way a parsed YAML mapping becomes a model: the
mapping check, the provenance split (for a ``ProvenanceModel``), validation, and every problem in
one ``ConfigError`` naming the origin (file) and the dotted key.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, PrivateAttr, ValidationError

from tvc_gym.config.reading import ConfigError, split_provenance, validation_problems

__all__ = ["FrozenModel", "ProvenanceModel", "ReadOnlyMapping", "parse_model"]


class ReadOnlyMapping(Mapping):
    """A read-only view of a private dict copy: ``types.MappingProxyType`` that pickles.

    Configs, vehicles and envs go through ``pickle`` and ``copy.deepcopy`` (``mappingproxy``
    refuses both).
    """

    __slots__ = ("_data",)

    def __init__(self, data: Mapping[Any, Any] | None = None) -> None:
        self._data = dict(data or {})

    def __getitem__(self, key: Any) -> Any:
        return self._data[key]

    def __iter__(self):
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:
        return f"ReadOnlyMapping({self._data!r})"

    def __reduce__(self):
        return type(self), (self._data,)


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
            private["_provenance"] = ReadOnlyMapping(kept)
        for name, value in private.items():
            setattr(result, name, copy.deepcopy(value) if deep else value)
        return result


class ProvenanceModel(FrozenModel):
    """A ``FrozenModel`` whose file may give any number as ``{value, source}``.

    ``parse_model`` fills ``provenance``; a model built directly has none.
    """

    _provenance: Mapping[str, str] = PrivateAttr(default_factory=ReadOnlyMapping)

    @property
    def provenance(self) -> Mapping[str, str]:
        """Read-only ``{dotted key: source}`` for every ``{value, source}`` value given."""
        return self._provenance


M = TypeVar("M", bound=FrozenModel)


def parse_model(
    model: type[M],
    data: Any,
    origin: str | Path | None = None,
    *,
    prefix: str = "",
    expected: str = "a mapping",
    none_is_empty: bool = False,
) -> M:
    """Validate a parsed YAML mapping into ``model``, reporting every problem at once.

    Args:
        model: The schema, a ``FrozenModel``. For a ``ProvenanceModel`` the ``{value, source}``
            wrappers are replaced by their values first and the sources kept in ``provenance``;
            any other model takes the mapping as it is.
        data: The parsed document (or the part of it at ``prefix``).
        origin: Where it came from (a file path, ``"flags"``), for the message.
        prefix: Dotted key of ``data`` inside a larger document (``"wind"``,
            ``"gains.hover.tvc_av"``): every problem line is relative to the document.
        expected: What a non-mapping should have been, for the message (``"a vehicle mapping"``).
        none_is_empty: Read ``None`` (an empty YAML file or section) as ``{}``, all defaults.

    Returns:
        The frozen model.

    Raises:
        ConfigError: One line per problem, ``<dotted.key>: <what>, allowed <range>, got <value>``,
            headed by ``origin``.
    """
    if data is None and none_is_empty:
        data = {}
    if not isinstance(data, Mapping):
        where = prefix or "(root)"
        raise ConfigError([f"{where}: not a mapping, allowed {expected}, got {data!r:.80}"], origin)
    problems: list[str] = []
    provenance: dict[str, str] = {}
    keeps_provenance = issubclass(model, ProvenanceModel)
    if keeps_provenance:
        data, provenance, problems = split_provenance(data, prefix)
    try:
        config = model.model_validate(data)
    except ValidationError as exc:
        problems += validation_problems(exc, model, prefix)
    if problems:
        raise ConfigError(problems, origin)
    if keeps_provenance:
        config._provenance = ReadOnlyMapping(provenance)
    return config
