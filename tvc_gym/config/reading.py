"""YAML reading for tvc-gym configuration: YAML 1.2 scalars, provenance wrappers, error messages.

Three jobs, independent of any particular schema:

- ``load_yaml`` reads a file with the YAML 1.2 core schema. PyYAML implements YAML 1.1, whose
  resolver reads ``1e5`` as a *string* (1.1 floats need a dot), ``010`` as octal 8, ``yes``/``no``/
  ``on``/``off`` as booleans and ``2024-01-01`` as a date. The loader here reads ``1e5``,
  ``-2.5e-3`` and ``.5`` as floats, ``010`` as 10, only ``true``/``false`` as booleans, and rejects
  duplicate keys (PyYAML silently keeps the last one).
- ``split_provenance`` replaces every ``{value: x, source: "..."}`` wrapper by ``x`` and records
  the source under the dotted key path (``mass.cg_station_m``, ``actuators.canards[2].delay_s``).
- ``ConfigError`` collects every problem, one line each, ``<dotted.key>: <what is wrong>, allowed
  <range>, got <value>``; ``validation_problems`` turns a pydantic ``ValidationError`` into those
  lines, reading the allowed range from the model's own ``Field`` constraints, so the message and
  the check cannot disagree.

``file_sha256`` is the checksum recorded next to saved files (model folders, checkpoints) and
checked when they are read back.
"""

from __future__ import annotations

import hashlib
import re
import types
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import annotated_types
import yaml
from pydantic import BaseModel, Tag, ValidationError
from pydantic.fields import FieldInfo


class ConfigError(ValueError):
    """An invalid configuration file or mapping.

    Attributes:
        problems: One line per problem, ``<dotted.key>: <what is wrong>, allowed <range>, got
            <value>``.
        origin: The file (or other origin) the configuration came from, if known.
    """

    def __init__(self, problems: Iterable[str], origin: str | Path | None = None):
        self.problems = tuple(problems)
        self.origin = None if origin is None else str(origin)
        count = len(self.problems)
        head = f"{self.origin}: " if self.origin else ""
        lines = "\n".join(f"  {line}" for line in self.problems)
        plural = "" if count == 1 else "s"
        super().__init__(f"{head}invalid configuration ({count} problem{plural}):\n{lines}")


@dataclass(frozen=True)
class Problem:
    """One problem found by a cross-field check, relative to the model that found it."""

    key: str  # dotted key relative to the model ("min_deg", "[0]", "" for the model itself)
    what: str
    allowed: str
    got: Any


class FieldProblems(ValueError):
    """Raised by model validators to report problems under the keys they concern.

    Pydantic keeps the exception in the error context; ``validation_problems`` reads ``problems``
    and joins each key to the location of the model that raised.
    """

    def __init__(self, problems: Sequence[Problem]):
        self.problems = tuple(problems)
        super().__init__("; ".join(f"{p.key}: {p.what}" for p in self.problems))


def format_problem(key: str, what: str, allowed: str, got: Any) -> str:
    """Format one problem line: ``<key>: <what>, allowed <allowed>, got <got>``."""
    return f"{key or '(root)'}: {what}, allowed {allowed}, got {format_value(got)}"


def format_value(value: Any, limit: int = 80) -> str:
    """Short ``repr`` of a configuration value for error messages."""
    text = "nothing" if value is MISSING else repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


MISSING = object()
"""Marker for "no value given" in ``format_problem`` (printed as ``nothing``)."""

# --- YAML 1.2 loader -------------------------------------------------------------------------

_TAG_BOOL = "tag:yaml.org,2002:bool"
_TAG_INT = "tag:yaml.org,2002:int"
_TAG_FLOAT = "tag:yaml.org,2002:float"
_REPLACED_TAGS = {_TAG_BOOL, _TAG_INT, _TAG_FLOAT, "tag:yaml.org,2002:timestamp"}

_BOOL_RE = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_INT_RE = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT_RE = re.compile(
    r"""^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
    re.VERBOSE,
)


class _Yaml12Loader(yaml.SafeLoader):
    """SafeLoader with the YAML 1.2 core schema's scalars and duplicate-key detection."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        """Build a mapping, rejecting a key that appears twice."""
        self.flatten_mapping(node)
        seen: dict[Any, yaml.Node] = {}
        for key_node, _ in node.value:
            if isinstance(key_node, yaml.ScalarNode):
                key = self.construct_object(key_node)
                if key in seen:
                    line = key_node.start_mark.line + 1
                    first = seen[key].start_mark.line + 1
                    raise ConfigError(
                        [f"line {line}: duplicate key {key!r} (first at line {first})"],
                        origin=key_node.start_mark.name,
                    )
                seen[key] = key_node
        return super().construct_mapping(node, deep=deep)


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> int:
    """YAML 1.2 integers: decimal (a leading zero is not octal), ``0o`` octal, ``0x`` hex."""
    text = loader.construct_scalar(node)
    return int(text, 0) if text[:2] in ("0o", "0x") else int(text, 10)


_Yaml12Loader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag not in _REPLACED_TAGS]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Yaml12Loader.add_implicit_resolver(_TAG_BOOL, _BOOL_RE, list("tTfF"))
_Yaml12Loader.add_implicit_resolver(_TAG_INT, _INT_RE, list("-+0123456789"))  # before float
_Yaml12Loader.add_implicit_resolver(_TAG_FLOAT, _FLOAT_RE, list("-+0123456789."))
_Yaml12Loader.add_constructor(_TAG_INT, _construct_int)


def load_yaml(path: str | Path) -> Any:
    """Read a YAML file with YAML 1.2 scalars (``1e5`` is a float) and no duplicate keys.

    Args:
        path: The file to read.

    Returns:
        The parsed document: mappings, lists, str, int, float, bool and None.

    Raises:
        FileNotFoundError: If ``path`` does not exist.
        ConfigError: For a syntax error or a duplicate key (with the line).
    """
    path = Path(path)
    with path.open(encoding="utf-8") as stream:
        try:
            return yaml.load(stream, Loader=_Yaml12Loader)
        except yaml.YAMLError as exc:
            raise ConfigError([f"invalid YAML: {exc}"], origin=path) from exc


# --- provenance ------------------------------------------------------------------------------


def join_key(parent: str, child: str | int) -> str:
    """Dotted key path: ``join_key("a", "b") == "a.b"``, ``join_key("a", 2) == "a[2]"``."""
    if isinstance(child, int):
        return f"{parent}[{child}]"
    if not child:
        return parent
    if child.startswith("["):
        return parent + child
    return f"{parent}.{child}" if parent else child


def split_provenance(data: Any, prefix: str = "") -> tuple[Any, dict[str, str], list[str]]:
    """Replace ``{value, source}`` wrappers by their values and collect the sources.

    A mapping with a ``value`` key is a wrapper and must have exactly the keys ``value`` and
    ``source``, a non-empty string source and a value that is not a mapping.

    Args:
        data: Parsed YAML.
        prefix: Dotted key of ``data`` itself.

    Returns:
        (plain data, provenance ``{dotted key: source}``, problem lines).
    """
    provenance: dict[str, str] = {}
    problems: list[str] = []

    def walk(node: Any, key: str) -> Any:
        if isinstance(node, Mapping):
            if "value" in node:
                return unwrap(node, key)
            out = {}
            for name, child in node.items():
                if not isinstance(name, str):
                    problems.append(format_problem(key, "keys must be strings", "a name", name))
                    continue
                out[name] = walk(child, join_key(key, name))
            return out
        if isinstance(node, list):
            return [walk(child, join_key(key, i)) for i, child in enumerate(node)]
        return node

    def unwrap(node: Mapping, key: str) -> Any:
        if set(node) != {"value", "source"}:
            problems.append(
                format_problem(
                    key,
                    "a provenance wrapper needs exactly the keys value and source",
                    "{value: <number or list>, source: <text>}",
                    sorted(map(str, node)),
                )
            )
            return node.get("value")
        source, value = node["source"], node["value"]
        if not isinstance(source, str) or not source.strip():
            problems.append(
                format_problem(key + ".source", "empty source", "non-empty text", source)
            )
        else:
            provenance[key] = source
        if isinstance(value, Mapping):
            problems.append(
                format_problem(
                    key + ".value",
                    "a wrapped value cannot be a mapping",
                    "a number, text or list",
                    value,
                )
            )
            return value
        return walk(value, key)

    return walk(data, prefix), provenance, problems


# --- pydantic errors -> problem lines ------------------------------------------------------


_UNIONS = (Union, types.UnionType)


def _strip(annotation: Any) -> tuple[Any, list[Any]]:
    """Unwrap ``Annotated`` and ``Optional``, collecting constraint metadata."""
    metadata: list[Any] = []
    while True:
        origin = get_origin(annotation)
        if origin is Annotated:
            annotation, *extra = get_args(annotation)
            for item in extra:
                metadata.extend(item.metadata if isinstance(item, FieldInfo) else [item])
            continue
        if origin in _UNIONS:
            members = [m for m in get_args(annotation) if m is not type(None)]
            if len(members) == 1:
                annotation = members[0]
                continue
        return annotation, metadata


def _tag(annotation: Any) -> str | None:
    if get_origin(annotation) is Annotated:
        for item in get_args(annotation)[1:]:
            if isinstance(item, Tag):
                return item.tag
    return None


@dataclass
class _Location:
    path: str
    annotation: Any
    metadata: list[Any]
    field: FieldInfo | None


def _locate(model: type[BaseModel], loc: Sequence[str | int]) -> _Location:
    """Follow a pydantic error location through the model's annotations."""
    annotation: Any = model
    metadata: list[Any] = []
    field: FieldInfo | None = None
    path = ""
    for item in loc:
        annotation, more = _strip(annotation)
        metadata += more
        if get_origin(annotation) in _UNIONS:  # a tagged union: the tag is not part of the key
            tags = {_tag(member): member for member in get_args(annotation)}
            if item in tags:
                annotation = tags[item]
                continue
        path = join_key(path, item)
        field, metadata = None, []
        if isinstance(item, int):
            args = get_args(annotation)
            if get_origin(annotation) is tuple and args and args[-1] is not Ellipsis:
                annotation = args[item] if item < len(args) else None
            else:
                annotation = args[0] if args else None
        elif isinstance(annotation, type) and issubclass(annotation, BaseModel):
            field = annotation.model_fields.get(item)
            annotation = None if field is None else field.annotation
            metadata = [] if field is None else list(field.metadata)
        else:
            annotation = None
    annotation, more = _strip(annotation)
    return _Location(path, annotation, metadata + more, field)


def _bounds(metadata: Iterable[Any]) -> str | None:
    low = high = None
    for item in metadata:
        if isinstance(item, annotated_types.Gt):
            low = f"({item.gt:g}"
        elif isinstance(item, annotated_types.Ge):
            low = f"[{item.ge:g}"
        elif isinstance(item, annotated_types.Lt):
            high = f"{item.lt:g})"
        elif isinstance(item, annotated_types.Le):
            high = f"{item.le:g}]"
    if low is None and high is None:
        return None
    return f"{low or '(-inf'}, {high or 'inf)'}"


def _length_bounds(metadata: Iterable[Any]) -> str:
    """``"1-32"``, ``"up to 16"``, ``"at least 1"`` or ``"any length"`` from MinLen / MaxLen."""
    low = high = None
    for item in metadata:
        if isinstance(item, annotated_types.MinLen):
            low = item.min_length
        elif isinstance(item, annotated_types.MaxLen):
            high = item.max_length
    if low and high is not None:
        return f"{low}-{high}"
    if high is not None:
        return f"up to {high}"
    return f"at least {low}" if low else "any length"


def describe_allowed(
    annotation: Any, metadata: Sequence[Any] = (), field: FieldInfo | None = None
) -> str:
    """Plain-words description of the values an annotation (with constraints) accepts."""
    extra = field.json_schema_extra if field is not None else None
    if isinstance(extra, dict) and "allowed" in extra:
        return str(extra["allowed"])
    annotation, more = _strip(annotation)
    metadata = [*metadata, *more]
    bounds = _bounds(metadata)
    origin = get_origin(annotation)
    if origin is Literal:
        return "one of " + ", ".join(repr(v) for v in get_args(annotation))
    if annotation is bool:
        return "true or false"
    if annotation in (int, float):
        kind = "an integer" if annotation is int else "a number"
        return bounds or kind
    if annotation is str:
        return "text" if bounds is None else f"text {bounds}"
    if origin is tuple:
        args = get_args(annotation)
        if len(args) == 2 and args[1] is Ellipsis:  # tuple[X, ...]: the length from Field
            return f"a list of {_length_bounds(metadata)}, each {describe_allowed(args[0])}"
        return f"a list of {len(args)}, each {describe_allowed(args[0])}"
    if origin in _UNIONS:
        return " or ".join(describe_allowed(member) for member in get_args(annotation))
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return "a mapping with keys " + ", ".join(annotation.model_fields)
    return bounds or "a valid value"


_WHAT = {
    "missing": "required key missing",
    "extra_forbidden": "unknown key",
    "literal_error": "not an allowed value",
    "greater_than": "out of range",
    "greater_than_equal": "out of range",
    "less_than": "out of range",
    "less_than_equal": "out of range",
    "finite_number": "not a finite number",
    "float_type": "not a number",
    "int_type": "not an integer",
    "bool_type": "not a boolean",
    "string_type": "not text",
    "tuple_type": "not a list",
    "too_short": "wrong length",
    "too_long": "wrong length",
    "model_type": "not a mapping",
    "model_attributes_type": "not a mapping",
    "string_pattern_mismatch": "not an allowed name",
    "string_too_short": "empty text",
}


def _length_within(value: Any, metadata: Iterable[Any]) -> bool:
    """Whether a list's own length (its bad elements counted) meets MinLen / MaxLen."""
    if not isinstance(value, (list, tuple)):
        return False
    for item in metadata:
        if isinstance(item, annotated_types.MinLen) and len(value) < item.min_length:
            return False
        if isinstance(item, annotated_types.MaxLen) and len(value) > item.max_length:
            return False
    return True


def validation_problems(
    exc: ValidationError, model: type[BaseModel], prefix: str = ""
) -> list[str]:
    """Turn a pydantic ``ValidationError`` for ``model`` into ``ConfigError`` problem lines."""
    lines: list[str] = []
    for error in exc.errors(include_url=False):
        loc = tuple(error["loc"])
        cause = error.get("ctx", {}).get("error")
        where = _locate(model, loc)
        path = join_key(prefix, where.path) if prefix else where.path
        if isinstance(cause, FieldProblems):
            lines += [
                format_problem(join_key(path, p.key), p.what, p.allowed, p.got)
                for p in cause.problems
            ]
            continue
        got = MISSING if error["type"] == "missing" else error.get("input")
        if error["type"] == "extra_forbidden":
            parent = _locate(model, loc[:-1])
            keys = describe_allowed(parent.annotation).removeprefix("a mapping with ")
            lines.append(format_problem(path, "unknown key", keys, got))
            continue
        if error["type"] in ("too_short", "too_long") and _length_within(got, where.metadata):
            continue  # pydantic counts only the valid elements: the bad ones are reported
        what = _WHAT.get(error["type"], error["msg"][:1].lower() + error["msg"][1:])
        if error["type"] in ("too_short", "too_long") and isinstance(got, (list, tuple)):
            what = f"wrong length ({len(got)})"
        if error["type"] == "missing" and loc and isinstance(loc[-1], int):
            what = "missing list element"
        allowed = describe_allowed(where.annotation, where.metadata, where.field)
        lines.append(format_problem(path, what, allowed, got))
    return lines


def file_sha256(path: str | Path) -> str:
    """Hex SHA-256 of a file's bytes (recorded in ``model.json`` and checkpoints)."""
    digest = hashlib.sha256()
    with Path(path).open("rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
