"""Attitude helpers: Hamilton quaternion (scalar first, body -> NED), DCM and ZYX Euler angles.

Conventions (ARCHITECTURE section 4, FIDELITY section 0):

- World frame NED (x north, y east, z down); body frame FRD (x nose, y right, z down).
- ``q_body_to_ned = [q0, q1, q2, q3]`` is a Hamilton quaternion, scalar first, that maps body
  vectors to NED: ``v_ned = q (x) [0, v_body] (x) q*``. It matches
  ``scipy.spatial.transform.Rotation.from_quat(q, scalar_first=True)``.
- Euler angles are ZYX (yaw psi, then pitch theta, then roll phi), for output and rewards only.
  Positive pitch raises the nose, positive yaw turns the nose right (east of north), positive roll
  puts the right wing down.

Scalar kernels (``*_scalar``, ``rotate_*``, ``normalize_quaternion_inplace``) take and return plain
floats and never allocate: the simulator calls them inside its per-vehicle kernels. They assume a
unit quaternion unless stated otherwise. The numpy functions at the bottom are batched wrappers that
loop the same kernels over ``N`` in compiled drivers; they accept ``(4,)`` or ``(N, 4)`` input,
normalize non-unit input and raise ``ValueError`` on non-finite or zero quaternions.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from tvc_gym.physics.elementary import sin_cos
from tvc_gym.physics.jit import jit

# ------------------------------------------------------------------------------------------------
# Scalar kernels.


@jit
def normalize_quaternion_scalar(q0, q1, q2, q3):
    """Return ``q / |q|`` as four floats (NaN/inf for a zero quaternion, as numpy would)."""
    n = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    return q0 / n, q1 / n, q2 / n, q3 / n


@jit
def normalize_quaternion_inplace(x, offset):
    """Normalize the quaternion stored in ``x[offset:offset + 4]`` in place.

    Args:
        x: 1-D float array (e.g. one row of the state); modified in place.
        offset: index of the scalar part q0 (``tvc_gym.physics.state.Q0`` for the state).
    """
    x[offset], x[offset + 1], x[offset + 2], x[offset + 3] = normalize_quaternion_scalar(
        x[offset], x[offset + 1], x[offset + 2], x[offset + 3]
    )


@jit
def dcm_body_to_ned_scalar(q0, q1, q2, q3):
    """Direction cosine matrix C_bn (body -> NED) of a unit quaternion, row-major, as 9 floats.

    Hamilton form, FIDELITY 3.1: ``v_ned = C_bn v_body``.

    Returns:
        ``(c11, c12, c13, c21, c22, c23, c31, c32, c33)``.
    """
    return (
        1.0 - 2.0 * (q2 * q2 + q3 * q3),
        2.0 * (q1 * q2 - q0 * q3),
        2.0 * (q1 * q3 + q0 * q2),
        2.0 * (q1 * q2 + q0 * q3),
        1.0 - 2.0 * (q1 * q1 + q3 * q3),
        2.0 * (q2 * q3 - q0 * q1),
        2.0 * (q1 * q3 - q0 * q2),
        2.0 * (q2 * q3 + q0 * q1),
        1.0 - 2.0 * (q1 * q1 + q2 * q2),
    )


@jit
def quaternion_from_dcm_scalar(c11, c12, c13, c21, c22, c23, c31, c32, c33):
    """Unit quaternion of a body -> NED DCM (Shepperd's method, largest pivot; MC chapter 2).

    Returns:
        ``(q0, q1, q2, q3)``; the inverse of ``dcm_body_to_ned_scalar``.
    """
    trace = c11 + c22 + c33
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = (0.25 * s, (c32 - c23) / s, (c13 - c31) / s, (c21 - c12) / s)
    elif c11 > c22 and c11 > c33:
        s = 2.0 * math.sqrt(1.0 + c11 - c22 - c33)
        q = ((c32 - c23) / s, 0.25 * s, (c12 + c21) / s, (c13 + c31) / s)
    elif c22 > c33:
        s = 2.0 * math.sqrt(1.0 + c22 - c11 - c33)
        q = ((c13 - c31) / s, (c12 + c21) / s, 0.25 * s, (c23 + c32) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + c33 - c11 - c22)
        q = ((c21 - c12) / s, (c13 + c31) / s, (c23 + c32) / s, 0.25 * s)
    return normalize_quaternion_scalar(q[0], q[1], q[2], q[3])


@jit
def rotate_body_to_ned(q0, q1, q2, q3, x, y, z):
    """Rotate a body-axis vector into NED: ``v_ned = C_bn(q) v_body`` (unit q).

    Returns:
        ``(x_n, y_n, z_n)``, same unit as the input.
    """
    c11, c12, c13, c21, c22, c23, c31, c32, c33 = dcm_body_to_ned_scalar(q0, q1, q2, q3)
    return (
        c11 * x + c12 * y + c13 * z,
        c21 * x + c22 * y + c23 * z,
        c31 * x + c32 * y + c33 * z,
    )


@jit
def rotate_ned_to_body(q0, q1, q2, q3, x, y, z):
    """Rotate a NED vector into body axes: ``v_body = C_bn(q)^T v_ned`` (unit q).

    Returns:
        ``(x_b, y_b, z_b)``, same unit as the input.
    """
    c11, c12, c13, c21, c22, c23, c31, c32, c33 = dcm_body_to_ned_scalar(q0, q1, q2, q3)
    return (
        c11 * x + c21 * y + c31 * z,
        c12 * x + c22 * y + c32 * z,
        c13 * x + c23 * y + c33 * z,
    )


@jit
def quaternion_multiply_scalar(a0, a1, a2, a3, b0, b1, b2, b3):
    """Hamilton product ``a (x) b`` (rotation b first, then a, as matrices ``C_a C_b``)."""
    return (
        a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
        a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
        a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
        a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
    )


@jit
def quaternion_rate_scalar(q0, q1, q2, q3, p, q, r):
    """Quaternion kinematics ``q_dot = 1/2 q (x) [0, omega_body]``.

    FIDELITY 3.1; Stevens & Lewis, 2nd ed., eq. 1.5-16b. The quaternion ``(q0, q1, q2, q3)``
    (body -> NED) need not be exactly unit; ``(p, q, r)`` is the body angular velocity relative to
    NED in body axes [rad/s].

    Returns:
        ``(dq0, dq1, dq2, dq3)`` [1/s].
    """
    return (
        0.5 * (-q1 * p - q2 * q - q3 * r),
        0.5 * (q0 * p + q2 * r - q3 * q),
        0.5 * (q0 * q - q1 * r + q3 * p),
        0.5 * (q0 * r + q1 * q - q2 * p),
    )


@jit
def euler_zyx_from_quaternion_scalar(q0, q1, q2, q3):
    """ZYX Euler angles of a unit quaternion (FIDELITY 3.1).

    Pitch is ``asin`` of its sine with the argument clipped to [-1, 1], so rounding never gives NaN.
    At pitch = +-90 deg roll and yaw are not separately defined; the formulas then return whatever
    split atan2 gives (the attitude is still reproduced by ``quaternion_from_euler_zyx_scalar``).

    Returns:
        ``(roll, pitch, yaw)`` [rad]; roll and yaw in (-pi, pi], pitch in [-pi/2, pi/2].
    """
    roll = math.atan2(2.0 * (q0 * q1 + q2 * q3), 1.0 - 2.0 * (q1 * q1 + q2 * q2))
    s = 2.0 * (q0 * q2 - q3 * q1)
    s = min(1.0, max(-1.0, s))
    pitch = math.asin(s)
    yaw = math.atan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3))
    return roll, pitch, yaw


@jit
def quaternion_from_euler_zyx_scalar(roll, pitch, yaw):
    """Unit quaternion ``q = q_z(yaw) (x) q_y(pitch) (x) q_x(roll)`` from ZYX Euler angles [rad].

    Returns:
        ``(q0, q1, q2, q3)``, body -> NED.
    """
    sr, cr = sin_cos(0.5 * roll)
    sp, cp = sin_cos(0.5 * pitch)
    sy, cy = sin_cos(0.5 * yaw)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


@jit
def canonical_quaternion_scalar(q0, q1, q2, q3):
    """Return ``q`` or ``-q`` (the same attitude) with q0 > 0; ties broken by q1, then q2, then q3.

    This is the same unique representative SciPy's ``as_quat(canonical=True)`` gives.
    """
    if q0 > 0.0 or (
        q0 == 0.0 and (q1 > 0.0 or (q1 == 0.0 and (q2 > 0.0 or (q2 == 0.0 and q3 >= 0.0))))
    ):
        return q0, q1, q2, q3
    return -q0, -q1, -q2, -q3


# ------------------------------------------------------------------------------------------------
# Compiled batch drivers (loop the scalar kernels over N rows).


@jit
def _unary_quaternion_batch(canonical, q, out):
    for i in range(q.shape[0]):
        if canonical:
            r = canonical_quaternion_scalar(q[i, 0], q[i, 1], q[i, 2], q[i, 3])
        else:
            r = normalize_quaternion_scalar(q[i, 0], q[i, 1], q[i, 2], q[i, 3])
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = r


@jit
def _dcm_batch(q, out):
    for i in range(q.shape[0]):
        c = dcm_body_to_ned_scalar(q[i, 0], q[i, 1], q[i, 2], q[i, 3])
        for j in range(9):
            out[i, j // 3, j % 3] = c[j]


@jit
def _rotate_batch(q, v, to_ned, out):
    for i in range(q.shape[0]):
        if to_ned:
            out[i, 0], out[i, 1], out[i, 2] = rotate_body_to_ned(
                q[i, 0], q[i, 1], q[i, 2], q[i, 3], v[i, 0], v[i, 1], v[i, 2]
            )
        else:
            out[i, 0], out[i, 1], out[i, 2] = rotate_ned_to_body(
                q[i, 0], q[i, 1], q[i, 2], q[i, 3], v[i, 0], v[i, 1], v[i, 2]
            )


@jit
def _euler_from_quaternion_batch(q, out):
    for i in range(q.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = euler_zyx_from_quaternion_scalar(
            q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        )


@jit
def _quaternion_from_euler_batch(e, out):
    for i in range(e.shape[0]):
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = quaternion_from_euler_zyx_scalar(
            e[i, 0], e[i, 1], e[i, 2]
        )


@jit
def _multiply_batch(a, b, out):
    for i in range(a.shape[0]):
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = quaternion_multiply_scalar(
            a[i, 0], a[i, 1], a[i, 2], a[i, 3], b[i, 0], b[i, 1], b[i, 2], b[i, 3]
        )


# ------------------------------------------------------------------------------------------------
# Public numpy API.


def _as_rows(a: ArrayLike, width: int, name: str) -> tuple[np.ndarray, bool]:
    """Return ``a`` as a C-contiguous float64 ``(N, width)`` array and whether it was 1-D."""
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim == 1 and arr.shape[0] == width:
        return np.ascontiguousarray(arr[None, :]), True
    if arr.ndim == 2 and arr.shape[1] == width:
        return np.ascontiguousarray(arr), False
    raise ValueError(f"{name} must have shape ({width},) or (N, {width}), got {arr.shape}")


def _unit_rows(q: ArrayLike, name: str = "q") -> tuple[np.ndarray, bool]:
    """Validate quaternions (finite, non-zero) and return them normalized as ``(N, 4)`` rows."""
    rows, single = _as_rows(q, 4, name)
    if not np.all(np.isfinite(rows)):
        raise ValueError(f"{name} must be finite")
    if np.any(np.einsum("ij,ij->i", rows, rows) == 0.0):
        raise ValueError(f"{name} must be non-zero quaternions")
    out = np.empty_like(rows)
    _unary_quaternion_batch(False, rows, out)
    return out, single


def _shape_back(out: np.ndarray, single: bool) -> np.ndarray:
    return out[0] if single else out


def normalize_quaternion(q: ArrayLike) -> np.ndarray:
    """Return unit quaternions.

    Args:
        q: ``(4,)`` or ``(N, 4)`` quaternions, scalar first; finite and non-zero.

    Returns:
        Same shape, ``q / |q|``.
    """
    out, single = _unit_rows(q)
    return _shape_back(out, single)


def dcm_body_to_ned(q: ArrayLike) -> np.ndarray:
    """Direction cosine matrices C_bn (body -> NED), ``v_ned = C_bn @ v_body``.

    Args:
        q: ``(4,)`` or ``(N, 4)`` ``q_body_to_ned`` (normalized here).

    Returns:
        ``(3, 3)`` or ``(N, 3, 3)``.
    """
    rows, single = _unit_rows(q)
    out = np.empty((rows.shape[0], 3, 3))
    _dcm_batch(rows, out)
    return _shape_back(out, single)


def _broadcast_pair(a: np.ndarray, b: np.ndarray, names: tuple[str, str]):
    """Broadcast two row batches to the same N (a single row broadcasts)."""
    n = max(a.shape[0], b.shape[0])
    if a.shape[0] not in (1, n) or b.shape[0] not in (1, n):
        raise ValueError(f"{names[0]} has {a.shape[0]} rows and {names[1]} has {b.shape[0]}; "
                         "they must match")  # fmt: skip
    a = np.ascontiguousarray(np.broadcast_to(a, (n, a.shape[1])))
    return a, np.ascontiguousarray(np.broadcast_to(b, (n, b.shape[1]))), n


def _rotate(q: ArrayLike, v: ArrayLike, to_ned: bool) -> np.ndarray:
    rows, single_q = _unit_rows(q)
    vec, single_v = _as_rows(v, 3, "v")
    rows, vec, n = _broadcast_pair(rows, vec, ("q", "v"))
    out = np.empty((n, 3))
    _rotate_batch(rows, vec, to_ned, out)
    return _shape_back(out, single_q and single_v)


def body_to_ned(q: ArrayLike, v_body: ArrayLike) -> np.ndarray:
    """Rotate body-axis vectors into NED.

    Args:
        q: ``(4,)`` or ``(N, 4)`` ``q_body_to_ned``.
        v_body: ``(3,)`` or ``(N, 3)`` vectors in body FRD axes (any unit); one row broadcasts.

    Returns:
        ``(3,)`` if both inputs are 1-D, else ``(N, 3)``: the vectors in NED axes.
    """
    return _rotate(q, v_body, True)


def ned_to_body(q: ArrayLike, v_ned: ArrayLike) -> np.ndarray:
    """Rotate NED vectors ``v_ned`` into body FRD axes: the inverse of ``body_to_ned``."""
    return _rotate(q, v_ned, False)


def euler_from_quaternion(q: ArrayLike) -> np.ndarray:
    """ZYX Euler angles ``[roll, pitch, yaw]`` [rad] of body -> NED quaternions.

    Args:
        q: ``(4,)`` or ``(N, 4)`` (normalized here).

    Returns:
        ``(3,)`` or ``(N, 3)``; see ``euler_zyx_from_quaternion_scalar`` for ranges and gimbal lock.
    """
    rows, single = _unit_rows(q)
    out = np.empty((rows.shape[0], 3))
    _euler_from_quaternion_batch(rows, out)
    return _shape_back(out, single)


def quaternion_from_euler(euler: ArrayLike) -> np.ndarray:
    """Body -> NED quaternions from ZYX Euler angles.

    Args:
        euler: ``(3,)`` or ``(N, 3)`` ``[roll, pitch, yaw]`` [rad].

    Returns:
        ``(4,)`` or ``(N, 4)`` unit quaternions, scalar first.
    """
    rows, single = _as_rows(euler, 3, "euler")
    if not np.all(np.isfinite(rows)):
        raise ValueError("euler must be finite")
    out = np.empty((rows.shape[0], 4))
    _quaternion_from_euler_batch(rows, out)
    return _shape_back(out, single)


def quaternion_multiply(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """Hamilton product ``a (x) b`` (apply b, then a), not normalized.

    Args:
        a: ``(4,)`` or ``(N, 4)``.
        b: ``(4,)`` or ``(N, 4)``; a single quaternion broadcasts against N.

    Returns:
        ``(4,)`` if both are 1-D, else ``(N, 4)``.
    """
    ra, single_a = _as_rows(a, 4, "a")
    rb, single_b = _as_rows(b, 4, "b")
    ra, rb, n = _broadcast_pair(ra, rb, ("a", "b"))
    out = np.empty((n, 4))
    _multiply_batch(ra, rb, out)
    return _shape_back(out, single_a and single_b)


def quaternion_conjugate(q: ArrayLike) -> np.ndarray:
    """Conjugate ``[q0, -q1, -q2, -q3]`` (the inverse rotation for a unit quaternion).

    Args:
        q: ``(4,)`` or ``(N, 4)``.

    Returns:
        Same shape.
    """
    rows, single = _as_rows(q, 4, "q")
    out = rows * np.array([1.0, -1.0, -1.0, -1.0])
    return _shape_back(out, single)


def canonical_quaternion(q: ArrayLike) -> np.ndarray:
    """Sign-canonical quaternions (q0 >= 0; see ``canonical_quaternion_scalar``), for observations.

    Args:
        q: ``(4,)`` or ``(N, 4)``; not normalized.

    Returns:
        Same shape: ``q`` or ``-q`` row by row.
    """
    rows, single = _as_rows(q, 4, "q")
    out = np.empty_like(rows)
    _unary_quaternion_batch(True, rows, out)
    return _shape_back(out, single)
