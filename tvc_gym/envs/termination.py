"""Termination: named reasons, checked in a fixed order, on the true state.

Order (the first that holds names the step): ``diverged`` (non-finite state or observation, or
the simulator's divergence flag: no NaN ever reaches an observation; or a physically impossible
state, a body rate above ``DIVERGED_RATE_RAD_S`` or an airspeed above ``DIVERGED_SPEED_M_S``:
an integration that blew up, e.g. a legal but absurd vehicle with 1e-6 kg m^2 of inertia spun to
4.5e14 rad/s in one step and fell through the ground), ``ground_contact``
(altitude <= ``ground_altitude_m``), ``altitude_limit`` (above ``max_altitude_m``),
``attitude_limit`` (the counted components of the true attitude error exceed
``max_attitude_error_deg``), ``rate_limit`` (|omega| > ``max_rate_deg_s``), ``airspeed_limit``
(true airspeed outside [``min_airspeed_m_s``, ``max_airspeed_m_s``]) and ``distance_limit``
(more than ``max_distance_m`` from the target point). Truncation (``episode_s``) is separate and
only applies to steps that did not terminate.
"""

from __future__ import annotations

import math

import numpy as np

from tvc_gym.physics.jit import jit

TERMINATION_REASONS = (
    "none",
    "diverged",
    "ground_contact",
    "altitude_limit",
    "attitude_limit",
    "rate_limit",
    "airspeed_limit",
    "distance_limit",
)
"""Reason names by code (``info["termination_code"]``)."""

NONE, DIVERGED, GROUND, ALTITUDE, ATTITUDE, RATE, AIRSPEED, DISTANCE = range(8)

DIVERGED_RATE_RAD_S = 1.0e4
"""Body rate [rad/s] no airframe reaches (~95 000 rpm; the config's limit is <= 5000 deg/s)."""
DIVERGED_SPEED_M_S = 1.0e4
"""Airspeed [m/s] no flight in the atmosphere reaches (the config's limit is <= 200 m/s)."""

REASON_ARRAY = np.array(TERMINATION_REASONS, dtype=object)
"""The names as an object array, for vectorized lookup by code."""

# Limits vector (built by ``limits_vector``).
L_GROUND = 0
L_MAX_ALTITUDE = 1
L_MAX_ATTITUDE = 2
L_ATTITUDE_AXES = 3  # 3 flags (1.0 counted)
L_MAX_RATE = 6
L_MIN_AIRSPEED = 7
L_MAX_AIRSPEED = 8
L_MAX_DISTANCE = 9
NL = 10


def limits_vector(termination) -> np.ndarray:
    """Pack a ``TerminationConfig`` into the (NL,) vector the kernel reads."""
    v = np.zeros(NL)
    v[L_GROUND] = termination.ground_altitude_m
    v[L_MAX_ALTITUDE] = termination.max_altitude_m
    v[L_MAX_ATTITUDE] = termination.max_attitude_error_rad
    v[L_ATTITUDE_AXES : L_ATTITUDE_AXES + 3] = [float(f) for f in termination.attitude_error_axes]
    v[L_MAX_RATE] = termination.max_rate_rad_s
    v[L_MIN_AIRSPEED] = termination.min_airspeed_m_s
    v[L_MAX_AIRSPEED] = termination.max_airspeed_m_s
    v[L_MAX_DISTANCE] = termination.max_distance_m
    return v


@jit
def termination_code(finite, altitude, error, omega, airspeed, distance, limits):
    """Reason code of one vehicle's step (``NONE`` if it goes on).

    Args:
        finite: False if the state or the observation is not finite, or the simulator flagged it.
        altitude: True altitude [m].
        error: (3,) true attitude error rotation vector [rad].
        omega: (3,) true body rates [rad/s].
        airspeed: True airspeed [m/s].
        distance: Distance from the target point [m].
        limits: (NL,) from ``limits_vector``.
    """
    if not finite:
        return DIVERGED
    rate = math.sqrt(omega[0] ** 2 + omega[1] ** 2 + omega[2] ** 2)
    if rate > DIVERGED_RATE_RAD_S or not airspeed <= DIVERGED_SPEED_M_S:
        return DIVERGED  # physically impossible: before any limit the blown-up state crossed
    if altitude <= limits[L_GROUND]:
        return GROUND
    if altitude > limits[L_MAX_ALTITUDE]:
        return ALTITUDE
    counted = 0.0
    for k in range(3):
        counted += limits[L_ATTITUDE_AXES + k] * error[k] * error[k]
    if math.sqrt(counted) > limits[L_MAX_ATTITUDE]:
        return ATTITUDE
    if rate > limits[L_MAX_RATE]:
        return RATE
    if airspeed < limits[L_MIN_AIRSPEED] or airspeed > limits[L_MAX_AIRSPEED]:
        return AIRSPEED
    if distance > limits[L_MAX_DISTANCE]:
        return DISTANCE
    return NONE
