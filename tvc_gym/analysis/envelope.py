"""Level-flight trim envelope: the airspeeds at which a steady level trim exists, and its table.

``trim_envelope`` trims at every airspeed of a grid (``trim.trim_level``), then bisects each change
between "trim" and "no trim" to locate the band edges to ``edge_tolerance_m_s``, and records which
constraint ends the band (the active constraints just outside it: typically the canard roll limit
at low speed, where the canards can no longer balance the EDF's residual torque, and the gimbal
limit at high speed, where thrust can no longer balance the aerodynamic pitching moment).
This module builds on ``trim`` (never the reverse: ``trim`` imports nothing of the envelope).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tvc_gym.analysis.trim import TrimResult, trim_level
from tvc_gym.physics.atmosphere import calibrated_airspeed, impact_pressure, standard_atmosphere

DEFAULT_AIRSPEEDS_M_S = np.arange(1.0, 40.5, 1.0)
"""Default airspeed grid [m/s] of ``trim_envelope``."""


@dataclass(frozen=True, eq=False)
class TrimEnvelope:
    """Level-flight trims over an airspeed grid at one altitude.

    Attributes:
        vehicle_name: the vehicle's name.
        altitude_m: geometric altitude [m].
        airspeeds_m_s: (k,) the grid [m/s].
        trims: the k ``TrimResult`` (converged or not).
        bands: ``(low, high)`` airspeed intervals [m/s] where level trim exists, edges located by
            bisection (an edge at a grid end is that grid value).
        limits: per band, ``(low-end, high-end)`` constraints that end it ("grid" at a grid end).
    """

    vehicle_name: str
    altitude_m: float
    airspeeds_m_s: np.ndarray
    trims: tuple[TrimResult, ...]
    bands: tuple[tuple[float, float], ...]
    limits: tuple[tuple[str, str], ...]

    @property
    def converged(self) -> np.ndarray:
        """(k,) bool: level trim exists at each grid airspeed."""
        return np.array([t.converged for t in self.trims])

    @property
    def airspeed_range_m_s(self) -> tuple[float, float] | None:
        """The widest band ``(low, high)`` [m/s], or None when no trim exists."""
        return max(self.bands, key=lambda b: b[1] - b[0]) if self.bands else None

    def table(self, *, only_converged: bool = True) -> str:
        """Markdown trim table: airspeed, CAS, alpha, pitch, throttle, thrust, gimbal, canards."""
        head = ["V [m/s]", "CAS [m/s]", "alpha [deg]", "theta [deg]", "throttle", "thrust [N]",
                "gimbal pitch [deg]", "gimbal yaw [deg]", "canard roll [deg]", "beta [deg]",
                "residual", "status"]  # fmt: skip
        atm = standard_atmosphere(self.altitude_m)
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for v, t in zip(self.airspeeds_m_s, self.trims, strict=True):
            if only_converged and not t.converged:
                continue
            mach = v / float(atm.speed_of_sound_m_s)
            cas = float(calibrated_airspeed(impact_pressure(atm.pressure_pa, mach)))
            roll = float(np.mean(t.canard_rad))
            status = "trim" if t.converged else ", ".join(t.active_constraints) or "residual"
            row = [f"{v:.1f}", f"{cas:.2f}", f"{math.degrees(t.alpha_rad):.3f}",
                   f"{math.degrees(t.euler_rad[1]):.3f}", f"{t.throttle:.4f}", f"{t.thrust_n:.3f}",
                   f"{math.degrees(t.gimbal_rad[0]):.3f}", f"{math.degrees(t.gimbal_rad[1]):.4f}",
                   f"{math.degrees(roll):.3f}", f"{math.degrees(t.beta_rad):.4f}",
                   f"{t.residual_norm:.1e}", status]  # fmt: skip
            lines.append("| " + " | ".join(row) + " |")
        return "\n".join(lines)

    def summary(self) -> str:
        """One line per band: range and the constraints that end it."""
        if not self.bands:
            return f"{self.vehicle_name} at {self.altitude_m:g} m: no level trim on the grid"
        return "\n".join(
            f"{self.vehicle_name} at {self.altitude_m:g} m: level trim from {lo:.2f} to "
            f"{hi:.2f} m/s (low end: {a}; high end: {b})"
            for (lo, hi), (a, b) in zip(self.bands, self.limits, strict=True)
        )


def _limit_name(trim: TrimResult) -> str:
    return ", ".join(trim.active_constraints) if trim.active_constraints else "residual"


def _edge(vehicle, altitude, params, v_ok, v_bad, tol):
    """Bisect between a trimmable and a non-trimmable airspeed; return (edge, limiting trim)."""
    bad = None
    while abs(v_bad - v_ok) > tol:
        mid = 0.5 * (v_ok + v_bad)
        t = trim_level(vehicle, mid, altitude, params=params)
        if t.converged:
            v_ok = mid
        else:
            v_bad, bad = mid, t
    return v_ok, bad


def trim_envelope(
    vehicle,
    altitude_m: float,
    airspeeds_m_s=None,
    *,
    params: np.ndarray | None = None,
    edge_tolerance_m_s: float = 0.01,
) -> TrimEnvelope:
    """Map the level-flight trim envelope: where ``trim_level`` converges, and the trim table.

    Args:
        vehicle: ``tvc_gym.vehicle.Vehicle``.
        altitude_m: Geometric altitude [m].
        airspeeds_m_s: Increasing airspeed grid [m/s], shape ``(K,)``; default 1, 2, ..., 40 m/s.
        params: Optional ``PARAMS_DTYPE`` record.
        edge_tolerance_m_s: Bisection tolerance of the band edges [m/s].

    Returns:
        ``TrimEnvelope`` (``bands``, ``limits``, ``trims``, ``table()``, ``summary()``).

    Raises:
        ValueError: If ``airspeeds_m_s`` is not a 1-D increasing array of positive airspeeds.
    """
    grid = DEFAULT_AIRSPEEDS_M_S if airspeeds_m_s is None else airspeeds_m_s
    grid = np.asarray(grid, dtype=np.float64)
    if grid.ndim != 1 or grid.size < 1 or np.any(grid <= 0.0) or np.any(np.diff(grid) <= 0.0):
        raise ValueError("airspeeds_m_s must be a 1-D increasing array of positive airspeeds")
    trims = tuple(trim_level(vehicle, float(v), altitude_m, params=params) for v in grid)
    ok = [t.converged for t in trims]
    bands, limits = [], []
    k = 0
    while k < grid.size:
        if not ok[k]:
            k += 1
            continue
        j = k
        while j + 1 < grid.size and ok[j + 1]:
            j += 1
        if k > 0:
            lo, bad = _edge(vehicle, altitude_m, params, grid[k], grid[k - 1], edge_tolerance_m_s)
            lo_limit = _limit_name(bad or trims[k - 1])
        else:
            lo, lo_limit = float(grid[0]), "grid"
        if j + 1 < grid.size:
            hi, bad = _edge(vehicle, altitude_m, params, grid[j], grid[j + 1], edge_tolerance_m_s)
            hi_limit = _limit_name(bad or trims[j + 1])
        else:
            hi, hi_limit = float(grid[-1]), "grid"
        bands.append((float(lo), float(hi)))
        limits.append((lo_limit, hi_limit))
        k = j + 1
    return TrimEnvelope(
        vehicle_name=vehicle.name,
        altitude_m=float(altitude_m),
        airspeeds_m_s=grid,
        trims=trims,
        bands=tuple(bands),
        limits=tuple(limits),
    )
