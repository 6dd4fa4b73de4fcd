"""The kernels' atan2 and sin/cos (fdlibm) against libm and exact arithmetic (mpmath).

Tolerances: the fdlibm routines are designed to below 1 ulp; ``math`` (glibc) is correctly rounded
in practice, so the two may differ by 1 ulp, and by 2 where the exact value lies just below a power
of two (the ulp of the reference halves there). Against mpmath at 60 digits the error of ours is
asserted below 1.5 ulp (atan2 for x < 0 adds pi in two parts, one more rounding).
"""

import math
import struct

import numba
import numpy as np
import pytest

from tvc_gym.physics import elementary as el

N = 200_000


@numba.njit
def _atan2_all(y, x, out):
    for i in range(y.size):
        out[i] = el.atan2(y[i], x[i])


@numba.njit
def _sin_cos_all(x, sine, cosine):
    for i in range(x.size):
        sine[i], cosine[i] = el.sin_cos(x[i])


def atan2(y, x):
    y, x = np.broadcast_arrays(np.asarray(y, dtype=np.float64), np.asarray(x, dtype=np.float64))
    out = np.empty(y.size)
    _atan2_all(np.ascontiguousarray(y).ravel(), np.ascontiguousarray(x).ravel(), out)
    return out.reshape(y.shape)


def sin_cos(x):
    x = np.ascontiguousarray(x, dtype=np.float64).ravel()
    sine, cosine = np.empty(x.size), np.empty(x.size)
    _sin_cos_all(x, sine, cosine)
    return sine, cosine


def ulps(value, reference):
    return np.abs(value - reference) / np.spacing(np.abs(reference))


def test_constants_are_fdlibm_bit_patterns():
    """Each decimal constant is the double of the hex word printed beside it in the source."""
    source = open(el.__file__).read().splitlines()
    checked = 0
    for line in source:
        if line.startswith("_") and "# 0x" in line:
            name = line.split("=")[0].strip()
            word = line.split("# 0x")[1].split()[0]
            assert struct.pack(">d", getattr(el, name)).hex().upper() == word, name
            checked += 1
    assert checked == 33


def _atan2_cases(rng):
    n = N
    angle = rng.uniform(-np.pi, np.pi, n)
    radius = 10.0 ** rng.uniform(-3, 3, (2, n))
    return {
        "force model (crossflow >= 0, axial mostly forward)": (
            np.abs(rng.normal(0.0, 5.0, n)),
            rng.normal(10.0, 8.0, n),
        ),
        "every direction, magnitudes 1e-3..1e3": (
            radius[0] * np.sin(angle),
            radius[1] * np.cos(angle),
        ),
        "wide exponents": (
            rng.normal(size=n) * 10.0 ** rng.uniform(-300, 300, n),
            rng.normal(size=n) * 10.0 ** rng.uniform(-300, 300, n),
        ),
        "near the reduction points 7/16, 11/16, 19/16, 39/16": (
            np.repeat([0.4375, 0.6875, 1.1875, 2.4375], n // 4) * (1.0 + rng.normal(0, 1e-9, n)),
            np.where(rng.random(n) < 0.5, 1.0, -1.0),
        ),
    }


def test_atan2_within_two_ulp_of_libm():
    rng = np.random.default_rng(0)
    for label, (y, x) in _atan2_cases(rng).items():
        ours, ref = atan2(y, x), np.arctan2(y, x)
        assert ulps(ours, ref).max() <= 2.0, label
        assert np.mean(ours == ref) > 0.7, label  # mostly the same bits


def test_atan2_within_one_and_a_half_ulp_of_exact():
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 60
    rng = np.random.default_rng(1)
    for label, (y, x) in _atan2_cases(rng).items():
        y, x = y[:500], x[:500]
        ours = atan2(y, x)
        for yi, xi, oi in zip(y, x, ours, strict=True):
            exact = mpmath.atan2(mpmath.mpf(float(yi)), mpmath.mpf(float(xi)))
            err = abs(mpmath.mpf(float(oi)) - exact) / mpmath.mpf(float(np.spacing(abs(oi))))
            assert err < 1.5, (label, yi, xi)


def test_atan2_special_cases_and_symmetry_as_libm():
    values = [0.0, -0.0, 1.0, -1.0, 2.5, -2.5, 1e-310, -1e-310, math.inf, -math.inf, math.nan]
    y, x = np.meshgrid(values, values)
    special = (y == 0.0) | (x == 0.0) | ~np.isfinite(y) | ~np.isfinite(x)
    assert special.sum() == 85  # every pair with a zero, an infinity or a NaN: C99's table
    ours, ref = atan2(y[special], x[special]), np.arctan2(y[special], x[special])
    same = (ours == ref) & (np.signbit(ours) == np.signbit(ref))
    assert np.all(same | (np.isnan(ours) & np.isnan(ref)))
    finite = atan2(y[~special], x[~special])  # subnormal x: within 1 ulp too
    assert ulps(finite, np.arctan2(y[~special], x[~special])).max() <= 1.0
    rng = np.random.default_rng(2)
    y, x = rng.normal(size=(2, N))
    assert np.array_equal(atan2(-y, x), -atan2(y, x))  # odd in y, bit for bit
    assert np.all(np.abs(atan2(y, x)) <= np.pi)


def test_sin_cos_within_one_ulp_of_libm():
    rng = np.random.default_rng(3)
    cases = {
        "gimbal angles": rng.uniform(-0.4, 0.4, N),
        "the kernels' range |x| <= pi/4": rng.uniform(-np.pi / 4, np.pi / 4, N),
        "beyond pi/4 (libm)": rng.uniform(-50.0, 50.0, N),
        "tiny": rng.normal(size=N) * 10.0 ** rng.uniform(-300, -4, N),
    }
    for label, x in cases.items():
        sine, cosine = sin_cos(x)
        assert ulps(sine, np.sin(x)).max() <= 1.0, label
        assert ulps(cosine, np.cos(x)).max() <= 1.0, label


def test_sin_cos_exact_points():
    sine, cosine = sin_cos(np.array([0.0, -0.0, math.nan, math.inf]))
    assert sine[0] == 0.0 and not np.signbit(sine[0]) and cosine[0] == 1.0
    assert sine[1] == 0.0 and np.signbit(sine[1]) and cosine[1] == 1.0  # sin(-0) = -0
    assert np.isnan(sine[2:]).all() and np.isnan(cosine[2:]).all()
    x = np.random.default_rng(4).uniform(-np.pi / 4, np.pi / 4, N)
    sine, cosine = sin_cos(x)
    minus_sine, minus_cosine = sin_cos(-x)
    assert np.array_equal(minus_sine, -sine) and np.array_equal(minus_cosine, cosine)
    assert np.abs(sine * sine + cosine * cosine - 1.0).max() < 4e-16
