"""Frames: conventions (one test per sign), SciPy agreement, kernels vs wrappers."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from tvc_gym.physics import frames

# Double-precision formulas of a few terms each: 1e-14 is ~50 ulp of O(1) results.
TIGHT = 1e-14


def random_quaternions(n, seed):
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def near_gimbal_lock_quaternions(n, seed):
    """Attitudes with pitch within 1e-3 .. 1e-9 rad of +-90 deg, random roll and yaw."""
    rng = np.random.default_rng(seed)
    gap = 10.0 ** rng.uniform(-9, -3, n)
    pitch = np.where(rng.random(n) < 0.5, 1.0, -1.0) * (np.pi / 2 - gap)
    roll, yaw = rng.uniform(-np.pi, np.pi, (2, n))
    return Rotation.from_euler("ZYX", np.c_[yaw, pitch, roll]).as_quat(scalar_first=True)


angle = st.floats(-math.pi, math.pi, allow_nan=False)
pitch_angle = st.floats(-math.pi / 2 + 1e-6, math.pi / 2 - 1e-6, allow_nan=False)


# -- Conventions (ARCHITECTURE 4): one test per sign. ---------------------------------------------


def test_positive_pitch_raises_the_nose():
    q = frames.quaternion_from_euler([0.0, 0.3, 0.0])
    nose_ned = frames.body_to_ned(q, [1.0, 0.0, 0.0])
    np.testing.assert_allclose(nose_ned, [math.cos(0.3), 0.0, -math.sin(0.3)], atol=TIGHT)


def test_positive_yaw_turns_the_nose_right():
    q = frames.quaternion_from_euler([0.0, 0.0, 0.4])
    nose_ned = frames.body_to_ned(q, [1.0, 0.0, 0.0])
    np.testing.assert_allclose(nose_ned, [math.cos(0.4), math.sin(0.4), 0.0], atol=TIGHT)


def test_positive_roll_puts_the_right_wing_down():
    q = frames.quaternion_from_euler([0.5, 0.0, 0.0])
    right_wing_ned = frames.body_to_ned(q, [0.0, 1.0, 0.0])
    np.testing.assert_allclose(right_wing_ned, [0.0, math.cos(0.5), math.sin(0.5)], atol=TIGHT)


def test_gravity_in_body_axes_when_pitched_up():
    """Nose up by theta: gravity has a -x (aft) body component g sin(theta)."""
    theta, g = 0.2, 9.81
    gb = frames.rotate_ned_to_body(*frames.quaternion_from_euler([0.0, theta, 0.0]), 0.0, 0.0, g)
    np.testing.assert_allclose(gb, [-g * math.sin(theta), 0.0, g * math.cos(theta)], atol=TIGHT)


def test_identity_quaternion_is_level_north():
    np.testing.assert_allclose(frames.dcm_body_to_ned([1.0, 0, 0, 0]), np.eye(3), atol=0)
    np.testing.assert_allclose(frames.euler_from_quaternion([1.0, 0, 0, 0]), 0.0, atol=0)


def test_quaternion_rate_is_body_rate_right_multiplied():
    """q(t) = q0 (x) exp(omega_body t / 2): finite-difference derivative matches the kernel."""
    q0 = random_quaternions(1, 1)[0]
    omega = np.array([0.7, -1.3, 2.1])
    r0 = Rotation.from_quat(q0, scalar_first=True)
    h = 1e-6

    def q_at(t):
        q = (r0 * Rotation.from_rotvec(omega * t)).as_quat(scalar_first=True)
        return q * np.sign(q @ q0)

    numeric = (q_at(h) - q_at(-h)) / (2 * h)
    # Central difference: error ~ h^2 |q'''| ~ 1e-12, plus rounding ~ eps / h ~ 1e-10.
    np.testing.assert_allclose(frames.quaternion_rate_scalar(*q0, *omega), numeric, atol=1e-9)


# -- Agreement with scipy.spatial.transform.Rotation(..., scalar_first=True). ---------------------


@pytest.mark.parametrize("make", [random_quaternions, near_gimbal_lock_quaternions])
def test_dcm_matches_scipy(make):
    q = make(500, 2)
    expected = Rotation.from_quat(q, scalar_first=True).as_matrix()
    np.testing.assert_allclose(frames.dcm_body_to_ned(q), expected, atol=TIGHT)


def test_rotations_match_scipy_and_invert():
    q = random_quaternions(300, 3)
    v = np.random.default_rng(4).normal(size=(300, 3))
    r = Rotation.from_quat(q, scalar_first=True)
    np.testing.assert_allclose(frames.body_to_ned(q, v), r.apply(v), atol=TIGHT)
    np.testing.assert_allclose(frames.ned_to_body(q, v), r.inv().apply(v), atol=TIGHT)
    back = frames.ned_to_body(q, frames.body_to_ned(q, v))
    np.testing.assert_allclose(back, v, atol=TIGHT)


def test_scalar_kernels_equal_batch_wrappers():
    q = random_quaternions(50, 5)
    v = np.random.default_rng(6).normal(size=(50, 3))
    ned = frames.body_to_ned(q, v)
    eul = frames.euler_from_quaternion(q)
    for i in range(50):
        qi = frames.normalize_quaternion_scalar(*q[i])  # the wrappers normalize their input
        assert frames.rotate_body_to_ned(*qi, *v[i]) == tuple(ned[i])
        assert frames.euler_zyx_from_quaternion_scalar(*qi) == tuple(eul[i])


def test_euler_matches_scipy_away_from_gimbal_lock():
    q = random_quaternions(2000, 7)
    ypr = Rotation.from_quat(q, scalar_first=True).as_euler("ZYX")
    ok = np.abs(ypr[:, 1]) < np.deg2rad(89.0)
    # asin amplifies a rounding error eps of its argument by 1/cos(pitch) <= 57 here.
    np.testing.assert_allclose(frames.euler_from_quaternion(q)[ok], ypr[ok, ::-1], atol=1e-12)


def test_euler_near_gimbal_lock_reproduces_the_attitude():
    """Near pitch +-90 deg roll/yaw split is ill-conditioned; the attitude must still round-trip."""
    q = near_gimbal_lock_quaternions(500, 8)
    euler = frames.euler_from_quaternion(q)
    assert np.all(np.abs(euler[:, 1]) <= np.pi / 2)
    with pytest.warns(UserWarning, match="Gimbal lock"):  # SciPy warns at the closest cases
        ypr = Rotation.from_quat(q, scalar_first=True).as_euler("ZYX")
    # asin near 1: a rounding error eps in sin(pitch) moves pitch by up to sqrt(2 eps) ~ 2e-8 rad.
    np.testing.assert_allclose(euler[:, 1], ypr[:, 1], atol=3e-8)
    # Roll and yaw each come from atan2 of two O(cos pitch) terms, so each carries an error of
    # order eps / cos(pitch); their difference sets the attitude. Bound: 10 eps / gap + 5e-8.
    gap = np.pi / 2 - np.abs(ypr[:, 1])
    err = np.abs(
        frames.dcm_body_to_ned(frames.quaternion_from_euler(euler)) - frames.dcm_body_to_ned(q)
    )
    assert np.all(err.max(axis=(1, 2)) <= 10 * np.finfo(float).eps / gap + 5e-8)


def test_exact_gimbal_lock_does_not_give_nan():
    for sign in (1.0, -1.0):
        q = frames.quaternion_from_euler([0.3, sign * np.pi / 2, -0.2])
        q_scaled = q * (1 + 1e-15)  # push sin(pitch) just past 1: clipped, not NaN
        roll, pitch, yaw = frames.euler_zyx_from_quaternion_scalar(*q_scaled)
        assert np.isfinite([roll, pitch, yaw]).all()
        assert pitch == pytest.approx(sign * np.pi / 2, abs=3e-8)


@settings(max_examples=200, deadline=None)
@given(roll=angle, pitch=pitch_angle, yaw=angle)
def test_quaternion_from_euler_matches_scipy(roll, pitch, yaw):
    q = np.array(frames.quaternion_from_euler_zyx_scalar(roll, pitch, yaw))
    expected = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_quat(scalar_first=True)
    assert abs(abs(q @ expected) - 1.0) < TIGHT  # same attitude (q or -q)
    assert abs(np.linalg.norm(q) - 1.0) < TIGHT


@settings(max_examples=200, deadline=None)
@given(roll=angle, pitch=st.floats(-1.5, 1.5), yaw=angle)
def test_euler_round_trip(roll, pitch, yaw):
    out = frames.euler_zyx_from_quaternion_scalar(
        *frames.quaternion_from_euler_zyx_scalar(roll, pitch, yaw)
    )
    wrap = np.angle(np.exp(1j * (np.array(out) - [roll, pitch, yaw])))
    np.testing.assert_allclose(wrap, 0.0, atol=1e-12)


def test_multiply_matches_scipy_composition():
    a, b = random_quaternions(200, 9), random_quaternions(200, 10)
    ab = frames.quaternion_multiply(a, b)
    expected = Rotation.from_quat(a, scalar_first=True) * Rotation.from_quat(b, scalar_first=True)
    np.testing.assert_allclose(frames.dcm_body_to_ned(ab), expected.as_matrix(), atol=TIGHT)
    # Matrix form: C(a (x) b) = C(a) C(b).
    np.testing.assert_allclose(
        frames.dcm_body_to_ned(ab),
        frames.dcm_body_to_ned(a) @ frames.dcm_body_to_ned(b),
        atol=TIGHT,
    )


def test_conjugate_is_inverse():
    q = random_quaternions(100, 11)
    prod = frames.quaternion_multiply(q, frames.quaternion_conjugate(q))
    np.testing.assert_allclose(prod, np.tile([1.0, 0, 0, 0], (100, 1)), atol=TIGHT)
    assert frames.quaternion_conjugate([1.0, 2.0, 3.0, 4.0]).tolist() == [1.0, -2.0, -3.0, -4.0]


def test_canonical_quaternion_matches_scipy_and_keeps_attitude():
    q = random_quaternions(300, 12)
    q = np.vstack([q, [[0.0, -0.6, 0.8, 0.0], [0.0, 0.0, 0.0, -1.0], [-1.0, 0, 0, 0]]])
    c = frames.canonical_quaternion(q)
    assert np.all(c[:, 0] >= 0)
    np.testing.assert_array_equal(np.abs(c), np.abs(q))
    expected = Rotation.from_quat(q, scalar_first=True).as_quat(canonical=True, scalar_first=True)
    np.testing.assert_allclose(c, expected, atol=TIGHT)


def test_normalize_inplace_touches_only_its_slice():
    x = np.arange(10.0)
    frames.normalize_quaternion_inplace(x, 3)
    np.testing.assert_array_equal(x[:3], [0.0, 1.0, 2.0])
    np.testing.assert_array_equal(x[7:], [7.0, 8.0, 9.0])
    np.testing.assert_allclose(x[3:7], np.arange(3.0, 7.0) / np.linalg.norm(np.arange(3.0, 7.0)))
    assert abs(np.linalg.norm(x[3:7]) - 1.0) < TIGHT


def test_wrappers_normalize_and_keep_shapes():
    q = np.array([2.0, 0.0, 0.0, 0.0])
    assert frames.dcm_body_to_ned(q).shape == (3, 3)
    assert frames.normalize_quaternion(q).tolist() == [1.0, 0.0, 0.0, 0.0]
    assert frames.euler_from_quaternion(np.tile(q, (5, 1))).shape == (5, 3)
    assert frames.quaternion_from_euler(np.zeros((5, 3))).shape == (5, 4)
    assert frames.body_to_ned(q, np.ones((7, 3))).shape == (7, 3)


@pytest.mark.parametrize(
    ("func", "arg"),
    [
        (frames.dcm_body_to_ned, np.zeros(4)),
        (frames.dcm_body_to_ned, [1.0, np.nan, 0, 0]),
        (frames.euler_from_quaternion, np.ones((3, 3))),
        (frames.quaternion_from_euler, [0.0, np.inf, 0.0]),
        (frames.canonical_quaternion, np.ones(5)),
    ],
)
def test_bad_input_raises(func, arg):
    with pytest.raises(ValueError):
        func(arg)


def test_mismatched_batch_sizes_raise():
    with pytest.raises(ValueError, match="must match"):
        frames.body_to_ned(random_quaternions(3, 0), np.ones((4, 3)))
