"""Gain-scheduled LQR with integral action and a Kalman filter, discrete at the control rate.

At every design point (``tvc_gym.agents.schedule``) ``tvc_gym.agents.lqr_design`` computes the
discrete LQR gain on the model with servo lag, the one-step servo delay and integrators on the
tracked attitudes, and a steady-state Kalman filter for the states the env does not observe. Online,
for each vehicle:

1. schedule on the estimated airspeed ``|(u, v, w)|`` of the filter: gains, models, trims are
   interpolated linearly between the two neighbouring points (held beyond the ends);
2. measurement update ``x = x_pred + L (y - y_trim - C (x_pred - x_trim))`` with ``y`` the attitude
   relative to the start trim (``a = rotvec(q_zyx(r) (x) exp(e))``, from the env's error and
   reference fields), the body rates, the altitude error and the airspeed reading (hover: the
   tilt error, the rates q and r, altitude and the NED velocity in body axes);
3. control ``u = u_trim - K [x - x_trim - x_ref; d - u_trim; z]``, ``x_ref`` the prefiltered
   reference attitude (the PID's prefilter), ``d`` the servo commands in flight (one step old),
   ``z`` the integrated attitude error;
4. limits (``limits.ActuatorLimits``: servo ranges, gimbal cone with pitch priority, canard range,
   thrust floor) and back-calculation of the integrators through ``pinv(K_z)``;
5. time update ``x_pred+ = Ad x + Bd_s (d - u_s,trim) + Bd_t (u_t - u_t,trim)``, ``d+ = u_s``.

All states are kept in absolute units so that a change of design point only changes the trim
they are compared with. Weights and noise levels: ``LQRWeights`` (``configs/agents/lqr.yaml``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import Field
from scipy.spatial.transform import Rotation

from tvc_gym.agents.base import ControlContext, Controller, airspeed_reading
from tvc_gym.agents.gains import gains_for, load_gain_file, shipped_gain_file
from tvc_gym.agents.limits import ActuatorLimits, tilt_error
from tvc_gym.agents.lqr_design import LQRPointDesign, LQRWeights, design_point
from tvc_gym.agents.pid import euler_rates_to_body
from tvc_gym.agents.schedule import blend, design_points, interpolate, schedule_weights
from tvc_gym.config.base import FrozenModel

__all__ = ["LQR_FILE", "LQRConfig", "LQRController", "LQRStep"]

LQR_FILE = shipped_gain_file("lqr.yaml")
"""The shipped LQR gain file (package data ``tvc_gym/configs/agents/lqr.yaml``)."""


class LQRConfig(FrozenModel):
    """Weights and the few non-LQR settings of the LQR controller."""

    weights: LQRWeights = Field(default_factory=LQRWeights)
    reference_bandwidth_rad_s: tuple[float, float, float] = Field(
        (2.0, 3.0, 3.0), description="[rad/s] reference prefilter (roll, pitch, yaw)"
    )
    max_reference_rate_deg_s: tuple[float, float, float] = Field(
        (30.0, 60.0, 60.0), description="[deg/s] prefilter rate limit"
    )
    anti_windup_s: float = Field(0.1, gt=0.0, le=10.0, description="[s] back-calculation")
    min_thrust_ratio: float = Field(0.8, ge=0.0, le=1.0, description="[-] thrust floor")


@dataclass(frozen=True, eq=False)
class LQRStep:
    """One control step's scheduled trim and estimate, (N, ...) rows.

    Attributes:
        obs: (N, D) observations.
        k: (N,) left design point, wk: (N,) its blend weight (``schedule_weights``).
        x0: (N, n) scheduled trim state, u0: (N, m) trim inputs.
        dx: (N, n) filtered state deviation from x0.
        dev: (N, n + d + z) the controlled deviation ``[dx - x_ref; d - u0_s; z]``.
        error: (N, z) attitude error the integrators integrate [rad].
    """

    obs: np.ndarray
    k: np.ndarray
    wk: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    dx: np.ndarray
    dev: np.ndarray
    error: np.ndarray


class LQRController(Controller):
    """Gain-scheduled LQR of the TVC-AV (module docstring).

    Args:
        context: ``ControlContext`` of the env.
        config: ``LQRConfig``; default: the entry of ``gain_file`` for the task and vehicle.
        gain_file: Gain YAML (default the shipped ``LQR_FILE``); it must exist.
    """

    def __init__(
        self,
        context: ControlContext,
        config: LQRConfig | None = None,
        gain_file: str | Path = LQR_FILE,
    ) -> None:
        super().__init__(context)
        if config is None:
            name = Path(context.vehicle_name).stem
            data = load_gain_file(gain_file)
            config = gains_for(LQRConfig, data, context.task_kind, name, Path(gain_file))
        self.config = config
        self.hover = context.task_kind == "hover"
        points = design_points(context.vehicle_name, context.trims, context.task_kind)
        self.designs: tuple[LQRPointDesign, ...] = tuple(
            design_point(p, config.weights, context.control_dt_s, context.source, self.hover)
            for p in points
        )
        self.limits = ActuatorLimits(context.params, self.hover)
        d0 = self.designs[0]
        self.n, self.nd, self.nz = d0.n, len(d0.servo_channels), len(d0.tracked)
        self._grid = np.array([d.point.trim.airspeed_m_s for d in self.designs])
        self._stack = {
            key: np.array([getattr(d, key) for d in self.designs])
            for key in ("Ad", "Bd", "K", "L", "C", "u0")
        }
        self._x0 = np.array([self._trim_state(d) for d in self.designs])
        self._y0 = np.array([self._trim_measurement(d) for d in self.designs])
        kz = np.array([d.K[:, self.n + self.nd :] for d in self.designs])
        self._kz_pinv = np.linalg.pinv(kz)
        names = d0.states
        self._att = list(d0.tracked)
        self._iv = [names.index(s) for s in ("u_m_s", "v_m_s", "w_m_s")]
        self._servo = list(d0.servo_channels)
        self._thr = [k for k, c in enumerate(d0.channels) if c == 3][0]
        self.w_ref = np.array(config.reference_bandwidth_rad_s)
        self.max_ref_rate = np.radians(config.max_reference_rate_deg_s)

    def _trim_state(self, d: LQRPointDesign) -> np.ndarray:
        """x_trim in the controller's absolute coordinates (attitude relative to the start trim)."""
        x = d.x0.copy()
        names = d.states
        if not self.hover:  # the design trim's pitch relative to the start trim's
            theta = d.point.trim.euler_rad[1] - self.context.trims[0].euler_rad[1]
            x[names.index("att_y_rad")] = theta
        x[names.index("altitude_m")] = d.point.trim.altitude_m - self.context.altitude_m[0]
        return x

    def _trim_measurement(self, d: LQRPointDesign) -> np.ndarray:
        """Y at the design trim (attitude, rates and altitude from x_trim; airspeed reading)."""
        x0 = self._trim_state(d)
        y = np.empty(len(d.measurements))
        for k, name in enumerate(d.measurements):
            if name == "airspeed_m_s":
                y[k] = airspeed_reading(d.point.trim, self.context.source)
            elif name.startswith("velocity_body"):
                y[k] = x0[self._index(d, ("u_m_s", "v_m_s", "w_m_s")[int(name[-2])])]
            else:
                y[k] = x0[d.states.index(name)]
        return y

    @staticmethod
    def _index(d: LQRPointDesign, name: str) -> int:
        return d.states.index(name)

    # -- state ------------------------------------------------------------------------------------

    def _allocate(self, n: int) -> None:
        self.x_pred = np.zeros((n, self.n))
        self.d = np.zeros((n, self.nd))
        self.z = np.zeros((n, self.nz))
        self.ref_f = np.zeros((n, 3))
        self.ref_rate = np.zeros((n, 3))
        self.fresh = np.ones(n, dtype=bool)

    def _reset_rows(self, rows: np.ndarray) -> None:
        """Start at the operating point's trim (the env starts there, perturbed)."""
        point = self.point[rows]
        speed = self.context.airspeed_m_s[point]
        self.x_pred[rows] = interpolate(self._grid, self._x0, speed)
        u0 = interpolate(self._grid, self._stack["u0"], speed)
        self.d[rows] = u0[:, self._servo]
        self.z[rows] = 0.0
        self.ref_f[rows] = 0.0
        self.ref_rate[rows] = 0.0
        self.fresh[rows] = True

    # -- control law ------------------------------------------------------------------------------

    def _measure(self, obs: np.ndarray):
        """(y, tracked error, reference attitude) of the observations."""
        ctx = self.context
        e = ctx.field(obs, "attitude_error_rad")
        w = ctx.field(obs, "omega_body_rad_s")
        h = ctx.field(obs, "altitude_error_m")[:, 0]
        if self.hover:
            tilt = tilt_error(e)[:, 1:]
            q = Rotation.from_quat(ctx.field(obs, "q_body_to_ned"), scalar_first=True)
            v_b = q.inv().apply(ctx.field(obs, "velocity_ned_m_s"))
            y = np.column_stack([tilt, w[:, 1:], h, v_b])
            return y, tilt, np.zeros_like(tilt)
        ref = ctx.field(obs, "reference_rad")
        fresh = self.fresh
        if fresh.any():
            self.ref_f[fresh] = ref[fresh]
        wr, dt = self.w_ref, ctx.control_dt_s
        acc = wr * wr * (ref - self.ref_f) - 2.0 * wr * self.ref_rate
        self.ref_rate = np.clip(self.ref_rate + dt * acc, -self.max_ref_rate, self.max_ref_rate)
        self.ref_f = self.ref_f + dt * self.ref_rate
        error = e + euler_rates_to_body(ref, ref - self.ref_f)
        offset = Rotation.from_euler("ZYX", ref[:, ::-1])
        a = (offset * Rotation.from_rotvec(e)).as_rotvec()
        a_ref = Rotation.from_euler("ZYX", self.ref_f[:, ::-1]).as_rotvec()
        speed = ctx.airspeed(obs, self.point)
        trim_reading = np.array([airspeed_reading(t, ctx.source) for t in ctx.trims])[self.point]
        speed = np.where(fresh, trim_reading, speed)
        y = np.column_stack([a, w, h, speed])
        return y, error, a_ref

    def _act(self, obs: np.ndarray) -> np.ndarray:
        step = self._estimate(obs)
        demand, command = self._control(step)
        sat = self._saturate(command, step)
        self._advance(step, demand, sat)
        return self._actions(sat)

    def _estimate(self, obs: np.ndarray) -> LQRStep:
        """Measurement update and the control deviation of this step (steps 1-2)."""
        y, error, a_ref = self._measure(obs)
        speed = np.linalg.norm(self.x_pred[:, self._iv], axis=1)
        s = self._stack
        k, wk = schedule_weights(self._grid, speed)
        x0, y0, u0 = blend(self._x0, k, wk), blend(self._y0, k, wk), blend(s["u0"], k, wk)
        L, C = blend(s["L"], k, wk), blend(s["C"], k, wk)
        # Measurement update (deviations from the scheduled trim).
        dx = self.x_pred - x0
        innovation = (y - y0) - np.einsum("npi,ni->np", C, dx)
        dx = dx + np.einsum("nip,np->ni", L, innovation)
        dev = np.concatenate([dx, self.d - u0[:, self._servo], self.z], axis=1)
        dev[:, self._att] -= a_ref - x0[:, self._att]
        return LQRStep(obs=obs, k=k, wk=wk, x0=x0, u0=u0, dx=dx, dev=dev, error=error)

    def _control(self, step: LQRStep) -> tuple[np.ndarray, np.ndarray]:
        """(demand, command): ``u = u_trim - K dev`` both (step 3; the MPC overrides this)."""
        u = step.u0 - np.einsum("nij,nj->ni", blend(self._stack["K"], step.k, step.wk), step.dev)
        return u, u

    def _saturate(self, u: np.ndarray, step: LQRStep) -> np.ndarray:
        """Commands within the actuator limits (step 4)."""
        sat = u.copy()
        defl = np.zeros((u.shape[0], 3))
        channels = [c for c in self.designs[0].channels if c != 3]
        defl[:, channels] = u[:, self._servo]
        defl = self.limits.deflections(defl)
        sat[:, self._servo] = defl[:, channels]
        t = self._thr
        sat[:, t] = self.limits.throttle(u[:, t], step.u0[:, t], self.config.min_thrust_ratio)
        return sat

    def _advance(self, step: LQRStep, demand: np.ndarray, sat: np.ndarray) -> None:
        """Integrators with back-calculation of ``demand - sat``, then the time update (step 5)."""
        cfg, dt, s = self.config, self.context.control_dt_s, self._stack
        k, wk, x0, u0 = step.k, step.wk, step.x0, step.u0
        # Integrators with back-calculation anti-windup.
        kz_pinv = blend(self._kz_pinv, k, wk)
        aw = np.einsum("nzm,nm->nz", kz_pinv, demand - sat)
        self.z += dt * step.error + (dt / cfg.anti_windup_s) * aw
        # Time update.
        Ad, Bd = blend(s["Ad"], k, wk), blend(s["Bd"], k, wk)
        du = sat - u0
        du[:, self._servo] = self.d - u0[:, self._servo]  # the servos see last step's command
        self.x_pred = x0 + np.einsum("nij,nj->ni", Ad, step.dx) + np.einsum("nij,nj->ni", Bd, du)
        self.d = sat[:, self._servo]
        self.fresh[:] = False

    def _actions(self, sat: np.ndarray) -> np.ndarray:
        """(N, 4) env actions of the commands in the design's channels."""
        ctx = self.context
        full = np.zeros((sat.shape[0], 4))
        full[:, list(self.designs[0].channels)] = sat
        if self.hover:
            full[:, 2] = ctx.canard_roll_center_rad[self.point]
        return ctx.to_actions(full[:, 0], full[:, 1], full[:, 2], full[:, 3], self.point)
