"""Open-loop manoeuvres from a trim: the nonlinear simulator and the linear model side by side.

``simulate_from_trim`` starts a one-vehicle ``Simulator`` exactly at a ``TrimResult`` and flies a
command deviation schedule on top of the trim commands, recording the signals of the paper's
open-loop figures (Figs. 34-40) at every control step. ``linear_response`` flies the same input
sequence through a ``LinearModel`` with the simulator's zero-order hold (exact discretization
``expm([[A, B], [0, 0]] dt)``), so the two can be compared sample by sample.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable

import numpy as np
import scipy.linalg

from tvc_gym.analysis.trim import TrimResult
from tvc_gym.physics import state as sx
from tvc_gym.physics.simulator import Simulator

SIGNALS = (
    "time_s",
    "gimbal_pitch_cmd_deg",
    "gimbal_pitch_deg",
    "alpha_deg",
    "beta_deg",
    "pitch_rate_deg_s",
    "roll_rate_deg_s",
    "yaw_rate_deg_s",
    "pitch_deg",
    "roll_deg",
    "airspeed_m_s",
    "calibrated_airspeed_m_s",
    "altitude_m",
    "load_factor",
    "thrust_n",
    "wind_north_m_s",
    "wind_east_m_s",
    "wind_down_m_s",
)
"""Columns of the recorded time series (angles in degrees for plotting; SI otherwise)."""


def doublet(t: float, start_s: float, width_s: float, amplitude: float) -> float:
    """``+amplitude`` on ``[start, start + width)``, ``-amplitude`` on the next width, else 0."""
    if start_s <= t < start_s + width_s:
        return amplitude
    if start_s + width_s <= t < start_s + 2.0 * width_s:
        return -amplitude
    return 0.0


def simulate_from_trim(
    vehicle,
    trim: TrimResult,
    command_deviation: Callable[[float], np.ndarray],
    duration_s: float,
    *,
    dt_s: float = 0.002,
    substeps: int = 5,
    integrator: str = "rk4",
    wind=None,
    wind_seed: int = 0,
) -> dict[str, np.ndarray]:
    """Fly a command schedule from a trim with the nonlinear simulator.

    Args:
        vehicle: ``tvc_gym.vehicle.Vehicle``.
        trim: the ``TrimResult`` to start from (its ``params`` are flown).
        command_deviation: ``f(t) -> (NU,)`` deviation from ``trim.commands`` held over the control
            step starting at time t [s].
        duration_s: simulated time [s].
        dt_s: physics step [s].
        substeps: physics steps per control step.
        integrator: ``"rk4"`` or ``"euler"``.
        wind: optional ``tvc_gym.physics.wind.field.WindField`` for one vehicle with this
            control step. If ``Simulator`` takes a ``wind`` argument it is passed there;
            otherwise it is driven here as the simulator would: before every step (and every
            sample)
            ``wind.advance(state, sim.wind_ned_m_s, sim.gust_rates_body_rad_s)`` fills the air
            velocity and gust rates held over the step.
        wind_seed: seed of the wind's random stream (``wind.reset([wind_seed])``).

    Returns:
        ``{name: (T + 1,) array}`` for the names of ``SIGNALS`` (samples at t = 0, dt, ...).

    Raises:
        RuntimeError: if the vehicle diverges (non-finite state).
    """
    drive_wind = wind is not None and "wind" not in inspect.signature(Simulator).parameters
    kwargs = {"wind": wind} if wind is not None and not drive_wind else {}
    sim = Simulator(
        vehicle, 1, dt_s=dt_s, substeps=substeps, integrator=integrator, params=trim.params,
        **kwargs,
    )  # fmt: skip
    sim.reset(**trim.reset_kwargs())
    if wind is not None:
        if abs(wind.control_dt_s - sim.control_dt_s) > 1e-12:
            raise ValueError(
                f"wind.control_dt_s = {wind.control_dt_s} must equal the control step "
                f"{sim.control_dt_s} s"
            )
        wind.reset([int(wind_seed)])
    steps = int(round(duration_s / sim.control_dt_s))
    rows = np.empty((steps + 1, len(SIGNALS)))
    cmd_dev = np.zeros(sx.NU)
    for k in range(steps + 1):
        if k < steps:
            cmd_dev = np.asarray(command_deviation(sim.time_s), dtype=np.float64)
        if drive_wind:
            wind.advance(sim.state, sim.wind_ned_m_s, sim.gust_rates_body_rad_s)
        out = sim.outputs()
        x = sim.state[0]
        w = sim.wind_ned_m_s[0]
        rows[k] = (
            sim.time_s,
            math.degrees(trim.commands[sx.SERVO_GIMBAL_PITCH] + cmd_dev[sx.SERVO_GIMBAL_PITCH]),
            math.degrees(out.gimbal_rad[0, 0]),
            math.degrees(out.alpha_rad[0]),
            math.degrees(out.beta_rad[0]),
            math.degrees(x[sx.OMEGA_Q]),
            math.degrees(x[sx.OMEGA_P]),
            math.degrees(x[sx.OMEGA_R]),
            math.degrees(out.euler_rad[0, 1]),
            math.degrees(out.euler_rad[0, 0]),
            out.airspeed_m_s[0],
            out.calibrated_airspeed_m_s[0],
            out.altitude_m[0],
            out.load_factor[0],
            out.thrust_n[0],
            w[0],
            w[1],
            w[2],
        )
        if k == steps:
            break
        sim.step((trim.commands + cmd_dev)[None, :])
        if sim.diverged[0]:
            raise RuntimeError(f"the vehicle diverged at t = {sim.time_s:.3f} s")
    return {name: rows[:, j].copy() for j, name in enumerate(SIGNALS)}


def linear_response(
    linear_model, inputs: np.ndarray, dt_s: float, sample_inputs: np.ndarray | None = None
) -> np.ndarray:
    """Outputs of a ``LinearModel`` for inputs held over steps of ``dt_s``, from the trim.

    Args:
        linear_model: the ``LinearModel``.
        inputs: (T, m) input deviations; row k is held over ``[k dt, (k + 1) dt)``.
        dt_s: hold period [s].
        sample_inputs: optional (T + 1, m) input deviations at the sample instants for the
            feedthrough ``D du``. Default none: a command applied at a sample instant acts on the
            state only, as in the simulator (with actuator states ``D`` is zero anyway).

    Returns:
        (T + 1, k) absolute outputs ``y0 + C dx (+ D du)`` at t = 0, dt, ..., T dt.
    """
    a, b = linear_model.A, linear_model.B
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = a * dt_s
    block[:n, n:] = b * dt_s
    e = scipy.linalg.expm(block)
    ad, bd = e[:n, :n], e[:n, n:]
    u = np.asarray(inputs, dtype=np.float64).reshape(-1, m)
    x = np.zeros(n)
    out = np.empty((u.shape[0] + 1, linear_model.C.shape[0]))
    for k in range(u.shape[0] + 1):
        out[k] = linear_model.y0 + linear_model.C @ x
        if sample_inputs is not None:
            out[k] += linear_model.D @ sample_inputs[k]
        if k < u.shape[0]:
            x = ad @ x + bd @ u[k]
    return out
