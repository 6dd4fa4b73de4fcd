"""Write identified parameters into a vehicle preset YAML that ``load_vehicle`` accepts.

A new preset is a copy of a base preset (a shipped name such as ``tvc_av``, or a file) with some
values replaced. Every replaced value is written as ``{value: ..., source: "identified (...): ...;
command: ..."}``, so ``Vehicle.provenance`` tells identified numbers from the base's estimates and
says how to reproduce them. The result is validated with ``tvc_gym.config.vehicle.parse_vehicle``
before anything is written.

What maps where:

- a servo fit -> ``actuators.<servo>``: ``order``, ``time_constant_s`` (first order) or
  ``natural_frequency_rad_s`` and ``damping_ratio`` (second order; the unused order's fields are
  removed so the schema derives them with the same mean delay), ``delay_s`` rounded to a multiple
  of the physics step (the simulator needs whole steps), optionally ``bias_deg``. The model servo
  has unit gain: the identified gain is recorded in the source only;
- a thrust fit -> ``propulsion``: ``thrust_max_n`` (scaled to the preset's ``density_ref_kg_m3``),
  ``thrust_expo``, ``spool_up_time_constant_s``, ``spool_down_time_constant_s`` (a throttle delay
  has no field and is recorded in the sources);
- a pendulum summary -> ``mass.inertia_kg_m2.<ixx|iyy|izz>``.

The aerodynamic table file is copied next to the new preset (``<name>_aero.yaml``) so the preset
is self-contained, or referenced by absolute path. Comments of the base file are not kept.
"""

from __future__ import annotations

import json
import math
import re
import shutil
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import yaml

from tvc_gym.config.reading import load_yaml
from tvc_gym.config.vehicle import parse_vehicle
from tvc_gym.data import AERO_TABLE_SUFFIX, vehicles_dir
from tvc_gym.sysid.fit import FirstOrderResult, SecondOrderResult
from tvc_gym.sysid.pendulum import InertiaSummary
from tvc_gym.sysid.thrust import ThrustResult
from tvc_gym.vehicle import list_presets

__all__ = [
    "SERVO_TARGETS",
    "Identified",
    "identified_source",
    "inertia_updates",
    "resolve_base",
    "servo_updates",
    "thrust_updates",
    "write_preset",
]

SERVO_TARGETS = (
    "gimbal",
    "gimbal_pitch",
    "gimbal_yaw",
    "canards",
    "canard_0",
    "canard_1",
    "canard_2",
    "canard_3",
)
"""Servo names ``servo_updates`` accepts: ``gimbal`` is both gimbal axes, ``canards`` all four."""

DEFAULT_DELAY_STEP_S = 0.002
"""Servo delays are rounded to a multiple of this [s] (the simulator's default physics step)."""


@dataclass(frozen=True)
class Identified:
    """A value to write with its provenance (``value: None`` removes the key instead)."""

    value: Any
    source: str


def identified_source(method: str, details: str, command: str | None = None) -> str:
    """``"identified (<method>): <details>; command: <command>"`` (the provenance text)."""
    text = f"identified ({method}): {details}"
    return f"{text}; command: {command}" if command else text


def resolve_base(base: str | Path) -> Path:
    """The YAML file of a preset name (``list_presets()``) or a path.

    Raises:
        FileNotFoundError: If a path does not exist.
        ValueError: For an unknown preset name.
    """
    text = str(base)
    if isinstance(base, Path) or text.endswith((".yaml", ".yml")) or "/" in text or "\\" in text:
        path = Path(text)
        if not path.is_file():
            raise FileNotFoundError(f"base vehicle file not found: {path}")
        return path
    if text not in list_presets():
        raise ValueError(f"unknown base preset {text!r}; presets: {', '.join(list_presets())}")
    return vehicles_dir() / f"{text}.yaml"


def _pct(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.2f} %"


def servo_updates(
    result: FirstOrderResult | SecondOrderResult,
    *,
    data_name: str,
    command: str | None = None,
    delay_step_s: float = DEFAULT_DELAY_STEP_S,
    bias_rad: float | None = None,
) -> dict[str, Identified | None]:
    """Servo fields (relative to one servo's mapping) for ``write_preset(servos=...)``.

    Args:
        result: A first- or second-order fit (the log in radians or degrees: only the
            dynamics, delay and, if given, ``bias_rad`` are written).
        data_name: What the log was (file name), for the source.
        command: The command line that produced the fit, for the source.
        delay_step_s: The delay is rounded to a multiple of this [s].
        bias_rad: Output bias to write as ``bias_deg`` [rad]; None writes none.

    Returns:
        ``{field: Identified or None (remove)}``.
    """
    if not delay_step_s > 0.0:
        raise ValueError(f"delay_step_s must be > 0, got {delay_step_s!r}")
    steps = round(result.delay_s / delay_step_s)
    delay = round(steps * delay_step_s, 12)
    first = isinstance(result, FirstOrderResult)
    method = "tvc_gym.sysid fit_first_order" if first else "tvc_gym.sysid fit_second_order"
    fits = f"fit {_pct(result.fit_percent)}, validation {_pct(result.validation_fit_percent)}"
    common = f"from {data_name}; gain K = {result.gain:.4g} (the model servo has unit gain); {fits}"

    def source(detail: str) -> str:
        return identified_source(method, f"{detail} {common}", command)

    rounding = f"{steps} x {1e3 * delay_step_s:g} ms (whole physics steps)"
    fields: dict[str, Identified | None] = {
        "order": Identified(1 if first else 2, source("model order")),
        "delay_s": Identified(
            delay, source(f"delay {1e3 * result.delay_s:.2f} ms rounded to {rounding}")
        ),
    }
    if first:
        fields["time_constant_s"] = Identified(
            float(result.time_constant_s), source("time constant")
        )
        fields["natural_frequency_rad_s"] = None
        fields["damping_ratio"] = None
    else:
        fields["natural_frequency_rad_s"] = Identified(
            float(result.natural_frequency_rad_s), source("natural frequency")
        )
        fields["damping_ratio"] = Identified(float(result.damping_ratio), source("damping ratio"))
        fields["time_constant_s"] = None
    if bias_rad is not None:
        fields["bias_deg"] = Identified(math.degrees(bias_rad), source("output offset"))
    return fields


def thrust_updates(
    result: ThrustResult,
    *,
    data_name: str,
    density_ref_kg_m3: float = 1.225,
    command: str | None = None,
) -> dict[str, Identified]:
    """``propulsion.*`` updates from a thrust fit, T_max scaled to ``density_ref_kg_m3``.

    Without a test density in ``result`` the test is taken to be at ``density_ref_kg_m3``.
    """
    if result.density_kg_m3 is None:
        t_max, note = result.thrust_max_n, "test density not given: taken as density_ref"
    else:
        t_max = result.thrust_max_at(density_ref_kg_m3)
        note = (
            f"{result.thrust_max_n:.4g} N at the test density {result.density_kg_m3:.4g} "
            f"kg/m^3 scaled to {density_ref_kg_m3:g} kg/m^3"
        )
    method = "tvc_gym.sysid fit_thrust_model"
    common = (
        f"from {data_name}; throttle delay {1e3 * result.delay_s:.1f} ms (not in the vehicle "
        f"model); fit {_pct(result.fit_percent)}, validation "
        f"{_pct(result.validation_fit_percent)}"
    )

    def item(value: float, detail: str) -> Identified:
        return Identified(float(value), identified_source(method, f"{detail} {common}", command))

    return {
        "propulsion.thrust_max_n": item(t_max, f"static map T_max ({note})"),
        "propulsion.thrust_expo": item(result.thrust_expo, "static map expo"),
        "propulsion.spool_up_time_constant_s": item(
            result.spool_up_time_constant_s, "spool-up lag"
        ),
        "propulsion.spool_down_time_constant_s": item(
            result.spool_down_time_constant_s, "spool-down lag"
        ),
    }


def inertia_updates(
    axis: Literal["ixx", "iyy", "izz"],
    summary: InertiaSummary,
    *,
    data_name: str,
    mass_kg: float | str,
    length_m: float | str,
    command: str | None = None,
) -> dict[str, Identified]:
    """``mass.inertia_kg_m2.<axis>`` from repeated pendulum tests (their mean).

    ``mass_kg`` and ``length_m`` are numbers, or text (e.g. "per test") for the source.
    """
    if axis not in ("ixx", "iyy", "izz"):
        raise ValueError(f"axis must be ixx, iyy or izz, got {axis!r}")
    spread = "" if summary.count < 2 else f" +- {summary.std_kg_m2:.4g} (sample std)"
    mass = f"{mass_kg:g} kg" if isinstance(mass_kg, (int, float)) else str(mass_kg)
    length = f"{length_m:g} m" if isinstance(length_m, (int, float)) else str(length_m)
    details = (
        f"pendulum eq. 23 from {data_name}: mean of {summary.count} test(s) "
        f"{summary.mean_kg_m2:.4g}{spread} kg m^2, m = {mass}, L = {length}"
    )
    source = identified_source("tvc_gym.sysid pendulum", details, command)
    return {f"mass.inertia_kg_m2.{axis}": Identified(float(summary.mean_kg_m2), source)}


_TOKEN = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def _tokens(key: str) -> list[str | int]:
    out: list[str | int] = []
    for name, index in _TOKEN.findall(key):
        out.append(int(index) if index else name)
    if not out:
        raise ValueError(f"empty key {key!r}")
    return out


def _set(data: dict, key: str, item: Identified | None) -> None:
    """Set (or, for None, remove) a dotted key such as ``actuators.canards[2].delay_s``."""
    *parents, last = _tokens(key)
    node: Any = data
    for token in parents:
        try:
            node = node[token]
        except (KeyError, IndexError, TypeError):
            raise ValueError(f"key {key!r}: {token!r} not found in the base preset") from None
        if isinstance(node, dict) and "value" in node:
            raise ValueError(f"key {key!r}: {token!r} is a value, not a section")
    if item is None:
        if isinstance(node, dict):
            node.pop(last, None)
        return
    node[last] = {"value": item.value, "source": item.source}


def _servo_prefixes(data: dict, target: str) -> list[str]:
    """Dotted prefixes of a servo target; a single canard mapping is split into four if needed."""
    if target not in SERVO_TARGETS:
        raise ValueError(f"unknown servo {target!r}; choose from {', '.join(SERVO_TARGETS)}")
    if target == "gimbal":
        return ["actuators.gimbal_pitch", "actuators.gimbal_yaw"]
    if target in ("gimbal_pitch", "gimbal_yaw"):
        return [f"actuators.{target}"]
    actuators = data.get("actuators", {})
    canards = actuators.get("canards")
    if target == "canards":
        return (
            [f"actuators.canards[{i}]" for i in range(4)]
            if isinstance(canards, list)
            else ["actuators.canards"]
        )
    if isinstance(canards, dict):
        actuators["canards"] = [json.loads(json.dumps(canards)) for _ in range(4)]
    return [f"actuators.canards[{int(target[-1])}]"]


class _Dumper(yaml.SafeDumper):
    """Flow style for ``{value, source}`` wrappers and lists of scalars, block style elsewhere."""


def _represent_dict(dumper: yaml.SafeDumper, data: dict) -> yaml.Node:
    flow = set(data) == {"value", "source"}
    return dumper.represent_mapping("tag:yaml.org,2002:map", data, flow_style=flow)


def _represent_list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    flow = all(not isinstance(x, (dict, list)) for x in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Dumper.add_representer(dict, _represent_dict)
_Dumper.add_representer(list, _represent_list)


def write_preset(
    base: str | Path,
    output_path: str | Path,
    *,
    updates: Mapping[str, Identified | None] | None = None,
    servos: Mapping[str, Mapping[str, Identified | None]] | None = None,
    name: str | None = None,
    command: str | None = None,
    aero_table: Literal["copy", "absolute"] = "copy",
) -> Path:
    """Write a preset: the base with identified values replaced, validated, with its table file.

    Args:
        base: Base preset name (``"tvc_av"``) or vehicle YAML path; it may be ``output_path``
            itself, to add identifications one tool at a time.
        output_path: The vehicle YAML to write (``.yaml``).
        updates: ``{dotted key: Identified or None (remove)}``, e.g. from ``thrust_updates``.
        servos: ``{servo target (SERVO_TARGETS): servo fields}``, e.g. from ``servo_updates``.
        name: The preset's ``name``; default the output file's stem.
        command: Recorded in the header comment.
        aero_table: ``"copy"`` the base's table file next to the output as ``<name>_aero.yaml``,
            or reference it by ``"absolute"`` path.

    Returns:
        The path written.

    Raises:
        ConfigError: If the result is not a valid vehicle (nothing is written).
        ValueError: For an unknown key, servo target or name, or a bad output suffix.
        FileNotFoundError: If the base or its table file is missing.
    """
    if aero_table not in ("copy", "absolute"):
        raise ValueError(f"aero_table must be 'copy' or 'absolute', got {aero_table!r}")
    base_path = resolve_base(base)
    output = Path(output_path)
    if output.suffix not in (".yaml", ".yml"):
        raise ValueError(f"output_path must end in .yaml or .yml, got {output}")
    name = output.stem if name is None else name
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name) or name.endswith(AERO_TABLE_SUFFIX):
        raise ValueError(f"preset name {name!r} must match [A-Za-z0-9_.-]+, not ending in _aero")
    # A JSON round trip gives plain, unshared containers (YAML anchors, e.g. the two gimbal
    # servos of tvc_av, would otherwise be one object and change together).
    data = json.loads(json.dumps(load_yaml(base_path)))
    changed: list[str] = []
    for target, fields in (servos or {}).items():
        for prefix in _servo_prefixes(data, target):
            for field, item in fields.items():
                _set(data, f"{prefix}.{field}", item)
        changed.append(f"actuators.{target}")
    for key, item in (updates or {}).items():
        _set(data, key, item)
        changed.append(key)
    table_file = data.get("aerodynamics", {}).get("table_file")
    if isinstance(table_file, dict):
        table_file = table_file.get("value")
    table_source = (base_path.parent / str(table_file)).resolve()
    if not table_source.is_file():
        raise FileNotFoundError(f"aerodynamic table file of the base not found: {table_source}")
    table_target = output.parent / f"{name}{AERO_TABLE_SUFFIX}.yaml"
    data["aerodynamics"]["table_file"] = (
        table_target.name if aero_table == "copy" else str(table_source)
    )
    data["name"] = name
    note = f"System identification (tvc_gym.sysid) replaced: {', '.join(changed) or 'nothing'}."
    data["description"] = f"{data.get('description', '')} {note}".strip()
    parse_vehicle(data, origin=output)  # raises ConfigError before anything is written
    output.parent.mkdir(parents=True, exist_ok=True)
    if aero_table == "copy" and not (
        table_target.exists() and table_target.resolve() == table_source
    ):
        shutil.copyfile(table_source, table_target)
    header = [
        f"Vehicle preset written by tvc_gym.sysid.preset from {base_path.name}.",
        "Values whose source starts with 'identified' come from system identification;",
        "the others are the base preset's.",
    ]
    if command:
        header.append(f"command: {command}")
    text = yaml.dump(data, Dumper=_Dumper, sort_keys=False, allow_unicode=True, width=1 << 20)
    output.write_text("".join(f"# {line}\n" for line in header) + text, encoding="utf-8")
    return output
