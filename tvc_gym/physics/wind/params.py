"""Packed per-vehicle wind parameters for the kernels, built from plain values.

One vehicle's wind is a ``PackedWind``: a ``WIND_DTYPE`` record (SI units, radians,
MIL-F-8785C-convention scale lengths) and a (G, GUST_COLUMNS) array of its discrete gusts. Kernels
read fields by subscript (``p["turb_model"]``). This package never imports the configuration
layer: ``pack_wind`` in ``config/packing.py`` builds a ``PackedWind`` from a ``WindConfig`` with
``fill_turbulence`` and the ``GUST_*`` columns; ``still_air()`` is the default (the packing of the
default configuration, tested); ``turbulence_record`` packs turbulence alone
(``generate_turbulence``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from tvc_gym.physics.wind.mil import (
    SPECS,
    severity_from_intensity,
    spec_lengths,
    w20_from_intensity,
)
from tvc_gym.physics.wind.turbulence import MODELS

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


class PackedWind(NamedTuple):
    """One vehicle's wind as the kernels read it.

    Attributes:
        record: a ``WIND_DTYPE`` scalar record (``record["num_gusts"]`` = G).
        gusts: (G, GUST_COLUMNS) float64 gust rows (``GUST_*`` columns: start [s], amplitudes
            [m/s] and lengths [m] per axis, frame ``GUST_FRAME_BODY`` / ``GUST_FRAME_NED``).
    """

    record: np.void
    gusts: np.ndarray


def fill_turbulence(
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
    """Write the turbulence fields of a ``WIND_DTYPE`` record from plain values.

    Args:
        rec: the record (written in place).
        model: a key of ``turbulence.MODELS`` (``"none"``, ``"dryden"``, ...).
        spec: ``"MIL-F-8785C"`` or ``"MIL-HDBK-1797"``.
        intensity: ``"light"``, ``"moderate"``, ``"severe"`` or W20 [m/s].
        severity_index: POE curve 1..7 above 1000 ft (None: from the intensity).
        sigma_m_s: explicit (sigma_u, sigma_v, sigma_w) [m/s], or None (altitude rule).
        scale_length_m: explicit (L_u, L_v, L_w) [m] in ``spec``'s convention, or None.
        wingspan_m: b of the rotational gusts [m], > 0.
        rates: rotational gusts on.
        airspeed_min_m_s: frozen-field clock clamp [m/s], >= 0.
        axis_ned: horizontal unit vector (north, east) of u_g.

    Raises:
        ValueError: an unknown model or spec, a wingspan <= 0 or a negative clamp.
    """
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
    fill_turbulence(
        rec[0], model, spec, intensity, severity_index, sigma_m_s, scale_length_m,
        float(wingspan_m), rates, float(airspeed_min_m_s), (1.0, 0.0),
    )  # fmt: skip
    return rec


def still_air() -> PackedWind:
    """The default wind: no steady wind, shear, gusts or turbulence (fresh arrays).

    The turbulence fields hold the documented defaults (model ``"none"``, MIL-F-8785C, light,
    ``DEFAULT_WINGSPAN_M``, ``DEFAULT_AIRSPEED_MIN_M_S``, u_g toward the south as for a wind
    from the north), so the record equals the config layer's packing of its default
    ``WindConfig()`` (tested).
    """
    rec = np.zeros(1, dtype=WIND_DTYPE)[0]
    fill_turbulence(
        rec, "none", SPECS[0], "light", None, None, None, DEFAULT_WINGSPAN_M, True,
        DEFAULT_AIRSPEED_MIN_M_S, toward_from_direction(0.0),
    )  # fmt: skip
    return PackedWind(rec, np.zeros((0, GUST_COLUMNS)))


def check_packed(wind: Any, name: str = "wind") -> PackedWind:
    """``wind`` if it is a ``PackedWind`` the kernels can read, else a ``ValueError`` naming it."""
    if not isinstance(wind, PackedWind):
        raise ValueError(
            f"{name} must be a PackedWind (still_air(), or the config layer's pack_wind), "
            f"got {type(wind).__name__}"
        )
    record, gusts = wind
    if not (isinstance(record, np.void) and record.dtype == WIND_DTYPE):
        raise ValueError(f"{name}.record must be a WIND_DTYPE record, got {record!r:.80}")
    num = int(record["num_gusts"])
    if not (
        isinstance(gusts, np.ndarray)
        and gusts.dtype == np.float64
        and gusts.shape == (num, GUST_COLUMNS)
    ):
        raise ValueError(
            f"{name}.gusts must be a ({num}, {GUST_COLUMNS}) float64 array (num_gusts rows), "
            f"got {getattr(gusts, 'shape', type(gusts).__name__)}"
        )
    return wind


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
