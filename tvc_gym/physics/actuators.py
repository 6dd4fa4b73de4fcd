"""Servo models (gimbal pitch, gimbal yaw, four canards) and the canard mixer.

Per servo, once per physics substep (FIDELITY 4.3; JSBSim ``FGActuator`` is the template)::

    command -> quantize -> transport delay -> deadband on the command error
            -> 1st-order lag or 2nd-order position loop (exact discretization)
            -> rate limit -> position limits -> backlash -> + bias

The caller keeps the delay line (``delay_line``) and passes the delayed command to
``advance_servo``, which does everything after the delay. Quantization is memoryless and the delay
a pure shift, so ``advance_servo`` quantizes the delayed command: the same as quantizing before it.

Canards, "+" layout seen from behind (canards ahead of the CG): canard 0 top (-z_b), 1 right
(+y_b), 2 bottom (+z_b), 3 left (-y_b). A positive deflection of canard i gives a force along
``x_b x r_i`` (tangential): 0 -> +y, 1 -> +z, 2 -> -y, 3 -> -z, so every canard rolls right wing
down, and with ``r_i = (x_c, ...)``, ``x_c > 0``: canard 0 yaws the nose right, 2 left, 3 pitches
it up, 1 down. Hence the effective deflections ``roll = (d0 + d1 + d2 + d3) / 4``,
``pitch = (d3 - d1) / 2``, ``yaw = (d0 - d2) / 2``, whose inverse is ``DEFAULT_CANARD_MIX``.
"""

from __future__ import annotations

import math

import numpy as np

from tvc_gym.physics.jit import jit
from tvc_gym.physics.params import PARAMS_DTYPE
from tvc_gym.physics.state import NUM_SERVOS, SERVO_NAMES

DEFAULT_CANARD_MIX = np.array(
    [[1.0, 0.0, 1.0], [1.0, -1.0, 0.0], [1.0, 0.0, -1.0], [1.0, 1.0, 0.0]]
)
"""(4, 3) canard commands from (roll, pitch, yaw) commands; rows canard 0..3."""

CANARD_RADIAL_DIRECTION_BODY = np.array(
    [[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]
)
"""(4, 3) unit radial direction of each canard from the body axis, body FRD."""

CANARD_FORCE_DIRECTION_BODY = np.cross([1.0, 0.0, 0.0], CANARD_RADIAL_DIRECTION_BODY)
"""(4, 3) direction of each canard's force for a positive deflection, ``x_b x r_i``, body FRD."""


@jit
def mix_canards(roll, pitch, yaw, mix):
    """Canard commands from roll, pitch and yaw commands: ``c = mix @ (roll, pitch, yaw)``.

    Args:
        roll: Roll command [rad], positive right wing down.
        pitch: Pitch command [rad], positive nose up.
        yaw: Yaw command [rad], positive nose right.
        mix: (4, 3) mixer, ``p["canard_mix"]``.

    Returns:
        (c0, c1, c2, c3) [rad], canard commands.
    """
    return (
        mix[0, 0] * roll + mix[0, 1] * pitch + mix[0, 2] * yaw,
        mix[1, 0] * roll + mix[1, 1] * pitch + mix[1, 2] * yaw,
        mix[2, 0] * roll + mix[2, 1] * pitch + mix[2, 2] * yaw,
        mix[3, 0] * roll + mix[3, 1] * pitch + mix[3, 2] * yaw,
    )


@jit
def canard_effective(c0, c1, c2, c3):
    """Effective roll, pitch and yaw deflections of the four canards (geometry, not the mixer).

    Args:
        c0: Canard 0 (top) deflection [rad].
        c1: Canard 1 (right) deflection [rad].
        c2: Canard 2 (bottom) deflection [rad].
        c3: Canard 3 (left) deflection [rad].

    Returns:
        (roll, pitch, yaw) [rad]: ``((c0+c1+c2+c3)/4, (c3-c1)/2, (c0-c2)/2)``.
    """
    return 0.25 * (c0 + c1 + c2 + c3), 0.5 * (c3 - c1), 0.5 * (c0 - c2)


@jit
def quantize(value, step):
    """Round to the nearest multiple of ``step`` (half up); ``step <= 0`` disables it.

    ``np.floor`` stays in floating point; numba's ``math.floor`` returns an int64, a round trip
    through the integer unit on every servo substep (the same numbers below 2^63).
    """
    if step > 0.0:
        return step * np.floor(value / step + 0.5)
    return value


@jit
def delay_line(buffer, head, servo, value, steps):
    """Write a command into a vehicle's delay ring and read it back ``steps`` substeps later.

    Args:
        buffer: (6, L) float64 ring of past commands [rad] for one vehicle, L = max steps + 1;
            fill it with the initial command before the first substep.
        head: Current write index in [0, L); the caller advances it once per substep,
            ``head = (head + 1) % L``, after all servos.
        servo: Servo index (``SERVO_*``).
        value: Command written now [rad].
        steps: Delay in substeps, in [0, L) (``servo_delay_steps``).

    Returns:
        The command written ``steps`` substeps ago [rad] (``value`` itself when steps = 0).
    """
    buffer[servo, head] = value
    index = head - steps
    if index < 0:  # 0 <= steps < L: one wrap at most (cheaper than an integer modulo)
        index += buffer.shape[1]
    return buffer[servo, index]


@jit
def advance_servo(command, position, rate, output, servo, p, coeffs, dt_s):
    """Advance one servo by one substep, from its (delayed) command to the achieved angle.

    Args:
        command: Delayed command [rad] (from ``delay_line``); quantized here.
        position: Shaft angle at the start of the substep [rad] (state ``servo_position``).
        rate: Shaft rate [rad/s] (state ``servo_rate``): the 2nd-order state, or for a 1st-order
            servo the mean rate of the last substep (not used by its dynamics).
        output: Achieved angle [rad] after backlash, including bias (state ``servo_output``);
            initialize it to ``position + bias``.
        servo: Servo index (``SERVO_*``).
        p: Vehicle record (``PARAMS_DTYPE``).
        coeffs: (6, 6) this vehicle's ``servo_discretization`` rows.
        dt_s: Substep [s] (the one ``coeffs`` was computed for).

    Returns:
        (position [rad], rate [rad/s], output [rad]) after the substep.
    """
    # The data-dependent choices below (deadband, rate limit, backlash) are written as selects,
    # not branches: random commands reverse the servos at random, and the mispredicted branches
    # cost more than the servo's arithmetic (9.4 -> 6.3 ns per servo substep, the same numbers).
    cmd = quantize(command, p["servo_quantization_rad"][servo])
    # Deadband on the command error: hold inside +-w/2, shrink the error by w/2 outside
    # (|err| - w/2 with the sign of err is err - w/2 or err + w/2 exactly; a NaN passes).
    half = 0.5 * p["servo_deadband_rad"][servo]
    err = cmd - position
    excess = abs(err) - half
    err = math.copysign(excess, err) if not excess <= 0.0 else 0.0
    target = position + err
    c = coeffs[servo]
    # Exact discretization with the target held, in error form x = pos - target:
    # [x, rate]_new = [[a11, a12], [a21, a22]] [x, rate] (b1 = 1 - a11, b2 = -a21).
    x = -err
    pos_new = target + c[0] * x + c[1] * rate
    second = p["servo_order"][servo] == 2
    rate_new = c[2] * x + c[3] * rate
    # Rate limit |delta pos| <= rate_max dt (and |rate| <= rate_max for the 2nd order).
    rate_max = p["servo_rate_limit_rad_s"][servo]
    step_max = rate_max * dt_s
    move = pos_new - position
    pos_new = position + step_max if move > step_max else pos_new
    pos_new = position - step_max if move < -step_max else pos_new
    if second:
        rate_new = rate_max if rate_new > rate_max else rate_new
        rate_new = -rate_max if rate_new < -rate_max else rate_new
    else:
        rate_new = (pos_new - position) / dt_s
    # Position limits; the rate is zeroed at a stop.
    if pos_new > p["servo_max_rad"][servo]:
        pos_new = p["servo_max_rad"][servo]
        rate_new = 0.0
    elif pos_new < p["servo_min_rad"][servo]:
        pos_new = p["servo_min_rad"][servo]
        rate_new = 0.0
    # Backlash of full width b: the output moves only when the shaft leaves +-b/2 around it.
    bias = p["servo_bias_rad"][servo]
    half_play = 0.5 * p["servo_backlash_rad"][servo]
    out_play = output - bias
    pushed_up = pos_new - half_play + bias
    pushed_down = pos_new + half_play + bias
    output = pushed_up if pos_new > out_play + half_play else output
    output = pushed_down if pos_new < out_play - half_play else output
    return pos_new, rate_new, output


@jit
def _second_order_zoh(wn, zeta, dt_s):
    """Exact ``expm(A dt)`` for ``A = [[0, 1], [-wn^2, -2 zeta wn]]``, as (a11, a12, a21, a22).

    With ``m = -zeta wn`` and ``B = A - m I``, ``B^2 = (m^2 - wn^2) I = D I``, so
    ``expm(A t) = e^{mt} (C I + g B)`` with ``(C, g) = (cos wd t, sin(wd t)/wd)``, ``wd^2 = -D``
    (underdamped), ``(1, t)`` (critical) or ``(cosh s t, sinh(s t)/s)``, ``s^2 = D`` (overdamped).
    """
    m = -zeta * wn
    d = wn * wn * (zeta * zeta - 1.0)
    if d < 0.0:
        wd = math.sqrt(-d)
        c = math.cos(wd * dt_s)
        g = math.sin(wd * dt_s) / wd
    elif d > 0.0:
        s = math.sqrt(d)
        c = math.cosh(s * dt_s)
        g = math.sinh(s * dt_s) / s
    else:
        c = 1.0
        g = dt_s
    em = math.exp(m * dt_s)
    return em * (c - m * g), em * g, -wn * wn * em * g, em * (c + m * g)


def _as_params(params: np.ndarray) -> np.ndarray:
    """Return the parameter records as a 1-D ``PARAMS_DTYPE`` array (a record becomes N = 1)."""
    arr = np.asarray(params)
    if arr.dtype != PARAMS_DTYPE:
        raise ValueError("params must be a PARAMS_DTYPE record or array of records")
    return arr.reshape(-1)


def _fail(i: int, servo: int, field: str, rule: str, value: object) -> ValueError:
    """Build the error naming vehicle, servo and field."""
    return ValueError(f"vehicle {i} servo {SERVO_NAMES[servo]!r}: {field} {rule}, got {value!r}")


def servo_discretization(params: np.ndarray, dt_s: float) -> np.ndarray:
    """Exact discretization of every servo's linear dynamics over the substep (target held).

    Args:
        params: (N,) ``PARAMS_DTYPE`` records (or one record).
        dt_s: Physics substep [s], > 0.

    Returns:
        (N, 6, 6) float64: per servo ``[a11, a12, a21, a22, b1, b2]`` with
        ``[pos, rate]_new = [[a11, a12], [a21, a22]] [pos, rate] + [b1, b2] target``. First order:
        ``a11 = exp(-dt/tau)``, ``b1 = 1 - a11``, rest 0. Second order
        (``pos'' = wn^2 (target - pos) - 2 zeta wn pos'``): ``expm(A dt)``, ``b1 = 1 - a11``,
        ``b2 = -a21``.

    Raises:
        ValueError: Naming the vehicle, servo and field, for an order not in {1, 2}, a time
            constant, natural frequency or damping ratio not > 0 where used, a rate limit not > 0
            (use inf for none), ``servo_min_rad > servo_max_rad`` or a negative deadband, backlash
            or quantization.
    """
    recs = _as_params(params)
    if not dt_s > 0.0:
        raise ValueError(f"dt_s must be > 0, got {dt_s!r}")
    coeffs = np.zeros((recs.shape[0], NUM_SERVOS, 6))
    for i, p in enumerate(recs):
        for s in range(NUM_SERVOS):
            order = int(p["servo_order"][s])
            if order not in (1, 2):
                raise _fail(i, s, "servo_order", "must be 1 or 2", order)
            checks = [("servo_rate_limit_rad_s", "must be > 0 (inf for no limit)")]
            if order == 1:
                checks.append(("servo_time_constant_s", "must be > 0 for a first-order servo"))
            else:
                rule = "must be > 0 for a second-order servo"
                checks.append(("servo_natural_frequency_rad_s", rule))
                checks.append(("servo_damping_ratio", rule))
            for field, rule in checks:
                if not p[field][s] > 0.0:
                    raise _fail(i, s, field, rule, float(p[field][s]))
            for field in ("servo_deadband_rad", "servo_backlash_rad", "servo_quantization_rad"):
                if not p[field][s] >= 0.0:
                    raise _fail(i, s, field, "must be >= 0", float(p[field][s]))
            if not p["servo_min_rad"][s] <= p["servo_max_rad"][s]:
                rng = (float(p["servo_min_rad"][s]), float(p["servo_max_rad"][s]))
                raise _fail(i, s, "servo_min_rad, servo_max_rad", "must have min <= max", rng)
    discretize_servos(recs, float(dt_s), coeffs)
    return coeffs


@jit
def discretize_servos(params, dt_s, out):
    """``servo_discretization``'s coefficients into ``out`` (N, 6, 6), without its checks.

    For records already validated (e.g. the env's randomized vehicles, checked when their
    randomization set was built).
    """
    for i in range(params.shape[0]):
        p = params[i]
        for s in range(NUM_SERVOS):
            if p["servo_order"][s] == 1:
                a11 = math.exp(-dt_s / p["servo_time_constant_s"][s])
                a12, a21, a22, b2 = 0.0, 0.0, 0.0, 0.0
            else:
                wn = p["servo_natural_frequency_rad_s"][s]
                a11, a12, a21, a22 = _second_order_zoh(wn, p["servo_damping_ratio"][s], dt_s)
                b2 = -a21
            row = out[i, s]
            row[0], row[1], row[2], row[3], row[4], row[5] = a11, a12, a21, a22, 1.0 - a11, b2


def servo_delay_steps(params: np.ndarray, dt_s: float) -> np.ndarray:
    """Transport delays as whole substeps.

    Args:
        params: (N,) ``PARAMS_DTYPE`` records (or one record).
        dt_s: Physics substep [s], > 0.

    Returns:
        (N, 6) int64, ``servo_delay_s / dt_s``.

    Raises:
        ValueError: If a delay is negative or not an integer multiple of dt_s (relative tolerance
            1e-9), naming the vehicle, servo, value and dt.
    """
    recs = _as_params(params)
    if not dt_s > 0.0:
        raise ValueError(f"dt_s must be > 0, got {dt_s!r}")
    steps = np.zeros((recs.shape[0], NUM_SERVOS), dtype=np.int64)
    for i, p in enumerate(recs):
        for s in range(NUM_SERVOS):
            delay = float(p["servo_delay_s"][s])
            k = delay / dt_s
            k_int = round(k) if math.isfinite(k) else -1
            if not delay >= 0.0 or abs(k - k_int) > 1e-9 * max(1.0, abs(k)):
                raise ValueError(
                    f"vehicle {i} servo {SERVO_NAMES[s]!r}: servo_delay_s = {delay!r} must be a "
                    f"non-negative integer multiple of the physics step dt_s = {dt_s!r}"
                )
            steps[i, s] = k_int
    return steps


@jit
def _servo_response_loop(commands, p, servo, coeffs, dt_s, steps, initial, out):
    """Run one servo through a command series (driver for ``servo_response``)."""
    length = steps + 1
    buffer = np.full((NUM_SERVOS, length), initial)
    head = 0
    position = initial
    rate = 0.0
    output = initial + p["servo_bias_rad"][servo]
    for k in range(commands.shape[0]):
        delayed = delay_line(buffer, head, servo, commands[k], steps)
        position, rate, output = advance_servo(
            delayed, position, rate, output, servo, p, coeffs, dt_s
        )
        head = (head + 1) % length
        out[k] = output


def servo_response(
    commands: np.ndarray,
    p: np.ndarray,
    servo: int,
    dt_s: float,
    initial_position_rad: float = 0.0,
) -> np.ndarray:
    """Achieved outputs of one servo for a command time series (the full chain, delay included).

    The servo starts at rest at ``initial_position_rad`` with the delay line full of that value.

    Args:
        commands: (T,) commands [rad], one per substep.
        p: One ``PARAMS_DTYPE`` record (or a 1-record array).
        servo: Servo index (``SERVO_*``).
        dt_s: Substep [s].
        initial_position_rad: Initial shaft angle and past command [rad].

    Returns:
        (T,) outputs [rad]: entry k is the output after the substep that consumed ``commands[k]``,
        i.e. at time ``(k + 1) dt``.
    """
    recs = _as_params(p)
    if recs.shape[0] != 1:
        raise ValueError(f"p must be one vehicle record, got {recs.shape[0]}")
    if not 0 <= servo < NUM_SERVOS:
        raise ValueError(f"servo must be in [0, {NUM_SERVOS}), got {servo}")
    coeffs = servo_discretization(recs, dt_s)[0]
    steps = int(servo_delay_steps(recs, dt_s)[0, servo])
    cmd = np.ascontiguousarray(commands, dtype=np.float64).reshape(-1)
    out = np.empty(cmd.shape[0])
    _servo_response_loop(cmd, recs[0], servo, coeffs, dt_s, steps, float(initial_position_rad), out)
    return out
