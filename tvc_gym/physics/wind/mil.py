"""MIL-F-8785C / MIL-HDBK-1797 wind parameters: turbulence scales, log wind shear, 1-cosine gust.

FIDELITY sections 2.3, 2.7 and 2.8. The formulas take the height above ground in **feet**
(``h_ft``), clipped to >= 10 ft for turbulence (as JSBSim ``FGWinds::Turbulence``):

- low altitude (h <= 1000 ft, MIL-F-8785C Figs. 10 and 11, p. 55-56)::

      L_w = h,  L_u = L_v = h / (0.177 + 0.000823 h)^1.2
      sigma_w = 0.1 W20,  sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4

- medium/high altitude (h >= 2000 ft, Sec. 3.7.2.1, p. 48): ``L_u = L_v = L_w = 1750 ft`` and
  ``sigma_u = sigma_v = sigma_w`` read from the probability-of-exceedance chart (Fig. 7, p. 49),
  interpolated linearly in altitude (``POE_TABLE_FT_S``, the table of JSBSim and MATLAB);
- 1000 ft < h < 2000 ft: JSBSim's linear blend, ``L = 1000 + 0.75 (h - 1000)`` ft and
  ``sigma = 0.1 W20 + (h - 1000)/1000 (sigma_POE(h) - 0.1 W20)``, continuous at both ends.

Lengths are returned in the MIL-F-8785C convention. The MIL-HDBK-1797 forms use ``L_v, L_w``
half as long and ``2 L`` in their v, w and p filters, so both specifications give the same filters
and the same numbers; only the reported lengths differ (``spec_lengths``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from tvc_gym.physics.jit import jit

FT_M = 0.3048  # [m/ft]
KNOT_M_S = 1852.0 / 3600.0  # [m/s per kt]

W20_M_S = {"light": 15.0 * KNOT_M_S, "moderate": 30.0 * KNOT_M_S, "severe": 45.0 * KNOT_M_S}
"""Mean wind at 20 ft for the named intensities: 15, 30, 45 kt (MIL-F-8785C; MATLAB doc)."""

SEVERITY_INDEX = {"light": 3, "moderate": 4, "severe": 6}
"""Row of ``POE_TABLE_FT_S`` (1-based, as JSBSim) for the named intensities: 1e-2, 1e-3, 1e-5."""

SEVERITY_INDEX_DEFAULT = 3
"""POE curve used above 1000 ft when the intensity is given as a W20 number (1e-2, MATLAB's
default "probability of exceedance of high-altitude intensity")."""

SPECS = ("MIL-F-8785C", "MIL-HDBK-1797")

POE_ALTITUDE_FT = np.array(
    [500.0, 1750.0, 3750.0, 7500.0, 15e3, 25e3, 35e3, 45e3, 55e3, 65e3, 75e3, 80e3]
)
POE_TABLE_FT_S = np.array(
    [
        [3.2, 2.2, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],  # 2e-1
        [4.2, 3.6, 3.3, 1.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],  # 1e-1
        [6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0],  # 1e-2 light
        [8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0],  # 1e-3 moderate
        [11.8, 13.0, 16.0, 15.1, 11.6, 9.7, 8.1, 8.2, 7.9, 4.9, 3.2, 2.1],  # 1e-4
        [15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1],  # 1e-5 severe
        [18.7, 21.5, 28.4, 30.2, 30.7, 31.0, 25.2, 23.1, 17.5, 10.7, 8.4, 7.2],  # 1e-6
    ]
)
"""sigma [ft/s] by POE curve (rows, 1e-1... 1e-6 after 2e-1) and altitude (``POE_ALTITUDE_FT``);
MIL-F-8785C Fig. 7 as tabulated in JSBSim ``FGWinds.cpp`` (FIDELITY 2.3)."""

SHEAR_Z0_FT = {"C": 0.15, "other": 2.0}
"""Surface roughness length z0 [ft] of the log shear: flight phase C (terminal) and the others."""

_H_MIN_FT = 10.0
_H_LOW_FT = 1000.0
_H_HIGH_FT = 2000.0
_L_HIGH_FT = 1750.0


@jit
def poe_sigma_ft_s(row, h_ft):
    """High-altitude sigma [ft/s] of POE curve ``row`` (1..7) at ``h_ft``, linear, ends held."""
    table = POE_TABLE_FT_S[row - 1]
    alts = POE_ALTITUDE_FT
    if h_ft <= alts[0]:
        return table[0]
    last = alts.shape[0] - 1
    if h_ft >= alts[last]:
        return table[last]
    k = 0
    while alts[k + 1] < h_ft:
        k += 1
    w = (h_ft - alts[k]) / (alts[k + 1] - alts[k])
    return table[k] + w * (table[k + 1] - table[k])


@jit
def turbulence_scales_ft(h_ft, w20_ft_s, row):
    """MIL-F-8785C scale lengths [ft] and intensities [ft/s] at height ``h_ft`` above ground.

    Returns:
        (sigma_u, sigma_v, sigma_w, L_u, L_v, L_w), lengths in the MIL-F-8785C convention.
    """
    h = max(h_ft, _H_MIN_FT)
    sigma_low = 0.1 * w20_ft_s
    if h <= _H_LOW_FT:
        base = 0.177 + 0.000823 * h
        length_u = h / base**1.2
        sigma_u = sigma_low / base**0.4
        return sigma_u, sigma_u, sigma_low, length_u, length_u, h
    sigma_high = poe_sigma_ft_s(row, h)
    if h < _H_HIGH_FT:
        blend = (h - _H_LOW_FT) / (_H_HIGH_FT - _H_LOW_FT)
        length = _H_LOW_FT + blend * (_L_HIGH_FT - _H_LOW_FT)
        sigma = sigma_low + blend * (sigma_high - sigma_low)
        return sigma, sigma, sigma, length, length, length
    return sigma_high, sigma_high, sigma_high, _L_HIGH_FT, _L_HIGH_FT, _L_HIGH_FT


@jit
def log_shear_speed(h_agl_m, w20_m_s, z0_ft):
    """MIL-F-8785C log wind-shear profile: mean wind speed [m/s] at ``h_agl_m``.

    ``u = W20 ln(h / z0) / ln(20 / z0)``, h in ft, valid for 3 ft < h < 1000 ft; h is clipped to
    that range (the wind below 3 ft is the 3 ft wind, above 1000 ft the 1000 ft wind).
    """
    h_ft = min(max(h_agl_m / FT_M, 3.0), 1000.0)
    return w20_m_s * math.log(h_ft / z0_ft) / math.log(20.0 / z0_ft)


@jit
def one_minus_cosine(x_m, amplitude, length_m):
    """MIL-F-8785C discrete gust at distance ``x_m`` into it: 0, (V_m/2)(1 - cos(pi x/d_m)), V_m."""
    if x_m <= 0.0:
        return 0.0
    if x_m >= length_m:
        return amplitude
    return 0.5 * amplitude * (1.0 - math.cos(math.pi * x_m / length_m))


# --- numpy API -------------------------------------------------------------------------------


class TurbulenceScales(NamedTuple):
    """Intensities [m/s] and scale lengths [m] (in the named specification's convention)."""

    sigma_u_m_s: np.ndarray
    sigma_v_m_s: np.ndarray
    sigma_w_m_s: np.ndarray
    length_u_m: np.ndarray
    length_v_m: np.ndarray
    length_w_m: np.ndarray


def w20_from_intensity(intensity: str | float) -> float:
    """W20 [m/s] from "light"/"moderate"/"severe" or a number (already W20 in m/s)."""
    if isinstance(intensity, str):
        if intensity not in W20_M_S:
            raise ValueError(
                f"intensity must be one of {sorted(W20_M_S)} or W20 [m/s], got {intensity!r}"
            )
        return W20_M_S[intensity]
    value = float(intensity)
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f"W20 must be finite and >= 0 m/s, got {intensity!r}")
    return value


def severity_from_intensity(intensity: str | float, severity_index: int | None = None) -> int:
    """POE curve (1..7) for the high-altitude intensity: explicit, from the name, or the default."""
    if severity_index is not None:
        if int(severity_index) != severity_index or not 1 <= severity_index <= 7:
            raise ValueError(f"severity_index must be an integer in [1, 7], got {severity_index!r}")
        return int(severity_index)
    if isinstance(intensity, str):
        return SEVERITY_INDEX[intensity]
    return SEVERITY_INDEX_DEFAULT


def spec_lengths(spec: str, length_u, length_v, length_w):
    """Convert MIL-F-8785C lengths to ``spec``'s convention (MIL-HDBK-1797: L_v, L_w halved)."""
    if spec not in SPECS:
        raise ValueError(f"spec must be one of {SPECS}, got {spec!r}")
    if spec == "MIL-HDBK-1797":
        return length_u, 0.5 * np.asarray(length_v), 0.5 * np.asarray(length_w)
    return length_u, length_v, length_w


def scale_lengths_and_intensities(
    altitude_agl_m: ArrayLike,
    intensity: str | float = "light",
    *,
    spec: str = "MIL-F-8785C",
    severity_index: int | None = None,
) -> TurbulenceScales:
    """Turbulence intensities and scale lengths at heights above ground (FIDELITY 2.3).

    Args:
        altitude_agl_m: height(s) above ground [m] (clipped to >= 10 ft).
        intensity: "light", "moderate", "severe" (W20 = 15, 30, 45 kt) or W20 [m/s].
        spec: "MIL-F-8785C" or "MIL-HDBK-1797" (the lengths' convention).
        severity_index: POE curve 1..7 above 1000 ft (default: from the name; 3 for a number).

    Returns:
        ``TurbulenceScales`` of arrays shaped like ``altitude_agl_m``, SI units.
    """
    h = np.asarray(altitude_agl_m, dtype=np.float64)
    if not np.all(np.isfinite(h)):
        raise ValueError(f"altitude_agl_m must be finite, got {altitude_agl_m}")
    w20_ft_s = w20_from_intensity(intensity) / FT_M
    row = severity_from_intensity(intensity, severity_index)
    flat = h.ravel()
    out = np.empty((flat.size, 6))
    for k, value in enumerate(flat):
        out[k] = turbulence_scales_ft(float(value) / FT_M, w20_ft_s, row)
    out *= FT_M
    lu, lv, lw = spec_lengths(spec, out[:, 3], out[:, 4], out[:, 5])
    cols = (out[:, 0], out[:, 1], out[:, 2], lu, lv, lw)
    return TurbulenceScales(*(np.asarray(c).reshape(h.shape) for c in cols))


def wind_shear_speed(
    altitude_agl_m: ArrayLike, w20_m_s: float, flight_phase: str = "other"
) -> np.ndarray:
    """MIL-F-8785C log-profile mean wind [m/s] at heights above ground (FIDELITY 2.8)."""
    if flight_phase not in SHEAR_Z0_FT:
        raise ValueError(f"flight_phase must be one of {sorted(SHEAR_Z0_FT)}, got {flight_phase!r}")
    h = np.asarray(altitude_agl_m, dtype=np.float64)
    z0 = SHEAR_Z0_FT[flight_phase]
    flat = [log_shear_speed(float(v), float(w20_m_s), z0) for v in h.ravel()]
    return np.array(flat).reshape(h.shape)


def one_minus_cosine_gust(x_m: ArrayLike, amplitude_m_s: float, length_m: float) -> np.ndarray:
    """MIL-F-8785C 1-cosine gust [m/s] at distances ``x_m`` into the gust (FIDELITY 2.7)."""
    if not length_m > 0.0:
        raise ValueError(f"length_m must be > 0, got {length_m}")
    x = np.asarray(x_m, dtype=np.float64)
    flat = [one_minus_cosine(float(v), float(amplitude_m_s), float(length_m)) for v in x.ravel()]
    return np.array(flat).reshape(x.shape)
