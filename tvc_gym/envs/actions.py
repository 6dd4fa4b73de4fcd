"""The action map, in one place: normalized actions in [-1, 1] -> simulator commands.

``mode="tvc"`` (4 actions): pitch gimbal, yaw gimbal, roll, throttle. ``mode="direct"``
(7 actions): the six servos (``tvc_gym.physics.state.SERVO_NAMES``) and throttle.

Per channel with center c (the start trim's command for ``center="trim"``; 0 rad and throttle 0.5
for ``center="zero"``) and range [L, H] (the servo limits ``servo_min_rad``/``servo_max_rad``,
throttle [0, 1]) the map is piecewise linear and continuous::

    command = (1 - a) c + a H     for a >= 0
    command = (1 + a) c - a L     for a <  0

so a = -1, 0, +1 give L, c, H exactly (bit for bit), whatever the center. In ``tvc`` mode the
roll action goes through the vehicle's canard mixer: canard i gets
``c_i + mix[i, 0] * a_roll * R``, with R half the smallest canard span divided by the largest
``|mix[i, 0]|``, then clipped to [L_i, H_i]
(pitch and yaw columns of the mixer are not used: the gimbal steers pitch and yaw).

Signs (ARCHITECTURE section 4): +pitch gimbal pitches the nose up, +yaw gimbal yaws it right,
+roll rolls right wing down.

Actions outside [-1, 1] are clipped to it (the clipped action is what ``previous_action``
observes and the effort terms use); NaN or inf raises ``ValueError`` before anything advances.
"""

from __future__ import annotations

import math

import numpy as np

from tvc_gym.envs.layout import A_PITCH, A_ROLL, A_THROTTLE_DIRECT, A_THROTTLE_TVC, A_YAW
from tvc_gym.physics import state as sx
from tvc_gym.physics.jit import jit

MODE_TVC = 0
MODE_DIRECT = 1


@jit
def _piecewise(a, center, low, high):
    # Interpolation form, exact at a = -1, 0 and +1 (the center form c + a (H - c) is not):
    # (1 - a) c + a H for a >= 0, (1 + a) c - a L below, written as (1 - s) c + s edge with
    # s = a or -a (the same roundings) and selects instead of a branch, which random actions
    # mispredict half of the time (the action map of 4096 vehicles: 95 -> 57 us).
    positive = a >= 0.0
    s = a if positive else -a
    edge = high if positive else low
    return (1.0 - s) * center + s * edge


@jit
def map_actions(actions, mode, center, low, high, roll_range, params, commands, clipped):
    """Clip actions and map them to commands, for every vehicle.

    Args:
        actions: (N, A) float64 actions.
        mode: ``MODE_TVC`` or ``MODE_DIRECT``.
        center: (N, NU) command at a = 0.
        low: (N, NU) lower command limits; ``high`` the upper ones.
        high: (N, NU).
        roll_range: (N,) roll scale R [rad].
        params: (N,) vehicle records (``canard_mix``).
        commands: (N, NU) out: servo commands [rad] and throttle.
        clipped: (N, A) out: the actions clipped to [-1, 1].

    Returns:
        -1 if all actions are finite, else the flat index ``i * A + j`` of the first non-finite
        one (nothing is written then).
    """
    n, width = actions.shape
    for i in range(n):
        for j in range(width):
            if not math.isfinite(actions[i, j]):
                return i * width + j
    for i in range(n):
        for j in range(width):
            clipped[i, j] = min(1.0, max(-1.0, actions[i, j]))
        a = clipped[i]
        c = center[i]
        lo = low[i]
        hi = high[i]
        cmd = commands[i]
        if mode == MODE_DIRECT:
            for s in range(sx.NUM_SERVOS):
                cmd[s] = _piecewise(a[s], c[s], lo[s], hi[s])
            t = sx.CMD_THROTTLE
            cmd[t] = _piecewise(a[A_THROTTLE_DIRECT], c[t], lo[t], hi[t])
        else:
            g = sx.SERVO_GIMBAL_PITCH
            cmd[g] = _piecewise(a[A_PITCH], c[g], lo[g], hi[g])
            g = sx.SERVO_GIMBAL_YAW
            cmd[g] = _piecewise(a[A_YAW], c[g], lo[g], hi[g])
            mix = params[i]["canard_mix"]
            roll = a[A_ROLL] * roll_range[i]
            for k in range(sx.NUM_CANARDS):
                s = sx.SERVO_CANARD0 + k
                cmd[s] = min(hi[s], max(lo[s], c[s] + mix[k, 0] * roll))
            t = sx.CMD_THROTTLE
            cmd[t] = _piecewise(a[A_THROTTLE_TVC], c[t], lo[t], hi[t])
    return -1


def command_limits(params: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Command limits and roll scale of vehicles.

    Args:
        params: (N,) ``PARAMS_DTYPE`` records.

    Returns:
        (low, high, roll_range): (N, NU) limits (servo limits [rad], throttle [0, 1]) and (N,)
        R [rad] (module docstring).
    """
    n = params.shape[0]
    low = np.zeros((n, sx.NU))
    high = np.ones((n, sx.NU))
    low[:, : sx.NUM_SERVOS] = params["servo_min_rad"]
    high[:, : sx.NUM_SERVOS] = params["servo_max_rad"]
    canards = slice(sx.SERVO_CANARD0, sx.SERVO_CANARD0 + sx.NUM_CANARDS)
    half_span = 0.5 * (high[:, canards] - low[:, canards]).min(axis=1)
    gain = np.abs(params["canard_mix"][:, :, 0]).max(axis=1)
    roll_range = np.where(gain > 0.0, half_span / np.where(gain > 0.0, gain, 1.0), 0.0)
    return low, high, roll_range


def zero_center(num: int) -> np.ndarray:
    """(num, NU) ``center="zero"`` commands: neutral servos, throttle 0.5."""
    center = np.zeros((num, sx.NU))
    center[:, sx.CMD_THROTTLE] = 0.5
    return center
