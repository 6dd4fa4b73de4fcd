"""Design points of the classical controllers: trims and linear models across the envelope.

Both baselines are designed from the simulator's own model (``tvc_gym.analysis``): for forward
flight, level trims on an airspeed grid at the operating altitude (every grid airspeed where the
trim converges, i.e. inside the printed envelope); for hover, the env's hover start trim. At each
point ``linearize`` gives the model with servo states (first-order lag) and the rotor spool,
attitude as the body-axis error ``a = 2 vec(q_trim^-1 q)`` (the coordinates the env's
``attitude_error_rad`` uses), inputs gimbal pitch, gimbal yaw, canard roll and throttle.

Scheduling variable: the true airspeed V of the design points (at the one design altitude, the
dynamic pressure ``qbar = rho V^2 / 2`` that sets the canards' authority is a function of it).
The controllers estimate V from what they observe (``tvc_gym.agents.airdata``, or the LQR's Kalman
filter); scheduled quantities are interpolated linearly in V between points and held beyond the
end points (``interpolate``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from tvc_gym.analysis.linear_model import LinearModel
from tvc_gym.analysis.linearize import linearize
from tvc_gym.analysis.trim import TrimResult, trim_level
from tvc_gym.envs.starts import cached_vehicle
from tvc_gym.physics.atmosphere import atmosphere_scalar

__all__ = [
    "CHANNELS",
    "DEFAULT_AIRSPEEDS_M_S",
    "DesignPoint",
    "blend",
    "design_points",
    "interpolate",
    "schedule_weights",
]

CHANNELS = ("gimbal_pitch", "gimbal_yaw", "canard_roll", "throttle")
"""Inputs of the design models, in the order of the TVC actions."""
INPUTS = ("gimbal_pitch_cmd_rad", "gimbal_yaw_cmd_rad", "canard_roll_cmd_rad", "throttle")
SERVO_STATES = ("gimbal_pitch_servo_rad", "gimbal_yaw_servo_rad", "canard_roll_servo_rad")
RATE_STATES = ("p_rad_s", "q_rad_s", "r_rad_s")
DEFAULT_AIRSPEEDS_M_S = tuple(float(v) for v in np.arange(12.0, 24.0, 1.0))
"""Candidate forward-flight design airspeeds; those without a level trim are skipped."""


@dataclass(frozen=True, eq=False)
class DesignPoint:
    """One trim with its linear model.

    Attributes:
        trim: The trim.
        model: Linear model (servo and spool states; inputs ``INPUTS``; canard pitch and yaw
            channels dropped, the canards roll only).
        dynamic_pressure_pa: ``rho V^2 / 2`` at the trim (0 in hover).
        trim_inputs: (4,) trim gimbal pitch, gimbal yaw [rad], canard roll [rad], throttle.
        effectiveness: (3, 3) steady angular acceleration [rad/s^2] of (p, q, r) per rad of
            (gimbal pitch, gimbal yaw, canard roll) deflection at rest: the servo-state columns of
            A plus the command columns of B (``A`` alone also holds the rotor's gimbal-rate
            reaction ``-k s'`` with ``s' = (c - s) / tau``, which B's ``k / tau`` cancels at rest).
        rate_coupling: (3, 3) angular acceleration per rad/s of servo rate (the gyroscopic
            reaction of the spinning rotor to gimbal motion: B's command columns times tau).
    """

    trim: TrimResult
    model: LinearModel
    dynamic_pressure_pa: float
    trim_inputs: np.ndarray
    effectiveness: np.ndarray
    rate_coupling: np.ndarray

    def _rotor_per_throttle(self) -> tuple[np.ndarray, int]:
        m = self.model
        r = m.state_names.index("rotor_speed_rad_s")
        t = m.input_names.index("throttle")
        return -m.B[r, t] / m.A[r, r], r

    def throttle_effectiveness(self) -> float:
        """Steady acceleration [m/s^2] along the trim velocity per unit throttle (hover: body x).

        The rotor settles at ``-B[w, thr] / A[w, w]`` per throttle, and ``A[u, w]``, ``A[w_z, w]``
        map rotor speed to body accelerations.
        """
        m = self.model
        rotor, r = self._rotor_per_throttle()
        du = m.A[m.state_names.index("u_m_s"), r] * rotor
        dw = m.A[m.state_names.index("w_m_s"), r] * rotor
        u, _, w = self.trim.state[3:6]
        speed = float(np.hypot(u, w))
        return float(du) if speed < 1e-3 else float((u * du + w * dw) / speed)

    def climb_effectiveness(self) -> float:
        """Steady climb acceleration [m/s^2] per unit throttle at a fixed attitude."""
        m = self.model
        names = m.state_names
        rotor, r = self._rotor_per_throttle()
        h, iu, iw = (names.index(s) for s in ("altitude_m", "u_m_s", "w_m_s"))
        return float(m.A[h, iu] * m.A[iu, r] * rotor + m.A[h, iw] * m.A[iw, r] * rotor)


def _point(vehicle, trim: TrimResult) -> DesignPoint:
    full = linearize(
        vehicle, trim, include_actuators=True, include_propulsion=True, attitude="quaternion"
    )
    keep = [s for s in full.state_names if not s.startswith(("canard_pitch", "canard_yaw"))]
    model = full.subset(keep, INPUTS, keep)
    rows = [model.state_names.index(s) for s in RATE_STATES]
    cols = [model.state_names.index(s) for s in SERVO_STATES]
    rho = atmosphere_scalar(trim.altitude_m, False)[2]
    # Servos of the channels: gimbal pitch 0, gimbal yaw 1, canard roll (canard 0) 2.
    tau = np.asarray(trim.params["servo_time_constant_s"]).reshape(-1)[[0, 1, 2]]
    command = model.B[np.ix_(rows, [0, 1, 2])]
    return DesignPoint(
        trim=trim,
        model=model,
        dynamic_pressure_pa=0.5 * rho * trim.airspeed_m_s**2,
        trim_inputs=model.u0.copy(),
        effectiveness=model.A[np.ix_(rows, cols)] + command,
        rate_coupling=command * tau[None, :],
    )


@lru_cache(maxsize=32)
def _forward(vehicle_name: str, altitude_m: float, airspeeds: tuple[float, ...]):
    vehicle = cached_vehicle(vehicle_name)
    points = []
    for v in airspeeds:
        trim = trim_level(vehicle, v, altitude_m)
        if trim.converged:
            points.append(_point(vehicle, trim))
    if not points:
        raise ValueError(
            f"no level trim of {vehicle_name!r} at {altitude_m} m for airspeeds {airspeeds}"
        )
    return tuple(points)


def design_points(
    vehicle_name: str,
    trims: tuple[TrimResult, ...],
    kind: str,
    airspeeds_m_s: tuple[float, ...] = DEFAULT_AIRSPEEDS_M_S,
) -> tuple[DesignPoint, ...]:
    """The schedule of a task, sorted by dynamic pressure (cached per vehicle and altitude).

    Args:
        vehicle_name: Vehicle preset or path.
        trims: The env's start trims (their altitude sets the design altitude; hover: its trim).
        kind: ``"attitude_tracking"`` or ``"hover"``.
        airspeeds_m_s: Candidate forward-flight airspeeds.
    """
    if kind == "hover":
        return (_point(cached_vehicle(vehicle_name), trims[0]),)
    altitude = float(np.mean([t.altitude_m for t in trims]))
    return _forward(vehicle_name, altitude, tuple(float(v) for v in airspeeds_m_s))


def schedule_weights(grid: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Left design-point index k and weight w of each vehicle: value = (1 - w) v_k + w v_k+1.

    Linear in the scheduling variable between points, held beyond the end points.
    """
    if len(grid) == 1:
        return np.zeros(x.shape[0], dtype=np.int64), np.zeros(x.shape[0])
    xc = np.clip(x, grid[0], grid[-1])
    k = np.clip(np.searchsorted(grid, xc) - 1, 0, len(grid) - 2)
    return k, (xc - grid[k]) / (grid[k + 1] - grid[k])


def blend(values: np.ndarray, k: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(N, ...) scheduled values from (P, ...) per-point values and ``schedule_weights``."""
    if values.shape[0] == 1:
        return np.broadcast_to(values[0], (k.shape[0], *values.shape[1:])).copy()
    w = w.reshape(-1, *([1] * (values.ndim - 1)))
    return (1.0 - w) * values[k] + w * values[k + 1]


def interpolate(grid: np.ndarray, values: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Scheduled values (``schedule_weights`` and ``blend`` in one call).

    Args:
        grid: (P,) increasing scheduling variable of the design points.
        values: (P, ...) one value (array) per point.
        x: (N,) scheduling variable of each vehicle.

    Returns:
        (N, ...) interpolated values.
    """
    k, w = schedule_weights(np.asarray(grid), x)
    return blend(np.asarray(values, dtype=np.float64), k, w)
