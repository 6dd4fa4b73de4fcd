"""Gimbal geometry, sign conventions, cone limit, misalignment, thrust moment (FIDELITY 4)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tvc_gym.physics.params import (
    GIMBAL_LIMIT_BOX,
    GIMBAL_LIMIT_CONE,
    GIMBAL_ORDER_PITCH_YAW,
    GIMBAL_ORDER_YAW_PITCH,
)
from tvc_gym.physics.tvc import (
    apply_misalignment,
    gimbal_deflection,
    limit_gimbal,
    thrust_direction,
    thrust_direction_and_rate,
    thrust_direction_rate,
    thrust_force_moment,
    thrust_force_moment_scalar,
)

ORDERS = (GIMBAL_ORDER_PITCH_YAW, GIMBAL_ORDER_YAW_PITCH)
ORDER_NAMES = ("pitch_yaw", "yaw_pitch")
ARM_M = 0.4
PIVOT_AFT = np.array([-ARM_M, 0.0, 0.0])
ANGLE = st.floats(-math.pi / 2, math.pi / 2, allow_nan=False)


def paper_eqs_18_20(force, tau, eta):
    """The paper's (wrong) decomposition: F_x = F cos t + F sin e, F_y = F cos e, F_z = F sin t."""
    return np.array([force * math.cos(tau) + force * math.sin(eta), force * math.cos(eta),
                     force * math.sin(tau)])  # fmt: skip


# |F| = T: a rotation of the thrust keeps its length (relative 1e-12: a few ulps of sin/cos).
@pytest.mark.parametrize("order", ORDER_NAMES)
def test_force_magnitude_dense_grid(order):
    t, e = np.meshgrid(np.linspace(-0.6, 0.6, 41), np.linspace(-0.6, 0.6, 41))
    force, _ = thrust_force_moment(37.0, t.ravel(), e.ravel(), PIVOT_AFT, order)
    np.testing.assert_allclose(np.linalg.norm(force, axis=1), 37.0, rtol=1e-12)


@settings(max_examples=200, deadline=None)
@given(ANGLE, ANGLE, st.sampled_from(ORDERS))
def test_unit_direction_property(t, e, order):
    u = np.array(thrust_direction(t, e, order))
    assert abs(np.linalg.norm(u) - 1.0) < 1e-12


@pytest.mark.parametrize("order", ORDER_NAMES)
def test_zero_deflection_axial_and_no_moment_on_axis(order):
    force, moment = thrust_force_moment(40.0, 0.0, 0.0, PIVOT_AFT, order)
    np.testing.assert_array_equal(force, [[40.0, 0.0, 0.0]])
    np.testing.assert_array_equal(moment, [[0.0, 0.0, 0.0]])


def test_moment_is_r_cross_f():
    rng = np.random.default_rng(0)
    n = 50
    thrust = rng.uniform(0, 60, n)
    t, e = rng.uniform(-0.4, 0.4, (2, n))
    pivot = rng.normal(0, 0.5, (n, 3))
    for order in ORDER_NAMES:
        force, moment = thrust_force_moment(thrust, t, e, pivot, order)
        np.testing.assert_allclose(moment, np.cross(pivot, force), rtol=0, atol=1e-13)


def test_scalar_kernel_matches_cross_product():
    u = np.array(thrust_direction(0.1, -0.2, GIMBAL_ORDER_PITCH_YAW))
    r = np.array([-0.35, 0.01, -0.02])
    out = thrust_force_moment_scalar(25.0, *u, *r)
    np.testing.assert_allclose(out[:3], 25.0 * u, rtol=1e-15)
    np.testing.assert_allclose(out[3:], np.cross(r, 25.0 * u), atol=1e-14)


@pytest.mark.parametrize("order", ORDER_NAMES)
def test_sign_positive_pitch_is_nose_up(order):
    force, moment = thrust_force_moment(40.0, math.radians(5), 0.0, PIVOT_AFT, order)
    assert force[0, 2] > 0.0  # thrust tilted toward +z_b pushes the tail down
    assert moment[0, 1] > 0.0  # M_y > 0: nose up in FRD
    assert moment[0, 1] == pytest.approx(40.0 * ARM_M * math.sin(math.radians(5)), rel=1e-12)


@pytest.mark.parametrize("order", ORDER_NAMES)
def test_sign_positive_yaw_is_nose_right(order):
    force, moment = thrust_force_moment(40.0, 0.0, math.radians(5), PIVOT_AFT, order)
    assert force[0, 1] < 0.0  # thrust tilted toward -y_b pushes the tail left
    assert moment[0, 2] > 0.0  # M_z > 0: nose right in FRD
    assert moment[0, 2] == pytest.approx(40.0 * ARM_M * math.sin(math.radians(5)), rel=1e-12)


def test_orders_agree_to_first_order_and_differ_beyond():
    # The rotations differ at second order by a roll about the thrust axis, which leaves u alone:
    # the directions differ at third order, u_py - u_yp = (0, -se (1 - ct), -st (1 - ce)).
    for scale in (1e-2, 1e-3):
        t, e = 0.7 * scale, -1.3 * scale
        a = np.array(thrust_direction(t, e, GIMBAL_ORDER_PITCH_YAW))
        b = np.array(thrust_direction(t, e, GIMBAL_ORDER_YAW_PITCH))
        third = [0.0, -math.sin(e) * (1 - math.cos(t)), -math.sin(t) * (1 - math.cos(e))]
        np.testing.assert_allclose(a - b, third, rtol=0, atol=1e-17)
        assert np.max(np.abs(a - b)) < scale**3
        np.testing.assert_allclose(a[1:], [-e, t], atol=scale**2)  # first order: (F e, F t)
    # FIDELITY 4.2: at 10/10 deg the side components differ by about 1.5 % (1 - cos 10 deg).
    t = e = math.radians(10)
    a = np.array(thrust_direction(t, e, GIMBAL_ORDER_PITCH_YAW))
    b = np.array(thrust_direction(t, e, GIMBAL_ORDER_YAW_PITCH))
    assert a[0] == b[0]
    assert b[1] / a[1] == pytest.approx(math.cos(t), rel=1e-14)
    assert abs(1 - b[1] / a[1]) == pytest.approx(0.0152, abs=5e-5)


@pytest.mark.parametrize("order", ORDERS)
def test_direction_rate_vs_finite_difference(order):
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(20):
        t0, e0 = rng.uniform(-0.5, 0.5, 2)
        dt_, de_ = rng.uniform(-5, 5, 2)
        plus = np.array(thrust_direction(t0 + h * dt_, e0 + h * de_, order))
        minus = np.array(thrust_direction(t0 - h * dt_, e0 - h * de_, order))
        fd = (plus - minus) / (2 * h)  # central difference: O(h^2) truncation, O(1e-10) rounding
        np.testing.assert_allclose(thrust_direction_rate(t0, e0, dt_, de_, order), fd, atol=1e-8)


@pytest.mark.parametrize("order", ORDERS)
def test_direction_and_rate_together_equal_the_two_apart(order):
    # The force model's held rows take both from one evaluation of the gimbal sines.
    rng = np.random.default_rng(2)
    for t, e, dt_, de_ in rng.uniform(-1.2, 1.2, (50, 4)):  # beyond pi/4 too (libm's branch)
        both = thrust_direction_and_rate(t, e, dt_, de_, order)
        assert both == thrust_direction(t, e, order) + thrust_direction_rate(t, e, dt_, de_, order)


def test_box_limit_leaves_angles_alone():
    assert limit_gimbal(0.5, -0.4, GIMBAL_LIMIT_BOX, 0.1) == (0.5, -0.4)


@settings(max_examples=200, deadline=None)
@given(st.floats(-0.7, 0.7), st.floats(-0.7, 0.7), st.floats(0.02, 0.5), st.sampled_from(ORDERS))
def test_cone_limit_total_deflection(t, e, limit, order):
    tl, el = limit_gimbal(t, e, GIMBAL_LIMIT_CONE, limit)
    ux = thrust_direction(tl, el, order)[0]
    deflection = gimbal_deflection(tl, el)
    assert deflection <= limit  # never outside, in floating point
    assert math.acos(min(ux, 1.0)) <= limit + 1e-7  # acos loses digits near 1
    if gimbal_deflection(t, e) <= limit:
        assert (tl, el) == (t, e)
    else:
        assert deflection == pytest.approx(limit, rel=1e-12, abs=0)  # on the cone
        k = tl / t if abs(t) >= abs(e) else el / e
        assert 0 < k < 1
        if min(abs(t), abs(e)) > 1e-300:  # subnormals lose digits when scaled
            assert (tl / t, el / e) == pytest.approx((k, k), rel=1e-12)  # scaled together


@settings(max_examples=300, deadline=None)
@given(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5))
def test_deflection_never_exceeds_the_plane_hypotenuse(t, e):
    # limit_gimbal's trig-free exit rests on this: on the unit sphere the right triangle with
    # legs t and e has a hypotenuse acos(cos t cos e) <= hypot(t, e) (equal only on an axis).
    # (1e-150: squares of angles below ~1e-154 are subnormal and lose relative precision.)
    assert gimbal_deflection(t, e) <= math.hypot(t, e) * (1.0 + 4e-16) + 1e-150


def test_cone_limit_fast_exit_matches_the_exact_test_at_its_edge():
    limit = math.radians(15)
    for angle in np.linspace(0.0, 2.0 * math.pi, 73):
        for radius in (limit * (1.0 - 1e-9), limit * (1.0 - 2e-9), limit * (1.0 - 1e-6)):
            t, e = radius * math.cos(angle), radius * math.sin(angle)
            assert gimbal_deflection(t, e) <= limit  # so the exact test keeps them too
            assert limit_gimbal(t, e, GIMBAL_LIMIT_CONE, limit) == (t, e)


def test_cone_limit_single_axis_and_diagonal():
    limit = math.radians(15)
    assert limit_gimbal(0.5, 0.0, GIMBAL_LIMIT_CONE, limit) == pytest.approx(
        (limit, 0.0), rel=1e-15
    )
    t, e = limit_gimbal(0.4, 0.4, GIMBAL_LIMIT_CONE, limit)
    # Diagonal: cos(k a)^2 = cos(limit), so each axis reaches acos(sqrt(cos 15 deg)) = 10.57 deg.
    assert t == e == pytest.approx(math.acos(math.sqrt(math.cos(limit))), rel=1e-12)


def test_misalignment_small_angle_moment_fidelity_numbers():
    # FIDELITY 4.2: T = 40 N, l = 0.4 m, eps = 0.25 deg -> T l eps = 0.070 N m.
    eps = math.radians(0.25)
    for ey, ez, axis in ((eps, 0.0, 1), (0.0, eps, 2)):
        u = apply_misalignment(1.0, 0.0, 0.0, ey, ez)
        assert np.linalg.norm(u) == pytest.approx(1.0, abs=1e-15)
        out = thrust_force_moment_scalar(40.0, *u, *PIVOT_AFT)
        assert abs(out[3 + axis]) == pytest.approx(40.0 * 0.4 * math.sin(eps), rel=1e-12)
        assert abs(out[3 + axis]) == pytest.approx(0.070, abs=5e-4)
    # Right-handed rotations: +eps_y tilts the thrust to -z (nose down), +eps_z to +y (nose left).
    assert apply_misalignment(1.0, 0.0, 0.0, eps, 0.0)[2] < 0
    assert apply_misalignment(1.0, 0.0, 0.0, 0.0, eps)[1] > 0


@settings(max_examples=100, deadline=None)
@given(ANGLE, ANGLE, st.floats(-0.02, 0.02), st.floats(-0.02, 0.02))
def test_misalignment_keeps_unit_length(t, e, ey, ez):
    u = apply_misalignment(*thrust_direction(t, e, GIMBAL_ORDER_PITCH_YAW), ey, ez)
    assert abs(np.linalg.norm(u) - 1.0) < 1e-12


def test_paper_eqs_18_20_violate_magnitude():
    # Negative reference (FIDELITY 4.1): why tvc_gym does not use the paper's decomposition.
    for tau_deg, eta_deg, ratio in ((0, 0, 1.414214), (5, 5, 1.474330), (10, -7, 1.326636)):
        f = paper_eqs_18_20(1.0, math.radians(tau_deg), math.radians(eta_deg))
        assert np.linalg.norm(f) == pytest.approx(ratio, abs=1e-6)
        ours, _ = thrust_force_moment(1.0, math.radians(tau_deg), math.radians(eta_deg), PIVOT_AFT)
        assert np.linalg.norm(ours) == pytest.approx(1.0, rel=1e-12)
    np.testing.assert_allclose(paper_eqs_18_20(1.0, 0, 0), [1.0, 1.0, 0.0])  # full side force


def test_public_api_broadcast_and_errors():
    force, moment = thrust_force_moment(np.array([10.0, 20.0]), 0.1, 0.0, PIVOT_AFT)
    assert force.shape == moment.shape == (2, 3)
    assert force[1, 2] == pytest.approx(2 * force[0, 2], rel=1e-15)
    with pytest.raises(ValueError, match="order"):
        thrust_force_moment(1.0, 0.0, 0.0, PIVOT_AFT, order="roll_pitch")
    with pytest.raises(ValueError, match="gimbal_yaw_rad"):
        thrust_force_moment(1.0, 0.0, np.nan, PIVOT_AFT)
    with pytest.raises(ValueError, match="pivot_body_m"):
        thrust_force_moment(1.0, 0.0, 0.0, [0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="broadcast"):
        thrust_force_moment(np.ones(3), np.zeros(2), 0.0, PIVOT_AFT)
