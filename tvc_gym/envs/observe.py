"""The compiled per-step drivers of the env engine: observation, reward and termination in one call.

``observe_rows`` runs after ``Simulator.step`` (``MODE_STEP``) or after a reset (``MODE_RESET``)
over the given rows: it advances the episode clocks, applies scheduled disturbances, evaluates the
reference, fills the feature row, copies the configured columns into the float32 observation
(clipped to the space, NaN replaced and flagged), and in step mode computes the named reward
terms, the termination reason and the time-limit truncation. ``commit_rows`` writes sampled start
states into the simulator's arrays (the per-row equivalent of ``Simulator.reset``).
``begin_episodes`` draws the per-episode stream seeds and samples the episodes.

Nothing here allocates; every array is owned by ``tvc_gym.envs.engine.Engine``.
"""

from __future__ import annotations

import math

import numpy as np

from tvc_gym.envs import layout as lay
from tvc_gym.envs import tasks as tk
from tvc_gym.envs.rewards import NW, reward_terms
from tvc_gym.envs.termination import NL, termination_code
from tvc_gym.physics import state as sx
from tvc_gym.physics.aero import air_data, airspeed_crossflow
from tvc_gym.physics.elementary import atan2
from tvc_gym.physics.frames import (
    euler_zyx_from_quaternion_scalar,
    normalize_quaternion_inplace,
    quaternion_multiply_scalar,
    rotate_body_to_ned,
    rotate_ned_to_body,
)
from tvc_gym.physics.jit import jit
from tvc_gym.physics.propulsion import rotor_speed_target
from tvc_gym.physics.rng import next_word

MODE_STEP = 0
MODE_RESET = 1

SOURCE_CODES = {"true": 0, "estimated": 1, "sensors": 2}

# Settings vector: scalars, then the reward weights, then the termination limits.
E_DT = 0
E_MAX_STEPS = 1
E_SOURCE = 2
E_EULER_OBSERVED = 3  # 1.0 if an observation column reads euler_rad (else it is not computed)
E_AIR_ANGLES_OBSERVED = 4  # likewise alpha_rad or beta_rad
E_WEIGHTS = 5
E_LIMITS = E_WEIGHTS + NW
NE = E_LIMITS + NL

# Truth scratch row: true attitude error, position error, ground velocity NED.
X_ERROR = 0
X_POSITION = 3
X_VELOCITY = 6
NX_TRUTH = 9

EPISODE_WORDS = ("episode", "initial", "parameters", "reference", "wind", "sensors")
"""Per-episode stream seeds drawn from a vehicle's episode stream, in this order."""
NUM_WORDS = len(EPISODE_WORDS)
W_EPISODE, W_INITIAL, W_PARAMETERS, W_REFERENCE, W_WIND, W_SENSORS = range(NUM_WORDS)

RECORD_SEEDS = ("id", "sensor_seed", "wind_seed")
"""Columns of the engine's (N, 3) int64 seed record: 63-bit ids and seeds from the words."""


def settings_vector(
    dt_s: float, max_steps: int, source: str, weights, limits, columns: np.ndarray
) -> np.ndarray:
    """Pack the engine settings into the (NE,) vector ``observe_rows`` reads.

    ``weights`` come from ``rewards.weights_vector``, ``limits`` from
    ``termination.limits_vector``, ``columns`` (the feature column of each observation element)
    from ``layout.ObservationLayout``: features no column reads and nothing else needs (the
    Euler angles, alpha and beta) are not computed.
    """
    v = np.zeros(NE)
    v[E_DT] = dt_s
    v[E_MAX_STEPS] = max_steps
    v[E_SOURCE] = SOURCE_CODES[source]
    observed = set(np.asarray(columns).tolist())
    v[E_EULER_OBSERVED] = bool(observed & set(range(lay.F_EULER, lay.F_EULER + 3)))
    v[E_AIR_ANGLES_OBSERVED] = bool(observed & {lay.F_ALPHA, lay.F_BETA})
    v[E_WEIGHTS:E_LIMITS] = weights
    v[E_LIMITS:] = limits
    return v


@jit
def begin_episodes(
    rows, streams, words, settings, starts, start_commands, start, start_cmd, reference, task,
    seeds,
):  # fmt: skip
    """Draw the episode words of ``rows`` and sample their start, reference and task rows.

    Args:
        rows: (k,) int64 vehicle indices.
        streams: (N,) uint64 episode streams (advanced).
        words: (k, NUM_WORDS) uint64 out: the episode's stream seeds (``EPISODE_WORDS``).
        settings: (NS,) ``tasks.sampling_settings``.
        starts: (P, NX) trim states; ``start_commands`` (P, NU) their commands.
        start_commands: (P, NU).
        start: (k, NX) out: start states; ``start_cmd`` (k, NU) out: start commands.
        start_cmd: (k, NU).
        reference: (N, 3, NR) reference rows (rows ``rows`` written).
        task: (N, NT) task rows (rows ``rows`` written).
        seeds: (N, 3) int64 seed record (``RECORD_SEEDS``; rows ``rows`` written).
    """
    for j in range(rows.shape[0]):
        for k in range(NUM_WORDS):
            words[j, k] = next_word(streams, rows[j])
        one = np.uint64(1)
        seeds[rows[j], 0] = np.int64(words[j, W_EPISODE] >> one)
        seeds[rows[j], 1] = np.int64(words[j, W_SENSORS] >> one)
        seeds[rows[j], 2] = np.int64(words[j, W_WIND] >> one)
    tk.sample_episode(
        rows, words[:, W_INITIAL], words[:, W_REFERENCE], settings, starts, start_commands,
        start, start_cmd, reference, task,
    )  # fmt: skip


@jit
def _rotation_vector(w, x, y, z):
    """Rotation vector [rad] of a unit quaternion, the shorter way round (|angle| <= pi)."""
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        return 2.0 * x, 2.0 * y, 2.0 * z
    k = 2.0 * atan2(s, w) / s
    return k * x, k * y, k * z


@jit
def _error(r0, r1, r2, r3, q0, q1, q2, q3):
    """Attitude error: rotation vector of ``q_ref^-1 (x) q`` (body axes)."""
    e0, e1, e2, e3 = quaternion_multiply_scalar(r0, -r1, -r2, -r3, q0, q1, q2, q3)
    return _rotation_vector(e0, e1, e2, e3)


@jit
def observe_row(
    i, mode, state, wind, measured, actions, previous, reference, task, steps, diverged,
    settings, columns, bounds, features, truth, obs, terms, reward, code, truncated,
):  # fmt: skip
    """Row ``i`` of ``observe_rows`` (the same arguments, with one vehicle index)."""
    dt = settings[E_DT]
    source = settings[E_SOURCE]
    weights = settings[E_WEIGHTS:E_LIMITS]
    limits = settings[E_LIMITS:]
    x = state[i]
    row = task[i]
    f = features[i]
    if mode == MODE_STEP:
        steps[i] += 1
    t = steps[i] * dt
    kick = row[tk.T_KICK_TIME]
    if mode == MODE_STEP and t - dt < kick <= t:
        for k in range(3):
            x[sx.OMEGA_P + k] += row[tk.T_KICK_RATE + k]
    r0, r1, r2, r3 = tk.reference_attitude(reference[i], row, t, f[lay.F_REF : lay.F_REF + 3])
    q0, q1, q2, q3 = x[sx.Q0], x[sx.Q1], x[sx.Q2], x[sx.Q3]
    err = truth[i]
    err[X_ERROR], err[X_ERROR + 1], err[X_ERROR + 2] = _error(r0, r1, r2, r3, q0, q1, q2, q3)
    wn, we, wd = rotate_ned_to_body(q0, q1, q2, q3, wind[i, 0], wind[i, 1], wind[i, 2])
    u_air, v_air, w_air = x[sx.VEL_U] - wn, x[sx.VEL_V] - we, x[sx.VEL_W] - wd
    if settings[E_AIR_ANGLES_OBSERVED] != 0.0:
        airspeed, _, _, f[lay.F_ALPHA], f[lay.F_BETA] = air_data(u_air, v_air, w_air)
    else:
        airspeed, _ = airspeed_crossflow(u_air, v_air, w_air)
    altitude = -x[sx.POS_D]
    vn, ve, vd = rotate_body_to_ned(q0, q1, q2, q3, x[sx.VEL_U], x[sx.VEL_V], x[sx.VEL_W])
    err[X_VELOCITY], err[X_VELOCITY + 1], err[X_VELOCITY + 2] = vn, ve, vd
    distance = 0.0
    for k in range(3):
        d = x[sx.POS_N + k] - row[tk.T_POSITION + k]
        err[X_POSITION + k] = d
        distance += d * d
    distance = math.sqrt(distance)
    m = measured[i]
    if source == 0:
        mq0, mq1, mq2, mq3 = q0, q1, q2, q3
        omega0, omega1, omega2 = x[sx.OMEGA_P], x[sx.OMEGA_Q], x[sx.OMEGA_R]
        m_airspeed = airspeed
        m_altitude = altitude
    else:
        mq0, mq1, mq2, mq3 = m[lay.M_Q], m[lay.M_Q + 1], m[lay.M_Q + 2], m[lay.M_Q + 3]
        omega0, omega1, omega2 = m[lay.M_OMEGA], m[lay.M_OMEGA + 1], m[lay.M_OMEGA + 2]
        m_airspeed = m[lay.M_AIRSPEED]
        m_altitude = m[lay.M_ALTITUDE]
    a = lay.F_ATT_ERR
    f[a], f[a + 1], f[a + 2] = _error(r0, r1, r2, r3, mq0, mq1, mq2, mq3)
    f[lay.F_OMEGA], f[lay.F_OMEGA + 1], f[lay.F_OMEGA + 2] = omega0, omega1, omega2
    f[lay.F_Q], f[lay.F_Q + 1], f[lay.F_Q + 2], f[lay.F_Q + 3] = mq0, mq1, mq2, mq3
    if settings[E_EULER_OBSERVED] != 0.0:
        e = lay.F_EULER
        f[e], f[e + 1], f[e + 2] = euler_zyx_from_quaternion_scalar(mq0, mq1, mq2, mq3)
    f[lay.F_AIRSPEED] = m_airspeed
    f[lay.F_AIRSPEED_ERR] = m_airspeed - row[tk.T_AIRSPEED if source == 0 else tk.T_AIRSPEED_PITOT]
    f[lay.F_ALT_ERR] = m_altitude - row[tk.T_ALTITUDE]
    for k in range(3):
        f[lay.F_POS_ERR + k] = err[X_POSITION + k]
        f[lay.F_VEL + k] = err[X_VELOCITY + k]
        f[lay.F_GYRO + k] = m[lay.M_OMEGA + k]
        f[lay.F_ACCEL + k] = m[lay.M_ACCEL + k]
        f[lay.F_MAG + k] = m[lay.M_MAG + k]
    width = actions.shape[1]
    for k in range(width):
        f[lay.F_PREV_ACTION + k] = actions[i, k] if mode == MODE_STEP else 0.0
    finite = diverged[i] == 0
    o = obs[i]
    for d in range(columns.shape[0]):
        v = f[columns[d]]
        if not math.isfinite(v):
            finite = False
            v = 0.0
        b = bounds[d]
        o[d] = min(b, max(-b, v))
    if mode == MODE_STEP:
        c = termination_code(
            finite, altitude, err[X_ERROR : X_ERROR + 3], x[sx.OMEGA_P : sx.OMEGA_R + 1],
            airspeed, distance, limits,
        )  # fmt: skip
        code[i] = c
        reward[i] = reward_terms(
            c, err[X_ERROR : X_ERROR + 3], x[sx.OMEGA_P : sx.OMEGA_R + 1],
            airspeed - row[tk.T_AIRSPEED], altitude - row[tk.T_ALTITUDE],
            err[X_POSITION : X_POSITION + 3], err[X_VELOCITY : X_VELOCITY + 3], actions[i],
            previous[i], weights, terms[i],
        )  # fmt: skip
        truncated[i] = c == 0 and steps[i] >= settings[E_MAX_STEPS]
        for k in range(width):
            previous[i, k] = actions[i, k]
    else:
        code[i] = 0
        reward[i] = 0.0
        truncated[i] = False
        for k in range(terms.shape[1]):
            terms[i, k] = 0.0
        for k in range(width):
            previous[i, k] = 0.0


@jit
def observe_rows(
    rows, mode, state, wind, measured, actions, previous, reference, task, steps, diverged,
    settings, columns, bounds, features, truth, obs, terms, reward, code, truncated,
):  # fmt: skip
    """Observation, reward terms and termination of the given rows (module docstring).

    Args:
        rows: (k,) int64 vehicle indices.
        mode: ``MODE_STEP`` or ``MODE_RESET``.
        state: (N, NX) simulator state (a scheduled disturbance kick is added to omega).
        wind: (N, 3) wind NED [m/s] at the vehicles.
        measured: (N, NUM_MEASURED) measured quantities (ignored for the "true" source).
        actions: (N, A) clipped actions of this step.
        previous: (N, A) previous clipped actions (updated).
        reference: (N, 3, NR) reference rows.
        task: (N, NT) task rows.
        steps: (N,) int64 episode steps (advanced in step mode).
        diverged: (N,) int64 simulator divergence flags.
        settings: (NE,) from ``settings_vector``.
        columns: (D,) int64 feature column of each observation element.
        bounds: (D,) observation bound (the space is [-bound, bound]).
        features: (N, F) scratch feature rows.
        truth: (N, NX_TRUTH) scratch.
        obs: (N, D) float32 out.
        terms: (N, NUM_TERMS) out: reward terms.
        reward: (N,) out.
        code: (N,) int64 out: termination reason codes.
        truncated: (N,) bool out.
    """
    for j in range(rows.shape[0]):
        observe_row(
            rows[j], mode, state, wind, measured, actions, previous, reference, task, steps,
            diverged, settings, columns, bounds, features, truth, obs, terms, reward, code,
            truncated,
        )  # fmt: skip


@jit
def add_wind_to_velocity(start, wind_ned):
    """Add the wind (k, 3) NED [m/s] to the body-axis velocities of start states (k, NX)."""
    for j in range(start.shape[0]):
        x = start[j]
        u, v, w = rotate_ned_to_body(
            x[sx.Q0], x[sx.Q1], x[sx.Q2], x[sx.Q3], wind_ned[j, 0], wind_ned[j, 1], wind_ned[j, 2]
        )
        x[sx.VEL_U] += u
        x[sx.VEL_V] += v
        x[sx.VEL_W] += w


@jit
def commit_rows(
    rows, starts, start_commands, params, state, buffers, heads, commands, diverged, steps,
    wind, gust, center, trim_center, initial_state, initial_commands,
):  # fmt: skip
    """Write start states into the simulator arrays (``Simulator.reset``, row by row).

    The rotor starts at the steady speed of the start throttle, the servos at rest at the start
    commands (clipped to their limits) with their delay lines filled, battery full, the held wind
    and gust rates zero; the clipped commands are written back into ``start_commands``.

    Args:
        rows: (k,) int64 vehicle indices.
        starts: (k, NX) start states (rigid-body part used).
        start_commands: (k, NU) start commands (servo angles clipped in place).
        params: (N,) vehicle records.
        state: (N, NX) simulator state.
        buffers: (N, 6, L) simulator delay lines.
        heads: (N,) int64 delay-line heads.
        commands: (N, NU) the simulator's held commands.
        diverged: (N,) int64 divergence flags.
        steps: (N,) int64 episode steps.
        wind: (N, 3) the simulator's held wind; ``gust`` (N, 3) its gust rates.
        gust: (N, 3).
        center: (N, NU) action centers (set to the start commands when ``trim_center``).
        trim_center: bool.
        initial_state: (N, NX) record of the start state; ``initial_commands`` (N, NU) likewise.
        initial_commands: (N, NU).
    """
    for j in range(rows.shape[0]):
        i = rows[j]
        p = params[i]
        x = state[i]
        x[:] = 0.0
        for k in range(sx.NX_RIGID):
            x[k] = starts[j, k]
        normalize_quaternion_inplace(x, sx.Q0)
        throttle = min(1.0, max(0.0, start_commands[j, sx.CMD_THROTTLE]))
        start_commands[j, sx.CMD_THROTTLE] = throttle
        x[sx.ROTOR_SPEED] = rotor_speed_target(throttle, p, 1.0)
        for s in range(sx.NUM_SERVOS):
            servo = min(p["servo_max_rad"][s], max(p["servo_min_rad"][s], start_commands[j, s]))
            start_commands[j, s] = servo
            x[sx.SERVO_POSITION0 + s] = servo
            x[sx.SERVO_OUTPUT0 + s] = servo + p["servo_bias_rad"][s]
            for k in range(buffers.shape[2]):
                buffers[i, s, k] = servo
            commands[i, s] = servo
        commands[i, sx.CMD_THROTTLE] = throttle
        heads[i] = 0
        diverged[i] = 0
        steps[i] = 0
        for k in range(3):
            wind[i, k] = 0.0
            gust[i, k] = 0.0
        for k in range(sx.NU):
            initial_commands[i, k] = start_commands[j, k]
            if trim_center:
                center[i, k] = start_commands[j, k]
        for k in range(sx.NX):
            initial_state[i, k] = x[k]
