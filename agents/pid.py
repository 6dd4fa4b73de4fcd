"""Cascaded PID: attitude -> rate loops on a model-based allocation, gain-scheduled on airspeed.

Per body axis (roll x, pitch y, yaw z; ``docs/baselines.md``):

- reference prefilter: the offsets ``r`` pass a critically damped second-order filter, rate
  limited; the error from the filtered attitude is ``e_f = e + M(r) (r - r_f)`` (``e`` the env's
  ``attitude_error_rad``, ``M`` the ZYX Euler-rate -> body-rate matrix) and the feedforward body
  rate ``w_ref = M(r_f) r_f'``; hover uses the tilt error (``limits.tilt_error``) minus the tilt
  the horizontal-velocity loop asks for;
- attitude loop: ``w_c = k_ff w_ref - sign(e_f) min(K_a |e_f|, sqrt(2 eta a_avail |e_f|))``: linear
  near zero, and never faster than the angular acceleration left by the trim deflections
  (``a_avail``) can stop within the remaining error; limited to ``max_rate_deg_s``;
- rate loop: ``alpha_c = K_r (w_c - w) + I - K_r T_d w_f'`` with the integral
  ``I' = K_r w_i (w_c - w) + (alpha_sat - alpha_c) / T_t`` (back-calculation anti-windup) and
  the derivative on the measured rate through a first-order filter ``T_f``;
- gyroscopic feedforward: the rotor's reaction to this step's gimbal rate (a servo model: first
  order behind the one-step delay; the design points' rate coupling) is taken off ``alpha_c``;
- allocation: ``d = d_trim(V) + B(V, T)^-1 alpha_c``; ``B`` is the steady angular acceleration per
  rad of (gimbal pitch, gimbal yaw, canard roll) from the linear model at the design points
  (``tvc_gym.agents.schedule``), its gimbal columns scaled by the thrust ratio of the last throttle
  command, ``d_trim`` the trim deflections (feedforward). The canard column grows with dynamic
  pressure, so the inverse schedules the roll loop on qbar; in hover only the gimbal block is
  inverted and the canards stay at trim;
- limits (``limits.ActuatorLimits``): servo ranges, the gimbal cone with pitch priority, canard
  range; ``alpha_sat = B (d_sat - d_trim)`` feeds the anti-windup;
- throttle: forward flight holds an energy height ``h + w_V (V^2 - V0^2) / 2g`` (``mode:
  altitude``, the default) or the airspeed (``mode: airspeed``) through a vertical-speed PI whose
  output acceleration is divided by the model's climb (or speed) acceleration per throttle; hover
  holds the altitude with the trim throttle divided by the tilt cosine as feedforward. The thrust
  never drops under ``min_thrust_ratio`` of the trim thrust, and rises to what the gimbal needs to
  make the commanded moment inside 90 % of its cone (TVC authority is proportional to thrust).

Why an energy height rather than the airspeed: on this back-side, thrust-borne vehicle the
throttle mostly sets the flight path, and a pitch reference changes the trim speed (pitch attitude
and speed are tied along the trim line); holding the airspeed with the throttle alone descends
steeply, holding the altitude alone lets the speed run past the gimbal's authority. The blend
does neither (``docs/baselines.md``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from tvc_gym.agents.airdata import AirDataFilter
from tvc_gym.agents.base import ControlContext, Controller
from tvc_gym.agents.gains import gains_for, load_gain_file, shipped_gain_file
from tvc_gym.agents.limits import ActuatorLimits, tilt_error
from tvc_gym.agents.pid_gains import PIDGains
from tvc_gym.agents.schedule import blend, design_points, interpolate, schedule_weights
from tvc_gym.physics.atmosphere import G0

__all__ = ["PID_FILE", "PIDController", "euler_rates_to_body"]

PID_FILE = shipped_gain_file("pid.yaml")
"""The shipped PID gain file (package data ``tvc_gym/configs/agents/pid.yaml``)."""


def euler_rates_to_body(euler: np.ndarray, rates: np.ndarray) -> np.ndarray:
    """Body rates (N, 3) of ZYX Euler-angle rates (N, 3) at attitude ``euler`` (roll, pitch)."""
    phi, theta = euler[:, 0], euler[:, 1]
    dphi, dtheta, dpsi = rates[:, 0], rates[:, 1], rates[:, 2]
    out = np.empty_like(rates)
    out[:, 0] = dphi - dpsi * np.sin(theta)
    out[:, 1] = dtheta * np.cos(phi) + dpsi * np.sin(phi) * np.cos(theta)
    out[:, 2] = -dtheta * np.sin(phi) + dpsi * np.cos(phi) * np.cos(theta)
    return out


class PIDController(Controller):
    """Cascaded PID of the TVC-AV (module docstring).

    Args:
        context: ``ControlContext`` of the env.
        gains: ``PIDGains``; default: the entry of ``gain_file`` for the task and vehicle.
        gain_file: Gain YAML (default the shipped ``PID_FILE``); it must exist.
    """

    def __init__(
        self,
        context: ControlContext,
        gains: PIDGains | None = None,
        gain_file: str | Path = PID_FILE,
    ) -> None:
        super().__init__(context)
        if gains is None:
            name = Path(context.vehicle_name).stem
            data = load_gain_file(gain_file)
            gains = gains_for(PIDGains, data, context.task_kind, name, Path(gain_file))
        self.gains = gains
        self.hover = context.task_kind == "hover"
        self.points = design_points(context.vehicle_name, context.trims, context.task_kind)
        self.limits = ActuatorLimits(context.params, self.hover)
        self._grid = np.array([p.trim.airspeed_m_s for p in self.points])
        self._trim_inputs = np.array([p.trim_inputs for p in self.points])
        b = np.array([p.effectiveness for p in self.points])
        if self.hover:  # canards have no authority: invert the gimbal (q, r) block only
            inv = np.zeros_like(b)
            inv[:, :2, 1:] = np.linalg.inv(b[:, 1:, :2])
        else:
            inv = np.linalg.inv(b)
        self._b, self._b_inv = b, inv
        self._coupling = np.array([p.rate_coupling for p in self.points])
        tau = np.asarray(context.params[0]["servo_time_constant_s"])[[0, 1, 2]]
        self._servo_gain = -np.expm1(-context.control_dt_s / tau)  # ZOH of s' = (c - s) / tau
        self._servo_tau = tau
        self._a_avail = self._available_acceleration(b)
        self._speed_eff = np.array([p.throttle_effectiveness() for p in self.points])
        self._climb_eff = np.array([p.climb_effectiveness() for p in self.points])
        self.air_data = AirDataFilter(context)
        axes = (gains.roll, gains.pitch, gains.yaw)
        self.k_att = np.array([a.attitude_rad_s for a in axes])
        self.k_rate = np.array([a.rate_rad_s for a in axes])
        self.k_int = self.k_rate * np.array([a.integral_rad_s for a in axes])
        self.k_der = self.k_rate * np.array([a.derivative_s for a in axes])
        self.max_rate = np.radians([a.max_rate_deg_s for a in axes])
        self.k_ff = np.array([a.reference_feedforward for a in axes])
        self.w_ref = np.array([a.reference_bandwidth_rad_s for a in axes])
        if self.hover:  # no roll authority
            self.k_att[0] = self.k_rate[0] = self.k_int[0] = self.k_der[0] = 0.0

    def _available_acceleration(self, b: np.ndarray) -> np.ndarray:
        """(P, 3) angular acceleration per axis left by the trim deflections at each point.

        Roll: canard range minus the trim; pitch: the gimbal cone minus the trim; yaw: what the
        pitch trim leaves of the cone (pitch has priority). Hover roll: 1e9 (no authority; the
        roll gains are zero there).
        """
        cone, roll_limit = self.limits.gimbal_rad, self.limits.roll_rad
        out = np.empty((b.shape[0], 3))
        for k, point in enumerate(self.points):
            gp, _, roll, _ = point.trim_inputs
            out[k, 0] = abs(b[k, 0, 2]) * max(roll_limit - abs(roll), 0.0)
            out[k, 1] = abs(b[k, 1, 0]) * max(cone - abs(gp), 0.0)
            out[k, 2] = abs(b[k, 2, 1]) * np.sqrt(max(cone**2 - gp**2, 0.0))
        if self.hover:
            out[:, 0] = 1e9
        return out

    # -- state ------------------------------------------------------------------------------------

    def _allocate(self, n: int) -> None:
        self.integral = np.zeros((n, 3))  # rate-loop integrators [rad/s^2]
        self.derivative = np.zeros((n, 3))  # filtered derivative term [rad/s^2]
        self.last_rate = np.zeros((n, 3))
        self.ref_f = np.zeros((n, 3))  # prefiltered reference offsets [rad]
        self.ref_rate = np.zeros((n, 3))  # and their rates [rad/s]
        self.throttle_integral = np.zeros(n)  # [m/s^2]
        self.thrust_ratio = np.ones(n)
        self.servo = np.zeros((n, 3))  # servo model: positions [rad] and the command in flight
        self.servo_cmd = np.zeros((n, 3))
        self.fresh = np.ones(n, dtype=bool)
        self.air_data.allocate(n)

    def _reset_rows(self, rows: np.ndarray) -> None:
        for a in (self.integral, self.derivative, self.last_rate, self.ref_f, self.ref_rate):
            a[rows] = 0.0
        self.throttle_integral[rows] = 0.0
        self.thrust_ratio[rows] = 1.0
        center = self.context.center[self.point[rows]]
        start = np.column_stack(
            [center[:, 0], center[:, 1], self.context.canard_roll_center_rad[self.point[rows]]]
        )
        self.servo[rows] = start
        self.servo_cmd[rows] = start
        self.fresh[rows] = True
        self.air_data.reset_rows(rows)

    # -- control law ------------------------------------------------------------------------------

    def _act(self, obs: np.ndarray) -> np.ndarray:
        ctx, g, dt = self.context, self.gains, self.context.control_dt_s
        point, fresh = self.point, self.fresh
        e = ctx.field(obs, "attitude_error_rad")
        w = ctx.field(obs, "omega_body_rad_s")
        if fresh.any():  # first step of an episode: no derivative or reference history
            self.last_rate[fresh] = w[fresh]
            self.air_data.speed_m_s[fresh] = ctx.airspeed_m_s[point[fresh]]
            if ctx.has("reference_rad"):
                self.ref_f[fresh] = ctx.field(obs, "reference_rad")[fresh]
        if self.hover:
            speed = np.zeros(obs.shape[0])
        else:  # the filter starts each episode at the trim airspeed
            speed = self.air_data.update(obs, point)
            speed[fresh] = ctx.airspeed_m_s[point[fresh]]
            self.air_data.speed_m_s[fresh] = speed[fresh]
        # Attitude loop.
        w_ff = 0.0
        if ctx.has("reference_rad"):
            e, w_ff = self._prefilter(e, ctx.field(obs, "reference_rad"))
            w_ff = self.k_ff * w_ff
        if self.hover:
            e = tilt_error(e) - self._tilt_command(obs)
        k, wk = schedule_weights(self._grid, speed)
        accel = blend(self._a_avail, k, wk) * g.deceleration_margin
        mag = np.minimum(self.k_att * np.abs(e), np.sqrt(2.0 * accel * np.abs(e)))
        w_cmd = np.clip(w_ff - np.sign(e) * mag, -self.max_rate, self.max_rate)
        # Rate loop: P + I + filtered D on the measurement.
        err = w_cmd - w
        tf = g.derivative_filter_s
        self.derivative = (tf * self.derivative - self.k_der * (w - self.last_rate)) / (tf + dt)
        self.last_rate = w.copy()
        alpha_cmd = self.k_rate * err + self.integral + self.derivative
        # Gyroscopic feedforward: the rotor's reaction to the gimbal's rate this step, from the
        # servo model (first-order lag behind the one-step delay) and the design's coupling.
        servo_rate = (self.servo_cmd - self.servo) / self._servo_tau
        reaction = np.einsum("nij,nj->ni", blend(self._coupling, k, wk), servo_rate)
        if self.hover:
            reaction[:, 0] = 0.0
        alpha_cmd = alpha_cmd - g.gyroscopic_feedforward * reaction
        self.servo += self._servo_gain * (self.servo_cmd - self.servo)
        # Allocation with the gimbal authority scaled by the thrust ratio, trim feedforward.
        trim = blend(self._trim_inputs, k, wk)
        scale = np.ones((obs.shape[0], 3))
        scale[:, :2] = self.thrust_ratio[:, None]
        b = blend(self._b, k, wk) * scale[:, None, :]
        b_inv = blend(self._b_inv, k, wk) / scale[:, :, None]
        delta = trim[:, :3] + np.einsum("nij,nj->ni", b_inv, alpha_cmd)
        delta_sat = self.limits.deflections(delta)
        alpha_sat = np.einsum("nij,nj->ni", b, delta_sat - trim[:, :3])
        if self.hover:
            alpha_sat[:, 0] = alpha_cmd[:, 0]
        self.integral += dt * (self.k_int * err + (alpha_sat - alpha_cmd) / g.anti_windup_s)
        self.servo_cmd = delta_sat.copy()
        # Thrust the gimbal needs for the commanded moment inside 90 % of its cone.
        need = (
            self.thrust_ratio * np.hypot(delta[:, 0], delta[:, 1]) / (0.9 * self.limits.gimbal_rad)
        )
        throttle = self._throttle(obs, trim[:, 3], speed, need)
        self.thrust_ratio = self.limits.thrust_ratio(throttle, trim[:, 3])
        self.fresh[:] = False
        return ctx.to_actions(delta_sat[:, 0], delta_sat[:, 1], delta_sat[:, 2], throttle, point)

    def _prefilter(self, e: np.ndarray, ref: np.ndarray):
        """Error from the prefiltered reference and the prefilter's body rate (module docstring)."""
        w, dt = self.w_ref, self.context.control_dt_s
        acc = w * w * (ref - self.ref_f) - 2.0 * w * self.ref_rate
        self.ref_rate = np.clip(self.ref_rate + dt * acc, -self.max_rate, self.max_rate)
        self.ref_f = self.ref_f + dt * self.ref_rate
        error = e + euler_rates_to_body(ref, ref - self.ref_f)
        return error, euler_rates_to_body(self.ref_f, self.ref_rate)

    def _tilt_command(self, obs: np.ndarray) -> np.ndarray:
        """Hover: body rotation (N, 3) that tilts the thrust toward the wanted acceleration.

        ``a_h = K_v (v_c - v)`` horizontal (``v_c = -K_p p`` limited when the position is
        observed); in body axes (x up) a tilt toward +z is a rotation ``-a_z / g`` about y and a
        tilt toward +y a rotation ``+a_y / g`` about z.
        """
        ctx, g = self.context, self.gains.hover
        v = ctx.field(obs, "velocity_ned_m_s").copy()
        v[:, 2] = 0.0
        v_cmd = np.zeros_like(v)
        if ctx.has("position_error_ned_m"):
            p = ctx.field(obs, "position_error_ned_m").copy()
            p[:, 2] = 0.0
            v_cmd = -g.position_rad_s * p
            norm = np.linalg.norm(v_cmd, axis=1, keepdims=True)
            v_cmd *= np.minimum(1.0, g.max_speed_m_s / np.maximum(norm, 1e-12))
        a_ned = g.velocity_rad_s * (v_cmd - v)
        q = ctx.field(obs, "q_body_to_ned")
        a_b = Rotation.from_quat(q, scalar_first=True).inv().apply(a_ned)
        tilt = np.zeros_like(a_b)
        tilt[:, 1] = -a_b[:, 2] / G0
        tilt[:, 2] = a_b[:, 1] / G0
        limit = np.radians(g.max_tilt_deg)
        norm = np.linalg.norm(tilt, axis=1, keepdims=True)
        return tilt * np.minimum(1.0, limit / np.maximum(norm, 1e-12))

    def _throttle(
        self, obs: np.ndarray, trim: np.ndarray, speed: np.ndarray, need: np.ndarray
    ) -> np.ndarray:
        """Throttle of the task's law (module docstring), bounded by ``ActuatorLimits.throttle``."""
        ctx, g, dt = self.context, self.gains.throttle, self.context.control_dt_s
        if self.hover:
            eff = interpolate(self._grid, self._speed_eff, speed)
            h_err = ctx.field(obs, "altitude_error_m")[:, 0]
            vz = ctx.field(obs, "velocity_ned_m_s")[:, 2]  # down
            vmax = g.max_vertical_speed_m_s
            vz_cmd = np.clip(g.altitude_rad_s * h_err, -vmax, vmax)
            err = vz - vz_cmd  # > 0: sinking too fast -> more thrust
            ki = g.vertical_speed_rad_s * g.vertical_integral_rad_s
            accel = g.vertical_speed_rad_s * err + self.throttle_integral
            q = ctx.field(obs, "q_body_to_ned")
            cos_tilt = np.clip(2.0 * (q[:, 0] * q[:, 2] - q[:, 1] * q[:, 3]), 0.5, 1.0)
            thr = trim + ((G0 + accel) / cos_tilt - G0) / eff
        elif g.mode == "altitude":
            eff = interpolate(self._grid, self._climb_eff, speed)
            v0 = ctx.airspeed_m_s[self.point]
            h_err = ctx.field(obs, "altitude_error_m")[:, 0]
            h_err = h_err + g.speed_weight * (speed * speed - v0 * v0) / (2.0 * G0)
            vmax = g.max_vertical_speed_m_s
            climb_cmd = np.clip(-g.altitude_rad_s * h_err, -vmax, vmax)
            err = climb_cmd - self.air_data.climb_rate_m_s
            ki = g.vertical_speed_rad_s * g.vertical_integral_rad_s
            accel = g.vertical_speed_rad_s * err + self.throttle_integral
            thr = trim + accel / eff
        else:
            eff = interpolate(self._grid, self._speed_eff, speed)
            err = ctx.airspeed_m_s[self.point] - speed
            ki = g.airspeed_rad_s * g.airspeed_integral_rad_s
            accel = g.airspeed_rad_s * err + self.throttle_integral
            thr = trim + accel / eff
        sat = self.limits.throttle(thr, trim, g.min_thrust_ratio, need, g.max_thrust_ratio)
        self.throttle_integral += dt * (ki * err + (sat - thr) * eff / self.gains.anti_windup_s)
        return sat
