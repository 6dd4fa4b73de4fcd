"""Gain-scheduled linear MPC: the LQR's model and estimator, the actuator limits as constraints.

Everything but the control law is the LQR's (``tvc_gym.agents.lqr``): design points and trims,
the discrete model with servo lag, the one-step servo delay and attitude integrators
(offset-free: the integrators are states of the model), the steady Kalman filter flying on the
AHRS estimate, the reference prefilter, the schedule on the filter's airspeed. In place of
``u = u_trim - K dev`` each vehicle solves, every control step, the condensed QP of
``tvc_gym.agents.mpc_design`` at its nearest design point:

    min  1/2 V' H V + V' (Gx x0 + Gr R) + rho_1 1's + 1/2 rho_2 s's     (OSQP's form: J / 2)
    s.t. servo ranges, gimbal cone, canard range, throttle in [floor, 1]     (every block)
         |u_b - u_{b-1}| <= rate_max T (servo channels; u_{-1} the command in flight)
         -b - s <= x_k (tracked attitude, rates) <= b + s,  s >= 0         (block ends)

- ``R``: the prefilter's own future over the horizon (the reference held, the filter run ahead):
  the preview of a reference the task does not expose ahead of time;
- the gimbal cone ``sqrt(p^2 + y^2) <= c`` as the inscribed regular polygon of ``cone_faces``
  faces (apothem ``c cos(pi / F)``: every feasible point is inside the cone);
- the servo rate bound on the *command* keeps the commanded ramp within the servo's rate limit
  (``tvc_gym.physics.actuators``: a first-order servo following such a ramp never reaches its
  limiter);
- the throttle floor is the LQR's (``min_thrust_ratio`` of the trim thrust).

The QP's Hessian and constraint matrix are fixed per design point: one OSQP object per (vehicle,
point), set up at ``reset``, updated (``q``, ``l``, ``u``) and warm-started every step (from
the vehicle's previous solution when it changes point). A solve that ends ``solved inaccurate``
(within 10 eps at ``max_iter``) is used and counted; any other status falls back to the LQR law
(counted as failed); the hard constraints act on the inputs only and always
admit the previous command, and the state bounds are soft, so the QP is always feasible. The
applied command still passes the LQR's limits (a no-op up to OSQP's tolerance). The
integrators' back-calculation uses the unconstrained MPC's first move minus the applied one.

``solver_statistics()``: solves, failed solves, steps with an active slack, iterations and the
per-vehicle solve time (update + warm start + solve; the objects are set up at ``reset``), as
wall-clock time (``perf_counter``: includes the preemptions of a shared machine) and as the
thread's CPU time (``thread_time``: the work itself).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import osqp
import scipy.sparse as sp
from pydantic import Field, model_validator
from scipy.spatial.transform import Rotation

from tvc_gym.agents.base import ControlContext
from tvc_gym.agents.gains import gains_for, load_gain_file, shipped_gain_file
from tvc_gym.agents.limits import throttle_of_fraction, thrust_fraction
from tvc_gym.agents.lqr import LQRConfig, LQRController, LQRStep
from tvc_gym.agents.mpc_design import CondensedMPC, condense, unconstrained_gain
from tvc_gym.agents.pid import euler_rates_to_body
from tvc_gym.config.base import FrozenModel
from tvc_gym.physics import state as sx

__all__ = ["MPC_FILE", "MPCConfig", "MPCController", "OSQPSettings"]

MPC_FILE = shipped_gain_file("mpc.yaml")
_INF = 1e30  # OSQP_INFTY
_USABLE = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)


class OSQPSettings(FrozenModel):
    """OSQP settings (deterministic: a fixed adaptive-rho interval, no time limit)."""

    eps_abs: float = Field(1e-5, gt=0.0, le=1e-2, description="[-] absolute tolerance")
    eps_rel: float = Field(1e-5, gt=0.0, le=1e-2, description="[-] relative tolerance")
    max_iter: int = Field(1000, ge=10, le=100000, description="[-] iterations per solve")
    rho: float = Field(0.1, gt=0.0, description="[-] initial ADMM step")
    adaptive_rho_interval: int = Field(
        25, ge=1, le=10000, description="[-] iterations between rho updates (0 is clock-based)"
    )
    polishing: bool = Field(False, description="polish the solution")


class MPCConfig(LQRConfig):
    """The LQR's weights and settings, plus the horizon, constraints and solver of the MPC."""

    horizon_steps: int = Field(80, ge=1, le=400, description="[steps] prediction horizon N")
    blocks: tuple[int, ...] = Field(
        (1, 1, 2, 2, 4, 6, 8, 16, 40), description="[steps] input blocks (sum = horizon_steps)"
    )
    rate_reference: bool = Field(
        False, description="shift the body rates by the reference's too (else attitude, as LQR)"
    )
    cone_faces: int = Field(16, ge=4, le=64, description="[-] faces of the cone polygon (even)")
    soft_attitude_deg: float = Field(20.0, gt=0.0, le=90.0, description="[deg] soft bound")
    soft_rate_deg_s: float = Field(120.0, gt=0.0, le=720.0, description="[deg/s] soft bound")
    slack_linear: float = Field(10.0, ge=0.0, description="[1/rad] rho_1, slack penalty")
    slack_quadratic: float = Field(10.0, gt=0.0, description="[1/rad^2] rho_2, slack penalty")
    soft_active_tolerance: float = Field(1e-4, gt=0.0, description="[rad, rad/s] slack counted")
    solver: OSQPSettings = Field(default_factory=OSQPSettings)

    @model_validator(mode="after")
    def _check(self) -> MPCConfig:
        if sum(self.blocks) != self.horizon_steps or min(self.blocks) < 1:
            raise ValueError(
                f"blocks must be >= 1 and sum to horizon_steps={self.horizon_steps}, "
                f"got {list(self.blocks)} (sum {sum(self.blocks)})"
            )
        if self.cone_faces % 2:
            raise ValueError(f"cone_faces must be even, got {self.cone_faces}")
        return self


class _PointQP:
    """The fixed matrices of one design point's QP and its constraint row layout."""

    def __init__(self, qp: CondensedMPC, cfg: MPCConfig, cone: bool) -> None:
        d = qp.design
        m, nb = qp.num_inputs, len(qp.blocks)
        nv, ns = nb * m, len(qp.soft_states)
        self.qp, self.m, self.nb, self.nv, self.ns = qp, m, nb, nv, ns
        self.kx, self.kr = unconstrained_gain(qp)
        self.hessian_inv = np.linalg.inv(qp.hessian)  # cold starts at the unconstrained optimum
        servo = list(d.servo_channels)
        rows = [sp.eye(nv, nv + ns, format="csr")]  # boxes
        self.n_box = nv
        self.angles = np.zeros(0)
        if cone:  # channels 0, 1 are gimbal pitch, gimbal yaw in both tasks
            self.angles = 2.0 * np.pi * np.arange(cfg.cone_faces // 2) / cfg.cone_faces
            face = np.zeros((len(self.angles), m))
            face[:, 0], face[:, 1] = np.cos(self.angles), np.sin(self.angles)
            rows.append(sp.hstack([sp.kron(sp.eye(nb), face), sp.csr_matrix((nb * len(face), ns))]))
        diff = sp.eye(nb) - sp.eye(nb, k=-1)  # u_b - u_{b-1}; u_{-1} enters the bounds
        pick = sp.csr_matrix(np.eye(m)[servo])
        rows.append(sp.hstack([sp.kron(diff, pick), sp.csr_matrix((nb * len(servo), ns))]))
        slack = np.tile(np.eye(ns), (len(qp.soft_steps), 1))
        rows.append(sp.csr_matrix(np.hstack([qp.soft_u, -slack])))  # x_k - s <= b
        rows.append(sp.csr_matrix(np.hstack([qp.soft_u, slack])))  # x_k + s >= -b
        rows.append(sp.hstack([sp.csr_matrix((ns, nv)), sp.eye(ns)]))  # s >= 0
        self.A = sp.vstack(rows, format="csc")
        hess = sp.block_diag([qp.hessian, cfg.slack_quadratic * np.eye(ns)])
        self.P = sp.triu(sp.csc_matrix(hess), format="csc")
        self.q_slack = np.full(ns, cfg.slack_linear)
        names = d.states
        self.soft_bound = np.array([
            math.radians(cfg.soft_attitude_deg) if names[i].startswith("att_")
            else math.radians(cfg.soft_rate_deg_s) for i in qp.soft_states
        ])  # fmt: skip
        self.n_soft = qp.soft_u.shape[0]


class MPCController(LQRController):
    """Gain-scheduled linear MPC of the TVC-AV (module docstring).

    Args:
        context: ``ControlContext`` of the env.
        config: ``MPCConfig``; default: the entry of ``gain_file`` for the task and vehicle.
        gain_file: YAML of weights and horizon (default ``configs/agents/mpc.yaml``).
    """

    def __init__(
        self,
        context: ControlContext,
        config: MPCConfig | None = None,
        gain_file: str | Path = MPC_FILE,
    ) -> None:
        if config is None:
            name = Path(context.vehicle_name).stem
            data = load_gain_file(gain_file)
            config = gains_for(MPCConfig, data, context.task_kind, name, Path(gain_file))
        super().__init__(context, config)
        self.config: MPCConfig = config
        cone = bool(np.isfinite(self.limits.cone_rad))
        self.qps = tuple(
            _PointQP(condense(d, config.blocks, config.rate_reference), config, cone)
            for d in self.designs
        )
        self._settings = dict(config.solver.model_dump(), warm_starting=True, verbose=False)
        self._box_low, self._box_high, self._rate_step = self._channel_limits()
        self._rates = [self.designs[0].states.index(s) for s in ("p_rad_s", "q_rad_s", "r_rad_s")
                       if s in self.designs[0].states]  # fmt: skip
        self._clear_statistics()

    def _channel_limits(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per channel: hard range low/high (throttle: [0, 1]; floor added online), rate * T."""
        lim, p, d0 = self.limits, self.context.params[0], self.designs[0]
        rate = np.asarray(p["servo_rate_limit_rad_s"], dtype=np.float64)
        mix = np.abs(np.asarray(p["canard_mix"])[:, 0])
        canards = slice(sx.SERVO_CANARD0, sx.SERVO_CANARD0 + sx.NUM_CANARDS)
        canard_rate = float(np.min(rate[canards][mix > 0] / mix[mix > 0]))
        cone = lim.cone_rad
        low, high, step = [], [], []
        for c in d0.channels:
            if c in (0, 1):
                s = sx.SERVO_GIMBAL_PITCH if c == 0 else sx.SERVO_GIMBAL_YAW
                low.append(max(lim.low[s], -cone))
                high.append(min(lim.high[s], cone))
                step.append(rate[s])
            elif c == 2:
                low.append(-lim.roll_rad)
                high.append(lim.roll_rad)
                step.append(canard_rate)
            else:
                low.append(0.0)
                high.append(1.0)
                step.append(np.inf)
        step = np.minimum(np.array(step) * self.context.control_dt_s, _INF)
        return np.array(low), np.array(high), step

    # -- state ------------------------------------------------------------------------------------

    def _allocate(self, n: int) -> None:
        """Row state, and one OSQP object per (row, design point), set up here, not in ``act``."""
        super()._allocate(n)
        self._solvers: list[list[osqp.OSQP]] = [
            [self._setup(p) for p in self.qps] for _ in range(n)
        ]
        self._last_point = np.full(n, -1, dtype=np.int64)
        self._last_xy: list[tuple[np.ndarray, np.ndarray] | None] = [None] * n

    def _setup(self, point: _PointQP) -> osqp.OSQP:
        """An OSQP object with the point's fixed P and A (q, l, u are set before each solve)."""
        solver = osqp.OSQP()
        rows = point.A.shape[0]
        q = np.zeros(point.P.shape[0])
        solver.setup(point.P, q, point.A, np.full(rows, -_INF), np.full(rows, _INF),
                     **self._settings)  # fmt: skip
        return solver

    def _reset_rows(self, rows: np.ndarray) -> None:
        super()._reset_rows(rows)
        for i in rows:  # the next solve warm-starts from the row's own (older) solution
            self._last_point[i] = -1
            self._last_xy[i] = None

    def reset(self, num_envs: int, info: Any = None) -> None:
        """Clear every row's state and the solver statistics."""
        super().reset(num_envs, info)
        self._clear_statistics()

    def _clear_statistics(self) -> None:
        self._times_s: list[np.ndarray] = []
        self._cpu_s: list[np.ndarray] = []
        self._iters: list[np.ndarray] = []
        self._failed = 0
        self._inaccurate = 0
        self._failures: dict[str, int] = {}
        self._soft = 0
        self._solves = 0

    def solver_statistics(self) -> dict[str, Any]:
        """Counts and per-vehicle solve times since the last ``reset`` (JSON-ready)."""
        times = np.concatenate(self._times_s) * 1e3 if self._times_s else np.zeros(0)
        cpu = np.concatenate(self._cpu_s) * 1e3 if self._cpu_s else np.zeros(0)
        iters = np.concatenate(self._iters) if self._iters else np.zeros(0)

        def q(x: np.ndarray, p: float) -> float | None:
            return float(f"{np.percentile(x, p):.4g}") if x.size else None

        return {
            "solver": "osqp",
            "solves": int(self._solves),
            "failed_solves": int(self._failed),
            "failed_statuses": dict(sorted(self._failures.items())),
            "inaccurate_solves": int(self._inaccurate),
            "soft_constraint_active": int(self._soft),
            "iterations_median": q(iters, 50),
            "iterations_p99": q(iters, 99),
            "solve_time_ms_median": q(times, 50),
            "solve_time_ms_p99": q(times, 99),
            "solve_time_ms_max": q(times, 100),
            "solve_cpu_ms_median": q(cpu, 50),
            "solve_cpu_ms_p99": q(cpu, 99),
            "solve_cpu_ms_max": q(cpu, 100),
        }

    # -- control law ------------------------------------------------------------------------------

    def _advance(self, step: LQRStep, demand: np.ndarray, sat: np.ndarray) -> None:
        """The LQR's integrator and time update; keeps the applied commands (``command``)."""
        super()._advance(step, demand, sat)
        self.command = sat.copy()

    def _preview(self, step: LQRStep) -> tuple[np.ndarray, np.ndarray]:
        """(N, nr) shift of the initial rates and (N, (H + 1) nr) reference trajectory R."""
        n, horizon = step.dev.shape[0], self.config.horizon_steps
        nr = len(self.qps[0].qp.tracked)
        traj = np.zeros((n, horizon + 1, nr))
        if self.hover:  # the hover tilt reference is zero
            return traj[:, 0], traj.reshape(n, -1)
        ctx, dt = self.context, self.context.control_dt_s
        ref = ctx.field(step.obs, "reference_rad")
        wr = self.w_ref
        rf, rr = self.ref_f.copy(), self.ref_rate.copy()
        euler, rates = [rf], [rr]
        for _ in range(horizon):  # the prefilter of _measure run ahead, the reference held
            acc = wr * wr * (ref - rf) - 2.0 * wr * rr
            rr = np.clip(rr + dt * acc, -self.max_ref_rate, self.max_ref_rate)
            rf = rf + dt * rr
            euler.append(rf)
            rates.append(rr)
        euler_k = np.stack(euler, axis=1)  # (N, H + 1, 3)
        a = Rotation.from_euler("ZYX", euler_k.reshape(-1, 3)[:, ::-1]).as_rotvec()
        a = a.reshape(n, horizon + 1, 3)
        traj[:, :, :3] = a - a[:, :1]
        if self.config.rate_reference:
            w = euler_rates_to_body(euler_k.reshape(-1, 3), np.stack(rates, 1).reshape(-1, 3))
            traj[:, :, 3:] = w.reshape(n, horizon + 1, 3)
        return traj[:, 0], traj.reshape(n, -1)

    def _bounds(self, point: _PointQP, u0: np.ndarray, d: np.ndarray, soft: np.ndarray):
        """(l, u) of the QP's rows for one vehicle (``_PointQP`` layout)."""
        nb = point.nb
        low, high = self._box_low - u0, self._box_high - u0
        t = self._thr
        floor = throttle_of_fraction(
            self.config.min_thrust_ratio * thrust_fraction(u0[t], self.limits.expo),
            self.limits.expo,
        )
        low[t] = min(float(floor), 1.0) - u0[t]
        parts_l, parts_u = [np.tile(low, nb)], [np.tile(high, nb)]
        if point.angles.size:
            apothem = self.limits.cone_rad * math.cos(math.pi / self.config.cone_faces)
            c = np.cos(point.angles) * u0[0] + np.sin(point.angles) * u0[1]
            parts_l.append(np.tile(-apothem - c, nb))
            parts_u.append(np.tile(apothem - c, nb))
        servo = self._servo
        step = self._rate_step[servo]
        first = d - u0[servo]
        rl = np.tile(-step, nb)
        ru = np.tile(step, nb)
        rl[: len(servo)] += first
        ru[: len(servo)] += first
        parts_l.append(rl)
        parts_u.append(ru)
        bound = np.tile(point.soft_bound, len(point.qp.soft_steps))
        parts_l += [np.full(point.n_soft, -_INF), -bound - soft, np.zeros(point.ns)]
        parts_u += [bound - soft, np.full(point.n_soft, _INF), np.full(point.ns, _INF)]
        return np.concatenate(parts_l), np.concatenate(parts_u)

    def _control(self, step: LQRStep) -> tuple[np.ndarray, np.ndarray]:
        """(demand, command): the unconstrained MPC's first move and the QP's (module doc)."""
        n = step.dev.shape[0]
        shift, traj = self._preview(step)
        x0 = step.dev.copy()
        if self.config.rate_reference and not self.hover:
            x0[:, self._rates] -= shift[:, 3:]
        # Nearest design point (the trims are blended as in the LQR).
        point_index = np.clip(step.k + (step.wk >= 0.5), 0, len(self.qps) - 1)
        u_lqr = None
        demand = np.empty((n, len(step.u0[0])))
        command = np.empty_like(demand)
        times, cpu, iters = np.empty(n), np.empty(n), np.empty(n)
        for i in range(n):
            j = int(point_index[i])
            point = self.qps[j]
            qp = point.qp
            grad = qp.grad_x @ x0[i] + qp.grad_r @ traj[i]
            demand[i] = step.u0[i] - (point.kx @ x0[i] + point.kr @ traj[i])
            soft = qp.soft_x @ x0[i] + qp.soft_r @ traj[i]
            lo, up = self._bounds(point, step.u0[i], self.d[i], soft)
            q = np.concatenate([grad, point.q_slack])
            start, start_cpu = time.perf_counter(), time.thread_time()
            solver = self._solvers[i][j]
            solver.update(q=q, l=lo, u=up)
            if self._last_xy[i] is None:  # no solution of this row yet: the unconstrained one
                x = np.concatenate([-point.hessian_inv @ grad, np.zeros(point.ns)])
                solver.warm_start(x=x, y=np.zeros(point.A.shape[0]))
            elif self._last_point[i] != j:
                solver.warm_start(x=self._last_xy[i][0], y=self._last_xy[i][1])
            result = solver.solve(raise_error=False)
            times[i] = time.perf_counter() - start
            cpu[i] = time.thread_time() - start_cpu
            iters[i] = result.info.iter
            self._last_point[i] = j
            self._last_xy[i] = (result.x.copy(), result.y.copy())  # also a failed iterate
            status = result.info.status_val
            if status == osqp.SolverStatus.OSQP_SOLVED_INACCURATE:
                self._inaccurate += 1  # within 10 eps at max_iter: used, and counted
            if status in _USABLE:
                command[i] = step.u0[i] + result.x[: point.m]
                if np.any(result.x[point.nv :] > self.config.soft_active_tolerance):
                    self._soft += 1
            else:  # fall back to the LQR law (limited by _saturate)
                self._failed += 1
                status = str(result.info.status)
                self._failures[status] = self._failures.get(status, 0) + 1
                if u_lqr is None:
                    u_lqr = super()._control(step)[1]
                command[i] = u_lqr[i]
        self._solves += n
        self._times_s.append(times)
        self._cpu_s.append(cpu)
        self._iters.append(iters)
        return demand, command
