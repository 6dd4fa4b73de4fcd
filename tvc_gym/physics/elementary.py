"""``atan2`` and small-angle ``sin``/``cos`` for the per-step kernels: fdlibm's algorithms.

The per-vehicle step calls ``atan2`` seven times (the total angle of attack of every force-model
evaluation: four RK4 stages and the IMU's; the two attitude errors of the observation) and the
sine and cosine of both gimbal angles four times, of the reference's half Euler angles once and
of the AHRS's rotations twice. glibc's ``atan2`` is correctly rounded at the price of an
extra-precision evaluation with table lookups: profiled on the vector env (random actions, 50
steps after each reset, one thread), glibc's ``atan2`` and ``sincos`` took ~8 % and ~5 % of the
step's compiled time (benchmarks/README.md, 12.1d). These are the classic fdlibm routines (Sun
Microsystems, 1993; the same in FreeBSD's and musl's libm and Java's ``StrictMath``), designed to
below 1 ulp, written with plain float arithmetic (no FMA contraction: numba compiles without
fast-math), so they give the same bits on every platform, where the libm of another system may
differ in the last one.

- ``atan2(y, x)``: fdlibm ``e_atan2.c`` over ``s_atan.c`` (reduction of ``|y / x|`` onto
  ``|t| < 7/16`` at 7/16, 11/16, 19/16 and 39/16 against tabulated ``atan`` values in two parts,
  then an odd polynomial of degree 23 evaluated in two interleaved halves). Zeros, infinities
  and NaN go to ``math.atan2``, so every special case follows C99.
- ``sin_cos(x)``: fdlibm's kernels ``__kernel_sin`` / ``__kernel_cos`` (musl's form) on
  ``|x| <= pi/4``, the range of gimbal and misalignment angles and of the AHRS's per-step
  rotations; larger arguments and NaN go to ``math.sin`` / ``math.cos`` (their range reduction).

Measured against ``math`` (glibc, correctly rounded in practice) and mpmath in ``tests/physics/
test_elementary.py``: within 1 ulp (``sin``/``cos``) and 2 ulp (``atan2``) of glibc.

Both are compiled once and called (``jit_outlined``; LLVM still inlines them into a caller's
machine code): inlined at numba's IR level into each of their ~20 call sites, they made the cold
compile of the first env step 2.6 times as long (161 -> 425 s).

fdlibm's notice, which its license asks to keep with the code derived from it::

    Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
    Developed at SunPro, a Sun Microsystems, Inc. business.
    Permission to use, copy, modify, and distribute this software is freely granted,
    provided that this notice is preserved.
"""

from __future__ import annotations

import math

from tvc_gym.physics.jit import jit, jit_outlined

__all__ = ["atan2", "sin_cos"]

# s_atan.c: atan at the reduction points 0.5, 1, 1.5 and inf, each as a high and a low part.
_ATAN_HI_0 = 4.63647609000806093515e-01  # 0x3FDDAC670561BB4F
_ATAN_HI_1 = 7.85398163397448278999e-01  # 0x3FE921FB54442D18
_ATAN_HI_2 = 9.82793723247329054082e-01  # 0x3FEF730BD281F69B
_ATAN_HI_3 = 1.57079632679489655800e00  # 0x3FF921FB54442D18
_ATAN_LO_0 = 2.26987774529616870924e-17  # 0x3C7A2B7F222F65E2
_ATAN_LO_1 = 3.06161699786838301793e-17  # 0x3C81A62633145C07
_ATAN_LO_2 = 1.39033110312309984516e-17  # 0x3C7007887AF0CBBD
_ATAN_LO_3 = 6.12323399573676603587e-17  # 0x3C91A62633145C07
# s_atan.c aT[0..10]: atan(t) = t - t^3 (aT0 + aT1 t^2 + ... + aT10 t^20) on |t| < 7/16.
_AT0 = 3.33333333333329318027e-01  # 0x3FD555555555550D
_AT1 = -1.99999999998764832476e-01  # 0xBFC999999998EBC4
_AT2 = 1.42857142725034663711e-01  # 0x3FC24924920083FF
_AT3 = -1.11111104054623557880e-01  # 0xBFBC71C6FE231671
_AT4 = 9.09088713343650656196e-02  # 0x3FB745CDC54C206E
_AT5 = -7.69187620504482999495e-02  # 0xBFB3B0F2AF749A6D
_AT6 = 6.66107313738753120669e-02  # 0x3FB10D66A0D03D51
_AT7 = -5.83357013379057348645e-02  # 0xBFADDE2D52DEFD9A
_AT8 = 4.97687799461593236017e-02  # 0x3FA97B4B24760DEB
_AT9 = -3.65315727442169155270e-02  # 0xBFA2B4442C6A6C2F
_AT10 = 1.62858201153657823623e-02  # 0x3F90AD3AE322DA11
# e_atan2.c: pi in two parts.
_PI = 3.1415926535897931160e00  # 0x400921FB54442D18
_PI_LO = 1.2246467991473531772e-16  # 0x3CA1A62633145C07
# k_sin.c and k_cos.c: sin(x) = x + x^3 (S1 + ... + S6 x^10), cos(x) = 1 - x^2/2 + x^4 (C1 + ...
# + C6 x^10) on |x| <= pi/4.
_S1 = -1.66666666666666324348e-01  # 0xBFC5555555555549
_S2 = 8.33333333332248946124e-03  # 0x3F8111111110F8A6
_S3 = -1.98412698298579493134e-04  # 0xBF2A01A019C161D5
_S4 = 2.75573137070700676789e-06  # 0x3EC71DE357B1FE7D
_S5 = -2.50507602534068634195e-08  # 0xBE5AE5E68A2B9CEB
_S6 = 1.58969099521155010221e-10  # 0x3DE5D93A5ACFD57C
_C1 = 4.16666666666666019037e-02  # 0x3FA555555555554C
_C2 = -1.38888888888741095749e-03  # 0xBF56C16C16C15177
_C3 = 2.48015872894767294178e-05  # 0x3EFA01A019CB1590
_C4 = -2.75573143513906633035e-07  # 0xBE927E4F809C52AD
_C5 = 2.08757232129817482790e-09  # 0x3E21EE9EBDB4B1C4
_C6 = -1.13596475577881948265e-11  # 0xBDA8FAE9BE8838D4
_PI_4 = _ATAN_HI_1  # atan(1) = pi/4: the kernels' range, |x| <= pi/4
_TINY = 2.0**-27  # k_sin.c, k_cos.c: below it the kernels return x and 1


@jit
def _atan_nonnegative(t):
    """``atan(t)`` for ``t >= 0`` (inf included): fdlibm ``s_atan.c`` without its sign handling."""
    reduced = t < 0.4375
    hi = 0.0
    lo = 0.0
    if not reduced:
        if t < 1.1875:
            if t < 0.6875:
                hi, lo, t = _ATAN_HI_0, _ATAN_LO_0, (2.0 * t - 1.0) / (2.0 + t)
            else:
                hi, lo, t = _ATAN_HI_1, _ATAN_LO_1, (t - 1.0) / (t + 1.0)
        elif t < 2.4375:
            hi, lo, t = _ATAN_HI_2, _ATAN_LO_2, (t - 1.5) / (1.0 + 1.5 * t)
        else:
            hi, lo, t = _ATAN_HI_3, _ATAN_LO_3, -1.0 / t
    z = t * t
    w = z * z
    # The odd and even coefficients in two independent Horner chains (fdlibm's s1 and s2).
    s1 = z * (_AT0 + w * (_AT2 + w * (_AT4 + w * (_AT6 + w * (_AT8 + w * _AT10)))))
    s2 = w * (_AT1 + w * (_AT3 + w * (_AT5 + w * (_AT7 + w * _AT9))))
    if reduced:
        return t - t * (s1 + s2)
    return hi - ((t * (s1 + s2) - lo) - t)


@jit_outlined
def atan2(y, x):
    """The angle of ``(x, y)`` [rad] in ``[-pi, pi]``, as ``math.atan2`` (fdlibm ``e_atan2.c``).

    Within 1.5 ulp of the exact value for finite nonzero arguments (tested; 1.25 the largest
    seen); zeros, infinities and NaN are passed to ``math.atan2`` (C99's special cases).
    """
    ax = abs(x)
    ay = abs(y)
    if not (ax < math.inf and ay < math.inf) or ax == 0.0 or ay == 0.0:  # NaN fails both tests
        return math.atan2(y, x)
    z = _atan_nonnegative(ay / ax)
    if x < 0.0:
        z = _PI - (z - _PI_LO)
    return z if y > 0.0 else -z


@jit_outlined
def sin_cos(x):
    """``(sin(x), cos(x))``: fdlibm's kernels on ``|x| <= pi/4``, ``math`` beyond (and for NaN).

    Within 1 ulp of the correctly rounded values (tested).
    """
    if not abs(x) <= _PI_4:
        return math.sin(x), math.cos(x)
    if abs(x) < _TINY:  # sin(x) rounds to x (the sign of a zero kept), cos(x) to 1
        return x, 1.0
    z = x * x
    w = z * z
    r = _S2 + z * (_S3 + z * _S4) + z * w * (_S5 + z * _S6)
    sine = x + z * x * (_S1 + z * r)
    r = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    half = 0.5 * z
    head = 1.0 - half
    return sine, head + (((1.0 - head) - half) + z * r)
