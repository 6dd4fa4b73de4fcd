"""Turbulence records at a constant height and airspeed: ``generate_turbulence``.

The same kernels and random stream ("wind") as ``wind.WindField``; for verification against the
MIL spectra and other implementations, and for plots. Re-exported by ``tvc_gym.physics.wind.field``.
"""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

import numpy as np

from tvc_gym.physics.jit import jit
from tvc_gym.physics.rng import seed_streams
from tvc_gym.physics.wind.params import (
    DEFAULT_AIRSPEED_MIN_M_S,
    DEFAULT_WINGSPAN_M,
    NDIAG,
    STREAM,
    turbulence_record,
)
from tvc_gym.physics.wind.turbulence import (
    MODEL_DRYDEN_DISCRETE,
    MODELS,
    NS,
    NWORK,
    OUT,
    YEAGER_GUARD_RATIO,
    turbulence_step,
)

__all__ = ["Turbulence", "coarse_step_warning", "generate_turbulence"]


@jit
def _generate(params, filters, work, rng, h_agl_m, airspeed, dt, out, diag):
    guarded = 0
    first = np.int64(0)  # not a literal 0: the same compiled turbulence_step as wind_vehicle's
    for k in range(out.shape[0]):
        guarded += turbulence_step(
            params[0], filters[0], work[0], rng, first, h_agl_m, airspeed, dt, k == 0, diag
        )
        for j in range(6):
            out[k, j] = work[0, OUT + j]
    return guarded


class Turbulence(NamedTuple):
    """A turbulence record from ``generate_turbulence``."""

    time_s: np.ndarray  # (T,) sample times [s]
    velocity_m_s: np.ndarray  # (T, 3) u, v, w [m/s] in the turbulence frame (u along the mean
    # wind and the flight path, w down)
    rates_rad_s: np.ndarray  # (T, 3) p, q, r [rad/s], body axes of a vehicle flying along u


def coarse_step_warning(where: str, dt_s: float) -> None:
    """Warn that the discrete Dryden's coarse-step guard engaged (``where``: the caller)."""
    warnings.warn(
        f"{where}: discrete Dryden step dt = {dt_s:g} s exceeds {YEAGER_GUARD_RATIO:g} of a "
        "filter time constant (T/tau); those recursions use the exact coefficient exp(-T/tau) "
        "instead of Yeager's 1 - T/tau (use 'dryden' for exact statistics at any step)",
        RuntimeWarning,
        stacklevel=3,
    )


def generate_turbulence(
    model: str,
    altitude_m: float,
    airspeed_m_s: float,
    duration_s: float,
    dt_s: float,
    intensity: str | float,
    seed: int,
    spec: str = "MIL-F-8785C",
    *,
    wingspan_m: float = DEFAULT_WINGSPAN_M,
    rates: bool = True,
    airspeed_min_m_s: float = DEFAULT_AIRSPEED_MIN_M_S,
) -> Turbulence:
    """Sample turbulence at a constant height above ground and airspeed.

    The same kernels and random stream as ``WindField`` (seed ``seed``, stream "wind"), starting
    from the stationary distribution, sampled every ``dt_s``.

    Args:
        model: "dryden", "dryden_discrete" or "von_karman".
        altitude_m: height above ground [m] (scale lengths and intensities, FIDELITY 2.3).
        airspeed_m_s: true airspeed [m/s] (clamped below at ``airspeed_min_m_s``).
        duration_s: record length [s]; ``round(duration_s / dt_s)`` samples.
        dt_s: sample interval [s].
        intensity: "light", "moderate", "severe" or W20 [m/s].
        seed: non-negative integer.
        spec: "MIL-F-8785C" or "MIL-HDBK-1797" (same numbers, FIDELITY 2.1).
        wingspan_m: b of the rotational gusts [m].
        rates: generate p, q, r (else zeros).
        airspeed_min_m_s: frozen-field clamp [m/s].

    Returns:
        ``Turbulence(time_s (T,), velocity_m_s (T, 3), rates_rad_s (T, 3))``.
    """
    if model not in MODELS or model == "none":
        raise ValueError(
            f"model must be 'dryden', 'dryden_discrete' or 'von_karman', got {model!r}"
        )
    values = {"altitude_m": altitude_m, "airspeed_m_s": airspeed_m_s, "duration_s": duration_s}
    for name, value in values.items():
        if not (math.isfinite(value) and value >= 0.0):
            raise ValueError(f"{name} must be finite and >= 0, got {value}")
    if not (math.isfinite(dt_s) and dt_s > 0.0):
        raise ValueError(f"dt_s must be > 0, got {dt_s}")
    steps = int(round(duration_s / dt_s))
    if steps < 1:
        raise ValueError(
            f"duration_s / dt_s must give at least one sample, got {duration_s}/{dt_s}"
        )
    params = turbulence_record(
        model, intensity, spec=spec, wingspan_m=wingspan_m, rates=rates,
        airspeed_min_m_s=airspeed_min_m_s,
    )  # fmt: skip
    out = np.empty((steps, 6))
    clock = max(float(airspeed_m_s), float(airspeed_min_m_s))
    guarded = _generate(
        params, np.zeros((1, NS)), np.full((1, NWORK), np.nan), seed_streams([seed], STREAM),
        float(altitude_m), clock, float(dt_s), out, np.zeros(NDIAG),
    )  # fmt: skip
    if guarded and params[0]["turb_model"] == MODEL_DRYDEN_DISCRETE:
        coarse_step_warning("generate_turbulence", dt_s)
    return Turbulence(np.arange(steps) * float(dt_s), out[:, :3].copy(), out[:, 3:].copy())
