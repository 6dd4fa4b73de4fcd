"""Tasks: reference signals, start states and scheduled disturbances, sampled per episode.

Every episode draws, per vehicle, from its own streams (``tvc_gym.physics.rng``):

- the *initial* stream: operating point, heading, start-state perturbation, disturbance;
- the *reference* stream: per axis (roll, pitch, yaw) a signal kind and its parameters.

Each draw consumes a fixed number of uniforms whatever the kind, so the streams stay aligned.
What is drawn is stored in plain arrays (``reference`` rows, ``task`` rows, the start state), which
are also what ``info["episode_record"]`` reports and what a replay writes back.

Reference signals r(t) (offsets from the base attitude, per axis; A amplitude, t0 start,
T unit duration; flight-test manoeuvres, e.g. Jategaonkar, *Flight Vehicle System
Identification*, 2nd ed., sec. 2.5):

- ``hold``: 0;
- ``step``: A for t >= t0;
- ``doublet``: +A on [t0, t0 + T), -A on [t0 + T, t0 + 2T);
- ``3211``: +A for 3T, -A for 2T, +A for T, -A for T, from t0;
- ``smooth``: sum_k a_k (sin(2 pi f_k t + phi_k) - sin phi_k), K = 4, sum a_k = A / 2 (so
  |r| <= |A|, r(0) = 0), f_k uniform in [0.05, f_max].

A is drawn uniform in [-A_max, A_max] per axis (``reference.amplitude_deg``), t0 and T uniform in
``start_s`` and ``pulse_s``.

The reference attitude is ``q_ref = q_base (x) q_zyx(r_roll, r_pitch, r_yaw)``: offsets are body
rotations applied to the base (trim, or nose-up hover) attitude.
"""

from __future__ import annotations

import math

import numpy as np

from tvc_gym.physics import state as sx
from tvc_gym.physics.atmosphere import (
    atmosphere_scalar,
    calibrated_airspeed_scalar,
    impact_pressure_scalar,
)
from tvc_gym.physics.frames import quaternion_from_euler_zyx_scalar, quaternion_multiply_scalar
from tvc_gym.physics.jit import jit
from tvc_gym.physics.rng import next_uniform

REFERENCE_KINDS = ("hold", "step", "doublet", "3211", "smooth")
K_HOLD, K_STEP, K_DOUBLET, K_3211, K_SMOOTH = range(5)
SMOOTH_COMPONENTS = 4
SMOOTH_MIN_FREQUENCY_HZ = 0.05

# Reference row (per axis) layout.
R_KIND = 0
R_AMPLITUDE = 1
R_START = 2
R_UNIT = 3
R_SMOOTH_A = 4
R_SMOOTH_F = R_SMOOTH_A + SMOOTH_COMPONENTS
R_SMOOTH_PHASE = R_SMOOTH_F + SMOOTH_COMPONENTS
R_SMOOTH_SIN_PHASE = R_SMOOTH_PHASE + SMOOTH_COMPONENTS  # sin(phase_k): spares a sine a step
NR = R_SMOOTH_SIN_PHASE + SMOOTH_COMPONENTS
REFERENCE_DRAWS = NR  # uniforms per axis

# Task row layout (per vehicle).
T_Q_BASE = 0  # 4: base attitude
T_POSITION = 4  # 3: target position NED [m]
T_AIRSPEED = 7  # target airspeed [m/s]
T_ALTITUDE = 8  # target altitude [m]
T_KICK_TIME = 9  # disturbance time [s] (inf: none)
T_KICK_RATE = 10  # 3: body-rate kick [rad/s]
T_OPERATING_POINT = 13  # index of the operating point
T_AIRSPEED_PITOT = 14  # the target as the pitot reads it: CAS of the axial airspeed [m/s]
NT = 15

# Sampling settings vector (built by ``sampling_settings``).
S_KIND_CDF = 0  # 5 cumulative kind weights
S_AMPLITUDE = 5  # 3 [rad]
S_START = 8  # 2 [s]
S_UNIT = 10  # 2 [s]
S_SMOOTH_FMAX = 12
S_INIT_ATTITUDE = 13  # [rad]
S_INIT_RATE = 14  # [rad/s]
S_INIT_VELOCITY = 15  # [m/s]
S_HEADING = 16  # [rad], nan: random
S_KICK_RATE = 17  # [rad/s], 0: none
S_KICK_TIME = 18  # 2 [s]
S_HOVER = 20  # 1.0 for the hover task
NS = 21


def sampling_settings(task) -> np.ndarray:
    """Pack a task configuration (``tvc_gym.envs.config``) into the (NS,) settings vector."""
    s = np.zeros(NS)
    s[S_INIT_ATTITUDE] = task.initial.attitude_rad
    s[S_INIT_RATE] = task.initial.rate_rad_s
    s[S_INIT_VELOCITY] = task.initial.velocity_m_s
    s[S_KICK_TIME : S_KICK_TIME + 2] = math.inf
    if task.kind == "attitude_tracking":
        ref = task.reference
        weights = np.array([ref.kinds.get(name, 0.0) for name in REFERENCE_KINDS])
        s[S_KIND_CDF : S_KIND_CDF + 5] = np.cumsum(weights) / weights.sum()
        s[S_AMPLITUDE : S_AMPLITUDE + 3] = ref.amplitude_rad
        s[S_START : S_START + 2] = ref.start_s
        s[S_UNIT : S_UNIT + 2] = ref.pulse_s
        s[S_SMOOTH_FMAX] = ref.smooth_max_frequency_hz
        s[S_HEADING] = 0.0
    else:
        s[S_KIND_CDF : S_KIND_CDF + 5] = 1.0  # always "hold"
        s[S_SMOOTH_FMAX] = 1.0
        s[S_HEADING] = task.heading_rad
        s[S_KICK_RATE] = task.disturbance.rate_rad_s
        if task.disturbance.rate_deg_s > 0.0:
            s[S_KICK_TIME : S_KICK_TIME + 2] = task.disturbance.time_s
        s[S_HOVER] = 1.0
    return s


@jit
def _uniform_between(states, i, low, high):
    """One draw, uniform in [low, high]; exactly ``low`` when the bounds are equal (even inf)."""
    u = next_uniform(states, i)
    if high == low:
        return low
    return low + (high - low) * u


@jit
def sample_reference_axis(states, i, settings, axis, row):
    """Draw one axis's reference parameters into ``row`` (NR,) from stream ``states[i]``."""
    u = next_uniform(states, i)
    kind = K_SMOOTH
    for k in range(5):
        if u <= settings[S_KIND_CDF + k]:
            kind = k
            break
    row[R_KIND] = kind
    amplitude = settings[S_AMPLITUDE + axis]
    row[R_AMPLITUDE] = amplitude * (2.0 * next_uniform(states, i) - 1.0)
    row[R_START] = _uniform_between(states, i, settings[S_START], settings[S_START + 1])
    row[R_UNIT] = _uniform_between(states, i, settings[S_UNIT], settings[S_UNIT + 1])
    total = 0.0
    for k in range(SMOOTH_COMPONENTS):
        row[R_SMOOTH_A + k] = next_uniform(states, i)
        total += row[R_SMOOTH_A + k]
        row[R_SMOOTH_F + k] = _uniform_between(
            states,
            i,
            SMOOTH_MIN_FREQUENCY_HZ,
            max(SMOOTH_MIN_FREQUENCY_HZ, settings[S_SMOOTH_FMAX]),
        )
        row[R_SMOOTH_PHASE + k] = 2.0 * math.pi * next_uniform(states, i)
        row[R_SMOOTH_SIN_PHASE + k] = math.sin(row[R_SMOOTH_PHASE + k])
    for k in range(SMOOTH_COMPONENTS):  # sum a_k = A / 2 (signed): |r| <= |A|
        row[R_SMOOTH_A + k] *= 0.5 * row[R_AMPLITUDE] / total
    if kind == K_HOLD:
        row[R_AMPLITUDE] = 0.0


@jit
def reference_value(row, t):
    """Reference offset r(t) [rad] of one axis (module docstring)."""
    kind = row[R_KIND]
    a = row[R_AMPLITUDE]
    s = t - row[R_START]
    unit = row[R_UNIT]
    if kind == K_STEP:
        return a if s >= 0.0 else 0.0
    if kind == K_DOUBLET:
        if 0.0 <= s < unit:
            return a
        if unit <= s < 2.0 * unit:
            return -a
        return 0.0
    if kind == K_3211:
        if 0.0 <= s < 3.0 * unit:
            return a
        if 3.0 * unit <= s < 5.0 * unit:
            return -a
        if 5.0 * unit <= s < 6.0 * unit:
            return a
        if 6.0 * unit <= s < 7.0 * unit:
            return -a
        return 0.0
    if kind == K_SMOOTH:
        total = 0.0
        for k in range(SMOOTH_COMPONENTS):
            phase = row[R_SMOOTH_PHASE + k]
            total += row[R_SMOOTH_A + k] * (
                math.sin(2.0 * math.pi * row[R_SMOOTH_F + k] * t + phase)
                - row[R_SMOOTH_SIN_PHASE + k]
            )
        return total
    return 0.0


@jit
def reference_attitude(reference, task, t, offsets):
    """Reference quaternion at time t; writes the three offsets [rad] into ``offsets``."""
    for axis in range(3):
        offsets[axis] = reference_value(reference[axis], t)
    d0, d1, d2, d3 = quaternion_from_euler_zyx_scalar(offsets[0], offsets[1], offsets[2])
    b = T_Q_BASE
    return quaternion_multiply_scalar(
        task[b], task[b + 1], task[b + 2], task[b + 3], d0, d1, d2, d3
    )


@jit
def _axis_angle_quaternion(x, y, z):
    """Unit quaternion of the rotation vector (x, y, z) [rad]."""
    angle = math.sqrt(x * x + y * y + z * z)
    if angle < 1e-12:
        return 1.0, 0.5 * x, 0.5 * y, 0.5 * z
    s = math.sin(0.5 * angle) / angle
    return math.cos(0.5 * angle), s * x, s * y, s * z


@jit
def pitot_airspeed_m_s(altitude_m, axial_airspeed_m_s):
    """Noise-free pitot reading [m/s]: the CAS of the axial air velocity, in still air.

    ``sensors_models.pitot_sample`` without noise, bias and installation error, at a geopotential
    altitude [m].
    """
    _, pressure, _, sound, _ = atmosphere_scalar(altitude_m, False)
    qc = impact_pressure_scalar(pressure, max(axial_airspeed_m_s, 0.0) / sound)
    return calibrated_airspeed_scalar(qc)


@jit
def sample_episode(
    rows, initial_states, reference_states, settings, starts, start_commands, state, commands,
    reference, task,
):  # fmt: skip
    """Draw one episode per row: start state, start commands, reference and task rows.

    Args:
        rows: (k,) int64 vehicle index of each draw (where ``reference`` and ``task`` go).
        initial_states: (k,) uint64 "initial" streams (advanced).
        reference_states: (k,) uint64 "reference" streams (advanced).
        settings: (NS,) from ``sampling_settings``.
        starts: (P, NX) trim states of the P operating points (nose-up hover: P = 1).
        start_commands: (P, NU) their trim commands.
        state: (k, NX) out: start states (rotor speed and servo outputs are set on commit).
        commands: (k, NU) out: start commands.
        reference: (N, 3, NR) out, rows ``rows``.
        task: (N, NT) out, rows ``rows``.
    """
    for i in range(state.shape[0]):
        num_points = starts.shape[0]
        point = min(num_points - 1, int(next_uniform(initial_states, i) * num_points))
        x = state[i]
        x[:] = starts[point]
        commands[i] = start_commands[point]
        heading = settings[S_HEADING]
        u_heading = next_uniform(initial_states, i)
        if math.isnan(heading):
            heading = math.pi * (2.0 * u_heading - 1.0)
        row = task[rows[i]]
        if settings[S_HOVER] > 0.0:
            b0, b1, b2, b3 = quaternion_from_euler_zyx_scalar(0.0, 0.5 * math.pi, heading)
        else:
            b0, b1, b2, b3 = x[sx.Q0], x[sx.Q1], x[sx.Q2], x[sx.Q3]
            h0, h1, h2, h3 = quaternion_from_euler_zyx_scalar(0.0, 0.0, heading)
            b0, b1, b2, b3 = quaternion_multiply_scalar(h0, h1, h2, h3, b0, b1, b2, b3)
        row[T_Q_BASE], row[T_Q_BASE + 1], row[T_Q_BASE + 2], row[T_Q_BASE + 3] = b0, b1, b2, b3
        row[T_POSITION] = x[sx.POS_N]
        row[T_POSITION + 1] = x[sx.POS_E]
        row[T_POSITION + 2] = x[sx.POS_D]
        row[T_ALTITUDE] = -x[sx.POS_D]
        u, v, w = x[sx.VEL_U], x[sx.VEL_V], x[sx.VEL_W]
        row[T_AIRSPEED] = math.sqrt(u * u + v * v + w * w)
        # The pitot senses the axial component: at the trim's 57 deg angle of attack its CAS is
        # about half the airspeed, so the measured sources' airspeed error is taken against it.
        row[T_AIRSPEED_PITOT] = pitot_airspeed_m_s(-x[sx.POS_D], u)
        row[T_OPERATING_POINT] = point
        a = settings[S_INIT_ATTITUDE]
        e0, e1, e2, e3 = _axis_angle_quaternion(
            _uniform_between(initial_states, i, -a, a),
            _uniform_between(initial_states, i, -a, a),
            _uniform_between(initial_states, i, -a, a),
        )
        q0, q1, q2, q3 = quaternion_multiply_scalar(b0, b1, b2, b3, e0, e1, e2, e3)
        x[sx.Q0], x[sx.Q1], x[sx.Q2], x[sx.Q3] = q0, q1, q2, q3
        r = settings[S_INIT_RATE]
        v = settings[S_INIT_VELOCITY]
        for k in range(3):
            x[sx.OMEGA_P + k] = _uniform_between(initial_states, i, -r, r)
        for k in range(3):
            x[sx.VEL_U + k] += _uniform_between(initial_states, i, -v, v)
        row[T_KICK_TIME] = _uniform_between(
            initial_states, i, settings[S_KICK_TIME], settings[S_KICK_TIME + 1]
        )
        # Uniform direction on the sphere (Archimedes): z uniform in [-1, 1], azimuth uniform.
        z = 2.0 * next_uniform(initial_states, i) - 1.0
        azimuth = 2.0 * math.pi * next_uniform(initial_states, i)
        ring = math.sqrt(max(0.0, 1.0 - z * z))
        kick = settings[S_KICK_RATE]
        row[T_KICK_RATE] = kick * ring * math.cos(azimuth)
        row[T_KICK_RATE + 1] = kick * ring * math.sin(azimuth)
        row[T_KICK_RATE + 2] = kick * z
        for axis in range(3):
            sample_reference_axis(reference_states, i, settings, axis, reference[rows[i], axis])
