"""Analytic turbulence spectra (FIDELITY 2.1, 2.5, 2.6), for plots and documentation.

One-sided temporal PSDs per hertz, ``S(f) = 2 pi Phi(Omega = 2 pi f / V) / V`` with the spatial
spectra ``Phi(Omega)`` of MIL-F-8785C (``sigma^2 = integral_0^inf S df``). Lengths are in the
MIL-F-8785C convention (``wind_mil``), so both specifications use the same call.

- ``"dryden"``: the Dryden spectra; the rotational ones ``Phi_p`` (curve fit),
  ``Phi_q = Omega^2 / (1 + (4b Omega/pi)^2) Phi_w`` and ``Phi_r = Omega^2 / (1 + (3b Omega/pi)^2)
  Phi_v``;
- ``"von_karman"``: the von Karman spectra (length constant 1.339), the Dryden ``Phi_p`` and
  ``Phi_q, Phi_r`` on the von Karman ``Phi_w, Phi_v``. The forming filters approximate these
  (FIDELITY 2.6: within 5 % for ``L Omega < 16`` (u), ``< 21`` (v, w));
- ``"dryden_discrete"``: the exact spectra of Yeager's recursions at the step ``dt_s`` (not of
  the continuous model they approximate), as ``turbulence._yeager_step`` runs them.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

VK_LENGTH = 1.339  # von Karman length constant


def _rate_factors(omega: np.ndarray, span: float) -> tuple[np.ndarray, np.ndarray]:
    q = omega**2 / (1.0 + (4.0 * span * omega / math.pi) ** 2)
    r = omega**2 / (1.0 + (3.0 * span * omega / math.pi) ** 2)
    return q, r


def spatial_spectra(
    model: str,
    omega_rad_m: ArrayLike,
    sigma_m_s: tuple[float, float, float],
    length_m: tuple[float, float, float],
    wingspan_m: float,
) -> np.ndarray:
    """One-sided spatial spectra Phi(Omega): u, v, w [m^3/s^2], p, q, r [rad^2 m/s^2].

    Args:
        model: "dryden" or "von_karman".
        omega_rad_m: spatial frequencies [rad/m], shape (F,).
        sigma_m_s: (sigma_u, sigma_v, sigma_w).
        length_m: (L_u, L_v, L_w), MIL-F-8785C convention.
        wingspan_m: b.

    Returns:
        (F, 6) array, columns u, v, w, p, q, r.
    """
    om = np.asarray(omega_rad_m, dtype=np.float64)
    (su, sv, sw), (lu, lv, lw) = sigma_m_s, length_m
    out = np.empty((om.size, 6))
    if model == "dryden":
        out[:, 0] = su**2 * (2 * lu / math.pi) / (1 + (lu * om) ** 2)
        for col, s, length in ((1, sv, lv), (2, sw, lw)):
            x = (length * om) ** 2
            out[:, col] = s**2 * (length / math.pi) * (1 + 3 * x) / (1 + x) ** 2
    elif model == "von_karman":
        out[:, 0] = su**2 * (2 * lu / math.pi) / (1 + (VK_LENGTH * lu * om) ** 2) ** (5 / 6)
        for col, s, length in ((1, sv, lv), (2, sw, lw)):
            x = (VK_LENGTH * length * om) ** 2
            out[:, col] = s**2 * (length / math.pi) * (1 + 8 / 3 * x) / (1 + x) ** (11 / 6)
    else:
        raise ValueError(f"model must be 'dryden' or 'von_karman', got {model!r}")
    b = wingspan_m
    out[:, 3] = (
        sw**2 / lw * 0.8 * (math.pi * lw / (4 * b)) ** (1 / 3) / (1 + (4 * b * om / math.pi) ** 2)
    )
    fq, fr = _rate_factors(om, b)
    out[:, 4] = fq * out[:, 2]
    out[:, 5] = fr * out[:, 1]
    return out


def _ar1(f: np.ndarray, dt: float, a: float, gain: float) -> np.ndarray:
    """One-sided PSD per Hz of x_k = a x_(k-1) + gain eta_k, sampled at dt."""
    z = np.exp(-2j * math.pi * f * dt)
    return 2.0 * dt * gain**2 / np.abs(1.0 - a * z) ** 2


def yeager_spectra(
    frequency_hz: ArrayLike,
    airspeed_m_s: float,
    sigma_m_s: tuple[float, float, float],
    length_m: tuple[float, float, float],
    wingspan_m: float,
    dt_s: float,
) -> np.ndarray:
    """(F, 6) one-sided PSDs per Hz of the discrete Dryden recursions (FIDELITY 2.5 A).

    Uses the Euler coefficients (valid while every ``T/tau <= turbulence.YEAGER_GUARD_RATIO``).
    """
    f = np.asarray(frequency_hz, dtype=np.float64)
    (su, sv, sw), (lu, lv, lw) = sigma_m_s, length_m
    b, dist = wingspan_m, airspeed_m_s * dt_s
    lp = math.sqrt(lw * b) / 2.6
    sp = 1.9 * sw / math.sqrt(lw * b)
    out = np.empty((f.size, 6))
    for col, ratio, s in ((0, dist / lu, su), (1, 2 * dist / lv, sv), (2, 2 * dist / lw, sw),
                          (3, dist / lp, sp)):  # fmt: skip
        out[:, col] = _ar1(f, dt_s, 1.0 - ratio, s * math.sqrt(2.0 * ratio))
    z = np.exp(-2j * math.pi * f * dt_s)
    for col, source, k in ((4, 2, math.pi / (4 * b)), (5, 1, math.pi / (3 * b))):
        a = 1.0 - dist * k
        out[:, col] = k**2 * np.abs(1.0 - z) ** 2 / np.abs(1.0 - a * z) ** 2 * out[:, source]
    return out


def temporal_spectra(
    model: str,
    frequency_hz: ArrayLike,
    airspeed_m_s: float,
    sigma_m_s: tuple[float, float, float],
    length_m: tuple[float, float, float],
    wingspan_m: float,
    dt_s: float | None = None,
    *,
    aliased: bool = False,
    images: int = 50,
) -> np.ndarray:
    """(F, 6) one-sided temporal PSDs per Hz of u, v, w [(m/s)^2/Hz] and p, q, r [(rad/s)^2/Hz].

    Args:
        model: "dryden", "von_karman" or "dryden_discrete" (needs ``dt_s``).
        frequency_hz: (F,) frequencies [Hz].
        airspeed_m_s: V > 0.
        sigma_m_s: (sigma_u, sigma_v, sigma_w) [m/s].
        length_m: (L_u, L_v, L_w) [m], MIL-F-8785C convention.
        wingspan_m: b.
        dt_s: sample interval (the discrete model's step; for the continuous models the sampling
            of ``aliased``).
        aliased: continuous models: the spectrum of the process sampled every ``dt_s``, the
            continuous one folded about the Nyquist frequency.
        images: images folded in on each side.
    """
    f = np.asarray(frequency_hz, dtype=np.float64)
    if model == "dryden_discrete":
        if dt_s is None:
            raise ValueError("dryden_discrete needs dt_s")
        return yeager_spectra(f, airspeed_m_s, sigma_m_s, length_m, wingspan_m, dt_s)

    def continuous(freq: np.ndarray) -> np.ndarray:
        omega = 2.0 * math.pi * freq / airspeed_m_s
        return (
            2.0
            * math.pi
            / airspeed_m_s
            * spatial_spectra(model, omega, sigma_m_s, length_m, wingspan_m)
        )

    out = continuous(f)
    if aliased:
        if dt_s is None:
            raise ValueError("aliased spectra need dt_s")
        fs = 1.0 / dt_s
        for k in range(1, images + 1):
            out += continuous(k * fs - f) + continuous(k * fs + f)
    return out
