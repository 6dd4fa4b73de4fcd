"""Servo chain against closed-form responses; canard mixer against the layout (FIDELITY 4.3)."""

import math

import numpy as np
import pytest
import scipy.linalg

from tvc_gym.physics.actuators import (
    CANARD_FORCE_DIRECTION_BODY,
    CANARD_RADIAL_DIRECTION_BODY,
    DEFAULT_CANARD_MIX,
    advance_servo,
    canard_effective,
    delay_line,
    mix_canards,
    quantize,
    servo_delay_steps,
    servo_discretization,
    servo_response,
)
from tvc_gym.physics.params import empty_params
from tvc_gym.physics.state import SERVO_CANARD0, SERVO_GIMBAL_PITCH, SERVO_GIMBAL_YAW

DT = 1e-3
S = SERVO_GIMBAL_PITCH


def servos(n=1, **overrides):
    """Ideal first-order servos (tau 30 ms, no limits), with per-field overrides for servo S."""
    p = empty_params(n)
    p["servo_order"] = 1
    p["servo_time_constant_s"] = 0.03
    p["servo_natural_frequency_rad_s"] = 2 * math.pi * 8
    p["servo_damping_ratio"] = 0.7
    p["servo_rate_limit_rad_s"] = np.inf
    p["servo_min_rad"] = -np.inf
    p["servo_max_rad"] = np.inf
    for key, value in overrides.items():
        p[key][:, S] = value
    return p


def t_samples(n):
    return np.arange(1, n + 1) * DT  # servo_response entry k is the output at (k + 1) dt


def test_first_order_step_is_exponential():
    out = servo_response(np.ones(300), servos()[0], S, DT)
    np.testing.assert_allclose(out, 1 - np.exp(-t_samples(300) / 0.03), rtol=0, atol=1e-12)


def test_second_order_step_matches_analytic_underdamped():
    wn, zeta = 2 * math.pi * 8, 0.6
    p = servos(servo_order=2, servo_natural_frequency_rad_s=wn, servo_damping_ratio=zeta)[0]
    out = servo_response(np.full(2000, 0.2), p, S, DT)
    t = t_samples(2000)
    wd = wn * math.sqrt(1 - zeta**2)
    c = np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    np.testing.assert_allclose(out, 0.2 * (1 - c), rtol=0, atol=1e-12)
    assert out.max() > 0.2  # overshoot (underdamped)
    assert out[-1] == pytest.approx(0.2, abs=1e-12)  # DC gain 1


@pytest.mark.parametrize("zeta", [0.3, 0.999999, 1.0, 1.000001, 2.5])
def test_second_order_discretization_is_expm(zeta):
    wn = 40.0
    p = servos(servo_order=2, servo_natural_frequency_rad_s=wn, servo_damping_ratio=zeta)
    c = servo_discretization(p, DT)[0, S]
    ad = scipy.linalg.expm(np.array([[0.0, 1.0], [-(wn**2), -2 * zeta * wn]]) * DT)
    np.testing.assert_allclose(c[:4], ad.ravel(), rtol=1e-12, atol=1e-15)
    assert c[4] == 1 - c[0] and c[5] == -c[2]  # DC gain 1: target is the fixed point


def test_first_order_coefficients():
    c = servo_discretization(servos(), DT)[0, S]
    np.testing.assert_array_equal(c, [math.exp(-DT / 0.03), 0, 0, 0, 1 - math.exp(-DT / 0.03), 0])


@pytest.mark.parametrize("order", [1, 2])
def test_rate_limited_ramp_slope(order):
    rate = 2.0
    p = servos(servo_order=order, servo_rate_limit_rad_s=rate, servo_time_constant_s=0.01)[0]
    out = servo_response(np.ones(1200), p, S, DT)
    slope = np.diff(np.concatenate([[0.0], out])) / DT
    ramp = out < 0.9  # far from the target the lag would be faster than the limit
    ramp[:3] = False  # a second-order servo first accelerates from rest (wn^2 e = 2500 rad/s^2)
    np.testing.assert_allclose(slope[ramp], rate, rtol=1e-9)
    assert np.all(np.abs(slope) <= rate * (1 + 1e-9))
    assert out[-1] == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("order", [1, 2])
def test_position_limits(order):
    p = servos(servo_order=order, servo_min_rad=-0.2, servo_max_rad=0.25)
    out = servo_response(np.full(500, 1.0), p[0], S, DT)
    assert out.max() == 0.25 and out[-1] == 0.25
    out = servo_response(np.full(500, -1.0), p[0], S, DT)
    assert out.min() == -0.2 and out[-1] == -0.2
    # Rate zeroed at the stop: a 2nd-order servo leaves the stop without the saved-up rate.
    pos, rate, _ = advance_servo(1.0, 0.24, 50.0, 0.24, S, p[0], servo_discretization(p, DT)[0], DT)
    assert pos == 0.25 and rate == 0.0


def test_deadband_small_sine_gives_zero_output():
    width = math.radians(0.4)
    p = servos(servo_deadband_rad=width)[0]
    t = t_samples(2000)
    out = servo_response(0.49 * width * np.sin(2 * math.pi * 3 * t), p, S, DT)
    np.testing.assert_array_equal(out, 0.0)


def test_deadband_step_settles_within_half_width():
    width = math.radians(0.4)
    for order in (1, 2):
        p = servos(servo_order=order, servo_deadband_rad=width)[0]
        out = servo_response(np.full(3000, 0.1), p, S, DT)
        assert abs(0.1 - out[-1]) <= width / 2 + 1e-12
        if order == 1:  # the lag creeps up to the band edge: the error is shrunk by w/2
            assert abs(0.1 - out[-1]) == pytest.approx(width / 2, abs=1e-12)
        else:  # the position loop stops driving at the edge and coasts a little into the band
            assert abs(0.1 - out[-1]) < width / 2


def test_backlash_dead_zone_on_reversal():
    play = 0.02
    p = servos(servo_backlash_rad=play, servo_time_constant_s=1e-5)[0]  # the shaft follows at once
    up = np.linspace(0, 0.3, 301)
    cmd = np.concatenate([up, up[::-1]])
    out = servo_response(cmd, p, S, DT)
    rising, falling = out[:301], out[301:][::-1]
    inside = (up > play) & (up < 0.3 - play)
    np.testing.assert_allclose(rising[inside], up[inside] - play / 2, atol=1e-12)
    np.testing.assert_allclose(falling[inside], up[inside] + play / 2, atol=1e-12)
    # At the reversal the output holds while the shaft travels back through the full play b.
    held = falling[(up >= 0.3 - play + 1e-9)]
    np.testing.assert_allclose(held, 0.3 - play / 2, atol=1e-12)


@pytest.mark.parametrize("order", [1, 2])
def test_exact_delay_is_a_shift(order):
    rng = np.random.default_rng(3)
    cmd = np.repeat(rng.uniform(-0.3, 0.3, 40), 25)
    base = dict(servo_order=order, servo_rate_limit_rad_s=4.0, servo_deadband_rad=1e-3)
    ref = servo_response(cmd, servos(**base)[0], S, DT)
    for k in (1, 7, 20):
        out = servo_response(cmd, servos(servo_delay_s=k * DT, **base)[0], S, DT)
        np.testing.assert_array_equal(out[k:], ref[:-k])  # bit for bit
        np.testing.assert_array_equal(out[:k], 0.0)


def test_bias_is_added_to_the_output():
    out = servo_response(np.ones(400), servos(servo_bias_rad=0.01)[0], S, DT)
    np.testing.assert_allclose(out, 0.01 + 1 - np.exp(-t_samples(400) / 0.03), atol=1e-12)


def test_quantization():
    q = math.radians(0.09)  # 1 us of 1000 us / 90 deg
    assert quantize(0.5 * q + 1e-12, q) == q and quantize(0.5 * q - 1e-12, q) == 0.0
    assert quantize(-3.4 * q, q) == pytest.approx(-3 * q, rel=1e-15)
    assert quantize(0.123, 0.0) == 0.123
    cmd = 7.3 * q
    out = servo_response(np.full(1500, cmd), servos(servo_quantization_rad=q)[0], S, DT)
    ref = servo_response(np.full(1500, quantize(cmd, q)), servos()[0], S, DT)
    np.testing.assert_array_equal(out, ref)
    assert out[-1] == pytest.approx(7 * q, rel=1e-12)


def test_delay_line_ring():
    buffer = np.zeros((6, 4))
    got = []
    for head_count, value in enumerate([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]):
        got.append(delay_line(buffer, head_count % 4, 2, value, 3))
    assert got == [0.0, 0.0, 0.0, 1.0, 2.0, 3.0]
    assert delay_line(buffer, 1, 4, 9.0, 0) == 9.0


def test_mixer_then_effective_is_identity():
    rng = np.random.default_rng(5)
    for roll, pitch, yaw in rng.uniform(-0.3, 0.3, (20, 3)):
        c = mix_canards(roll, pitch, yaw, DEFAULT_CANARD_MIX)
        np.testing.assert_allclose(canard_effective(*c), (roll, pitch, yaw), atol=1e-16)
    np.testing.assert_array_equal(
        DEFAULT_CANARD_MIX, [[1, 0, 1], [1, -1, 0], [1, 0, -1], [1, 1, 0]]
    )


def test_canard_force_signs_follow_the_layout():
    # "+" seen from behind: 0 top (-z), 1 right (+y), 2 bottom (+z), 3 left (-y); force x_b x r_i.
    np.testing.assert_array_equal(
        CANARD_RADIAL_DIRECTION_BODY[:, 1:], [[0, -1], [1, 0], [0, 1], [-1, 0]]
    )
    np.testing.assert_array_equal(
        CANARD_FORCE_DIRECTION_BODY, [[0, 1, 0], [0, 0, 1], [0, -1, 0], [0, 0, -1]]
    )
    x_canard, radius = 0.35, 0.08  # ahead of the CG
    for i in range(4):
        r = np.array([x_canard, 0, 0]) + radius * CANARD_RADIAL_DIRECTION_BODY[i]
        moment = np.cross(r, CANARD_FORCE_DIRECTION_BODY[i])  # unit force, positive deflection
        deflection = np.zeros(4)
        deflection[i] = 1.0
        effective = np.array(canard_effective(*deflection))
        assert moment[0] > 0  # every canard rolls right wing down
        # The effective (roll, pitch, yaw) has the sign of the geometric (M_x, M_y, M_z).
        np.testing.assert_array_equal(np.sign(effective), np.sign(np.round(moment, 12)))


def test_discretization_validation_errors():
    bad = servos()
    bad["servo_time_constant_s"][0, SERVO_CANARD0 + 1] = 0.0
    with pytest.raises(ValueError, match="canard_1.*servo_time_constant_s"):
        servo_discretization(bad, DT)
    bad = servos()
    bad["servo_order"][0, SERVO_GIMBAL_YAW] = 3
    with pytest.raises(ValueError, match="gimbal_yaw.*servo_order"):
        servo_discretization(bad, DT)
    for field in ("servo_natural_frequency_rad_s", "servo_damping_ratio"):
        bad = servos(servo_order=2)
        bad[field][0, S] = -1.0
        with pytest.raises(ValueError, match=f"gimbal_pitch.*{field}"):
            servo_discretization(bad, DT)
    ok = servos()
    ok["servo_damping_ratio"][0, S] = 0.0  # unused by a first-order servo
    servo_discretization(ok, DT)
    with pytest.raises(ValueError, match="servo_rate_limit_rad_s"):
        servo_discretization(servos(servo_rate_limit_rad_s=0.0), DT)


def test_delay_validation_errors():
    p = servos(n=2)
    p["servo_delay_s"][1, SERVO_CANARD0] = 0.0025
    p["servo_delay_s"][0, S] = 0.003
    with pytest.raises(ValueError, match=r"vehicle 1 servo 'canard_0'.*0\.0025.*0\.001"):
        servo_delay_steps(p, DT)
    p["servo_delay_s"][1, SERVO_CANARD0] = 0.002
    steps = servo_delay_steps(p, DT)
    assert steps.dtype == np.int64 and steps[0, S] == 3 and steps[1, SERVO_CANARD0] == 2
    p["servo_delay_s"][1, SERVO_CANARD0] = -0.002
    with pytest.raises(ValueError, match="non-negative"):
        servo_delay_steps(p, DT)
