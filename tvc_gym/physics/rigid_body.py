"""6-DOF rigid-body equations of motion: flat, non-rotating Earth, constant mass (FIDELITY 3.1).

The 13-state block ``x = [position_ned (3), velocity_body (3), q_body_to_ned (4), omega_body (3)]``
is laid out by ``tvc_gym.physics.state`` (``POS_N`` .. ``OMEGA_R``)::

    p_n_dot     = C_bn(q) v_b
    v_b_dot     = F_b / m + C_bn(q)^T [0, 0, g] - omega x v_b
    q_dot       = 1/2 q (x) [0, omega]
    omega_dot   = J^-1 (M_b - omega x (J omega + h_r) - h_r_dot)

with F_b, M_b the external body-axis force (gravity excluded) and moment about the CG, J the full
inertia tensor about the CG (body axes) and h_r the rotor angular momentum (body axes; ``h_r_dot``
its rate relative to the body). ``rigid_body_derivative`` is the kernel the simulator calls at
every RK4 stage; ``propagate`` integrates the rigid body alone with constant loads.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import ArrayLike

from tvc_gym.physics.frames import (
    normalize_quaternion_inplace,
    quaternion_rate_scalar,
    rotate_body_to_ned,
    rotate_ned_to_body,
)
from tvc_gym.physics.integrators import (
    INTEGRATOR_RK4,
    axpy_into,
    euler_update,
    integrator_id,
    rk4_combine,
)
from tvc_gym.physics.jit import jit, jit_parallel
from tvc_gym.physics.state import (
    NX_RIGID,
    OMEGA_P,
    OMEGA_Q,
    OMEGA_R,
    POS_D,
    POS_E,
    POS_N,
    Q0,
    Q1,
    Q2,
    Q3,
    VEL_U,
    VEL_V,
    VEL_W,
)

QUATERNION_NORM_TOLERANCE = 1e-6  # |(|q| - 1)| accepted in a state given to ``propagate``


@jit
def rigid_body_derivative(
    x, fx, fy, fz, mx, my, mz, mass_kg, inertia, inertia_inv, gravity_m_s2,
    hx, hy, hz, hdx, hdy, hdz, out,
):  # fmt: skip
    """Time derivative of the 13-state rigid body (FIDELITY 3.1); no allocation.

    Args:
        x: 1-D state row, at least ``NX_RIGID`` entries (``state`` layout); q need not be exactly
            unit (RK4 stage points are not).
        fx: external force, body x [N], gravity excluded (it is added here along +z NED).
        fy: external force, body y [N].
        fz: external force, body z [N].
        mx: external moment about the CG, body x [N m].
        my: external moment about the CG, body y [N m].
        mz: external moment about the CG, body z [N m].
        mass_kg: vehicle mass [kg].
        inertia: (3, 3) inertia tensor J about the CG, body axes [kg m^2].
        inertia_inv: (3, 3) its inverse [1/(kg m^2)].
        gravity_m_s2: gravity magnitude along +z NED [m/s^2].
        hx: rotor angular momentum, body x [N m s].
        hy: rotor angular momentum, body y [N m s].
        hz: rotor angular momentum, body z [N m s].
        hdx: rate of the rotor angular momentum relative to the body, body x [N m].
        hdy: same, body y [N m].
        hdz: same, body z [N m].
        out: 1-D array; its first ``NX_RIGID`` entries receive dx/dt (other entries untouched).
    """
    q0 = x[Q0]
    q1 = x[Q1]
    q2 = x[Q2]
    q3 = x[Q3]
    u = x[VEL_U]
    v = x[VEL_V]
    w = x[VEL_W]
    p = x[OMEGA_P]
    q = x[OMEGA_Q]
    r = x[OMEGA_R]

    out[POS_N], out[POS_E], out[POS_D] = rotate_body_to_ned(q0, q1, q2, q3, u, v, w)

    gx, gy, gz = rotate_ned_to_body(q0, q1, q2, q3, 0.0, 0.0, gravity_m_s2)
    out[VEL_U] = fx / mass_kg + gx - (q * w - r * v)
    out[VEL_V] = fy / mass_kg + gy - (r * u - p * w)
    out[VEL_W] = fz / mass_kg + gz - (p * v - q * u)

    out[Q0], out[Q1], out[Q2], out[Q3] = quaternion_rate_scalar(q0, q1, q2, q3, p, q, r)

    # Total body angular momentum J omega + h_r; Euler's equation with the gyroscopic term.
    lx = inertia[0, 0] * p + inertia[0, 1] * q + inertia[0, 2] * r + hx
    ly = inertia[1, 0] * p + inertia[1, 1] * q + inertia[1, 2] * r + hy
    lz = inertia[2, 0] * p + inertia[2, 1] * q + inertia[2, 2] * r + hz
    tx = mx - (q * lz - r * ly) - hdx
    ty = my - (r * lx - p * lz) - hdy
    tz = mz - (p * ly - q * lx) - hdz
    out[OMEGA_P] = inertia_inv[0, 0] * tx + inertia_inv[0, 1] * ty + inertia_inv[0, 2] * tz
    out[OMEGA_Q] = inertia_inv[1, 0] * tx + inertia_inv[1, 1] * ty + inertia_inv[1, 2] * tz
    out[OMEGA_R] = inertia_inv[2, 0] * tx + inertia_inv[2, 1] * ty + inertia_inv[2, 2] * tz


@jit
def _step(x, f, m, mass_kg, inertia, inertia_inv, g, h, hd, dt, method, k1, k2, k3, k4, xs):
    """One fixed step of the rigid body with loads held constant, then renormalize q."""
    n = NX_RIGID
    rigid_body_derivative(
        x, f[0], f[1], f[2], m[0], m[1], m[2], mass_kg, inertia, inertia_inv, g,
        h[0], h[1], h[2], hd[0], hd[1], hd[2], k1,
    )  # fmt: skip
    if method == INTEGRATOR_RK4:
        axpy_into(x, k1, 0.5 * dt, xs, n)
        rigid_body_derivative(
            xs, f[0], f[1], f[2], m[0], m[1], m[2], mass_kg, inertia, inertia_inv, g,
            h[0], h[1], h[2], hd[0], hd[1], hd[2], k2,
        )  # fmt: skip
        axpy_into(x, k2, 0.5 * dt, xs, n)
        rigid_body_derivative(
            xs, f[0], f[1], f[2], m[0], m[1], m[2], mass_kg, inertia, inertia_inv, g,
            h[0], h[1], h[2], hd[0], hd[1], hd[2], k3,
        )  # fmt: skip
        axpy_into(x, k3, dt, xs, n)
        rigid_body_derivative(
            xs, f[0], f[1], f[2], m[0], m[1], m[2], mass_kg, inertia, inertia_inv, g,
            h[0], h[1], h[2], hd[0], hd[1], hd[2], k4,
        )  # fmt: skip
        rk4_combine(x, k1, k2, k3, k4, dt, n)
    else:
        euler_update(x, k1, dt, n)
    normalize_quaternion_inplace(x, Q0)


@jit_parallel
def _propagate_batch(
    x, force, moment, mass, inertia, inertia_inv, g, h, hd, dt, steps, method, save, history
):
    """Advance every row of ``x`` (N, 13) in place by ``steps`` steps; optionally fill history."""
    n_vehicles = x.shape[0]
    # Scratch allocated once per call, one row per vehicle (no allocation inside the loops).
    k1 = np.empty((n_vehicles, NX_RIGID))
    k2 = np.empty((n_vehicles, NX_RIGID))
    k3 = np.empty((n_vehicles, NX_RIGID))
    k4 = np.empty((n_vehicles, NX_RIGID))
    xs = np.empty((n_vehicles, NX_RIGID))
    for i in numba.prange(n_vehicles):
        xi = x[i]
        for s in range(steps):
            _step(
                xi, force[i], moment[i], mass[i], inertia[i], inertia_inv[i], g, h[i], hd[i],
                dt, method, k1[i], k2[i], k3[i], k4[i], xs[i],
            )  # fmt: skip
            if save:
                for j in range(NX_RIGID):
                    history[s + 1, i, j] = xi[j]


@jit
def _derivative_batch(x, force, moment, mass, inertia, inertia_inv, g, h, hd, out):
    for i in range(x.shape[0]):
        f = force[i]
        m = moment[i]
        rigid_body_derivative(
            x[i], f[0], f[1], f[2], m[0], m[1], m[2], mass[i], inertia[i], inertia_inv[i], g,
            h[i, 0], h[i, 1], h[i, 2], hd[i, 0], hd[i, 1], hd[i, 2], out[i],
        )  # fmt: skip


# ------------------------------------------------------------------------------------------------
# Public numpy API: validation, broadcasting, then one call of a compiled driver.


def _finite(a: np.ndarray, name: str) -> np.ndarray:
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite (no NaN or inf)")
    return a


def _rows(a, trailing: tuple[int, ...], n: int, name: str) -> np.ndarray:
    """Broadcast ``a`` of shape ``trailing`` or ``(n, *trailing)`` to a contiguous float64 batch."""
    arr = np.asarray(a, dtype=np.float64)
    if arr.shape == trailing:
        arr = np.broadcast_to(arr, (n, *trailing))
    elif arr.shape != (n, *trailing):
        one = str(trailing) if trailing else "a scalar"
        raise ValueError(f"{name} must be {one} or shape {(n, *trailing)}, got shape {arr.shape}")
    return np.ascontiguousarray(_finite(arr, name))


def _prepare(state, force, moment, mass, inertia, gravity, rotor_h, rotor_hd):
    """Validate and broadcast the inputs shared by ``derivative`` and ``propagate``."""
    x = np.asarray(state, dtype=np.float64)
    single = x.ndim == 1
    if x.shape[-1:] != (NX_RIGID,) or x.ndim not in (1, 2):
        raise ValueError(f"state must have shape ({NX_RIGID},) or (N, {NX_RIGID}), got {x.shape}")
    x = np.ascontiguousarray(_finite(np.atleast_2d(x), "state")).copy()
    n = x.shape[0]
    f = _rows(force, (3,), n, "force_body_n")
    m = _rows(moment, (3,), n, "moment_body_nm")
    zero = np.zeros(3)
    h = _rows(zero if rotor_h is None else rotor_h, (3,), n, "rotor_momentum_body_nms")
    hd = _rows(zero if rotor_hd is None else rotor_hd, (3,), n, "rotor_momentum_rate_body_nm")
    mass_arr = _rows(mass, (), n, "mass_kg")
    if np.any(mass_arr <= 0.0):
        raise ValueError(f"mass_kg must be > 0, got min {mass_arr.min()}")
    j = _rows(inertia, (3, 3), n, "inertia_kg_m2")
    scale = np.abs(j).max(axis=(1, 2), keepdims=True)
    if np.any(np.abs(j - j.transpose(0, 2, 1)) > 1e-9 * scale):
        raise ValueError("inertia_kg_m2 must be symmetric (about the CG, body axes)")
    if np.any(np.linalg.eigvalsh(j)[:, 0] <= 0.0):
        raise ValueError("inertia_kg_m2 must be positive definite")
    j_inv = np.ascontiguousarray(np.linalg.inv(j))
    g = float(gravity)
    if not np.isfinite(g):
        raise ValueError(f"gravity_m_s2 must be finite, got {gravity}")
    return x, single, f, m, mass_arr, j, j_inv, g, h, hd


def derivative(
    state: ArrayLike, force_body_n: ArrayLike, moment_body_nm: ArrayLike, mass_kg: ArrayLike,
    inertia_kg_m2: ArrayLike, gravity_m_s2: float, rotor_momentum_body_nms: ArrayLike | None = None,
    rotor_momentum_rate_body_nm: ArrayLike | None = None,
) -> np.ndarray:  # fmt: skip
    """Rigid-body state derivative (numpy wrapper of ``rigid_body_derivative``), for analysis.

    Args:
        state: ``(13,)`` or ``(N, 13)`` states (``state`` layout); q need not be exactly unit
            (so the function can drive an adaptive ODE solver).
        force_body_n: ``(3,)`` or ``(N, 3)`` external body-axis force [N], gravity excluded.
        moment_body_nm: ``(3,)`` or ``(N, 3)`` external moment about the CG, body axes [N m].
        mass_kg: scalar or ``(N,)`` [kg], > 0.
        inertia_kg_m2: ``(3, 3)`` or ``(N, 3, 3)`` symmetric positive-definite tensor [kg m^2].
        gravity_m_s2: gravity along +z NED [m/s^2].
        rotor_momentum_body_nms: ``(3,)`` or ``(N, 3)`` rotor angular momentum [N m s]; default 0.
        rotor_momentum_rate_body_nm: ``(3,)`` or ``(N, 3)`` its body-relative rate [N m]; default 0.

    Returns:
        dstate/dt of the same shape as ``state``.
    """
    x, single, f, m, mass, j, j_inv, g, h, hd = _prepare(
        state, force_body_n, moment_body_nm, mass_kg, inertia_kg_m2, gravity_m_s2,
        rotor_momentum_body_nms, rotor_momentum_rate_body_nm,
    )  # fmt: skip
    out = np.empty_like(x)
    _derivative_batch(x, f, m, mass, j, j_inv, g, h, hd, out)
    return out[0] if single else out


def propagate(
    state: ArrayLike, force_body_n: ArrayLike, moment_body_nm: ArrayLike, mass_kg: ArrayLike,
    inertia_kg_m2: ArrayLike, gravity_m_s2: float, dt_s: float, steps: int,
    integrator: str = "rk4", *, rotor_momentum_body_nms: ArrayLike | None = None,
    rotor_momentum_rate_body_nm: ArrayLike | None = None, return_history: bool = False,
) -> np.ndarray:  # fmt: skip
    """Integrate the rigid body with loads held constant, renormalizing q after every step.

    Args:
        state: ``(13,)`` or ``(N, 13)`` initial states (``state`` layout), unit quaternions.
        force_body_n: ``(3,)`` or ``(N, 3)`` external body-axis force [N], gravity excluded.
        moment_body_nm: ``(3,)`` or ``(N, 3)`` external moment about the CG, body axes [N m].
        mass_kg: scalar or ``(N,)`` [kg], > 0.
        inertia_kg_m2: ``(3, 3)`` or ``(N, 3, 3)`` symmetric positive-definite tensor [kg m^2].
        gravity_m_s2: gravity along +z NED [m/s^2] (0 for space).
        dt_s: fixed step [s], > 0.
        steps: number of steps, >= 0.
        integrator: ``"rk4"`` or ``"euler"``.
        rotor_momentum_body_nms: ``(3,)`` or ``(N, 3)`` rotor angular momentum [N m s]; default 0.
        rotor_momentum_rate_body_nm: ``(3,)`` or ``(N, 3)`` its body-relative rate [N m]; default 0.
        return_history: also return every step.

    Returns:
        The final state, same shape as ``state``; with ``return_history`` the states after
        0 .. ``steps`` steps, shape ``(steps + 1, *state.shape)``.

    Raises:
        ValueError: on a bad shape, non-finite value, non-unit quaternion, mass <= 0, inertia not
            symmetric positive-definite, dt_s <= 0, steps < 0 or an unknown integrator.
    """
    method = integrator_id(integrator)
    if not (np.isfinite(dt_s) and dt_s > 0.0):
        raise ValueError(f"dt_s must be finite and > 0, got {dt_s}")
    if int(steps) != steps or steps < 0:
        raise ValueError(f"steps must be an integer >= 0, got {steps}")
    x, single, f, m, mass, j, j_inv, g, h, hd = _prepare(
        state, force_body_n, moment_body_nm, mass_kg, inertia_kg_m2, gravity_m_s2,
        rotor_momentum_body_nms, rotor_momentum_rate_body_nm,
    )  # fmt: skip
    qnorm = np.linalg.norm(x[:, Q0 : Q3 + 1], axis=1)
    if np.any(np.abs(qnorm - 1.0) > QUATERNION_NORM_TOLERANCE):
        raise ValueError(
            f"state q_body_to_ned must be unit quaternions (| |q| - 1 | <= "
            f"{QUATERNION_NORM_TOLERANCE:g}); normalize with frames.normalize_quaternion"
        )
    steps = int(steps)
    history = np.empty((steps + 1 if return_history else 1, x.shape[0], NX_RIGID))
    history[0] = x
    _propagate_batch(
        x, f, m, mass, j, j_inv, g, h, hd, float(dt_s), steps, method, bool(return_history), history
    )
    if return_history:
        return history[:, 0] if single else history
    return x[0] if single else x
