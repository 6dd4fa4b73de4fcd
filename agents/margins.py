"""Stability margins of the baselines, loop by loop, at the design points (python-control).

Both controllers are linear where their limits are not reached, so at each design point the
loop is the discrete plant of ``tvc_gym.agents.lqr_design`` (ZOH at the control step, servo lag, the
one-step servo delay, rotor spool) closed by the controller's linear part:

- PID: per axis ``alpha = K_r (-K_a a - w) + I - D`` with the integrator and the filtered
  derivative as controller states and ``u = B^-1 alpha`` (throttle held at trim: its energy loop
  is an order of magnitude slower); measurements are the true attitude and rates (the AHRS is
  not part of the linear loop);
- LQR: the Kalman filter, the integrators and the gain, with its own copy of the commands in
  flight (the filter and the ``d`` feedback use what the controller *sent*).

Breaking the loop at one actuator input (gimbal pitch, gimbal yaw, canard roll, throttle) with
the other loops closed gives a SISO loop transfer ``L_i(z) = -r_i / v_i`` (``v_i`` injected in
place of the controller's output ``r_i``). ``control.stability_margins`` on its frequency
response (4000 log-spaced frequencies up to Nyquist) gives the gain margin, phase margin and
crossovers; the delay margin is the smallest ``((angle L(w_c) + 180 deg) mod 360 deg) / w_c``
over the gain crossovers (the added lag at which ``L`` reaches -1: ``PM / w_c`` for a positive
phase margin). A gain margin below 1 (negative dB) is a gain-*reduction* margin: the loop is
conditionally stable (an open-loop unstable plant needs a minimum gain), as the pitch loop of
these airframes is.

``python -m tvc_gym.agents.margins`` prints the table of ``docs/baselines.md``.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import control
import numpy as np

from tvc_gym.agents.lqr_design import LQRPointDesign
from tvc_gym.agents.pid_gains import PIDGains

__all__ = [
    "LoopMargins",
    "closed_loop_eigenvalues",
    "lqr_loops",
    "margins_of",
    "pid_loops",
]

CHANNEL_NAMES = ("gimbal_pitch", "gimbal_yaw", "canard_roll", "throttle")


@dataclass(frozen=True)
class LoopMargins:
    """Margins of one loop broken at one actuator input.

    Attributes:
        channel: Actuator channel name.
        gain_margin_db: Smallest gain margin [dB] (inf: none).
        phase_margin_deg: Smallest phase margin [deg] (inf: no gain crossover).
        crossover_rad_s: Gain-crossover frequency of that phase margin [rad/s].
        delay_margin_s: Smallest delay that brings the loop to -1 at a gain crossover [s].
    """

    channel: str
    gain_margin_db: float
    phase_margin_deg: float
    crossover_rad_s: float
    delay_margin_s: float


@dataclass(frozen=True)
class LinearLoop:
    """A discrete plant and controller in state-space form (controller: y -> u)."""

    Ap: np.ndarray
    Bp: np.ndarray
    Cp: np.ndarray
    Ac: np.ndarray
    Bc: np.ndarray
    Cc: np.ndarray
    Dc: np.ndarray
    channels: tuple[int, ...]
    dt_s: float

    def closed(self) -> np.ndarray:
        """Closed-loop state matrix ``[x_p; x_c]``."""
        a = self.Ap + self.Bp @ self.Dc @ self.Cp
        return np.block([[a, self.Bp @ self.Cc], [self.Bc @ self.Cp, self.Ac]])

    def broken(self, k: int) -> control.StateSpace:
        """SISO loop transfer ``L_k = -r_k / v_k`` with the loop broken at input k."""
        m = self.Bp.shape[1]
        e = np.zeros((m, 1))
        e[k] = 1.0
        s = np.eye(m) - e @ e.T
        a = np.block(
            [[self.Ap + self.Bp @ s @ self.Dc @ self.Cp, self.Bp @ s @ self.Cc],
             [self.Bc @ self.Cp, self.Ac]]
        )  # fmt: skip
        b = np.vstack([self.Bp @ e, np.zeros((self.Ac.shape[0], 1))])
        c = -np.hstack([e.T @ self.Dc @ self.Cp, e.T @ self.Cc])
        return control.ss(a, b, c, np.zeros((1, 1)), self.dt_s)


def _plant(design: LQRPointDesign):
    """Plant [x; d] with inputs (used channels) and the servo delay."""
    n, nd = design.n, len(design.servo_channels)
    m = len(design.channels)
    servo = list(design.servo_channels)
    other = [k for k in range(m) if k not in servo]
    a = np.zeros((n + nd, n + nd))
    b = np.zeros((n + nd, m))
    a[:n, :n] = design.Ad
    a[:n, n:] = design.Bd[:, servo]
    b[:n, other] = design.Bd[:, other]
    b[n:, servo] = np.eye(nd)
    return a, b


def lqr_loops(design: LQRPointDesign) -> LinearLoop:
    """The LQR loop at one design point (module docstring)."""
    n, nd, nz = design.n, len(design.servo_channels), len(design.tracked)
    m = len(design.channels)
    servo = list(design.servo_channels)
    other = [k for k in range(m) if k not in servo]
    ap, bp = _plant(design)
    p = design.C.shape[0]
    cp = np.hstack([design.C, np.zeros((p, nd))])  # the plant's measurements
    kx, kd, kz = design.K[:, :n], design.K[:, n : n + nd], design.K[:, n + nd :]
    lc = design.L @ design.C
    leak = design.A[n + nd :, n + nd :]
    # Controller states [x_pred (n); d_c (nd); z (nz)], input y (p).
    # x_hat = (I - L C) x_pred + L y; u = -kx x_hat - kd d_c - kz z.
    nc = n + nd + nz
    cc = np.zeros((m, nc))
    cc[:, :n] = -kx @ (np.eye(n) - lc)
    cc[:, n : n + nd] = -kd
    cc[:, n + nd :] = -kz
    dc = -kx @ design.L
    ac = np.zeros((nc, nc))
    bc = np.zeros((nc, p))
    xhat_pred = np.eye(n) - lc
    ac[:n, :n] = design.Ad @ xhat_pred
    ac[:n, n : n + nd] = design.Bd[:, servo]
    ac[:n] += design.Bd[:, other] @ cc[other]
    bc[:n] = design.Ad @ design.L + design.Bd[:, other] @ dc[other]
    ac[n : n + nd] = cc[servo]
    bc[n : n + nd] = dc[servo]
    att_rows = [design.measurements.index(design.states[i]) for i in design.tracked]
    ac[n + nd :, n + nd :] = leak
    bc[n + nd :, att_rows] = design.dt_s * np.eye(nz)
    return LinearLoop(ap, bp, cp, ac, bc, cc, dc, design.channels, design.dt_s)


def pid_loops(design: LQRPointDesign, gains: PIDGains, hover: bool) -> LinearLoop:
    """The PID loop at one design point (module docstring); ``design`` supplies the plant.

    Measurements ``y = [a_e (k); w (k); h; h'; dV]``: attitude (hover: minus the tilt the
    velocity loop asks for, ``(0, K_v w, -K_v v) / g``), rates, altitude, climb rate (exact:
    ``h' = A[h, :] x``, the climb filter's lag left out), airspeed deviation ``(u0 du + w0 dw) /
    V0`` (the air-data estimate is exact to first order in still air). Throttle: the energy,
    airspeed or hover altitude law with its integrator; limits and the thrust floor inactive.
    """
    n, nd = design.n, len(design.servo_channels)
    m = len(design.channels)
    dt = design.dt_s
    ap, bp = _plant(design)
    names = design.states
    model = design.point.model
    axes = (1, 2) if hover else (0, 1, 2)
    k = len(axes)
    att = [names.index(("att_x_rad", "att_y_rad", "att_z_rad")[a]) for a in axes]
    rate = [names.index(("p_rad_s", "q_rad_s", "r_rad_s")[a]) for a in axes]
    iu, iv, iw = (names.index(s) for s in ("u_m_s", "v_m_s", "w_m_s"))
    ih = names.index("altitude_m")
    sub = [model.state_names.index(s) for s in names]
    cp = np.zeros((2 * k + 3, n + nd))
    cp[np.arange(k), att] = 1.0
    if hover:  # a_e = a - tilt command of the velocity loop
        kv = gains.hover.velocity_rad_s / 9.80665
        cp[0, iw] -= kv
        cp[1, iv] += kv
    cp[k + np.arange(k), rate] = 1.0
    cp[2 * k, ih] = 1.0
    cp[2 * k + 1, :n] = model.A[model.state_names.index("altitude_m"), sub]
    u0, _, w0 = design.point.trim.state[3:6]
    speed = float(np.hypot(u0, w0))
    if speed > 1e-3:
        cp[2 * k + 2, iu], cp[2 * k + 2, iw] = u0 / speed, w0 / speed
    b = design.point.effectiveness
    if hover:
        inv = np.zeros((3, 3))
        inv[:2, 1:] = np.linalg.inv(b[1:, :2])
    else:
        inv = np.linalg.inv(b)
    g = (gains.roll, gains.pitch, gains.yaw)
    ka = np.array([g[a].attitude_rad_s for a in axes])
    kr = np.array([g[a].rate_rad_s for a in axes])
    ki = kr * np.array([g[a].integral_rad_s for a in axes])
    kd = kr * np.array([g[a].derivative_s for a in axes])
    tf = gains.derivative_filter_s
    p = cp.shape[0]
    # Controller states [I (k); D (k); w_prev (k); I_t].
    # err = -ka a - w; alpha = kr err + I + D_new, D_new = (tf D - kd (w - w_prev)) / (tf + dt).
    nc = 3 * k + 1
    ac = np.zeros((nc, nc))
    bc = np.zeros((nc, p))
    ia, idd, iw_, it = slice(0, k), slice(k, 2 * k), slice(2 * k, 3 * k), 3 * k
    ya, yw = slice(0, k), slice(k, 2 * k)
    f = tf / (tf + dt)
    ac[ia, ia] = np.eye(k)
    bc[ia, ya] = dt * np.diag(-ki * ka)
    bc[ia, yw] = dt * np.diag(-ki)
    ac[idd, idd] = f * np.eye(k)
    ac[idd, iw_] = np.diag(kd / (tf + dt))
    bc[idd, yw] = -np.diag(kd / (tf + dt))
    bc[iw_, yw] = np.eye(k)
    c_alpha = np.zeros((k, nc))
    c_alpha[:, ia] = np.eye(k)
    c_alpha[:, idd] = f * np.eye(k)
    c_alpha[:, iw_] = np.diag(kd / (tf + dt))
    d_alpha = np.zeros((k, p))
    d_alpha[:, ya] = np.diag(-kr * ka)
    d_alpha[:, yw] = np.diag(-kr - kd / (tf + dt))
    full_c = np.zeros((3, nc))
    full_d = np.zeros((3, p))
    full_c[list(axes)] = c_alpha
    full_d[list(axes)] = d_alpha
    defl_c, defl_d = inv @ full_c, inv @ full_d
    # Throttle: err_t (a row over y), accel = K err_t + I_t, throttle = accel / eff.
    t = gains.throttle
    err_t = np.zeros(p)
    h, hdot, dv = 2 * k, 2 * k + 1, 2 * k + 2
    if hover:
        err_t[hdot], err_t[h] = -1.0, -t.altitude_rad_s
        kt, wi, eff = t.vertical_speed_rad_s, t.vertical_integral_rad_s, None
        eff = design.point.throttle_effectiveness()
    elif t.mode == "altitude":
        err_t[h] = -t.altitude_rad_s
        err_t[dv] = -t.altitude_rad_s * t.speed_weight * speed / 9.80665
        err_t[hdot] = -1.0
        kt, wi = t.vertical_speed_rad_s, t.vertical_integral_rad_s
        eff = design.point.climb_effectiveness()
    else:
        err_t[dv] = -1.0
        kt, wi = t.airspeed_rad_s, t.airspeed_integral_rad_s
        eff = design.point.throttle_effectiveness()
    ac[it, it] = 1.0
    bc[it] = dt * kt * wi * err_t
    cc = np.zeros((m, nc))
    dc = np.zeros((m, p))
    for j, ch in enumerate(design.channels):
        if ch < 3:
            cc[j] = defl_c[ch]
            dc[j] = defl_d[ch]
        else:
            cc[j, it] = 1.0 / eff
            dc[j] = kt * err_t / eff
    return LinearLoop(ap, bp, cp, ac, bc, cc, dc, design.channels, dt)


def margins_of(loop: LinearLoop, channels: tuple[int, ...] | None = None) -> list[LoopMargins]:
    """Margins of each loop (``channels``: indices into ``loop.channels``; default all)."""
    nyquist = np.pi / loop.dt_s
    omega = np.logspace(-2, np.log10(nyquist * 0.999), 4000)
    out = []
    for k in range(len(loop.channels)) if channels is None else channels:
        sys = loop.broken(k)
        resp = sys.frequency_response(omega)
        mag, phase = np.abs(resp.complex).ravel(), np.unwrap(np.angle(resp.complex).ravel())
        gm, pm, _, _, wgc, _ = control.stability_margins((mag, phase * 180 / np.pi, omega),
                                                         returnall=True)  # fmt: skip
        gm, pm, wgc = np.atleast_1d(gm), np.atleast_1d(pm), np.atleast_1d(wgc)
        gm_db = float(20 * np.log10(gm[np.argmin(np.abs(np.log(gm)))])) if gm.size else np.inf
        name = CHANNEL_NAMES[loop.channels[k]]
        if not pm.size:
            out.append(LoopMargins(name, gm_db, np.inf, np.nan, np.inf))
            continue
        j = int(np.argmin(np.abs(pm)))
        # A delay tau adds phase lag w tau; the loop reaches -1 at a crossover when the lag
        # equals (angle(L) + 180 deg) mod 360 deg, whether or not L is open-loop stable.
        lag = np.mod(np.radians(pm), 2.0 * np.pi)
        delay = float(np.min(lag / np.maximum(wgc, 1e-12)))
        out.append(LoopMargins(name, gm_db, float(pm[j]), float(wgc[j]), delay))
    return out


def closed_loop_eigenvalues(loop: LinearLoop) -> np.ndarray:
    """Eigenvalues of the closed loop (discrete: stable inside the unit circle)."""
    return np.linalg.eigvals(loop.closed())


def _table(vehicle: str, task: str) -> list[str]:
    from tvc_gym.agents.base import ControlContext
    from tvc_gym.agents.lqr import LQRController
    from tvc_gym.agents.pid import PIDController
    from tvc_gym.envs.config import default_fields, load_env_config
    from tvc_gym.envs.layout import ObservationLayout

    cfg = load_env_config(task, {"vehicle": vehicle})
    layout = ObservationLayout.build(
        default_fields(cfg),
        cfg.observation.source,
        ("gimbal_pitch", "gimbal_yaw", "roll", "throttle"),
    )
    ctx = ControlContext.from_config(cfg, layout)
    lqr = LQRController(ctx)
    pid = PIDController(ctx)
    hover = task == "hover"
    rows = []
    for design in lqr.designs:
        v = design.point.trim.airspeed_m_s
        for name, loop in (
            ("PID", pid_loops(design, pid.gains, hover)),
            ("LQR", lqr_loops(design)),
        ):
            rho = float(np.abs(closed_loop_eigenvalues(loop)).max())
            for mg in margins_of(loop):
                rows.append(
                    f"| {vehicle} | {task} | {v:.0f} | {name} | {mg.channel} | "
                    f"{mg.gain_margin_db:+.1f} | {mg.phase_margin_deg:.1f} | "
                    f"{mg.crossover_rad_s:.2f} | {1e3 * mg.delay_margin_s:.0f} | {rho:.5f} |"
                )
    return rows


def main(argv=None) -> None:
    """Print the margins table (markdown)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicle", nargs="+", default=["tvc_av", "tvc_av_estimated"])
    parser.add_argument("--task", nargs="+", default=["attitude_tracking", "hover"])
    args = parser.parse_args(argv)
    print("| vehicle | task | V [m/s] | controller | loop | GM [dB] | PM [deg] | w_c [rad/s] | "
          "delay margin [ms] | max abs eig (closed loop) |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    for vehicle in args.vehicle:
        for task in args.task:
            for row in _table(vehicle, task):
                print(row)


if __name__ == "__main__":
    main()
