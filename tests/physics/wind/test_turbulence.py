"""Turbulence statistics against the MIL-F-8785C spectra (FIDELITY 2.1-2.6).

References are written here from the FIDELITY formulas (scale lengths and intensities, Dryden and
von Karman spectra, Yeager's recursions), independently of the package's modules; the
discretization is checked against ``scipy.linalg.expm`` of the Van Loan matrix.

Sampling error, which sets every statistical tolerance below:
- sigma: the relative standard error of a sample sigma over a record T of a process with
  integral time scale tau is about sqrt(tau / (2 T)); records are sized so that the 3 % tolerance
  is at least 5 standard errors.
- Welch PSD: the relative standard error of a PSD averaged over a band of width B with a record T
  is about 1 / sqrt(T B); the lowest of six 0.25-decade bands over the 1.5 decades has T B >=
  1500, so +-15 % is at least 5.5 standard errors (about 3 % per band).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import scipy.linalg as sl
from scipy.integrate import quad
from scipy.signal import csd, welch

from tvc_gym.physics.rng import seed_streams
from tvc_gym.physics.wind import filters as tf
from tvc_gym.physics.wind import turbulence as tb
from tvc_gym.physics.wind.field import generate_turbulence

FT = 0.3048
H = 10 * FT  # 10 ft: L_u = 23.05 m, L_w = 3.048 m (short records for 2000 L/V)
V = 20.0
B = 3.0  # wingspan [m] (keeps the discrete model's p recursion unguarded at 5 ms)
W20 = 30 * 1852 / 3600  # moderate
MODELS = ("dryden", "von_karman", "dryden_discrete")


# --- references (FIDELITY 2.3, 2.1, 2.6, 2.5 A) ----------------------------------------------


def mil_scales(h_m):
    """Low-altitude MIL-F-8785C sigma_u, sigma_v, sigma_w [m/s] and L_u, L_v, L_w [m]."""
    h = max(h_m / FT, 10.0)
    c = 0.177 + 0.000823 * h
    sw = 0.1 * W20
    su = sw / c**0.4
    lu = h / c**1.2 * FT
    return (su, su, sw), (lu, lu, h * FT)


SIG, LEN = mil_scales(H)


def rational_vk_lateral(s_norm):
    return (1 + 2.7478 * s_norm + 0.3398 * s_norm**2) / (
        1 + 2.9958 * s_norm + 1.9754 * s_norm**2 + 0.1539 * s_norm**3
    )


def spatial(model, om, sig=SIG, length=LEN, b=B):
    """(F, 6) one-sided spatial spectra; von Karman q, r on the published rational H_w, H_v."""
    (su, sv, sw), (lu, lv, lw) = sig, length
    out = np.empty((om.size, 6))
    if model == "dryden":
        out[:, 0] = su**2 * 2 * lu / math.pi / (1 + (lu * om) ** 2)
        for c, s, lx in ((1, sv, lv), (2, sw, lw)):
            out[:, c] = s**2 * lx / math.pi * (1 + 3 * (lx * om) ** 2) / (1 + (lx * om) ** 2) ** 2
        lat_v, lat_w = out[:, 1], out[:, 2]
    else:
        k = 1.339
        out[:, 0] = su**2 * 2 * lu / math.pi / (1 + (k * lu * om) ** 2) ** (5 / 6)
        for c, s, lx in ((1, sv, lv), (2, sw, lw)):
            x = (k * lx * om) ** 2
            out[:, c] = s**2 * lx / math.pi * (1 + 8 / 3 * x) / (1 + x) ** (11 / 6)
        # |H(j lx om)|^2 lx / pi sigma^2: the one-sided spatial spectrum of the published filter.
        lat_v = sv**2 * lv / math.pi * np.abs(rational_vk_lateral(1j * lv * om)) ** 2
        lat_w = sw**2 * lw / math.pi * np.abs(rational_vk_lateral(1j * lw * om)) ** 2
    out[:, 3] = (
        sw**2 / lw * 0.8 * (math.pi * lw / (4 * b)) ** (1 / 3) / (1 + (4 * b * om / math.pi) ** 2)
    )
    out[:, 4] = om**2 / (1 + (4 * b * om / math.pi) ** 2) * lat_w
    out[:, 5] = om**2 / (1 + (3 * b * om / math.pi) ** 2) * lat_v
    return out


def temporal(model, f, dt, airspeed=V, b=B):
    """(F, 6) one-sided PSD per Hz of the sampled process (continuous models: aliased)."""
    f = np.asarray(f, dtype=float)
    if model == "dryden_discrete":
        return yeager(f, dt, airspeed, b)
    fs = 1.0 / dt
    total = np.zeros((f.size, 6))
    for k in range(0, 60):  # images of the continuous spectrum folded by sampling
        for g in (f + k * fs,) if k == 0 else (k * fs - f, k * fs + f):
            total += 2 * math.pi / airspeed * spatial(model, 2 * math.pi * g / airspeed, b=b)
    return total


def ar1(f, dt, a, gain):
    return 2 * dt * gain**2 / np.abs(1 - a * np.exp(-2j * math.pi * f * dt)) ** 2


def yeager(f, dt, airspeed=V, b=B):
    """Exact PSDs of the recursions of JSBSim ttMilspec (Yeager eqs. 30-35)."""
    (su, sv, sw), (lu, lv, lw) = SIG, LEN
    d = airspeed * dt
    lp, sp = math.sqrt(lw * b) / 2.6, 1.9 * sw / math.sqrt(lw * b)
    out = np.empty((f.size, 6))
    for c, ratio, s in ((0, d / lu, su), (1, 2 * d / lv, sv), (2, 2 * d / lw, sw), (3, d / lp, sp)):
        if ratio <= tb.YEAGER_GUARD_RATIO:  # Yeager's Euler coefficient
            out[:, c] = ar1(f, dt, 1 - ratio, s * math.sqrt(2 * ratio))
        else:  # the guard's exact first-order coefficient
            out[:, c] = ar1(f, dt, math.exp(-ratio), s * math.sqrt(1 - math.exp(-2 * ratio)))
    z = np.exp(-2j * math.pi * f * dt)
    for c, src, k in ((4, 2, math.pi / (4 * b)), (5, 1, math.pi / (3 * b))):
        a = 1 - d * k if d * k <= tb.YEAGER_GUARD_RATIO else math.exp(-d * k)
        out[:, c] = k**2 * np.abs(1 - z) ** 2 / np.abs(1 - a * z) ** 2 * out[:, src]
    return out


def reference_sigma(model, dt):
    """Stationary sigma of each component of the sampled process (integral of its spectrum)."""
    if model == "dryden_discrete":
        f = np.linspace(0, 0.5 / dt, 400001)
        return np.sqrt(np.trapezoid(yeager(f, dt), f, axis=0))
    out = []
    for c in range(6):
        value, _ = quad(lambda om, c=c: spatial(model, np.array([om]))[0, c], 0, np.inf, limit=400)
        out.append(math.sqrt(value))
    if model == "von_karman":  # the published rational filters' variance, not the exact spectrum's
        longitudinal = ([math.sqrt(2) * 0.25, math.sqrt(2)], [0.1987, 1.357, 1.0])
        lateral = ([0.3398, 2.7478, 1.0], [0.1539, 1.9754, 2.9958, 1.0])
        for c in range(3):
            num, den = longitudinal if c == 0 else lateral

            def gain(x, num=num, den=den):
                return abs(np.polyval(num, 1j * x) / np.polyval(den, 1j * x)) ** 2

            value, _ = quad(gain, 0, np.inf, limit=400)
            out[c] = SIG[c] * math.sqrt(value / math.pi)
    return np.array(out)


def break_hz(model, airspeed=V, b=B):
    """Break frequencies [Hz] of u, v, w, p, q, r: the first-order corners V/L, pi V/(4b) ..."""
    (lu, lv, lw), k = LEN, (1.339 if model == "von_karman" else 1.0)
    if model == "dryden_discrete":
        lp = math.sqrt(lw * b) / 2.6
        return np.array([1 / lu, 2 / lv, 2 / lw, 1 / lp, math.pi / (4 * b), math.pi / (3 * b)]) * (
            airspeed / (2 * math.pi)
        )
    return airspeed / (2 * math.pi) * np.array(
        [1 / (k * lu), 1 / (k * lv), 1 / (k * lw), math.pi / (4 * b), math.pi / (4 * b),
         math.pi / (3 * b)]
    )  # fmt: skip


# --- records ---------------------------------------------------------------------------------

# Two records per model: "slow" for u, v (dt 0.1 s, 84 000 s = 73 000 L_u/V) and "fast" for w, p,
# q, r (dt 0.01 s, 14 000 s); the discrete model runs at 0.05 / 0.005 s, where its Euler
# coefficients are unguarded. Lowest band x record: u 0.024 Hz band 0.019 Hz x 84 000 s = 1600.
PLAN = {
    "dryden": ((0.1, 84_000.0), (0.01, 14_000.0)),
    "von_karman": ((0.1, 84_000.0), (0.01, 14_000.0)),
    "dryden_discrete": ((0.05, 84_000.0), (0.005, 11_000.0)),
}
SLOW = (0, 1)
FAST = (2, 3, 4, 5)


@pytest.fixture(scope="module")
def records():
    out = {}
    for model, plans in PLAN.items():
        out[model] = []
        for seed, (dt, duration) in enumerate(plans):
            with warnings.catch_warnings():  # the discrete slow record guards w, p, q, r (unused)
                warnings.simplefilter("ignore", RuntimeWarning)
                r = generate_turbulence(model, H, V, duration, dt, "moderate", 100 + seed,
                                        wingspan_m=B)  # fmt: skip
            out[model].append((dt, np.column_stack([r.velocity_m_s, r.rates_rad_s])))
    return out


def test_records_are_long_enough():
    for plans in PLAN.values():
        assert min(duration for _, duration in plans) >= 2000 * LEN[0] / V


@pytest.mark.parametrize("model", MODELS)
def test_sigma_within_3_percent_of_the_specification(records, model):
    (dt_slow, slow), (dt_fast, fast) = records[model]
    for columns, dt, x in ((SLOW, dt_slow, slow), (FAST, dt_fast, fast)):
        ref = reference_sigma(model, dt)
        measured = x.std(axis=0)
        for c in columns:
            assert measured[c] == pytest.approx(ref[c], rel=0.03), (model, c)
    # The linear components' references are the MIL sigmas themselves (Euler-inflated by at most
    # 1/sqrt(1 - T/(2 tau)) = 1.3 % for the discrete model; 0.986 / 0.984 for the published von
    # Karman filters): within 3 % of sigma_u, sigma_v, sigma_w. The noise-scaling error (unit
    # instead of pi PSD noise) would give 0.564 of them.
    ref = reference_sigma(model, dt_slow)
    assert np.all(np.abs(ref[:2] / SIG[:2] - 1) < 0.03)
    assert abs(reference_sigma(model, dt_fast)[2] / SIG[2] - 1) < 0.03


@pytest.mark.parametrize("model", MODELS)
def test_welch_psd_within_15_percent_over_1_5_decades(records, model):
    """Six 0.25-decade bands from f_b / 10^0.75 to f_b * 10^0.75 around each break frequency."""
    fb = break_hz(model)
    for (dt, x), columns, nperseg in zip(records[model], (SLOW, FAST), (8192, 16384), strict=True):
        f, pxx = welch(x, fs=1 / dt, nperseg=nperseg, axis=0)
        ref = temporal(model, f, dt)
        for c in columns:
            edges = fb[c] * np.logspace(-0.75, 0.75, 7)
            assert edges[-1] < 0.5 / dt
            for lo, hi in zip(edges[:-1], edges[1:], strict=True):
                band = (f >= lo) & (f < hi)
                ratio = pxx[band, c].mean() / ref[band, c].mean()
                assert abs(ratio - 1) < 0.15, (model, c, lo, ratio)


def test_exact_discretization_same_statistics_at_2_ms_and_50_ms():
    """sigma of every component within 3 % of the exact value at dt = 0.002 s and 0.05 s.

    V = 40 m/s: 8 records of 2000 L_u/V (1150 s) each; sqrt(tau/(2T)) = 0.56 % for u.
    """
    airspeed, b = 40.0, 1.0
    duration = 2000 * LEN[0] / airspeed
    for model in ("dryden", "von_karman"):
        ref = None
        for dt in (0.002, 0.05):
            var = np.zeros(6)
            for seed in range(8):
                r = generate_turbulence(model, H, airspeed, duration, dt, 15.0, seed, wingspan_m=b)
                var += np.column_stack([r.velocity_m_s, r.rates_rad_s]).var(axis=0) / 8
            if ref is None:
                ref = np.array([_continuous_sigma(model, c, airspeed, b) for c in range(6)])
                ref *= 15.0 / W20
            np.testing.assert_allclose(np.sqrt(var), ref, rtol=0.03, err_msg=f"{model} {dt}")


def _continuous_sigma(model, c, airspeed, b):
    value, _ = quad(lambda om: spatial(model, np.array([om]), b=b)[0, c], 0, np.inf, limit=400)
    if model == "von_karman" and c < 3:
        return reference_sigma(model, 0.01)[c]
    return math.sqrt(value)


def test_rate_gust_signs_are_the_frozen_field_gradients(records):
    """q_g = -(s/V)/(1 + 4b s/(pi V)) w_g and r_g = +(s/V)/(1 + 3b s/(pi V)) v_g (MIL-F-8785C
    variation; q_g = -dw_g/dx so that omega_air = omega - omega_gust): the cross-spectral
    transfer estimate Pxy/Pxx within 15 % of it (complex) around the rate break frequency."""
    dt, x = records["dryden"][1]
    fb = break_hz("dryden")
    for src, dst, sign, tau in (
        (2, 4, -1, 4 * B / (math.pi * V)),
        (1, 5, 1, 3 * B / (math.pi * V)),
    ):
        f, pxy = csd(x[:, src], x[:, dst], fs=1 / dt, nperseg=16384)
        _, pxx = welch(x[:, src], fs=1 / dt, nperseg=16384)
        s = 2j * math.pi * f
        expected = sign * (s / V) / (1 + tau * s)
        edges = fb[dst] * np.logspace(-0.5, 0.5, 5)
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            band = (f >= lo) & (f < hi)
            ratio = (pxy[band] / pxx[band]).mean() / expected[band].mean()
            assert abs(ratio - 1) < 0.15, (dst, lo, ratio)


# --- discretization and normalization ---------------------------------------------------------


def _kernel_matrices(shape, dtau, section, c):
    row, w = np.zeros(tb.NS), np.full(tb.NWORK, np.nan)
    tf.modal_channel(
        row, 2, shape, dtau, section, c, seed_streams([0], "t"), 0, w, False, tb.CACHE0
    )
    n = tf.SHAPE_MODES[shape] + section
    phi = w[tb.CACHE0 + 2 : tb.CACHE0 + 18].reshape(4, 4)[:n, :n]
    factor = w[tb.CACHE0 + 18 : tb.CACHE0 + 34].reshape(4, 4)[:n, :n]
    return phi, factor @ factor.T


def _van_loan(shape, dtau, section, c):
    """Phi = e^(A dtau), Q = Van Loan integral (scipy), for the realization x_s' = c (y - x_s)."""
    m = tf.SHAPE_MODES[shape]
    n = m + section
    a, b = np.zeros((n, n)), np.zeros((n, 1))
    for k in range(m):
        a[k, k] = tf.SHAPE_POLE[shape, k]
        if k + 1 < m:
            a[k, k + 1] = tf.SHAPE_CHAIN[shape, k]
        b[k, 0] = tf.SHAPE_BETA[shape, k]
    if section:
        a[m, :m] = c * tf.SHAPE_GAMMA[shape, :m]
        a[m, m] = -c
    phi = sl.expm(a * dtau)
    if np.abs(a).max() * dtau < 2:  # Van Loan (1978): expm([[-A, BB^T], [0, A^T]] T)
        vl = np.zeros((2 * n, 2 * n))
        vl[:n, :n], vl[:n, n:], vl[n:, n:] = -a, b @ b.T, a.T
        q = phi @ sl.expm(vl * dtau)[:n, n:]
    else:  # there e^(+A T) overflows its accuracy; the Lyapunov identity instead
        p = sl.solve_continuous_lyapunov(a, -b @ b.T)
        q = p - phi @ p @ phi.T
    return phi, q


CASES = [(0, False, 0.0), (1, False, 0.0), (2, False, 0.0), (3, False, 0.0)] + [
    (shape, True, c)
    for shape in (1, 3)
    for c in (0.05, 0.48010621, 1.0, 1.0004, 1.21482116, 7.0, 300.0)  # incl. coincident poles
]


@pytest.mark.parametrize(("shape", "section", "c"), CASES)
def test_discretization_equals_van_loan(shape, section, c):
    for dtau in (1e-5, 1e-3, 0.05, 0.7, 3.0, 30.0):
        phi, q = _kernel_matrices(shape, dtau, section, c)
        phi_ref, q_ref = _van_loan(shape, dtau, section, c)
        np.testing.assert_allclose(phi, phi_ref, atol=1e-10 * np.abs(phi_ref).max() + 1e-300)
        # Pivots below 1e-15 of the stationary variance are dropped: Q matches to ~1e-9.
        np.testing.assert_allclose(q, q_ref, atol=1e-9 * np.abs(q_ref).max())


def test_normalized_filters_reproduce_the_spectra():
    """|H0(j nu)|^2 / pi: Dryden exactly, the von Karman approximation within 5 % for L Omega < 16
    (u) and < 21 (v, w) (FIDELITY 2.6). Its variance is 96.87 % (u) / 96.23 % (v, w) of the exact
    spectrum's (quadrature of the published rational filters; FIDELITY 2.6 prints 97.3 / 96.8)."""
    nu = np.logspace(-3, np.log10(16), 400)

    def gain(shape, x):
        return np.abs(np.polyval(tf.SHAPE_NUMERATOR[shape], 1j * x) /
                      np.polyval(tf.SHAPE_DENOMINATOR[shape], 1j * x)) ** 2  # fmt: skip

    np.testing.assert_allclose(
        gain(tf.SHAPE_OU, nu) / math.pi, 2 / math.pi / (1 + nu**2), rtol=1e-12
    )
    np.testing.assert_allclose(
        gain(tf.SHAPE_DRYDEN_LATERAL, nu) / math.pi,
        (1 + 3 * nu**2) / (1 + nu**2) ** 2 / math.pi, rtol=1e-12,
    )  # fmt: skip
    k = 1.339
    vk_u = 2 / math.pi / (1 + (k * nu) ** 2) ** (5 / 6)
    np.testing.assert_allclose(gain(tf.SHAPE_VK_LONGITUDINAL, nu) / math.pi, vk_u, rtol=0.05)
    nu = np.logspace(-3, np.log10(21), 400)
    vk_w = (1 + 8 / 3 * (k * nu) ** 2) / (1 + (k * nu) ** 2) ** (11 / 6) / math.pi
    np.testing.assert_allclose(gain(tf.SHAPE_VK_LATERAL, nu) / math.pi, vk_w, rtol=0.05)
    # Modal realizations: unit-PSD noise, P = stationary covariance, output variance.
    for shape, variance in ((0, 1.0), (1, 1.0), (2, 0.968714), (3, 0.962336)):
        m = tf.SHAPE_MODES[shape]
        gamma = tf.SHAPE_GAMMA[shape, :m]
        assert gamma @ tf.SHAPE_COVARIANCE[shape, :m, :m] @ gamma == pytest.approx(
            variance, abs=1e-6
        )


def test_mil_gain_needs_noise_of_psd_pi():
    """FIDELITY finding 2: H_w = sigma sqrt(L/(pi V)) (1 + sqrt3 T s)/(1 + T s)^2 driven by unit
    PSD noise gives 0.846284 for sigma = 1.5, by PSD pi gives 1.5; ours is normalized to sigma."""
    sigma, length, speed = 1.5, 30.48, 20.0
    t = length / speed
    gain = sigma * math.sqrt(length / (math.pi * speed))
    # Controllable realization of gain (1 + sqrt3 t s) / (t^2 s^2 + 2 t s + 1).
    a = np.array([[0.0, 1.0], [-1 / t**2, -2 / t]])
    b = np.array([[0.0], [1.0]])
    c = gain * np.array([[1 / t**2, math.sqrt(3) / t]])
    for intensity, expected in ((1.0, 0.846284), (math.pi, 1.5)):
        p = sl.solve_continuous_lyapunov(a, -intensity * b @ b.T)
        assert math.sqrt((c @ p @ c.T).item()) == pytest.approx(expected, abs=1e-6)


def test_first_sample_is_drawn_from_the_stationary_distribution():
    """600 seeds: the t = 0 sample has the stationary sigma (no start-up transient); standard
    error of a sample sigma over 600 draws is 2.9 %, tolerance 12 %."""
    first = []
    for seed in range(600):
        r = generate_turbulence("dryden", H, V, 0.02, 0.01, "moderate", seed, wingspan_m=B)
        first.append(np.concatenate([r.velocity_m_s[0], r.rates_rad_s[0]])[[0, 2, 3, 5]])
    first = np.array(first)
    ref = reference_sigma("dryden", 0.01)
    np.testing.assert_allclose(first.std(axis=0), [ref[0], ref[2], ref[3], ref[5]], rtol=0.12)


def test_both_specifications_give_the_same_turbulence():
    a = generate_turbulence("von_karman", 80.0, 15.0, 50.0, 0.01, "severe", 5, "MIL-F-8785C")
    b = generate_turbulence("von_karman", 80.0, 15.0, 50.0, 0.01, "severe", 5, "MIL-HDBK-1797")
    np.testing.assert_allclose(a.velocity_m_s, b.velocity_m_s, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(a.rates_rad_s, b.rates_rad_s, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("model", MODELS)
def test_same_seed_same_sequence(model):
    a = generate_turbulence(model, 30.0, 12.0, 20.0, 0.01, "light", 11, wingspan_m=B)
    b = generate_turbulence(model, 30.0, 12.0, 20.0, 0.01, "light", 11, wingspan_m=B)
    c = generate_turbulence(model, 30.0, 12.0, 20.0, 0.01, "light", 12, wingspan_m=B)
    np.testing.assert_array_equal(a.velocity_m_s, b.velocity_m_s)
    np.testing.assert_array_equal(a.rates_rad_s, b.rates_rad_s)
    assert not np.allclose(a.velocity_m_s, c.velocity_m_s)
    np.testing.assert_allclose(a.time_s, np.arange(2000) * 0.01)


@pytest.mark.parametrize("model", MODELS)
def test_zero_airspeed_is_finite(model):
    """Hover: with no clamp the frozen field stands still (finite, constant); with the default
    3 m/s clamp it evolves as if traversed at 3 m/s."""
    frozen = generate_turbulence(model, 2.0, 0.0, 5.0, 0.01, "severe", 3, airspeed_min_m_s=0.0)
    assert np.all(np.isfinite(frozen.velocity_m_s)) and np.all(np.isfinite(frozen.rates_rad_s))
    np.testing.assert_array_equal(
        frozen.velocity_m_s, np.broadcast_to(frozen.velocity_m_s[0], (500, 3))
    )
    clamped = generate_turbulence(model, 2.0, 0.0, 200.0, 0.01, "severe", 3)
    assert np.all(np.isfinite(clamped.velocity_m_s)) and np.all(np.isfinite(clamped.rates_rad_s))
    assert np.ptp(clamped.velocity_m_s[:, 0]) > 0.1


def test_discrete_dryden_guards_coarse_steps():
    """At 100 Hz the tvc_av wingspan gives T/tau_q = 1.5 (FIDELITY 2.5): Euler would be
    oscillatory and inflate sigma; the guard uses the exact coefficients and warns."""
    with pytest.warns(RuntimeWarning, match="discrete Dryden step"):
        r = generate_turbulence("dryden_discrete", H, V, 2000.0, 0.01, "moderate", 2)
    np.testing.assert_allclose(r.velocity_m_s.std(axis=0), SIG, rtol=0.06)  # 2000 s: SE 1.7 %
    assert np.all(np.isfinite(r.rates_rad_s))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        generate_turbulence("dryden_discrete", H, V, 10.0, 0.001, "moderate", 2, wingspan_m=B)
