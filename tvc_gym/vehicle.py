"""Vehicles: load a preset or file, read its aerodynamic tables, pack parameters for the kernels.

>>> vehicle = load_vehicle("tvc_av")          # or load_vehicle("path/to/my_vehicle.yaml")
>>> params = vehicle.batch(1024)              # (1024,) PARAMS_DTYPE records, a fresh copy

A vehicle file (schema: ``docs/vehicle.md``) names an aerodynamic table file, relative to itself:

.. code-block:: yaml

    vehicle: tvc_av
    method: "..."
    reference_area_m2: 0.007853981633974483
    reference_length_m: 0.1
    moment_reference_station_m: 0.6
    alpha_deg: [0, 1, ..., 90]
    mach: [0.0, 0.05, ...]
    coefficients:
      CA: {source: "...", values: [[...] * len(mach)] * len(alpha_deg)}
      ...                                    # every name of tvc_gym.physics.aero.COEFFICIENT_NAMES

The parameters are packed once, at load, into one read-only record; ``Vehicle.batch`` copies it.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tvc_gym.config.base import ReadOnlyMapping
from tvc_gym.config.reading import MISSING, format_problem, load_yaml, split_provenance
from tvc_gym.config.vehicle import ConfigError, VehicleConfig
from tvc_gym.data import AERO_TABLE_SUFFIX, vehicles_dir
from tvc_gym.physics.actuators import DEFAULT_CANARD_MIX
from tvc_gym.physics.aero import COEFFICIENT_NAMES, AeroTables, validate_tables
from tvc_gym.physics.params import (
    GIMBAL_LIMIT_BOX,
    GIMBAL_LIMIT_CONE,
    GIMBAL_ORDER_PITCH_YAW,
    GIMBAL_ORDER_YAW_PITCH,
    PARAMS_DTYPE,
)

__all__ = [
    "Vehicle",
    "list_presets",
    "load_aero_table_file",
    "load_vehicle",
    "pack_params",
]

_REFERENCE_KEYS = ("reference_area_m2", "reference_length_m", "moment_reference_station_m")
_REFERENCE_RANGES = {  # key: (low, high), low excluded
    "reference_area_m2": (0.0, 1.0),
    "reference_length_m": (0.0, 10.0),
    "moment_reference_station_m": (-10.0, 10.0),
}
_TABLE_KEYS = ("vehicle", "method", *_REFERENCE_KEYS, "alpha_deg", "mach", "coefficients")


@dataclass(frozen=True, eq=False)  # eq by identity: the fields hold arrays
class Vehicle:
    """One validated vehicle.

    Attributes:
        name: The configuration's ``name``.
        config: The validated configuration (degrees in ``*_deg``, radians in ``*_rad``).
        aero: Validated coefficient tables (read-only arrays), shared by a batch.
        provenance: ``{dotted key: source}``: the vehicle file's sources, plus the table file's
            under ``aerodynamics.table.*`` (``aerodynamics.table.coefficients.CA``, ...).
        params: (1,) ``PARAMS_DTYPE`` record, read-only; use ``batch`` for kernel input.
        aero_reference: The table file's reference quantities, ``vehicle`` and ``method``.
    """

    name: str
    config: VehicleConfig
    aero: AeroTables
    provenance: Mapping[str, str]
    params: np.ndarray
    aero_reference: Mapping[str, Any]

    def batch(self, num_vehicles: int) -> np.ndarray:
        """Return ``(num_vehicles,)`` writable copies of the parameter record.

        Raises:
            ValueError: If ``num_vehicles < 1``.
        """
        if not isinstance(num_vehicles, (int, np.integer)) or num_vehicles < 1:
            raise ValueError(f"num_vehicles must be an integer >= 1, got {num_vehicles!r}")
        return np.repeat(self.params, int(num_vehicles))


def list_presets() -> list[str]:
    """Names of the shipped vehicle presets (``tvc_gym/data/vehicles/*.yaml``, not tables)."""
    return sorted(
        path.stem
        for path in vehicles_dir().glob("*.yaml")
        if not path.stem.endswith(AERO_TABLE_SUFFIX)
    )


def _resolve(name_or_path: str | os.PathLike[str]) -> Path:
    text = os.fspath(name_or_path)
    if isinstance(name_or_path, os.PathLike) or text.endswith((".yaml", ".yml")) or os.sep in text:
        path = Path(text)
        if not path.is_file():
            raise FileNotFoundError(f"vehicle file not found: {path}")
        return path
    presets = list_presets()
    if text not in presets:
        raise ValueError(
            f"unknown vehicle preset {text!r}; presets: {', '.join(presets)} "
            "(or pass the path of a vehicle YAML file)"
        )
    return vehicles_dir() / f"{text}.yaml"


def load_vehicle(name_or_path: str | os.PathLike[str]) -> Vehicle:
    """Load a preset by name (``list_presets()``) or a vehicle YAML file by path.

    Args:
        name_or_path: ``"tvc_av"``, ``"tvc_av_estimated"``, or a path (a ``Path``, or text ending
            in ``.yaml``/``.yml`` or holding a path separator).

    Returns:
        The validated vehicle, with its aerodynamic tables and packed parameters.

    Raises:
        ValueError: For an unknown preset name (listing the presets).
        FileNotFoundError: If the vehicle file or its table file is missing.
        ConfigError: Listing every problem of the vehicle file, or of its table file.
    """
    path = _resolve(name_or_path)
    config = VehicleConfig.from_yaml(path)
    table_path = path.parent / config.aerodynamics.table_file
    aero, reference, sources = load_aero_table_file(table_path)
    station = reference["moment_reference_station_m"]
    if not 0.0 <= station <= config.geometry.body_length_m:
        raise ConfigError(
            [
                format_problem(
                    "moment_reference_station_m",
                    "outside the body",
                    f"[0, geometry.body_length_m = {config.geometry.body_length_m:g}]",
                    station,
                )
            ],
            table_path,
        )
    provenance = dict(config.provenance)
    provenance.update({f"aerodynamics.table.{key}": src for key, src in sources.items()})
    return Vehicle(
        name=config.name,
        config=config,
        aero=aero,
        provenance=ReadOnlyMapping(provenance),
        params=pack_params(config, reference),
        aero_reference=ReadOnlyMapping(reference),
    )


def load_aero_table_file(path: str | Path) -> tuple[AeroTables, dict[str, Any], dict[str, str]]:
    """Read an aerodynamic table file (format in the module docstring).

    Args:
        path: The table file.

    Returns:
        (tables, reference, sources): validated ``AeroTables`` (alpha in radians, coefficients
        ``(NUM_COEFFICIENTS, NA, NM)`` in ``COEFFICIENT_NAMES`` order, read-only); ``reference``
        with ``reference_area_m2``, ``reference_length_m``, ``moment_reference_station_m``,
        ``vehicle`` and ``method``; ``sources`` ``{"coefficients.CA": ..., "method": ...}`` plus
        any ``{value, source}`` wrapper of the file.

    Raises:
        FileNotFoundError: If the file is missing.
        ConfigError: Naming each bad key; a coefficient of the wrong shape names the coefficient
            and the expected ``(len(alpha_deg), len(mach))``.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"aerodynamic table file not found: {path}")
    data, sources, problems = split_provenance(load_yaml(path))
    if not isinstance(data, Mapping):
        raise ConfigError([format_problem("", "not a mapping", "a table mapping", data)], path)
    for key in data:
        if key not in _TABLE_KEYS:
            problems.append(
                format_problem(str(key), "unknown key", "keys " + ", ".join(_TABLE_KEYS), data[key])
            )
    for key in _TABLE_KEYS:
        if key not in data:
            problems.append(format_problem(key, "required key missing", "see the format", MISSING))
    reference: dict[str, Any] = {}
    for key in ("vehicle", "method"):
        value = data.get(key)
        if key in data and not isinstance(value, str):
            problems.append(format_problem(key, "not text", "text", value))
        reference[key] = value
    if isinstance(reference["method"], str):
        sources.setdefault("method", reference["method"])
    for key, (low, high) in _REFERENCE_RANGES.items():
        value = data.get(key)
        if key in data and not (_is_number(value) and low < value <= high):
            problems.append(format_problem(key, "out of range", f"({low:g}, {high:g}]", value))
        reference[key] = float(value) if _is_number(value) else None
    alpha_deg = _grid(data, "alpha_deg", problems)
    mach = _grid(data, "mach", problems)
    coefficients = _coefficients(data.get("coefficients"), alpha_deg, mach, sources, problems)
    if problems:
        raise ConfigError(problems, path)
    try:
        tables = validate_tables(AeroTables(np.radians(alpha_deg), mach, coefficients))
    except ValueError as exc:
        raise ConfigError([f"(tables): {exc}"], path) from exc
    for array in tables:
        array.flags.writeable = False
    return tables, reference, sources


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value)


def _grid(data: Mapping, key: str, problems: list[str]) -> np.ndarray:
    values = data.get(key)
    if not isinstance(values, list) or len(values) < 2 or not all(map(_is_number, values)):
        if key in data:
            problems.append(
                format_problem(key, "bad grid", ">= 2 finite numbers, increasing", values)
            )
        return np.zeros(0)
    return np.array(values, dtype=np.float64)


def _coefficients(
    table: Any,
    alpha_deg: np.ndarray,
    mach: np.ndarray,
    sources: dict[str, str],
    problems: list[str],
) -> np.ndarray:
    """Stack the coefficient tables as ``(NUM_COEFFICIENTS, NA, NM)``, recording problems."""
    shape = (alpha_deg.size, mach.size)
    out = np.zeros((len(COEFFICIENT_NAMES), *shape))
    if not isinstance(table, Mapping):
        if table is not None:
            problems.append(
                format_problem(
                    "coefficients", "not a mapping", "keys " + ", ".join(COEFFICIENT_NAMES), table
                )
            )
        return out
    for name in table:
        if name not in COEFFICIENT_NAMES:
            problems.append(
                format_problem(
                    f"coefficients.{name}",
                    "unknown coefficient",
                    "one of " + ", ".join(COEFFICIENT_NAMES),
                    table[name],
                )
            )
    for k, name in enumerate(COEFFICIENT_NAMES):
        key = f"coefficients.{name}"
        entry = table.get(name)
        if not isinstance(entry, Mapping) or set(entry) != {"source", "values"}:
            problems.append(
                format_problem(
                    key, "missing or malformed", "{source: <text>, values: <rows per alpha>}", entry
                )
            )
            continue
        if isinstance(entry["source"], str) and entry["source"].strip():
            sources[key] = entry["source"]
        else:
            problems.append(
                format_problem(f"{key}.source", "empty source", "text", entry["source"])
            )
        values = entry["values"]
        rows_ok = isinstance(values, list) and all(isinstance(row, list) for row in values)
        got_shape = (len(values), *{len(r) for r in values}) if rows_ok else type(values).__name__
        if not rows_ok or got_shape != shape:
            problems.append(
                format_problem(
                    f"{key}.values",
                    f"wrong shape for {name}",
                    f"{shape} = (len(alpha_deg), len(mach)), one row per alpha",
                    got_shape,
                )
            )
        elif not all(_is_number(v) for row in values for v in row):
            problems.append(
                format_problem(
                    f"{key}.values", f"non-numeric or non-finite {name}", "finite numbers", values
                )
            )
        else:
            out[k] = np.array(values, dtype=np.float64)
    return out


def pack_params(config: VehicleConfig, aero_reference: Mapping[str, Any]) -> np.ndarray:
    """Pack a configuration into one ``PARAMS_DTYPE`` record (SI units, radians).

    Args:
        config: The validated vehicle configuration.
        aero_reference: ``reference_area_m2``, ``reference_length_m`` and
            ``moment_reference_station_m`` of its aerodynamic tables.

    Returns:
        (1,) read-only ``PARAMS_DTYPE`` array. Servo arrays are in ``SERVO_*`` order (gimbal pitch,
        gimbal yaw, canards 0-3); ``thrust_scale`` and ``aero_scale`` are 1 (randomization
        scales them).

    Raises:
        RuntimeError: If a ``PARAMS_DTYPE`` field is left unfilled (a field added to the layout
            without a line here).
    """
    p = np.zeros(1, dtype=PARAMS_DTYPE)
    for name in PARAMS_DTYPE.names:  # sentinel: every field must be written below
        p[name] = -1 if p[name].dtype.kind == "i" else np.nan
    mass, tvc, prop = config.mass, config.tvc, config.propulsion
    inertia = mass.inertia_kg_m2.tensor
    p["mass_kg"] = mass.mass_kg
    p["inertia_kg_m2"] = inertia
    p["inertia_inv_kg_m2"] = np.linalg.inv(inertia)
    p["cg_station_m"] = mass.cg_station_m
    p["reference_area_m2"] = aero_reference["reference_area_m2"]
    p["reference_length_m"] = aero_reference["reference_length_m"]
    p["aero_reference_station_m"] = aero_reference["moment_reference_station_m"]

    p["pivot_station_m"] = tvc.pivot_station_m
    p["gimbal_order"] = {"pitch_yaw": GIMBAL_ORDER_PITCH_YAW, "yaw_pitch": GIMBAL_ORDER_YAW_PITCH}[
        tvc.order
    ]
    p["gimbal_limit_shape"] = {"box": GIMBAL_LIMIT_BOX, "cone": GIMBAL_LIMIT_CONE}[tvc.limit_shape]
    p["gimbal_limit_rad"] = tvc.limit_rad
    p["thrust_misalignment_rad"] = tvc.misalignment_rad
    p["thrust_offset_m"] = tvc.thrust_offset_m

    p["thrust_max_n"] = prop.thrust_max_n
    p["thrust_expo"] = prop.thrust_expo
    p["thrust_scale"] = 1.0
    p["aero_scale"] = 1.0
    p["rotor_speed_max_rad_s"] = prop.rotor_speed_max_rad_s
    p["spool_up_time_constant_s"] = prop.spool_up_time_constant_s
    p["spool_down_time_constant_s"] = prop.spool_down_time_constant_s
    p["rotor_inertia_kg_m2"] = prop.rotor_inertia_kg_m2
    p["rotor_direction"] = float(prop.rotor_direction)
    p["residual_torque_arm_m"] = prop.residual_torque_arm_m
    p["exit_area_m2"] = prop.exit_area_m2
    p["density_ref_kg_m3"] = prop.density_ref_kg_m3
    p["battery_enabled"] = int(prop.battery.enabled)
    p["battery_cells"] = float(prop.battery.cells)
    p["battery_capacity_c"] = prop.battery.capacity_c
    p["battery_resistance_ohm"] = prop.battery.resistance_ohm
    p["electrical_power_max_w"] = prop.battery.electrical_power_max_w

    servos = config.actuators.servos
    for field, attribute in (
        ("servo_order", "order"),
        ("servo_time_constant_s", "lag_time_constant_s"),
        ("servo_natural_frequency_rad_s", "loop_natural_frequency_rad_s"),
        ("servo_damping_ratio", "loop_damping_ratio"),
        ("servo_rate_limit_rad_s", "rate_limit_rad_s"),
        ("servo_min_rad", "min_rad"),
        ("servo_max_rad", "max_rad"),
        ("servo_deadband_rad", "deadband_rad"),
        ("servo_backlash_rad", "backlash_rad"),
        ("servo_delay_s", "delay_s"),
        ("servo_quantization_rad", "quantization_rad"),
        ("servo_bias_rad", "bias_rad"),
    ):
        p[field] = [getattr(servo, attribute) for servo in servos]
    mixer = DEFAULT_CANARD_MIX if config.canard_mixer is None else config.canard_mixer
    p["canard_mix"] = np.asarray(mixer, dtype=np.float64)

    unfilled = [
        name
        for name in PARAMS_DTYPE.names
        if (np.any(p[name] == -1) if p[name].dtype.kind == "i" else np.any(np.isnan(p[name])))
    ]
    if unfilled:
        raise RuntimeError(f"pack_params left PARAMS_DTYPE fields unfilled: {unfilled}")
    p.flags.writeable = False
    return p
