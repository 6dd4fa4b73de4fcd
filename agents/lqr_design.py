"""LQR design at one trim: discrete model with the servo delay, integral action, Kalman filter.

From a design point (``tvc_gym.agents.schedule``) with its continuous model (body velocities, rates,
body-axis attitude, altitude, first-order servo states, rotor speed; inputs gimbal pitch, gimbal
yaw, canard roll, throttle):

1. **Discretize** at the control step ``T`` with a zero-order hold (the env holds each action for
   one control step): ``Ad = expm(A T)``, ``Bd = int_0^T expm(A s) ds B`` (Van Loan,
   ``scipy.signal.cont2discrete``).
2. **Servo delay.** The servos see their command one transport delay late; with the delay equal
   to the control step (10 ms for both presets) the delay is exactly one sample: the previous
   servo commands ``d_k = u_{k-1}`` are states, ``x+ = Ad x + Bd_s d + Bd_t u_t``, ``d+ = u_s``.
   Delays that are not a whole number of control steps are rounded (``notes``).
3. **Integral action** on the tracked attitude errors (roll, pitch, yaw; hover: the two tilts):
   ``z+ = z + T (a - a_ref)``. In hover the integrators leak (``z+ = (1 - T / T_leak) z + ...``):
   with no aerodynamic force, the thrust line through the pivot ties the horizontal momentum to
   the tilt integral and the angular momentum, ``m v_h - T int(tilt) + I q / l = const``, a
   mode no input can move; a pure integrator on the tilt next to velocity feedback would make
   the problem unstabilizable (the DARE has no solution).
4. **Weights** by Bryson's rule, ``Q = diag(1 / x_max^2)``, ``R = diag(1 / u_max^2)``, with the
   maxima of ``LQRWeights``; the discrete problem uses ``Q T`` and ``R T`` (FIDELITY 6.1 step 6)
   and ``K`` solves the DARE (``scipy.linalg.solve_discrete_are``; ``control.dlqr`` gives the same).
5. **Kalman filter** (steady state, current-estimate form) for the states the env does not observe
   (body velocities, servo positions, rotor speed): measurements are the attitude, the body
   rates, the airspeed reading (the axial pitot: ``k_cas u``; ``true``: ``V``) and the altitude
   (hover: the GPS-like NED velocity in body axes instead of the airspeed); process noise is
   turbulence entering as air-velocity disturbances through the velocity columns of A, plus a
   small angular-acceleration noise. ``L`` solves the dual DARE.

The closed loop (plant + delay + integrators + filter + gain) is returned as one matrix so its
eigenvalues can be checked at every schedule point (``closed_loop_matrix``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import Field
from scipy.linalg import solve_discrete_are
from scipy.signal import cont2discrete

from tvc_gym.agents.schedule import DesignPoint
from tvc_gym.config.base import FrozenModel
from tvc_gym.physics.atmosphere import atmosphere_scalar

__all__ = ["LQRPointDesign", "LQRWeights", "design_point"]

RHO0_KG_M3 = 1.225


class LQRWeights(FrozenModel):
    """Bryson maxima of the LQR and noise levels of its Kalman filter."""

    attitude_deg: tuple[float, float, float] = Field(
        (4.0, 3.0, 3.0), description="[deg] roll, pitch, yaw attitude error"
    )
    rate_deg_s: tuple[float, float, float] = Field(
        (30.0, 30.0, 30.0), description="[deg/s] body rates p, q, r"
    )
    integral_deg_s: tuple[float, float, float] = Field(
        (4.0, 3.0, 3.0), description="[deg s] integrated attitude error"
    )
    velocity_m_s: float = Field(3.0, gt=0.0, le=100.0, description="[m/s] u, v, w")
    altitude_m: float = Field(10.0, gt=0.0, le=1e4, description="[m] altitude")
    gimbal_deg: float = Field(6.0, gt=0.0, le=45.0, description="[deg] gimbal deflection")
    canard_deg: float = Field(10.0, gt=0.0, le=45.0, description="[deg] canard roll deflection")
    throttle: float = Field(0.15, gt=0.0, le=1.0, description="[-] throttle")
    gust_m_s: float = Field(1.5, gt=0.0, le=20.0, description="[m/s] process: air velocity")
    gust_time_s: float = Field(1.0, gt=0.0, le=100.0, description="[s] its correlation time")
    angular_noise_rad_s2: float = Field(0.5, gt=0.0, le=100.0, description="[rad/s^2] process")
    attitude_noise_deg: float = Field(0.5, gt=0.0, le=30.0, description="[deg] measurement")
    rate_noise_deg_s: float = Field(0.3, gt=0.0, le=30.0, description="[deg/s] measurement")
    airspeed_noise_m_s: float = Field(0.3, gt=0.0, le=30.0, description="[m/s] measurement")
    altitude_noise_m: float = Field(0.5, gt=0.0, le=100.0, description="[m] measurement")
    velocity_noise_m_s: float = Field(0.1, gt=0.0, le=30.0, description="[m/s] GPS (hover)")
    hover_integral_leak_s: float = Field(
        20.0,
        gt=0.0,
        le=1e4,
        description="[s] hover: time constant of the tilt integrators' leak (see module docstring)",
    )


@dataclass(frozen=True, eq=False)
class LQRPointDesign:
    """The design at one point (module docstring). Matrices act on deviations from the trim.

    Attributes:
        point: The design point.
        states: Names of the model states x (n).
        servo_channels: Indices into the four channels of the delayed (servo) inputs.
        channels: Indices into the four channels of the inputs used (m).
        tracked: Indices into x of the integrated attitude states.
        Ad: (n, n), Bd: (n, m) discrete plant.
        A: (N, N), B: (N, m) augmented [x; d; z] model.
        K: (m, N) LQR gain, ``u = u0 - K [x; d; z]``.
        L: (n, p) Kalman gain (current estimate), C: (p, n) measurement matrix.
        measurements: Names of the p measurements.
        x0: (n,) trim values of x (velocities [m/s], rates, attitude 0, altitude, servo, rotor).
        u0: (m,) trim inputs.
        dt_s: Control step [s].
        Qd: (N, N), Rd: (m, m) discrete LQR weights (``Q T``, ``R T``).
        W: (n, n), V: (p, p) Kalman process and measurement noise covariances; P: (n, n) the
            filter's steady prediction covariance.
        notes: Remarks (rounded delays).
    """

    point: DesignPoint
    states: tuple[str, ...]
    servo_channels: tuple[int, ...]
    channels: tuple[int, ...]
    tracked: tuple[int, ...]
    Ad: np.ndarray
    Bd: np.ndarray
    A: np.ndarray
    B: np.ndarray
    K: np.ndarray
    L: np.ndarray
    C: np.ndarray
    measurements: tuple[str, ...]
    x0: np.ndarray
    u0: np.ndarray
    dt_s: float
    Qd: np.ndarray
    Rd: np.ndarray
    W: np.ndarray
    V: np.ndarray
    P: np.ndarray
    notes: tuple[str, ...] = ()

    @property
    def n(self) -> int:
        """Model states."""
        return len(self.states)

    def closed_loop_matrix(self) -> np.ndarray:
        """Closed loop of plant, delay, integrators, Kalman filter and LQR gain (2n + d + z).

        State ``[x; d; z; x_hat]``: the plant ``x+ = Ad x + Bd u`` with ``u = -K [x_hat; d; z]``
        and the filter ``x_hat = x_pred + L (C x - C x_pred)``, ``x_pred+ = Ad x_hat + Bd u``
        (measurement noise and references zero).
        """
        n, nd = self.n, len(self.servo_channels)
        nz = len(self.tracked)
        m = len(self.channels)
        kx, kd, kz = self.K[:, :n], self.K[:, n : n + nd], self.K[:, n + nd :]
        # Express everything with the predicted estimate xp as state: x_hat = (I - LC) xp + LC x.
        lc = self.L @ self.C
        xhat_x, xhat_p = lc, np.eye(n) - lc
        size = 2 * n + nd + nz
        ix, idd, iz, ip = (
            slice(0, n),
            slice(n, n + nd),
            slice(n + nd, n + nd + nz),
            slice(n + nd + nz, size),
        )
        # u = -(kx x_hat + kd d + kz z) as a row block over the full state.
        u = np.zeros((m, size))
        u[:, ix] = -kx @ xhat_x
        u[:, ip] = -kx @ xhat_p
        u[:, idd] = -kd
        u[:, iz] = -kz
        servo = list(self.servo_channels)
        other = [k for k in range(m) if k not in servo]
        bd_s = self.Bd[:, servo]
        bd_o = self.Bd[:, other]
        out = np.zeros((size, size))
        out[ix, ix] = self.Ad
        out[ix, idd] = bd_s
        out[ix] += bd_o @ u[other]
        out[idd] = u[servo]
        out[iz, iz] = self.A[n + nd :, n + nd :]
        out[iz, ix] = self.dt_s * np.eye(n)[list(self.tracked)]
        # Predicted estimate: xp+ = Ad x_hat + Bd_s d + Bd_o u_o.
        out[ip, ix] = self.Ad @ xhat_x
        out[ip, ip] = self.Ad @ xhat_p
        out[ip, idd] = bd_s
        out[ip] += bd_o @ u[other]
        return out


def _states(point: DesignPoint, hover: bool) -> list[str]:
    names = list(point.model.state_names)
    if hover:  # roll (att_x, p) and the canards have no authority at zero airspeed
        drop = {"p_rad_s", "att_x_rad", "canard_roll_servo_rad"}
        names = [s for s in names if s not in drop]
    return names


def design_point(
    point: DesignPoint,
    weights: LQRWeights,
    dt_s: float,
    source: str,
    hover: bool,
) -> LQRPointDesign:
    """The LQR and Kalman design at one point (module docstring)."""
    model = point.model
    names = _states(point, hover)
    channels = (0, 1, 3) if hover else (0, 1, 2, 3)
    si = [model.state_names.index(s) for s in names]
    a = model.A[np.ix_(si, si)]
    b = model.B[np.ix_(si, list(channels))]
    n, m = len(names), len(channels)
    ad, bd, *_ = cont2discrete((a, b, np.eye(n), np.zeros((n, m))), dt_s, method="zoh")
    params = point.trim.params[0]
    notes = []
    delays = np.asarray(params["servo_delay_s"])[[0, 1, 2]]
    if np.any(np.abs(delays / dt_s - 1.0) > 1e-6):
        notes.append(f"servo delays {delays} s modelled as one control step of {dt_s} s")
    servo = tuple(k for k, c in enumerate(channels) if c != 3)
    other = [k for k in range(m) if k not in servo]
    att = [names.index(s) for s in (("att_y_rad", "att_z_rad") if hover else
                                    ("att_x_rad", "att_y_rad", "att_z_rad"))]  # fmt: skip
    nd, nz = len(servo), len(att)
    size = n + nd + nz
    A = np.zeros((size, size))
    B = np.zeros((size, m))
    A[:n, :n] = ad
    A[:n, n : n + nd] = bd[:, list(servo)]
    B[:n, other] = bd[:, other]
    B[n : n + nd, list(servo)] = np.eye(nd)
    leak = 1.0 - dt_s / weights.hover_integral_leak_s if hover else 1.0
    A[n + nd :, n + nd :] = leak * np.eye(nz)
    A[n + nd :, :n] = dt_s * np.eye(n)[att]
    # Bryson weights.
    w = weights
    q = np.zeros(size)
    axes = (1, 2) if hover else (0, 1, 2)
    rate_names = ("p_rad_s", "q_rad_s", "r_rad_s")
    for k, axis in enumerate(axes):
        q[att[k]] = 1.0 / np.radians(w.attitude_deg[axis]) ** 2
        q[n + nd + k] = 1.0 / np.radians(w.integral_deg_s[axis]) ** 2
        q[names.index(rate_names[axis])] = 1.0 / np.radians(w.rate_deg_s[axis]) ** 2
    for s in ("u_m_s", "v_m_s", "w_m_s"):
        q[names.index(s)] = 1.0 / w.velocity_m_s**2
    q[names.index("altitude_m")] = 1.0 / w.altitude_m**2
    r_max = {0: np.radians(w.gimbal_deg), 1: np.radians(w.gimbal_deg),
             2: np.radians(w.canard_deg), 3: w.throttle}  # fmt: skip
    r = np.array([1.0 / r_max[c] ** 2 for c in channels])
    qd, rd = np.diag(q) * dt_s, np.diag(r) * dt_s
    p = solve_discrete_are(A, B, qd, rd)
    K = np.linalg.solve(rd + B.T @ p @ B, B.T @ p @ A)
    # Kalman filter on x (d and z are known exactly).
    C, meas, vmeas = _measurements(point, names, source, hover, w)
    air = [names.index(s) for s in ("u_m_s", "v_m_s", "w_m_s")]
    gust_var = w.gust_m_s**2 * 2.0 * dt_s / w.gust_time_s  # discrete white-noise equivalent
    g = -a[:, air] * dt_s  # an air-velocity disturbance acts like minus a body velocity
    qk = gust_var * g @ g.T
    for s in rate_names:
        if s in names:
            qk[names.index(s), names.index(s)] += (w.angular_noise_rad_s2 * dt_s) ** 2
    qk += 1e-10 * np.eye(n)
    pk = solve_discrete_are(ad.T, C.T, qk, np.diag(vmeas))
    L = pk @ C.T @ np.linalg.inv(C @ pk @ C.T + np.diag(vmeas))
    x0 = model.x0[si].copy()
    design = LQRPointDesign(
        point=point, states=tuple(names), servo_channels=servo, channels=channels,
        tracked=tuple(att), Ad=ad, Bd=bd, A=A, B=B, K=K, L=L, C=C, measurements=tuple(meas),
        x0=x0, u0=model.u0[list(channels)].copy(), dt_s=float(dt_s), Qd=qd, Rd=rd, W=qk,
        V=np.diag(vmeas), P=pk, notes=tuple(notes),
    )  # fmt: skip
    return design


def _measurements(point: DesignPoint, names: list[str], source: str, hover: bool, w):
    """Measurement matrix, names and noise variances (module docstring)."""
    n = len(names)
    rows, labels, var = [], [], []

    def add(label, row, sigma):
        rows.append(row)
        labels.append(label)
        var.append(sigma**2)

    for s in ("att_x_rad", "att_y_rad", "att_z_rad"):
        if s in names:
            add(s, np.eye(n)[names.index(s)], np.radians(w.attitude_noise_deg))
    for s in ("p_rad_s", "q_rad_s", "r_rad_s"):
        if s in names:
            add(s, np.eye(n)[names.index(s)], np.radians(w.rate_noise_deg_s))
    add("altitude_m", np.eye(n)[names.index("altitude_m")], w.altitude_noise_m)
    u, v, ww = point.trim.state[3:6]
    iu, iv, iw = (names.index(s) for s in ("u_m_s", "v_m_s", "w_m_s"))
    if hover:
        for k, s in enumerate(("u_m_s", "v_m_s", "w_m_s")):
            add(f"velocity_body[{k}]", np.eye(n)[names.index(s)], w.velocity_noise_m_s)
    elif source == "true":
        speed = float(np.sqrt(u * u + v * v + ww * ww))
        row = np.zeros(n)
        row[iu], row[iv], row[iw] = u / speed, v / speed, ww / speed
        add("airspeed_m_s", row, w.airspeed_noise_m_s)
    else:  # axial pitot: CAS(u) = u sqrt(rho / rho0) at these Mach numbers
        rho = atmosphere_scalar(point.trim.altitude_m, False)[2]
        row = np.zeros(n)
        row[iu] = np.sqrt(rho / RHO0_KG_M3)
        add("airspeed_m_s", row, w.airspeed_noise_m_s)
    return np.array(rows), labels, np.array(var)
