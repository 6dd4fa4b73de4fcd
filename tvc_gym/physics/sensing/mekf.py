"""Multiplicative (error-state) EKF for attitude and gyro bias: the per-vehicle numba kernels.

Nominal state: ``q`` (body -> NED, Hamilton, scalar first) and gyro bias ``b`` [rad/s]. Error
state ``dx = (dtheta, db)``: the true attitude is ``q (x) exp(dtheta)`` (``dtheta`` a small
rotation vector in body axes), the true bias ``b + db``; covariance ``P`` is 6 x 6. This is the
filter of Lefferts, Markley and Shuster (1982), "Kalman filtering for spacecraft attitude
estimation", J. Guidance 5(5), and Markley and Crassidis (2014), *Fundamentals of Spacecraft
Attitude Determination and Control*, section 6.2 (its equations cited below as MC):

- propagation with the bias-corrected rate ``w = (w_m,k-1 + w_m,k) / 2 - b`` over ``dt``:
  ``q <- q (x) exp(w dt)`` and ``P <- Phi P Phi^T + Q`` with
  ``Phi = [[R, -dt I], [0, I]]``, ``R = exp(-[w x] dt)`` (MC section 6.2; the bias block to first
  order), ``Q = diag(sigma_g^2 dt I, sigma_b^2 dt I)``;
- direction updates (gravity, and the magnetic field in ``vector`` mode): a measured unit vector
  ``m`` against its prediction ``u = C^T r`` (``r`` the NED reference: up ``(0, 0, -1)``, or the
  field direction from the configured declination and inclination), as the rotation vector
  ``z`` that turns ``m`` onto ``u`` (exact at any angle), ``z = P_perp dtheta + v`` with
  ``P_perp = I - u u^T`` (a body vector ``v = C^T v_ned`` perturbs as ``v_hat + [v_hat x]
  dtheta``, and ``m x u = P_perp dtheta`` to first order); its two components on an
  orthonormal basis of the plane normal to ``u`` are two independent scalar measurements (the
  component along ``u`` is zero: a rotation about a vector does not move it);
- gravity noise per component ``(sigma_a^2 + (k_v V)^2) / |f|^2 + k^2 max(|z|^2 -
  tr(P_perp P P_perp), 0)``: ``k_v V`` (``V`` the calibrated airspeed of the pitot) stands for
  the flight path's acceleration, which no sensor here measures (section 7 of docs/sensors.md);
  the robust last term de-weights residuals beyond what the covariance explains (manoeuvre
  accelerations rather than attitude error) and leaves a large error with a large ``P`` at full
  gain; skipped when ``||f| - g0| > gate``;
- field noise ``sigma_m^2`` (rad^2 per component); in ``heading`` mode instead the angle of the
  horizontal part of ``C m`` against the declination, ``H = [e3^T C, 0]`` (a rotation about NED
  down only: the magnetometer never tilts the estimate);
- each scalar measurement is processed in turn (uncorrelated noise): gravity from the predicted
  state, then the field; after a tilt correction above 1e-3 rad the error is first folded into
  ``q`` and ``b`` so that the field is linearised about the corrected attitude (sequential
  processing with relinearisation); finally the error is folded in and reset to zero. Every fold
  carries P into the corrected body frame (``_fold``: the covariance reset).

Observability: gravity and the field leave no rotation unobserved, but in forward flight, where
gravity's direction is de-weighted, the rotation about the field direction is held by the gyro
and its bias estimate alone (docs/sensors.md section 7).

No Euler angle appears anywhere, so pitch = +-90 deg (nose-up hover) is an ordinary attitude.
"""

from __future__ import annotations

import math

from tvc_gym.physics.atmosphere import G0
from tvc_gym.physics.elementary import sin_cos
from tvc_gym.physics.frames import (
    dcm_body_to_ned_scalar,
    quaternion_from_dcm_scalar,
    quaternion_multiply_scalar,
)
from tvc_gym.physics.jit import jit, jit_outlined
from tvc_gym.physics.sensing.params import O_ACCEL, O_CAS, O_GYRO, O_MAG

__all__ = [
    "E_B",
    "E_GYRO",
    "E_Q",
    "NE",
    "initialize_from_vectors",
    "propagate",
    "update_vehicle",
]

# Per-vehicle nominal state (N, NE).
E_Q = 0  # q0..q3
E_B = 4  # gyro bias, 3
E_GYRO = 7  # previous gyro sample, 3 (trapezoidal propagation)
NE = 10


@jit
def _rotation_quaternion(x, y, z):
    """``exp`` of the rotation vector ``(x, y, z)`` [rad] as a unit quaternion.

    Below 1e-3 rad (the size of the filter's corrections, and of a 100 Hz step below 0.1 rad/s)
    the series ``(1 - a^2/8, (1/2 - a^2/48) v)``, normalised, replaces the sine and cosine: its
    relative error, below a^4 / 3840 = 3e-16, is rounding.
    """
    angle2 = x * x + y * y + z * z
    if angle2 < 1e-6:
        w, k = 1.0 - angle2 * 0.125, 0.5 - angle2 * (1.0 / 48.0)
        unit = 1.0 / math.sqrt(w * w + k * k * angle2)
        k *= unit
        return w * unit, k * x, k * y, k * z
    angle = math.sqrt(angle2)
    sine, cosine = sin_cos(0.5 * angle)
    k = sine / angle
    return cosine, k * x, k * y, k * z


@jit
def _compose(est, i, d0, d1, d2, d3):
    """``q <- normalize(q (x) d)`` on vehicle ``i``'s quaternion."""
    a0, a1, a2, a3 = quaternion_multiply_scalar(
        est[i, E_Q], est[i, E_Q + 1], est[i, E_Q + 2], est[i, E_Q + 3], d0, d1, d2, d3
    )
    k = 1.0 / math.sqrt(a0 * a0 + a1 * a1 + a2 * a2 + a3 * a3)  # one division, not four
    est[i, E_Q], est[i, E_Q + 1], est[i, E_Q + 2], est[i, E_Q + 3] = a0 * k, a1 * k, a2 * k, a3 * k


@jit
def _dcm(est, i):
    return dcm_body_to_ned_scalar(est[i, E_Q], est[i, E_Q + 1], est[i, E_Q + 2], est[i, E_Q + 3])


@jit_outlined
def _fold(est, cov, work, vec, i):
    """Apply the error state (``q <- q (x) exp(dtheta)``, ``b += db``), then zero it.

    The attitude rows of P are carried into the corrected body frame, ``P_tt <- R^T P_tt R``,
    ``P_tb <- R^T P_tb`` with ``R = C(exp(dtheta))`` (the covariance reset). For the 1e-5..1e-4
    rad corrections of normal operation R is the identity to that order, and MC section 6.2.2
    drops it; here it is always applied, because P can be far from isotropic: after a large
    first correction of tilt it keeps the still unobserved heading axis on the measured vertical,
    and when one axis is much less certain than the others (the rotation about the field
    direction, which only gravity observes, in manoeuvres) even small unrotated corrections leak
    the other axes' information into it (measured without the accelerometer: magnetometer noise
    alone moved the estimate 0.9 deg about the field in 1 s; with the reset, 0.001 deg).
    """
    x, y, z = vec[i, 0, 0], vec[i, 0, 1], vec[i, 0, 2]
    for j in range(3):
        est[i, E_B + j] += vec[i, 0, 3 + j]
    for j in range(6):
        vec[i, 0, j] = 0.0
    if x == 0.0 and y == 0.0 and z == 0.0:  # nothing fused: exp(0) = 1, R = I
        return
    d0, d1, d2, d3 = _rotation_quaternion(x, y, z)
    _compose(est, i, d0, d1, d2, d3)
    c = dcm_body_to_ned_scalar(d0, d1, d2, d3)  # R, row-major
    for a in range(3):  # work[i, 0] = R^T P_tt, work[i, 1] = R^T P_tb
        for b in range(3):
            work[i, 0, a, b] = (
                c[a] * cov[i, 0, b] + c[3 + a] * cov[i, 1, b] + c[6 + a] * cov[i, 2, b]
            )
            work[i, 1, a, b] = (
                c[a] * cov[i, 0, 3 + b] + c[3 + a] * cov[i, 1, 3 + b] + c[6 + a] * cov[i, 2, 3 + b]
            )
    for a in range(3):
        for b in range(3):
            cov[i, a, 3 + b] = work[i, 1, a, b]
            cov[i, 3 + b, a] = work[i, 1, a, b]
        for b in range(a, 3):  # R^T P_tt R is symmetric: its upper triangle, mirrored
            t = work[i, 0, a, 0] * c[b] + work[i, 0, a, 1] * c[3 + b] + work[i, 0, a, 2] * c[6 + b]
            cov[i, a, b] = t
            cov[i, b, a] = t


@jit
def initialize_from_vectors(est, i, raw, declination_rad):
    """TRIAD attitude from one accelerometer and magnetometer sample (MC section 5.1); bias zero.

    Down in body axes is ``-f / |f|`` (at rest the accelerometer reads +g0 up), east is
    ``down x m``, north ``east x down``: the rows of the body -> magnetic-NED DCM, then turned
    by the declination about down. If the field is parallel to gravity the heading is set to 0
    about the body axis least aligned with down.

    Args:
        est: (N, NE) nominal states; row ``i`` is written.
        i: vehicle index.
        raw: (N, NOUT) sensor samples (``SensorReadings.raw`` layout).
        declination_rad: of the reference field.

    Returns:
        False (and leaves ``est`` alone) if the accelerometer reads zero.
    """
    ax, ay, az = raw[i, O_ACCEL], raw[i, O_ACCEL + 1], raw[i, O_ACCEL + 2]
    norm = math.sqrt(ax * ax + ay * ay + az * az)
    if not norm > 0.0:
        return False
    dx, dy, dz = -ax / norm, -ay / norm, -az / norm
    mx, my, mz = raw[i, O_MAG], raw[i, O_MAG + 1], raw[i, O_MAG + 2]
    ex, ey, ez = dy * mz - dz * my, dz * mx - dx * mz, dx * my - dy * mx
    e_norm = math.sqrt(ex * ex + ey * ey + ez * ez)
    m_norm = math.sqrt(mx * mx + my * my + mz * mz)
    if not e_norm > 1e-6 * m_norm:  # no usable horizontal field: any heading
        ax, ay, az = (1.0, 0.0, 0.0) if abs(dx) < 0.6 else (0.0, 1.0, 0.0)
        ex, ey, ez = dy * az - dz * ay, dz * ax - dx * az, dx * ay - dy * ax
        e_norm = math.sqrt(ex * ex + ey * ey + ez * ez)
    ex, ey, ez = ex / e_norm, ey / e_norm, ez / e_norm
    nx, ny, nz = ey * dz - ez * dy, ez * dx - ex * dz, ex * dy - ey * dx
    cd, sd = math.cos(declination_rad), math.sin(declination_rad)
    q = quaternion_from_dcm_scalar(
        cd * nx - sd * ex, cd * ny - sd * ey, cd * nz - sd * ez,
        sd * nx + cd * ex, sd * ny + cd * ey, sd * nz + cd * ez,
        dx, dy, dz,
    )  # fmt: skip
    est[i, E_Q], est[i, E_Q + 1], est[i, E_Q + 2], est[i, E_Q + 3] = q
    for j in range(3):
        est[i, E_B + j] = 0.0
    return True


@jit
def propagate(est, cov, work, i, raw, dt, gyro_var, bias_var):
    """Time update of vehicle ``i`` over ``dt`` to the time of its gyro sample (module doc).

    The rate over the step is the mean of the previous and this sample (trapezoidal rule): a
    rectangle on the newest sample alone would lag the attitude by dt / 2 (0.14 deg at
    0.5 rad/s and 100 Hz).
    """
    wx = (0.5 * (raw[i, O_GYRO] + est[i, E_GYRO]) - est[i, E_B]) * dt
    wy = (0.5 * (raw[i, O_GYRO + 1] + est[i, E_GYRO + 1]) - est[i, E_B + 1]) * dt
    wz = (0.5 * (raw[i, O_GYRO + 2] + est[i, E_GYRO + 2]) - est[i, E_B + 2]) * dt
    for j in range(3):
        est[i, E_GYRO + j] = raw[i, O_GYRO + j]
    d0, d1, d2, d3 = _rotation_quaternion(wx, wy, wz)
    _compose(est, i, d0, d1, d2, d3)
    # R = exp(-[w x]) = C(d)^T, so R[a, k] = c[3 k + a].
    c = dcm_body_to_ned_scalar(d0, d1, d2, d3)
    # Blocks of P = [[A, B], [B^T, D]]:  B' = R B - dt D,  A' = (R A - dt B^T) R^T - dt B'.
    for a in range(3):
        for b in range(3):
            sa = c[a] * cov[i, 0, b] + c[3 + a] * cov[i, 1, b] + c[6 + a] * cov[i, 2, b]
            sb = c[a] * cov[i, 0, 3 + b] + c[3 + a] * cov[i, 1, 3 + b] + c[6 + a] * cov[i, 2, 3 + b]
            work[i, 0, a, b] = sa - dt * cov[i, 3 + a, b]  # B^T = lower-left block
            work[i, 1, a, b] = sb - dt * cov[i, 3 + a, 3 + b]
    for a in range(3):
        for b in range(3):
            cov[i, a, 3 + b] = work[i, 1, a, b]
            cov[i, 3 + b, a] = work[i, 1, a, b]
        for b in range(a, 3):  # A' is symmetric: its upper triangle, mirrored
            t = work[i, 0, a, 0] * c[b] + work[i, 0, a, 1] * c[3 + b] + work[i, 0, a, 2] * c[6 + b]
            t -= dt * work[i, 1, a, b]
            cov[i, a, b] = t
            cov[i, b, a] = t
        cov[i, a, a] += gyro_var * dt
        cov[i, 3 + a, 3 + a] += bias_var * dt


@jit
def _scalar_update(cov, vec, i, h0, h1, h2, residual, variance):
    """Fold one scalar measurement ``residual = h . dtheta + noise`` into ``dx`` and ``P``.

    ``P <- P - (P h^T)(P h^T)^T / s`` is computed on the upper triangle and mirrored (P stays
    exactly symmetric; 21 products instead of 36).
    """
    for a in range(6):  # vec[i, 1] = P h^T
        vec[i, 1, a] = cov[i, a, 0] * h0 + cov[i, a, 1] * h1 + cov[i, a, 2] * h2
    inverse = 1.0 / (h0 * vec[i, 1, 0] + h1 * vec[i, 1, 1] + h2 * vec[i, 1, 2] + variance)
    gain = (residual - (h0 * vec[i, 0, 0] + h1 * vec[i, 0, 1] + h2 * vec[i, 0, 2])) * inverse
    for a in range(6):
        vec[i, 0, a] += vec[i, 1, a] * gain
        scaled = vec[i, 1, a] * inverse
        for b in range(a, 6):
            value = cov[i, a, b] - scaled * vec[i, 1, b]
            cov[i, a, b] = value
            cov[i, b, a] = value


@jit
def _direction_update(cov, vec, i, mx, my, mz, ux, uy, uz, variance, robust_gain):
    """Fuse a measured unit vector ``m`` against its prediction ``u`` (both in body axes).

    The residual is the rotation vector ``z`` that turns ``m`` onto ``u`` (exact at any angle),
    ``z = P_perp dtheta + v`` to first order with ``P_perp = I - u u^T``. Its components on an
    orthonormal basis ``(e1, e2)`` of the plane normal to ``u`` are two independent scalar
    measurements ``e_k . dtheta`` (the component along ``u`` is zero by construction: a rotation
    about ``u`` does not move it), each with noise
    ``variance + k^2 max(|z|^2 - tr(P_perp P P_perp), 0)`` (module docstring).
    """
    sx_, sy_, sz_ = my * uz - mz * uy, mz * ux - mx * uz, mx * uy - my * ux
    sine2 = sx_ * sx_ + sy_ * sy_ + sz_ * sz_
    cosine = mx * ux + my * uy + mz * uz
    if sine2 < 1e-2 and cosine > 0.0:
        # angle / sin(angle) = 1 + s^2/6 + 3 s^4/40 + 5 s^6/112 + ...: below s = 0.1 the first
        # omitted term is 35 s^8 / 1152 < 3.1e-10 (relative), far below any sensor noise.
        scale = 1.0 + sine2 * (1.0 / 6.0 + sine2 * (3.0 / 40.0 + sine2 * (5.0 / 112.0)))
    else:
        sine = math.sqrt(sine2)
        scale = math.atan2(sine, cosine) / sine if sine > 1e-12 else 1.0
    if robust_gain > 0.0:
        # Robust weighting: only the part of the residual beyond what the attitude uncertainty
        # explains is penalised, so a large error with a large P converges at once.
        spread = cov[i, 0, 0] + cov[i, 1, 1] + cov[i, 2, 2]
        for a in range(3):
            u_a = ux if a == 0 else (uy if a == 1 else uz)
            spread -= u_a * (cov[i, a, 0] * ux + cov[i, a, 1] * uy + cov[i, a, 2] * uz)
        variance += robust_gain * robust_gain * max(scale * scale * sine2 - spread, 0.0)
    # e1 = u x (the body axis least aligned with u), normalised; e2 = u x e1.
    if abs(ux) <= abs(uy) and abs(ux) <= abs(uz):
        ax, ay, az = 0.0, uz, -uy
    elif abs(uy) <= abs(uz):
        ax, ay, az = -uz, 0.0, ux
    else:
        ax, ay, az = uy, -ux, 0.0
    k = 1.0 / math.sqrt(ax * ax + ay * ay + az * az)
    ax, ay, az = ax * k, ay * k, az * k
    bx, by, bz = uy * az - uz * ay, uz * ax - ux * az, ux * ay - uy * ax
    zx, zy, zz = scale * sx_, scale * sy_, scale * sz_
    _scalar_update(cov, vec, i, ax, ay, az, ax * zx + ay * zy + az * zz, variance)
    _scalar_update(cov, vec, i, bx, by, bz, bx * zx + by * zy + bz * zz, variance)


@jit
def _heading_update(p, cov, vec, i, c, bx, by, bz):
    """Fuse the magnetic heading of the field sample ``b`` (heading mode, module docstring)."""
    mn = c[0] * bx + c[1] * by + c[2] * bz
    me = c[3] * bx + c[4] * by + c[5] * bz
    md = c[6] * bx + c[7] * by + c[8] * bz
    horizontal2 = mn * mn + me * me
    fraction = p["mag_min_horizontal_fraction"]
    if not horizontal2 > fraction * fraction * (horizontal2 + md * md):
        return
    residual = p["declination_rad"] - math.atan2(me, mn)
    if residual > math.pi:  # wrap to (-pi, pi]
        residual -= 2.0 * math.pi
    elif residual <= -math.pi:
        residual += 2.0 * math.pi
    _scalar_update(cov, vec, i, c[6], c[7], c[8], residual, p["heading_var"])


@jit
def update_vehicle(p, est, cov, work, vec, i, raw, use_accel, use_mag, dt):
    """Propagate vehicle ``i``, then fuse its gravity direction and magnetic field if given.

    The gravity noise grows with the pitot's calibrated airspeed (``raw[i, O_CAS]``; 0 in data
    without one) and the field is fused as a direction or a heading (``p["mag_vector"]``).

    Args:
        p: the estimator's parameter record.
        est: (N, NE) nominal states.
        cov: (N, 6, 6) error covariances.
        work: (N, 3, 3, 3) scratch.
        vec: (N, 2, 6) scratch; row 0 is the error state.
        i: vehicle index.
        raw: (N, NOUT) sensor samples (``SensorReadings.raw`` layout): gyro [rad/s],
            accelerometer [m/s^2], magnetometer [any unit], calibrated airspeed [m/s].
        use_accel: fuse this step's accelerometer sample.
        use_mag: fuse this step's magnetometer sample.
        dt: the step [s].
    """
    propagate(est, cov, work, i, raw, dt, p["gyro_var"], p["bias_var"])
    for a in range(6):
        vec[i, 0, a] = 0.0
    c = _dcm(est, i)
    ax, ay, az = raw[i, O_ACCEL], raw[i, O_ACCEL + 1], raw[i, O_ACCEL + 2]
    norm = math.sqrt(ax * ax + ay * ay + az * az)
    if use_accel and norm > 0.0 and abs(norm - G0) <= p["accel_gate_m_s2"]:
        # In flight the specific force is gravity plus the flight path's acceleration, which no
        # sensor here measures (the pitot sees only the axial airspeed): noise grows with speed.
        airspeed_noise = p["accel_airspeed_gain_per_s"] * raw[i, O_CAS]
        noise = p["accel_var"] + airspeed_noise * airspeed_noise
        inverse = 1.0 / norm
        _direction_update(
            cov, vec, i, ax * inverse, ay * inverse, az * inverse, -c[6], -c[7], -c[8],
            noise * inverse * inverse, p["accel_residual_gain"],
        )  # fmt: skip
    if use_mag:
        if vec[i, 0, 0] ** 2 + vec[i, 0, 1] ** 2 + vec[i, 0, 2] ** 2 > 1e-6:
            # Fold a large tilt correction in before the magnetometer is linearised: a field
            # measured through a wrong tilt is off by up to tan(inclination) x tilt.
            _fold(est, cov, work, vec, i)
            c = _dcm(est, i)
        bx, by, bz = raw[i, O_MAG], raw[i, O_MAG + 1], raw[i, O_MAG + 2]
        if p["mag_vector"] == 0:
            _heading_update(p, cov, vec, i, c, bx, by, bz)
        else:
            b_norm = math.sqrt(bx * bx + by * by + bz * bz)
            if b_norm > 0.0:
                rn, re, rd = p["mag_reference"][0], p["mag_reference"][1], p["mag_reference"][2]
                inverse = 1.0 / b_norm
                _direction_update(
                    cov, vec, i, bx * inverse, by * inverse, bz * inverse,
                    c[0] * rn + c[3] * re + c[6] * rd,
                    c[1] * rn + c[4] * re + c[7] * rd,
                    c[2] * rn + c[5] * re + c[8] * rd,
                    p["mag_var"], 0.0,
                )  # fmt: skip
    _fold(est, cov, work, vec, i)
