"""The held row's memos (atmosphere, gimbal trigonometry) give a fresh evaluation's bits.

``model.update_held_air`` keeps the row's last US76 evaluation with its altitude, and
``model.set_held_thrust_axis`` the last gimbal angles' cosines and sines, so that a step starting
from the state at which the env's IMU inputs evaluated the force model does not evaluate them
again. A memo may only answer for the very same input: the reference here is the plain function
(``atmosphere_scalar``, ``tvc.thrust_direction`` and ``thrust_direction_rate``) on each input,
compared bit for bit (signs of zeros included), along sequences that repeat inputs, change them,
flip the sign of a zero and start from a zeroed row (a memo key of 0 with stored zeros).
"""

from __future__ import annotations

import numpy as np
import pytest

from tvc_gym.physics import model
from tvc_gym.physics import state as sx
from tvc_gym.physics.atmosphere import atmosphere_scalar
from tvc_gym.physics.tvc import (
    GIMBAL_ORDER_PITCH_YAW,
    GIMBAL_ORDER_YAW_PITCH,
    rotate_misaligned,
    thrust_direction,
    thrust_direction_rate,
)
from tvc_gym.vehicle import load_vehicle


def bits(values) -> bytes:
    return np.asarray(values, dtype=np.float64).tobytes()


@pytest.fixture(scope="module")
def params():
    return load_vehicle("tvc_av").params


def test_air_memo_answers_only_for_the_same_altitude():
    held = np.zeros(model.NH)  # a fresh row: key 0 m, stored zeros
    x = np.zeros(sx.NX)
    wind, gust = np.array([1.0, -2.0, 0.5]), np.array([0.01, 0.0, -0.02])
    altitudes = [0.0, 0.0, -0.0, 1000.0, 1000.0, 1000.0 + 1e-12, 11_000.0, 0.0, 5e-324, 0.0]
    for altitude in altitudes:
        x[sx.POS_D] = -altitude
        pressure = model.update_held_air(x, held, wind, gust)
        _, p_ref, rho_ref, sound_ref, _ = atmosphere_scalar(-x[sx.POS_D], False)
        got = (pressure, held[model.H_RHO], held[model.H_SOUND])
        assert bits(got) == bits((p_ref, rho_ref, sound_ref)), altitude
        assert bits(held[model.H_WIND_N : model.H_GUST_R + 1]) == bits([*wind, *gust])
    assert held[model.H_RHO] == pytest.approx(1.225, rel=1e-4)  # sea level, not the zeroed row


@pytest.mark.parametrize("order", [GIMBAL_ORDER_PITCH_YAW, GIMBAL_ORDER_YAW_PITCH])
def test_gimbal_trig_memo_answers_only_for_the_same_angles(params, order):
    p = params[0].copy()
    p["gimbal_order"] = order
    mis = model.misalignment(p)
    held = np.zeros(model.NH)
    angles = [
        (0.0, 0.0), (0.0, 0.0), (-0.0, 0.0), (0.0, -0.0), (0.1, -0.2), (0.1, -0.2),
        (0.1, -0.2 + 1e-17), (-0.05, 0.0), (-0.05, 0.0), (0.0, 0.0),
    ]  # fmt: skip
    for k, (pitch, yaw) in enumerate(angles):
        rates = (0.3 * k - 1.0, 0.7 - 0.2 * k)
        model.set_held_thrust_axis(held, p, pitch, yaw, *rates, mis)
        u = rotate_misaligned(*thrust_direction(pitch, yaw, order), *mis)
        du = rotate_misaligned(*thrust_direction_rate(pitch, yaw, *rates, order), *mis)
        assert bits(held[model.H_UX : model.H_UZ + 1]) == bits(u), (pitch, yaw)
        assert bits(held[model.H_DUX : model.H_DUZ + 1]) == bits(du), (pitch, yaw)
    fresh = np.zeros(model.NH)
    model.set_held_thrust_axis(fresh, p, 0.0, 0.0, 0.0, 0.0, mis)
    assert fresh[model.H_UX] == pytest.approx(1.0, abs=1e-3)  # axial, not the zeroed memo
