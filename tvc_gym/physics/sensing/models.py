"""Sensor error models as numba kernels: IMU, magnetometer, barometer, pitot, delay lines.

One sample of each sensor for one vehicle; ``tvc_gym.physics.sensing.suite`` composes them into the
per-vehicle measurement and owns the arrays. Parameters are one ``SENSOR_PARAMS_DTYPE`` record
``p`` (read as ``p["field"]``), per-vehicle float state ``dyn`` (layout ``D_*`` of
``sensors_params``) and the vehicle's row of random streams (``tvc_gym.physics.rng``, one
column per sensor). A noise term whose standard deviation is 0 draws nothing, so an ideal sensor
consumes no random numbers and returns its true input exactly.

Models (docs/sensors.md sections 2-5):

- IMU axis ``j``: ``y_j = sat(quant(sum_c A_jc t_c + b_on_j + b_gm_j + b_rw_j + n_j))`` with
  ``A = diag(1 + s) + M`` (scale factor, non-orthogonal misalignment), ``t`` the true angular
  rate or specific force at the IMU;
- magnetometer ``m = sat(S C_bn^T B_ned + h + n)`` (soft iron S, hard iron h);
- barometer: lagged static pressure plus bias (turn-on + random walk) and white noise, converted
  to pressure altitude by the inverse US76 model (``pressure_altitude_scalar``);
- pitot: impact pressure of the air-relative speed along body +x, times the installation error
  ``(1 + e)``, plus bias and noise; IAS from it by the subsonic CAS formula, CAS after removing
  ``(1 + e)``; both 0 below the minimum IAS.
"""

from __future__ import annotations

import numpy as np

from tvc_gym.physics.atmosphere import (
    calibrated_airspeed_scalar,
    impact_pressure_scalar,
    pressure_altitude_scalar,
)
from tvc_gym.physics.jit import jit
from tvc_gym.physics.rng import next_normal
from tvc_gym.physics.sensing.params import (
    BARO,
    D_BARO_BIAS,
    D_BARO_LAG,
    D_BARO_RW,
    D_GM,
    D_MATRIX,
    D_PITOT_BIAS,
    D_RW,
    D_TURN_ON,
    MAG,
    PITOT,
    TURN_ON,
)

__all__ = [
    "baro_sample",
    "delay_fill",
    "delay_push",
    "draw_turn_on",
    "imu_sample",
    "mag_sample",
    "pitot_sample",
]


@jit
def _draw(std, streams, i, column):
    """``std`` times a standard normal of stream ``streams[i, column]``; 0 (no draw) if std = 0."""
    if std > 0.0:
        return std * next_normal(streams, (i, column))
    return 0.0


@jit
def _finish(value, quantum, limit):
    """Quantize (if ``quantum > 0``) then saturate at +-``limit``."""
    if quantum > 0.0:
        value = quantum * np.floor(value / quantum + 0.5)  # float floor (actuators.quantize)
    return min(max(value, -limit), limit)


@jit
def draw_turn_on(p, dyn, streams, i):
    """Draw vehicle ``i``'s power-on errors from its ``TURN_ON`` stream; clear the filter states.

    Order (fixed, so the same seed gives the same sensor): per IMU (gyro, accel): three biases,
    the 3x3 matrix row by row (diagonal ``1 + scale``, off-diagonal misalignment), the initial
    Gauss-Markov biases (stationary); then the barometer and pitot offsets.
    """
    for k in range(2):
        for j in range(3):
            dyn[i, D_TURN_ON + 3 * k + j] = _draw(p["imu_turn_on_std"][k], streams, i, TURN_ON)
        for row in range(3):
            for col in range(3):
                if row == col:
                    value = 1.0 + _draw(p["imu_scale_std"][k], streams, i, TURN_ON)
                else:
                    value = _draw(p["imu_misalignment_std"][k], streams, i, TURN_ON)
                dyn[i, D_MATRIX + 9 * k + 3 * row + col] = value
        for j in range(3):
            dyn[i, D_GM + 3 * k + j] = _draw(p["imu_gm_sigma"][k], streams, i, TURN_ON)
            dyn[i, D_RW + 3 * k + j] = 0.0
    dyn[i, D_BARO_BIAS] = _draw(p["baro_turn_on_std_pa"], streams, i, TURN_ON)
    dyn[i, D_BARO_RW] = 0.0
    dyn[i, D_BARO_LAG] = 0.0
    dyn[i, D_PITOT_BIAS] = _draw(p["pitot_turn_on_std_pa"], streams, i, TURN_ON)


@jit
def imu_sample(k, p, dyn, streams, i, tx, ty, tz, lines):
    """IMU sensor ``k`` (GYRO or ACCEL) of vehicle ``i`` samples the true ``(tx, ty, tz)``.

    Writes row 0 of its delay line ``lines[i, k]``. Per axis, in this order: white noise,
    Gauss-Markov step, random-walk step (stream ``k``).
    """
    m = D_MATRIX + 9 * k
    white = p["imu_white_std"][k]
    phi = p["imu_gm_phi"][k]
    drive = p["imu_gm_drive"][k]
    step = p["imu_rw_step"][k]
    quantum = p["imu_quantization"][k]
    limit = p["imu_range"][k]
    for j in range(3):
        r = m + 3 * j
        true = dyn[i, r] * tx + dyn[i, r + 1] * ty + dyn[i, r + 2] * tz
        noise = _draw(white, streams, i, k)
        g = D_GM + 3 * k + j
        if drive > 0.0:
            dyn[i, g] = phi * dyn[i, g] + drive * next_normal(streams, (i, k))
        w = D_RW + 3 * k + j
        if step > 0.0:
            dyn[i, w] += step * next_normal(streams, (i, k))
        value = true + dyn[i, D_TURN_ON + 3 * k + j] + dyn[i, g] + dyn[i, w] + noise
        lines[i, k, 0, j] = _finish(value, quantum, limit)


@jit
def mag_sample(p, streams, i, bx, by, bz, lines):
    """Magnetometer sample [uT] of the true body-axis field ``(bx, by, bz)`` (row 0 of its line)."""
    soft = p["mag_soft_iron"]
    hard = p["mag_hard_iron_ut"]
    white = p["mag_white_std_ut"]
    limit = p["mag_range_ut"]
    for j in range(3):
        value = soft[j, 0] * bx + soft[j, 1] * by + soft[j, 2] * bz + hard[j]
        lines[i, MAG, 0, j] = _finish(value + _draw(white, streams, i, MAG), 0.0, limit)


@jit
def baro_sample(p, dyn, streams, i, pressure_pa, first, lines):
    """Barometer sample: static pressure [Pa] and its pressure altitude [m] (row 0 of its line).

    The lag state starts at the true pressure on the first sample (no start-up transient).
    """
    if first:
        dyn[i, D_BARO_LAG] = pressure_pa
    else:
        alpha = p["baro_lag_alpha"]
        dyn[i, D_BARO_LAG] = alpha * dyn[i, D_BARO_LAG] + (1.0 - alpha) * pressure_pa
    step = p["baro_rw_step_pa"]
    if step > 0.0:
        dyn[i, D_BARO_RW] += step * next_normal(streams, (i, BARO))
    noise = _draw(p["baro_white_std_pa"], streams, i, BARO)
    measured = dyn[i, D_BARO_LAG] + dyn[i, D_BARO_BIAS] + dyn[i, D_BARO_RW] + noise
    lines[i, BARO, 0, 0] = measured
    lines[i, BARO, 0, 1] = pressure_altitude_scalar(measured)
    lines[i, BARO, 0, 2] = 0.0


@jit
def pitot_sample(p, dyn, streams, i, pressure_pa, sound_m_s, axial_airspeed_m_s, lines):
    """Pitot sample: (impact pressure [Pa], IAS [m/s], CAS [m/s]) in row 0 of its line.

    The probe points along body +x and senses the air-relative speed component along it
    (reverse flow reads 0 impact pressure).
    """
    speed = max(axial_airspeed_m_s, 0.0)
    error = p["pitot_position_error"]
    qc = impact_pressure_scalar(pressure_pa, speed / sound_m_s) * (1.0 + error)
    qc = qc + dyn[i, D_PITOT_BIAS] + _draw(p["pitot_white_std_pa"], streams, i, PITOT)
    ias = calibrated_airspeed_scalar(qc)
    cas = ias if error == 0.0 else calibrated_airspeed_scalar(qc / (1.0 + error))
    if not ias >= p["pitot_min_airspeed_m_s"] or ias <= 0.0:
        ias = 0.0
        cas = 0.0
    lines[i, PITOT, 0, 0] = qc
    lines[i, PITOT, 0, 1] = ias
    lines[i, PITOT, 0, 2] = cas


@jit
def delay_push(lines, i, s, first):
    """Shift delay line ``lines[i, s]`` (L, 3) by one sample (row 0 is written next)."""
    if not first:
        for j in range(lines.shape[2] - 1, 0, -1):
            for c in range(3):
                lines[i, s, j, c] = lines[i, s, j - 1, c]


@jit
def delay_fill(lines, i, s):
    """Copy row 0 of ``lines[i, s]`` into every row (the first sample stands for the history)."""
    for j in range(1, lines.shape[2]):
        for c in range(3):
            lines[i, s, j, c] = lines[i, s, 0, c]
