"""Trim: steady straight flight (level or climbing) and hover of the simulator's own model.

Method (FIDELITY 6.1). The residual is the six body accelerations ``(u, v, w, p, q, r)'`` of
``model.full_derivative``, evaluated with the held inputs the simulator uses in a steady state
(``plant.Plant``): every servo at rest at its commanded position, its achieved angle that position
plus the servo bias (a servo at rest inside its deadband does not move, so quantization of the
command and backlash do not shift it, see ``TrimResult.notes``); the gimbal angles through the
cone limit; the rotor at the steady speed of the throttle (``propulsion.rotor_speed_target``, as
``Simulator.reset`` sets it); still air; zero body rates (straight flight). The unknowns

- forward flight: ``alpha, beta, throttle, gimbal pitch, gimbal yaw, canard roll`` commands, with
  roll angle 0, heading 0 and pitch ``theta = alpha + asin(sin(gamma) / cos(beta))`` (the flight
  path angle gamma is given: ``sin(gamma) = cos(beta) sin(theta - alpha)`` for zero roll);
- hover: the two tilts of the body axis from the vertical, throttle and the two gimbal commands
  (canards have no authority at zero airspeed);

are solved by bounded least squares (``scipy.optimize.least_squares``, trust-region reflective,
tolerances 1e-15) from several starts (angle of attack 5..85 deg), with the servo ranges and
throttle [0, 1] as bounds. A solution is a trim only if ``|residual| < RESIDUAL_TOLERANCE`` and no
bound (nor the gimbal cone) is active: a bound-limited minimum is not an equilibrium. Canard pitch
and yaw commands are held at zero (the paper's canards roll; TVC pitches and yaws), which keeps the
problem square.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from tvc_gym.analysis.plant import Plant
from tvc_gym.analysis.trim_states import (
    ACCELERATION_NAMES,
    FORWARD_UNKNOWNS,
    HOVER_UNKNOWNS,
    accelerations,
    bounds,
    forward_state,
    hover_state,
    hover_throttle,
)
from tvc_gym.physics import state as sx
from tvc_gym.physics.actuators import quantize
from tvc_gym.physics.frames import euler_zyx_from_quaternion_scalar
from tvc_gym.physics.params import GIMBAL_LIMIT_CONE
from tvc_gym.physics.tvc import gimbal_deflection, limit_gimbal

RESIDUAL_TOLERANCE = 1e-8
"""Largest accepted 2-norm of the six body accelerations [m/s^2, rad/s^2] at a trim."""

_BOUND_TOLERANCE = 1e-9  # relative to the bound interval: closer counts as active
_ALPHA_STARTS_DEG = (5.0, 15.0, 30.0, 50.0, 70.0, 85.0)


@dataclass(frozen=True, eq=False)
class TrimResult:
    """One trim point. Angles [rad], SI units; arrays are read-only copies.

    Attributes:
        kind: ``"level"``, ``"climb"`` or ``"hover"``.
        state: (NX,) full simulator state (``state`` layout): rigid body, rotor at steady speed,
            servos at rest (positions = commands, outputs = positions + bias).
        commands: (NU,) the six servo commands [rad] and the throttle to hold it.
        converged: residual below ``RESIDUAL_TOLERANCE`` and no active constraint.
        residual_norm: 2-norm of ``residual``.
        residual: (6,) body accelerations at the trim, ``ACCELERATION_NAMES`` order.
        active_constraints: names of unknowns at a bound (``"throttle:max"``, ...), or
            ``"gimbal_cone"``; for hover also ``"roll_moment"`` when the roll moment cannot be
            balanced.
        alpha_rad: angle of attack ``atan2(w, u)``.
        beta_rad: sideslip ``asin(v / V)``.
        airspeed_m_s: true airspeed (still air: ground speed).
        altitude_m: geometric altitude (``-position_d``).
        flight_path_angle_rad: gamma, positive climbing.
        throttle: throttle command [0, 1].
        thrust_n: thrust at the trim.
        gimbal_rad: (2,) achieved gimbal pitch, yaw (after bias and cone limit).
        canard_rad: (4,) achieved canard angles (after bias).
        euler_rad: (3,) roll, pitch, yaw (ZYX).
        unknowns: names of the solved unknowns, ``solution`` their values.
        solution: (k,) solved unknowns (rad or throttle).
        params: (1,) ``PARAMS_DTYPE`` record the trim was computed for (``Simulator(params=)``).
        notes: remarks (e.g. a servo that cannot hold its command exactly).
        message: one-line summary of the outcome.
    """

    kind: str
    state: np.ndarray
    commands: np.ndarray
    converged: bool
    residual_norm: float
    residual: np.ndarray
    active_constraints: tuple[str, ...]
    alpha_rad: float
    beta_rad: float
    airspeed_m_s: float
    altitude_m: float
    flight_path_angle_rad: float
    throttle: float
    thrust_n: float
    gimbal_rad: np.ndarray
    canard_rad: np.ndarray
    euler_rad: np.ndarray
    unknowns: tuple[str, ...]
    solution: np.ndarray
    params: np.ndarray
    notes: tuple[str, ...] = field(default=())
    message: str = ""

    def reset_kwargs(self) -> dict:
        """Keyword arguments of ``Simulator.reset`` that start a simulator exactly at this trim."""
        return {
            "position_ned": self.state[sx.POSITION_NED].copy(),
            "velocity_body": self.state[sx.VELOCITY_BODY].copy(),
            "q_body_to_ned": self.state[sx.Q_BODY_TO_NED].copy(),
            "omega_body": self.state[sx.OMEGA_BODY].copy(),
            "throttle": float(self.commands[sx.CMD_THROTTLE]),
            "servo_rad": self.state[sx.SERVO_POSITION].copy(),
        }


# ------------------------------------------------------------------------------------------------
# Solver.


def _active(z, lower, upper, names) -> list[str]:
    out = []
    for v, lo, hi, name in zip(z, lower, upper, names, strict=True):
        tol = _BOUND_TOLERANCE * max(1.0, hi - lo if math.isfinite(hi - lo) else 1.0)
        if v <= lo + tol:
            out.append(f"{name}:min")
        elif v >= hi - tol:
            out.append(f"{name}:max")
    return out


def _solve(fun, starts, lower, upper):
    """Least squares from every start; return the solutions sorted by residual norm."""
    sols = []
    for z0 in starts:
        z0 = np.clip(z0, lower, upper)
        try:
            r = least_squares(
                fun, z0, bounds=(lower, upper), method="trf", jac="3-point",
                xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=400,
            )  # fmt: skip
        except ValueError:  # a start in an infeasible region (non-finite residual)
            continue
        if np.all(np.isfinite(r.fun)):
            sols.append((float(np.linalg.norm(r.fun)), r.x))
    sols.sort(key=lambda s: s[0])
    return sols


def _hold_notes(p, commands: np.ndarray) -> list[str]:
    """Why the simulator might not hold the trim exactly: servo quantization, battery sag."""
    notes = []
    if p["battery_enabled"]:
        notes.append(
            "battery enabled: the trim assumes nominal voltage (as Simulator.reset), the pack "
            "sags under load and the rotor slows from the first step"
        )
    for s in range(sx.NUM_SERVOS):
        q = quantize(float(commands[s]), float(p["servo_quantization_rad"][s]))
        if abs(q - commands[s]) >= 0.5 * float(p["servo_deadband_rad"][s]) and q != commands[s]:
            notes.append(
                f"{sx.SERVO_NAMES[s]}: quantized command {q:.6g} rad differs from the trim "
                f"position {commands[s]:.6g} rad by more than half the deadband; the servo settles "
                "off the trim"
            )
    return notes


def _result(
    plant, kind, x, z, names, lower, upper, gamma, extra_active=(), extra_notes=()
) -> TrimResult:
    p = plant.p
    res = accelerations(plant, x)
    norm = float(np.linalg.norm(res))
    active = _active(z, lower, upper, names)
    o = sx.SERVO_OUTPUT0
    gp, gy = limit_gimbal(x[o], x[o + 1], p["gimbal_limit_shape"], p["gimbal_limit_rad"])
    if p["gimbal_limit_shape"] == GIMBAL_LIMIT_CONE and gimbal_deflection(x[o], x[o + 1]) >= (
        float(p["gimbal_limit_rad"]) * (1.0 - _BOUND_TOLERANCE)
    ):
        active.append("gimbal_cone")
    active.extend(extra_active)
    converged = norm < RESIDUAL_TOLERANCE and not active
    commands = np.zeros(sx.NU)
    commands[: sx.NUM_SERVOS] = x[sx.SERVO_POSITION]
    throttle = float(z[names.index("throttle")])
    commands[sx.CMD_THROTTLE] = throttle
    u, v, w = x[sx.VELOCITY_BODY]
    airspeed = math.sqrt(u * u + v * v + w * w)
    euler = np.array(euler_zyx_from_quaternion_scalar(*x[sx.Q_BODY_TO_NED]))
    notes = [*extra_notes, *_hold_notes(p, commands)]
    if converged:
        message = f"trimmed: |residual| = {norm:.2e}"
    elif active:
        message = f"no trim: constraints active ({', '.join(active)}), |residual| = {norm:.2e}"
    else:
        message = f"no trim: |residual| = {norm:.2e} >= {RESIDUAL_TOLERANCE:g}"
    arrays = {
        "state": x.copy(),
        "commands": commands,
        "residual": res,
        "gimbal_rad": np.array([gp, gy]),
        "canard_rad": x[sx.SERVO_OUTPUT][sx.SERVO_CANARD0 :].copy(),
        "euler_rad": euler,
        "solution": np.array(z, dtype=np.float64),
        "params": plant.params.copy(),
    }
    for a in arrays.values():
        a.flags.writeable = False
    _, _, _, _, _, _, _, _, _, _, _, _, thrust = plant.forces(x)
    return TrimResult(
        kind=kind,
        converged=converged,
        residual_norm=norm,
        active_constraints=tuple(active),
        alpha_rad=math.atan2(w, u) if airspeed > 0.0 else 0.0,
        beta_rad=math.asin(max(-1.0, min(1.0, v / airspeed))) if airspeed > 0.0 else 0.0,
        airspeed_m_s=airspeed,
        altitude_m=-float(x[sx.POS_D]),
        flight_path_angle_rad=float(gamma),
        throttle=throttle,
        thrust_n=float(thrust),
        unknowns=tuple(names),
        notes=tuple(notes),
        message=message,
        **arrays,
    )


def _check(name: str, value: float, lo: float, hi: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and lo <= value <= hi):
        raise ValueError(f"{name} must be in [{lo:g}, {hi:g}], got {value!r}")
    return value


def trim_climb(
    vehicle,
    airspeed_m_s: float,
    altitude_m: float,
    flight_path_angle_rad: float,
    *,
    params: np.ndarray | None = None,
) -> TrimResult:
    """Trim for steady straight flight at an airspeed, altitude and flight path angle.

    Args:
        vehicle: ``tvc_gym.vehicle.Vehicle``.
        airspeed_m_s: true airspeed (still air) [m/s], in (0, 150].
        altitude_m: geometric altitude [m], in [-5000, 86000).
        flight_path_angle_rad: gamma [rad], in (-pi/2, pi/2), positive climbing.
        params: optional ``PARAMS_DTYPE`` record (e.g. a randomized vehicle).

    Returns:
        The best solution found; check ``converged`` (a non-converged result is the least-squares
        minimum, with its active constraints, not a trim).
    """
    airspeed = _check("airspeed_m_s", airspeed_m_s, 1e-6, 150.0)
    altitude = _check("altitude_m", altitude_m, -5000.0, 86000.0)
    gamma = _check("flight_path_angle_rad", flight_path_angle_rad, -1.5, 1.5)
    plant = Plant(vehicle, params)
    p = plant.p
    names = FORWARD_UNKNOWNS
    lower, upper = bounds(p, names)

    def fun(z):
        return accelerations(plant, forward_state(p, z, airspeed, altitude, gamma))

    thr = hover_throttle(p)
    starts = [np.array([math.radians(a), 0.0, thr, 0.0, 0.0, 0.0]) for a in _ALPHA_STARTS_DEG]
    sols = _solve(fun, starts, lower, upper)
    kind = "level" if gamma == 0.0 else "climb"
    results = [
        _result(plant, kind, forward_state(p, z, airspeed, altitude, gamma), z, names, lower,
                upper, gamma)
        for _, z in sols
    ]  # fmt: skip
    return _pick(results)


def _pick(results: list[TrimResult]) -> TrimResult:
    """The converged trim with the lowest throttle; else the smallest residual."""
    good = [r for r in results if r.converged]
    if good:
        return min(good, key=lambda r: (r.throttle, r.residual_norm))
    return min(results, key=lambda r: r.residual_norm)


def trim_level(
    vehicle, airspeed_m_s: float, altitude_m: float, *, params: np.ndarray | None = None
) -> TrimResult:
    """Trim for steady straight level flight (``trim_climb`` with gamma = 0)."""
    return trim_climb(vehicle, airspeed_m_s, altitude_m, 0.0, params=params)


def trim_hover(vehicle, altitude_m: float, *, params: np.ndarray | None = None) -> TrimResult:
    """Trim for a vertical hover at zero airspeed (body x axis near vertical, nose up).

    At zero airspeed the canards carry no load, so the roll moment (the EDF's residual reaction
    torque ``k_Q T``) cannot be balanced: for a vehicle with ``residual_torque_arm_m > 0`` the
    result is not converged, with ``"roll_moment"`` among the active constraints and
    ``residual[3]`` (p_dot) equal to that torque over ``I_xx``. The other five accelerations are
    solved to the usual tolerance.

    Args:
        vehicle: ``tvc_gym.vehicle.Vehicle``.
        altitude_m: geometric altitude [m].
        params: optional ``PARAMS_DTYPE`` record.
    """
    altitude = _check("altitude_m", altitude_m, -5000.0, 86000.0)
    plant = Plant(vehicle, params)
    p = plant.p
    names = HOVER_UNKNOWNS
    lower, upper = bounds(p, names)
    roll = ACCELERATION_NAMES.index("p_dot")

    def fun(z):
        acc = accelerations(plant, hover_state(p, z, altitude))
        return np.delete(acc, roll)  # no control acts on it: solved for the other five

    thr = hover_throttle(p)
    sols = _solve(fun, [np.array([0.0, 0.0, thr, 0.0, 0.0])], lower, upper)
    results = []
    for _, z in sols:
        x = hover_state(p, z, altitude)
        unbalanced = abs(accelerations(plant, x)[roll]) >= RESIDUAL_TOLERANCE
        extra = ("roll_moment",) if unbalanced else ()
        notes = (
            ("roll moment unbalanced: canards have no authority at zero airspeed",)
            if unbalanced
            else ()
        )
        results.append(_result(plant, "hover", x, z, names, lower, upper, 0.0, extra, notes))
    return _pick(results)
