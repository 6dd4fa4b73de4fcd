"""Ball-joint gimbal geometry: thrust direction, gimbal limits, thrust force and moment at the CG.

Conventions (body FRD, pivot aft of the CG, ``r_pivot = (-l, 0, 0)``; FIDELITY section 4.2 with the
signs chosen so that positive commands move the nose the positive way):

- ``M = r x F`` gives ``M = (0, l F_z, -l F_y)``. A positive pitch gimbal angle ``t`` pitches the
  nose up (``M_y > 0``), so it must tilt the thrust toward ``+z_b`` (``F_z > 0``); a positive yaw
  gimbal angle ``e`` yaws the nose right (``M_z > 0``), so it tilts the thrust toward ``-y_b``
  (``F_y < 0``).
  The gimbal angles are therefore *negative* right-handed rotations about body y and z.
- Pitch ring outer (``GIMBAL_ORDER_PITCH_YAW``): ``u = R_y(-t) R_z(-e) e_x
  = [cos t cos e, -sin e, sin t cos e]``.
- Yaw ring outer (``GIMBAL_ORDER_YAW_PITCH``): ``u = R_z(-e) R_y(-t) e_x
  = [cos t cos e, -cos t sin e, sin t]``.

Both are unit vectors for all angles. The two orders agree to first order; the rotations differ at
second order only by a roll about the thrust axis (the commutator of R_y and R_z is a rotation about
x), which leaves ``u`` unchanged, so the *directions* differ at third order:
``u_pitch_yaw - u_yaw_pitch = (0, -sin e (1 - cos t), -sin t (1 - cos e))`` (1.5 % of the side
components at 10/10 deg).
In both orders ``u_x = cos t cos e``, so the total deflection from ``+x_b`` is order-independent.

The paper's eqs. 18-20 (``F_x = F cos t + F sin e``, ``F_y = F cos e``, ``F_z = F sin t``) are
wrong: ``|F| = sqrt(2) F`` at zero deflection (FIDELITY 4.1); they are kept only as a negative test.
"""

from __future__ import annotations

import math

import numpy as np

from tvc_gym.physics.elementary import sin_cos
from tvc_gym.physics.jit import jit
from tvc_gym.physics.params import GIMBAL_LIMIT_CONE, GIMBAL_ORDER_PITCH_YAW, GIMBAL_ORDER_YAW_PITCH

_ORDERS = {"pitch_yaw": GIMBAL_ORDER_PITCH_YAW, "yaw_pitch": GIMBAL_ORDER_YAW_PITCH}


@jit
def thrust_direction(gimbal_pitch_rad, gimbal_yaw_rad, order):
    """Unit thrust direction for the gimbal angles.

    Args:
        gimbal_pitch_rad: Gimbal pitch angle t [rad]; positive pitches the nose up.
        gimbal_yaw_rad: Gimbal yaw angle e [rad]; positive yaws the nose right.
        order: ``GIMBAL_ORDER_YAW_PITCH`` for yaw ring outer; any other value is pitch ring outer
            (``GIMBAL_ORDER_PITCH_YAW``; vehicle packing validates the field).

    Returns:
        (ux, uy, uz) [-], unit vector along the thrust force, body FRD axes.
    """
    st, ct = sin_cos(gimbal_pitch_rad)
    se, ce = sin_cos(gimbal_yaw_rad)
    return _direction(st, ct, se, ce, order)


@jit
def _direction(st, ct, se, ce, order):
    """``thrust_direction`` from the gimbal angles' sines and cosines."""
    if order == GIMBAL_ORDER_YAW_PITCH:
        # u = R_z(-e) R_y(-t) e_x
        return ct * ce, -ct * se, st
    # u = R_y(-t) R_z(-e) e_x
    return ct * ce, -se, st * ce


@jit
def thrust_direction_rate(gimbal_pitch_rad, gimbal_yaw_rad, pitch_rate, yaw_rate, order):
    """Time derivative of the unit thrust direction (for the rotor gyroscopic term).

    Args:
        gimbal_pitch_rad: Gimbal pitch angle t [rad].
        gimbal_yaw_rad: Gimbal yaw angle e [rad].
        pitch_rate: dt/dt [rad/s].
        yaw_rate: de/dt [rad/s].
        order: ``GIMBAL_ORDER_*`` as in ``thrust_direction``.

    Returns:
        (dux, duy, duz) [1/s], du/dt in body axes (relative to the body).
    """
    st, ct = sin_cos(gimbal_pitch_rad)
    se, ce = sin_cos(gimbal_yaw_rad)
    return _direction_rate(st, ct, se, ce, pitch_rate, yaw_rate, order)


@jit
def thrust_direction_and_rate(gimbal_pitch_rad, gimbal_yaw_rad, pitch_rate, yaw_rate, order):
    """``thrust_direction`` and ``thrust_direction_rate`` with one evaluation of the sines.

    Returns:
        (ux, uy, uz, dux, duy, duz).
    """
    st, ct = sin_cos(gimbal_pitch_rad)
    se, ce = sin_cos(gimbal_yaw_rad)
    ux, uy, uz = _direction(st, ct, se, ce, order)
    dux, duy, duz = _direction_rate(st, ct, se, ce, pitch_rate, yaw_rate, order)
    return ux, uy, uz, dux, duy, duz


@jit
def _direction_rate(st, ct, se, ce, pitch_rate, yaw_rate, order):
    """``thrust_direction_rate`` from the gimbal angles' sines and cosines."""
    # d(ct ce)/dt is the same for both orders.
    dux = -st * ce * pitch_rate - ct * se * yaw_rate
    if order == GIMBAL_ORDER_YAW_PITCH:
        # u = (ct ce, -ct se, st)
        return dux, st * se * pitch_rate - ct * ce * yaw_rate, ct * pitch_rate
    # u = (ct ce, -se, st ce)
    return dux, -ce * yaw_rate, ct * ce * pitch_rate - st * se * yaw_rate


@jit
def apply_misalignment(ux, uy, uz, eps_y, eps_z):
    """Rotate the thrust direction by the fixed misalignment: ``u' = R_z(eps_z) R_y(eps_y) u``.

    The rotations are right-handed about body y (applied first) then body z, as the parameter
    ``thrust_misalignment_rad`` says ("rotation of the thrust line about body y, z"). Note the sign
    differs from the gimbal angles: a positive ``eps_y`` tilts an axial thrust toward ``-z_b`` (nose
    down for an aft pivot), a positive ``eps_z`` toward ``+y_b`` (nose left). A rotation keeps
    ``|u|``. The disturbance moment for an aft pivot is ``T l sin(eps)`` (FIDELITY 4.2).

    Args:
        ux: Thrust direction x component [-], body axes.
        uy: Thrust direction y component [-], body axes.
        uz: Thrust direction z component [-], body axes.
        eps_y: Misalignment rotation about body y [rad].
        eps_z: Misalignment rotation about body z [rad].

    Returns:
        (ux, uy, uz) [-], the rotated direction, body axes.
    """
    cy, sy, cz, sz = misalignment_cos_sin(eps_y, eps_z)
    return rotate_misaligned(ux, uy, uz, cy, sy, cz, sz)


@jit
def misalignment_cos_sin(eps_y, eps_z):
    """(cos eps_y, sin eps_y, cos eps_z, sin eps_z): ``rotate_misaligned``'s inputs.

    A vehicle's misalignment is fixed, so a caller that rotates several directions (the force
    model's stage rows) computes these once.
    """
    sy, cy = sin_cos(eps_y)
    sz, cz = sin_cos(eps_z)
    return cy, sy, cz, sz


@jit
def rotate_misaligned(ux, uy, uz, cy, sy, cz, sz):
    """``apply_misalignment`` with the angles given by their cosines and sines."""
    # R_y(a): x' = c x + s z, z' = -s x + c z
    x1 = cy * ux + sy * uz
    z1 = -sy * ux + cy * uz
    # R_z(b): x'' = c x' - s y, y'' = s x' + c y
    return cz * x1 - sz * uy, sz * x1 + cz * uy, z1


@jit
def gimbal_deflection(gimbal_pitch_rad, gimbal_yaw_rad):
    """Total deflection of the thrust from ``+x_b``, ``acos(cos t cos e)``, for either gimbal order.

    Computed as ``atan2(sqrt(sin^2 e + sin^2 t cos^2 e), cos t cos e)``, accurate at small angles.

    Args:
        gimbal_pitch_rad: Gimbal pitch angle t [rad].
        gimbal_yaw_rad: Gimbal yaw angle e [rad].

    Returns:
        Deflection angle [rad], in [0, pi].
    """
    # libm here, not ``elementary`` as in the step's other trigonometry: only the cone limit
    # evaluates this, rarely (benchmarks/README.md, section 12.1d).
    ct = math.cos(gimbal_pitch_rad)
    st = math.sin(gimbal_pitch_rad)
    ce = math.cos(gimbal_yaw_rad)
    se = math.sin(gimbal_yaw_rad)
    return math.atan2(math.sqrt(se * se + st * st * ce * ce), ct * ce)


@jit
def limit_gimbal(gimbal_pitch_rad, gimbal_yaw_rad, shape, limit_rad):
    """Apply the gimbal limit shape to a pair of gimbal angles.

    ``GIMBAL_LIMIT_BOX`` (or any shape other than cone) returns the angles unchanged: the box is the
    servo ranges, applied by the servos. ``GIMBAL_LIMIT_CONE`` scales both angles by one factor
    ``k`` in [0, 1] so that the total deflection ``acos(u_x) = acos(cos kt cos ke)`` equals
    ``limit_rad`` when it would exceed it (the same for both gimbal orders, since ``u_x`` is). ``k``
    solves ``delta(k) = limit`` by safeguarded Newton iteration (bracket [0, 1], at most 60
    iterations, no allocation); the result never exceeds the limit in floating point.

    Args:
        gimbal_pitch_rad: Gimbal pitch angle t [rad].
        gimbal_yaw_rad: Gimbal yaw angle e [rad].
        shape: ``GIMBAL_LIMIT_*``.
        limit_rad: Cone half-angle [rad].

    Returns:
        (pitch, yaw) [rad], the limited gimbal angles.
    """
    if shape != GIMBAL_LIMIT_CONE:
        return gimbal_pitch_rad, gimbal_yaw_rad
    t = gimbal_pitch_rad
    e = gimbal_yaw_rad
    # Fast exit without trigonometry: the deflection never exceeds hypot(t, e) (a right
    # spherical triangle's hypotenuse is shorter than the plane one on the same legs), so inside
    # that disc, less a margin far above rounding, the exact test below would pass too.
    if t * t + e * e < limit_rad * limit_rad * (1.0 - 1e-9):
        return t, e
    d = gimbal_deflection(t, e)
    if not d > limit_rad:  # inside the cone (a NaN passes through)
        return t, e
    if not limit_rad > 0.0:
        return 0.0 * t, 0.0 * e
    lo = 0.0
    hi = 1.0
    k = limit_rad / d  # exact when one angle is zero, the small-angle guess otherwise
    for _ in range(60):
        f = gimbal_deflection(k * t, k * e) - limit_rad
        if f > 0.0:
            hi = k
        else:
            lo = k
        if f == 0.0:
            break
        # d(delta)/dk = -(d cos(delta)/dk) / sin(delta), cos(delta) = cos(kt) cos(ke)
        ckt = math.cos(k * t)
        cke = math.cos(k * e)
        dc = -t * math.sin(k * t) * cke - e * ckt * math.sin(k * e)
        sd = math.sin(f + limit_rad)
        k_new = k + f * sd / dc if dc != 0.0 else 0.5 * (lo + hi)
        if not (lo < k_new < hi):
            k_new = 0.5 * (lo + hi)
        if abs(k_new - k) <= 1e-16 * k:
            break
        k = k_new
    # Newton ends within a few ulps of the root, on either side: nudge inward until inside.
    for _ in range(8):
        if gimbal_deflection(k * t, k * e) <= limit_rad:
            break
        k = k * (1.0 - 2.2e-16)
    if k < lo or gimbal_deflection(k * t, k * e) > limit_rad:
        k = lo  # the bracket's inner end is always inside the cone
    return k * t, k * e


@jit
def thrust_force_moment_scalar(thrust_n, ux, uy, uz, rx, ry, rz):
    """Thrust force and its moment about the CG: ``F = T u``, ``M = r x F``.

    Any point on the thrust line gives the same moment, since ``(r + s u) x T u = r x T u``.

    Args:
        thrust_n: Thrust magnitude T [N].
        ux: Unit thrust direction x [-], body axes.
        uy: Unit thrust direction y [-], body axes.
        uz: Unit thrust direction z [-], body axes.
        rx: Point on the thrust line relative to the CG, x [m], body axes.
        ry: Same, y [m].
        rz: Same, z [m].

    Returns:
        (fx, fy, fz) [N] and (mx, my, mz) [N m], body axes, moment about the CG.
    """
    fx = thrust_n * ux
    fy = thrust_n * uy
    fz = thrust_n * uz
    return fx, fy, fz, ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx


@jit
def _thrust_force_moment_batch(thrust, pitch, yaw, pivot, order, force, moment):
    """Loop the scalar kernels over N vehicles (driver for ``thrust_force_moment``)."""
    for i in range(thrust.shape[0]):
        ux, uy, uz = thrust_direction(pitch[i], yaw[i], order)
        fx, fy, fz, mx, my, mz = thrust_force_moment_scalar(
            thrust[i], ux, uy, uz, pivot[i, 0], pivot[i, 1], pivot[i, 2]
        )
        force[i, 0] = fx
        force[i, 1] = fy
        force[i, 2] = fz
        moment[i, 0] = mx
        moment[i, 1] = my
        moment[i, 2] = mz


def thrust_force_moment(
    thrust_n: np.ndarray | float,
    gimbal_pitch_rad: np.ndarray | float,
    gimbal_yaw_rad: np.ndarray | float,
    pivot_body_m: np.ndarray,
    order: str = "pitch_yaw",
) -> tuple[np.ndarray, np.ndarray]:
    """Thrust force and moment about the CG for a batch of gimbal settings.

    Args:
        thrust_n: Thrust magnitude [N], shape (N,) or scalar.
        gimbal_pitch_rad: Gimbal pitch angle [rad], (N,) or scalar; positive pitches the nose up.
        gimbal_yaw_rad: Gimbal yaw angle [rad], (N,) or scalar; positive yaws the nose right.
        pivot_body_m: Gimbal pivot (a point on the thrust line) relative to the CG [m], body FRD
            axes, shape (3,) or (N, 3); an aft pivot is ``(-l, 0, 0)``.
        order: ``"pitch_yaw"`` (pitch ring outer) or ``"yaw_pitch"`` (yaw ring outer).

    Returns:
        ``(force_body_n, moment_body_nm)``, each (N, 3) [N], [N m], body axes, moment about the CG
        (N = 1 when every input is a scalar or a single vector).

    Raises:
        ValueError: For an unknown order, non-finite inputs or shapes that do not broadcast.
    """
    if order not in _ORDERS:
        raise ValueError(f"order must be one of {sorted(_ORDERS)}, got {order!r}")
    scalars = [
        np.asarray(x, dtype=np.float64) for x in (thrust_n, gimbal_pitch_rad, gimbal_yaw_rad)
    ]
    pivot = np.asarray(pivot_body_m, dtype=np.float64)
    names = ("thrust_n", "gimbal_pitch_rad", "gimbal_yaw_rad")
    for name, x in zip(names, scalars, strict=True):
        if x.ndim > 1:
            raise ValueError(f"{name} must be a scalar or shape (N,), got shape {x.shape}")
    if pivot.shape[-1:] != (3,) or pivot.ndim > 2:
        raise ValueError(f"pivot_body_m must have shape (3,) or (N, 3), got {pivot.shape}")
    for name, x in (*zip(names, scalars, strict=True), ("pivot_body_m", pivot)):
        if not np.all(np.isfinite(x)):
            raise ValueError(f"{name} must be finite (no NaN or inf)")
    lead = [x.shape for x in scalars] + [pivot.shape[:-1]]
    try:
        (n,) = np.broadcast_shapes((1,), *lead)
    except ValueError as err:
        raise ValueError(f"input shapes do not broadcast: {lead}") from err
    thrust, pitch, yaw = (np.ascontiguousarray(np.broadcast_to(x, (n,))) for x in scalars)
    pivot_n = np.ascontiguousarray(np.broadcast_to(pivot, (n, 3)))
    force = np.empty((n, 3))
    moment = np.empty((n, 3))
    _thrust_force_moment_batch(thrust, pitch, yaw, pivot_n, _ORDERS[order], force, moment)
    return force, moment
