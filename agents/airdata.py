"""Airspeed from what the flight computer observes: axial pitot, attitude and altitude rate.

The pitot points along body +x and senses only the axial air velocity ``u`` (``tvc_gym.physics.
sensors_models.pitot_sample``). At the trim angles of attack (40-70 deg) ``u = V cos(alpha)``
changes by a third when alpha changes by ten degrees at the same speed, so neither holding nor
scheduling on the raw reading holds the speed. With the air-relative velocity in the body's
vertical plane (no sideslip) and no vertical wind, the velocity has a horizontal part ``V_h``
along the horizontal projection of the body axis and a vertical part ``h'`` (from the barometric
altitude), and the probe reads their component along the body axis ``x = C_bn e_x``::

    u = |x_h| V_h - x_d h'   =>   V_h = (u + x_d h') / |x_h|,   V = sqrt(V_h^2 + h'^2)

(``x_d = -sin(theta)``, ``|x_h| = cos(theta)`` for zero roll). ``h'`` is the derivative of
``altitude_error_m`` through a second-order filter, ``s / (T s + 1)^2`` (``rate_filter_s``; two
first-order lags h1, h2 and ``h' = (h1 - h2) / T``): a first-order "dirty derivative" does not
roll off, and the 0.1 m white noise of the barometer at 100 Hz would give ``0.1 / sqrt(T dt)`` =
1.4 m/s of climb-rate noise at T = 0.5 s, against about 0.03 m/s here at T = 0.3 s. The speed
passes a first-order filter (``speed_filter_s``): it schedules gains and trims, which must not
follow the sample noise either. The calibrated reading is
converted to true airspeed with the density at the design altitude. Near the vertical
(``|x_h| < 0.2``) the estimate falls back to the reading.

For the ``true`` source the observation already is the true airspeed and is returned as is.
"""

from __future__ import annotations

import numpy as np

from tvc_gym.agents.base import ControlContext
from tvc_gym.physics.atmosphere import atmosphere_scalar

__all__ = ["AirDataFilter"]

RHO0_KG_M3 = 1.225
"""ISA sea-level density (calibrated airspeed is referred to it)."""


class AirDataFilter:
    """Total true airspeed and climb rate of N vehicles (module docstring).

    Args:
        context: The env's ``ControlContext``.
        rate_filter_s: Time constant T of the climb-rate filter [s].
        speed_filter_s: Time constant of the speed filter [s].
    """

    def __init__(
        self, context: ControlContext, rate_filter_s: float = 0.3, speed_filter_s: float = 0.2
    ) -> None:
        self.context = context
        self.rate_filter_s = float(rate_filter_s)
        self.speed_filter_s = float(speed_filter_s)
        rho = np.array([atmosphere_scalar(h, False)[2] for h in context.altitude_m])
        self._tas_per_cas = np.sqrt(RHO0_KG_M3 / rho)
        self.altitude = np.zeros(0)
        self.climb_rate_m_s = np.zeros(0)

    def allocate(self, n: int) -> None:
        """Per-row filter state for N vehicles."""
        self.altitude = np.full((n, 2), np.nan)  # the two lags of the climb-rate filter
        self.climb_rate_m_s = np.zeros(n)
        self.speed_m_s = np.full(n, np.nan)

    def reset_rows(self, rows: np.ndarray) -> None:
        """Forget the altitude history of ``rows`` (set again at their next update)."""
        self.climb_rate_m_s[rows] = 0.0
        self.altitude[rows] = np.nan
        self.speed_m_s[rows] = np.nan

    def update(self, obs: np.ndarray, point: np.ndarray) -> np.ndarray:
        """(N,) estimated true airspeed [m/s]; advances the climb-rate filter one step."""
        ctx = self.context
        reading = ctx.airspeed(obs, point)
        if ctx.has("altitude_error_m"):
            h = ctx.field(obs, "altitude_error_m")[:, 0]
            new = np.isnan(self.altitude[:, 0])
            self.altitude[new] = h[new, None]
            tf, dt = self.rate_filter_s, ctx.control_dt_s
            k = dt / (tf + dt)
            self.altitude[:, 0] += k * (h - self.altitude[:, 0])
            self.altitude[:, 1] += k * (self.altitude[:, 0] - self.altitude[:, 1])
            self.climb_rate_m_s = (self.altitude[:, 0] - self.altitude[:, 1]) / tf
        if ctx.source == "true":
            return self._filter(reading)
        axial = reading * self._tas_per_cas[point]
        q = ctx.field(obs, "q_body_to_ned")
        q0, q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
        x_n = 1.0 - 2.0 * (q2 * q2 + q3 * q3)
        x_e = 2.0 * (q1 * q2 + q0 * q3)
        x_d = 2.0 * (q1 * q3 - q0 * q2)
        x_h = np.hypot(x_n, x_e)
        hdot = self.climb_rate_m_s
        v_h = (axial + x_d * hdot) / np.maximum(x_h, 0.2)
        speed = np.hypot(v_h, hdot)
        return self._filter(np.where(x_h > 0.2, speed, axial))

    def _filter(self, speed: np.ndarray) -> np.ndarray:
        new = np.isnan(self.speed_m_s)
        self.speed_m_s[new] = speed[new]
        k = self.context.control_dt_s / (self.speed_filter_s + self.context.control_dt_s)
        self.speed_m_s += k * (speed - self.speed_m_s)
        return self.speed_m_s.copy()
