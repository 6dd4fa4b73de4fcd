"""Reward: named terms that sum exactly to the reward (STYLE rule 9).

Each term is reported as ``info["reward_<name>"]``; the reward is their sum in ``REWARD_TERMS``
order (the kernel adds them in that order, so ``sum(info[f"reward_{n}"] for n in REWARD_TERMS)``
reproduces it bit for bit). With weights w and scales s from ``RewardConfig``:

- ``alive`` = w (steps that do not terminate);
- the state terms are saturating costs ``-w (1 - exp(-q))`` with q a normalized square, so each
  lies in [-w, 0] and, with the shipped weights, a step's reward is never below what ending the
  episode would give (no incentive to crash):

  - ``attitude``: q = (sum_k c_k e_k^2 / s^2)^(p / 2), e the true attitude error rotation
    vector, c the per-axis weights, p the ``attitude_exponent`` (2, the default: the Gaussian
    form; 1: ``-w (1 - exp(-|e|_c / s))``, whose slope at zero error does not vanish, so small
    errors are still paid for: an opt-in for tracking recipes);
  - ``rate``: q = |omega|^2 / s^2;
  - ``airspeed``: q = (V - V_target)^2 / s^2;  ``altitude``: q = (h - h_target)^2 / s^2;
  - ``position``: q = |p - p_target|^2 / s^2;  ``velocity``: q = |v_ned|^2 / s^2;

- ``effort`` = -w mean(a^2) (a the clipped action; 0 is the trim with ``center="trim"``);
- ``smoothness`` = -w mean((a - a_prev)^2) / 4 (in [-w, 0]);
- ``termination`` = -w on the terminating step.

All quantities are the *true* ones (privileged), whatever the observation source. On a diverged
step every term but ``termination`` is 0 (the state is not finite).
"""

from __future__ import annotations

import math

import numpy as np

from tvc_gym.physics.jit import jit

REWARD_TERMS = (
    "alive",
    "attitude",
    "rate",
    "airspeed",
    "altitude",
    "position",
    "velocity",
    "effort",
    "smoothness",
    "termination",
)
REWARD_KEYS = tuple(f"reward_{name}" for name in REWARD_TERMS)
NUM_TERMS = len(REWARD_TERMS)
(RW_ALIVE, RW_ATTITUDE, RW_RATE, RW_AIRSPEED, RW_ALTITUDE, RW_POSITION, RW_VELOCITY, RW_EFFORT,
 RW_SMOOTHNESS, RW_TERMINATION) = range(NUM_TERMS)  # fmt: skip

# Weights vector (built by ``weights_vector``): the NUM_TERMS weights, then scales.
W_ATTITUDE_SCALE = NUM_TERMS
W_AXIS = NUM_TERMS + 1  # 3
W_RATE_SCALE = NUM_TERMS + 4
W_AIRSPEED_SCALE = NUM_TERMS + 5
W_ALTITUDE_SCALE = NUM_TERMS + 6
W_POSITION_SCALE = NUM_TERMS + 7
W_VELOCITY_SCALE = NUM_TERMS + 8
W_ATTITUDE_EXPONENT = NUM_TERMS + 9
NW = NUM_TERMS + 10


def weights_vector(reward) -> np.ndarray:
    """Pack a ``RewardConfig`` into the (NW,) vector the kernel reads."""
    v = np.zeros(NW)
    for k, name in enumerate(REWARD_TERMS):
        v[k] = getattr(reward, name)
    v[W_ATTITUDE_SCALE] = reward.attitude_scale_rad
    v[W_AXIS : W_AXIS + 3] = reward.attitude_axis_weights
    v[W_RATE_SCALE] = reward.rate_scale_rad_s
    v[W_AIRSPEED_SCALE] = reward.airspeed_scale_m_s
    v[W_ALTITUDE_SCALE] = reward.altitude_scale_m
    v[W_POSITION_SCALE] = reward.position_scale_m
    v[W_VELOCITY_SCALE] = reward.velocity_scale_m_s
    v[W_ATTITUDE_EXPONENT] = reward.attitude_exponent
    return v


@jit
def _sq3(x, y, z):
    return x * x + y * y + z * z


@jit
def _cost(weight, q):
    """Saturating cost ``-w (1 - exp(-q))`` (``-w * -expm1(-q)``, accurate for small q).

    A zero weight gives 0 without evaluating the exponential (most tasks leave several terms
    off; the sum is the same).
    """
    if weight == 0.0:
        return 0.0
    return weight * math.expm1(-q)


@jit
def reward_terms(
    code, error, omega, airspeed_error, altitude_error, position_error, velocity, action,
    previous, weights, terms,
):  # fmt: skip
    """Fill ``terms`` (NUM_TERMS,) for one vehicle's step and return their sum.

    Args:
        code: Termination code of the step (``termination.NONE`` = 0 if it goes on).
        error: (3,) true attitude error [rad].
        omega: (3,) true body rates [rad/s].
        airspeed_error: V - V_target [m/s].
        altitude_error: h - h_target [m].
        position_error: (3,) p - p_target, NED [m].
        velocity: (3,) ground velocity, NED [m/s].
        action: (A,) clipped action of the step.
        previous: (A,) clipped action of the previous step.
        weights: (NW,) from ``weights_vector``.
        terms: (NUM_TERMS,) out.
    """
    for k in range(NUM_TERMS):
        terms[k] = 0.0
    if code != 0:
        terms[RW_TERMINATION] = -weights[RW_TERMINATION]
    if code != 1:  # termination.DIVERGED: nothing else is finite
        if code == 0:
            terms[RW_ALIVE] = weights[RW_ALIVE]
        weighted = 0.0
        for k in range(3):
            weighted += weights[W_AXIS + k] * error[k] * error[k]
        q = weighted / weights[W_ATTITUDE_SCALE] ** 2
        if weights[W_ATTITUDE_EXPONENT] != 2.0:  # opt-in; the default (2) computes as before
            q = q ** (0.5 * weights[W_ATTITUDE_EXPONENT])
        terms[RW_ATTITUDE] = _cost(weights[RW_ATTITUDE], q)
        terms[RW_RATE] = _cost(
            weights[RW_RATE], _sq3(omega[0], omega[1], omega[2]) / weights[W_RATE_SCALE] ** 2
        )
        terms[RW_AIRSPEED] = _cost(
            weights[RW_AIRSPEED], (airspeed_error / weights[W_AIRSPEED_SCALE]) ** 2
        )
        terms[RW_ALTITUDE] = _cost(
            weights[RW_ALTITUDE], (altitude_error / weights[W_ALTITUDE_SCALE]) ** 2
        )
        terms[RW_POSITION] = _cost(
            weights[RW_POSITION],
            _sq3(position_error[0], position_error[1], position_error[2])
            / weights[W_POSITION_SCALE] ** 2,
        )
        terms[RW_VELOCITY] = _cost(
            weights[RW_VELOCITY],
            _sq3(velocity[0], velocity[1], velocity[2]) / weights[W_VELOCITY_SCALE] ** 2,
        )
        effort = 0.0
        change = 0.0
        for j in range(action.shape[0]):
            effort += action[j] * action[j]
            change += (action[j] - previous[j]) ** 2
        terms[RW_EFFORT] = -weights[RW_EFFORT] * effort / action.shape[0]
        terms[RW_SMOOTHNESS] = -weights[RW_SMOOTHNESS] * 0.25 * change / action.shape[0]
    total = 0.0
    for k in range(NUM_TERMS):
        total += terms[k]
    return total
