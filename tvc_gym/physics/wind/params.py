"""Packed per-vehicle wind parameters for the kernels, and their packing from a configuration.

One record of ``WIND_DTYPE`` per vehicle (SI units, radians, MIL-F-8785C-convention scale lengths)
plus a (G, GUST_COLUMNS) array of its discrete gusts. Kernels read fields by subscript
(``p["turb_model"]``). ``pack_wind`` reads a ``tvc_gym.config.wind.WindConfig`` by attribute (the
physics package does not import the configuration layer); ``turbulence_record`` packs plain values
(``generate_turbulence``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from tvc_gym.physics.wind.mil import (
    SHEAR_Z0_FT,
    SPECS,
    severity_from_intensity,
    spec_lengths,
    w20_from_intensity,
)
from tvc_gym.physics.wind.turbulence import MODELS

if TYPE_CHECKING:
    from tvc_gym.config.wind import WindConfig

F8 = np.float64
I8 = np.int64

WIND_DTYPE = np.dtype(
    [
        ("ground_altitude_m", F8),  # h_agl = -position_d - ground_altitude_m
        ("steady_ned_m_s", F8, (3,)),  # steady wind velocity, NED
        ("shear_w20_m_s", F8),  # log-profile shear: W20 (0 = no shear)
        ("shear_z0_ft", F8),  # roughness length
        ("shear_toward_ned", F8, (2,)),  # horizontal unit vector the shear wind blows toward
        ("num_gusts", I8),  # rows used in the vehicle's gust array
        ("turb_model", I8),  # turbulence.MODEL_*
        ("turb_spec", I8),  # index in wind_mil.SPECS (reporting only: the filters are the same)
        ("turb_w20_m_s", F8),  # wind at 20 ft setting the low-altitude intensity
        ("turb_severity", I8),  # POE curve 1..7 above 1000 ft
        ("turb_sigma_fixed", I8),  # 1: turb_sigma_m_s replaces the altitude rule
        ("turb_sigma_m_s", F8, (3,)),
        ("turb_length_fixed", I8),  # 1: turb_length_m replaces the altitude rule
        ("turb_length_m", F8, (3,)),  # MIL-F-8785C convention (1797 v, w lengths doubled)
        ("turb_wingspan_m", F8),  # b of the rotational gusts
        ("turb_rates", I8),  # 1: rotational gusts on
        ("turb_airspeed_min_m_s", F8),  # frozen-field clock clamp (also drives the gusts)
        ("turb_axis_ned", F8, (2,)),  # horizontal unit vector of u_g (toward which it points)
    ]
)

GUST_START = 0  # [s]
GUST_AMPLITUDE = 1  # three columns [m/s]
GUST_LENGTH = 4  # three columns [m]
GUST_FRAME = 7  # GUST_FRAME_*
GUST_COLUMNS = 8
GUST_FRAME_BODY = 0
GUST_FRAME_NED = 1

DEFAULT_WINGSPAN_M = 0.34
"""b of the rotational gusts for ``tvc_av``: canard tip to tip, 0.10 m body + 2 x 0.12 m semi-span
(paper Table 1). The vehicle has no wing; see docs/wind.md."""

DEFAULT_AIRSPEED_MIN_M_S = 3.0
"""Frozen-field clock clamp (FIDELITY 2.9.1, an assumption)."""

STREAM = "wind"
"""Name of the vehicles' random streams (``rng.seed_streams(seeds, STREAM)``)."""

NDIAG = 8
"""Diagnostics per vehicle: clock airspeed, h_agl, sigma_u, sigma_v, sigma_w, L_u, L_v, L_w."""


def toward_from_direction(direction_from_rad: float) -> tuple[float, float]:
    """Horizontal unit vector (north, east) a wind coming *from* ``direction_from_rad`` blows to."""
    return -math.cos(direction_from_rad), -math.sin(direction_from_rad)


def filter_lengths(spec: str, lengths: Sequence[float]) -> tuple[float, float, float]:
    """Lengths given in ``spec``'s convention -> the MIL-F-8785C convention of the filters."""
    if spec not in SPECS:
        raise ValueError(f"spec must be one of {SPECS}, got {spec!r}")
    lu, lv, lw = (float(v) for v in lengths)
    return (lu, 2.0 * lv, 2.0 * lw) if spec == "MIL-HDBK-1797" else (lu, lv, lw)


def _fill_turbulence(
    rec: Any,
    model: str,
    spec: str,
    intensity: str | float,
    severity_index: int | None,
    sigma_m_s: Sequence[float] | None,
    scale_length_m: Sequence[float] | None,
    wingspan_m: float,
    rates: bool,
    airspeed_min_m_s: float,
    axis_ned: tuple[float, float],
) -> None:
    if model not in MODELS:
        raise ValueError(f"model must be one of {sorted(MODELS)}, got {model!r}")
    if spec not in SPECS:
        raise ValueError(f"spec must be one of {SPECS}, got {spec!r}")
    if not (math.isfinite(wingspan_m) and wingspan_m > 0.0):
        raise ValueError(f"wingspan_m must be > 0, got {wingspan_m}")
    if not (math.isfinite(airspeed_min_m_s) and airspeed_min_m_s >= 0.0):
        raise ValueError(f"airspeed_min_m_s must be >= 0, got {airspeed_min_m_s}")
    rec["turb_model"] = MODELS[model]
    rec["turb_spec"] = SPECS.index(spec)
    rec["turb_w20_m_s"] = w20_from_intensity(intensity)
    rec["turb_severity"] = severity_from_intensity(intensity, severity_index)
    rec["turb_sigma_fixed"] = sigma_m_s is not None
    rec["turb_sigma_m_s"] = (0.0, 0.0, 0.0) if sigma_m_s is None else tuple(sigma_m_s)
    rec["turb_length_fixed"] = scale_length_m is not None
    rec["turb_length_m"] = (
        (0.0, 0.0, 0.0) if scale_length_m is None else filter_lengths(spec, scale_length_m)
    )
    rec["turb_wingspan_m"] = wingspan_m
    rec["turb_rates"] = bool(rates)
    rec["turb_airspeed_min_m_s"] = airspeed_min_m_s
    rec["turb_axis_ned"] = axis_ned


def turbulence_record(
    model: str,
    intensity: str | float,
    *,
    spec: str = "MIL-F-8785C",
    severity_index: int | None = None,
    sigma_m_s: Sequence[float] | None = None,
    scale_length_m: Sequence[float] | None = None,
    wingspan_m: float = DEFAULT_WINGSPAN_M,
    rates: bool = True,
    airspeed_min_m_s: float = DEFAULT_AIRSPEED_MIN_M_S,
) -> np.ndarray:
    """A (1,) ``WIND_DTYPE`` array with only turbulence (u_g along north), from plain values."""
    rec = np.zeros(1, dtype=WIND_DTYPE)
    _fill_turbulence(
        rec[0], model, spec, intensity, severity_index, sigma_m_s, scale_length_m,
        float(wingspan_m), rates, float(airspeed_min_m_s), (1.0, 0.0),
    )  # fmt: skip
    return rec


def _turbulence_axis(config: WindConfig) -> tuple[float, float]:
    """u_g direction: the turbulence's own, else the steady wind's, else the shear's, else south."""
    turbulence = config.turbulence
    if turbulence.direction_from_rad is not None:
        return toward_from_direction(turbulence.direction_from_rad)
    north, east, _ = config.steady.velocity_ned_m_s
    horizontal = math.hypot(north, east)
    if horizontal > 0.0:
        return north / horizontal, east / horizontal
    if config.shear is not None:
        return toward_from_direction(config.shear.direction_from_rad)
    return toward_from_direction(0.0)


def pack_wind(config: WindConfig | None) -> tuple[np.void, np.ndarray]:
    """One vehicle's record and its (G, GUST_COLUMNS) gust rows from a ``WindConfig`` (None: calm).

    Returns:
        (record, gusts): a ``WIND_DTYPE`` scalar record and a float64 array (G >= 0 rows).
    """
    rec = np.zeros(1, dtype=WIND_DTYPE)[0]
    if config is None:
        return rec, np.zeros((0, GUST_COLUMNS))
    rec["ground_altitude_m"] = config.ground_altitude_m
    rec["steady_ned_m_s"] = config.steady.velocity_ned_m_s
    if config.shear is not None:
        rec["shear_w20_m_s"] = config.shear.w20_m_s
        rec["shear_z0_ft"] = SHEAR_Z0_FT[config.shear.flight_phase]
        rec["shear_toward_ned"] = toward_from_direction(config.shear.direction_from_rad)
    turbulence = config.turbulence
    _fill_turbulence(
        rec, turbulence.model, turbulence.spec, turbulence.intensity, turbulence.severity_index,
        turbulence.sigma_m_s, turbulence.scale_length_m, turbulence.wingspan_m,
        turbulence.rates, turbulence.airspeed_min_m_s, _turbulence_axis(config),
    )  # fmt: skip
    gusts = np.zeros((len(config.gusts), GUST_COLUMNS))
    for row, gust in zip(gusts, config.gusts, strict=True):
        row[GUST_START] = gust.start_s
        row[GUST_AMPLITUDE : GUST_AMPLITUDE + 3] = gust.amplitude_m_s
        row[GUST_LENGTH : GUST_LENGTH + 3] = gust.length_m
        row[GUST_FRAME] = GUST_FRAME_NED if gust.frame == "ned" else GUST_FRAME_BODY
    rec["num_gusts"] = len(config.gusts)
    return rec, gusts


def describe_record(
    p: np.void, gusts: np.ndarray, seed: int, diag: np.ndarray | None
) -> dict[str, Any]:
    """A vehicle's wind parameters as a plain dict (for ``info`` and replay).

    Args:
        p: its ``WIND_DTYPE`` record.
        gusts: its (G, GUST_COLUMNS) used gust rows.
        seed: its seed.
        diag: its (NDIAG,) diagnostics after an ``advance`` (clock airspeed, h_agl, sigmas,
            8785C lengths), or None.

    Returns:
        ``{"seed", "ground_altitude_m", "steady_ned_m_s", "shear", "gusts", "turbulence",
        "current"}``; ``turbulence`` holds the model, spec, W20 [m/s], POE curve, explicit sigmas
        and lengths (None: altitude rule), wingspan, rates flag, clamp and u_g azimuth.
    """
    spec = SPECS[int(p["turb_spec"])]
    model = next(name for name, code in MODELS.items() if code == p["turb_model"])
    shear = None
    if p["shear_w20_m_s"] > 0.0:
        toward = p["shear_toward_ned"]
        shear = {
            "w20_m_s": float(p["shear_w20_m_s"]),
            "z0_ft": float(p["shear_z0_ft"]),
            "direction_from_deg": _from_deg(toward),
        }
    gust_list = [
        {
            "start_s": float(row[GUST_START]),
            "amplitude_m_s": row[GUST_AMPLITUDE : GUST_AMPLITUDE + 3].tolist(),
            "length_m": row[GUST_LENGTH : GUST_LENGTH + 3].tolist(),
            "frame": "body" if row[GUST_FRAME] == GUST_FRAME_BODY else "ned",
        }
        for row in gusts
    ]
    lengths = spec_lengths(spec, *p["turb_length_m"])
    turbulence = {
        "model": model,
        "spec": spec,
        "w20_m_s": float(p["turb_w20_m_s"]),
        "severity_index": int(p["turb_severity"]),
        "sigma_m_s": p["turb_sigma_m_s"].tolist() if p["turb_sigma_fixed"] else None,
        "scale_length_m": [float(v) for v in lengths] if p["turb_length_fixed"] else None,
        "wingspan_m": float(p["turb_wingspan_m"]),
        "rates": bool(p["turb_rates"]),
        "airspeed_min_m_s": float(p["turb_airspeed_min_m_s"]),
        "direction_from_deg": _from_deg(p["turb_axis_ned"]),
    }
    current = None
    if diag is not None:
        current = {
            "airspeed_m_s": float(diag[0]),
            "altitude_agl_m": float(diag[1]),
            "sigma_m_s": diag[2:5].tolist(),
            "scale_length_m": [float(v) for v in spec_lengths(spec, *diag[5:8])],
        }
    return {
        "seed": int(seed),
        "ground_altitude_m": float(p["ground_altitude_m"]),
        "steady_ned_m_s": p["steady_ned_m_s"].tolist(),
        "shear": shear,
        "gusts": gust_list,
        "turbulence": turbulence,
        "current": current,
    }


def _from_deg(toward: np.ndarray) -> float:
    """Meteorological direction [deg, 0..360) of a wind blowing toward the unit vector (n, e)."""
    return float(math.degrees(math.atan2(-toward[1], -toward[0])) % 360.0)
