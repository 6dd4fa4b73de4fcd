"""Normalized turbulence forming filters and their exact discretization, one channel per call.

FIDELITY 2.2 and 2.6. Each filter ``H0(S)``, ``S = s L / V``, is driven by unit-intensity white
noise (two-sided PSD 1) in the dimensionless time ``tau = t V / L`` and has unit output variance
(the published von Karman approximation: 0.969 for u, 0.962 for v, w)::

    OU (Dryden u, p):   H0 = sqrt(2) / (1 + S)
    Dryden lateral:     H0 = (1 + sqrt(3) S) / (1 + S)^2
    von Karman u:       H0 = sqrt(2) (1 + 0.25 S) / (1 + 1.357 S + 0.1987 S^2)
    von Karman lateral: H0 = (1 + 2.7478 S + 0.3398 S^2)
                             / (1 + 2.9958 S + 1.9754 S^2 + 0.1539 S^3)

The MIL gains ``sigma sqrt(L / (pi V))`` with noise of PSD pi are the same (FIDELITY finding 2).

**Exact discretization** (``modal_channel``). A channel's stage is in modal (Jordan) form, modes
``z_k' = lambda_k z_k + [z_(k+1)] + beta_k n`` (a chain only for Dryden's double pole; the von
Karman poles are real and distinct), optionally followed by a first-order section ``x_s' = c (y -
x_s)`` in physical form (the rate gusts). ``Phi`` is closed form (``exp(J d tau)`` for the stage,
phi-function integrals for the section row), so is the stationary covariance ``P`` (stage:
``integral_0^inf f_i f_j`` of the impulse responses; section: the Lyapunov blocks), and ``Q_d =
P - Phi P Phi^T`` is the exact noise covariance of the step (the Van Loan integral, by the
Lyapunov identity). The samples therefore have exactly the continuous statistics at any step,
with no matrix exponential at run time; ``tests/physics/wind/test_turbulence.py`` checks ``Phi``
and ``Q_d`` against ``scipy.linalg.expm`` of the Van Loan matrix.
"""

from __future__ import annotations

import math

import numpy as np

from tvc_gym.physics.jit import jit, jit_outlined
from tvc_gym.physics.rng import next_normal

SHAPE_OU = 0  # Dryden u, rotational p
SHAPE_DRYDEN_LATERAL = 1  # Dryden v, w
SHAPE_VK_LONGITUDINAL = 2  # von Karman u
SHAPE_VK_LATERAL = 3  # von Karman v, w

SECTION = 3  # offset of the rate section's state after a channel's first slot
SCRATCH = 92  # scratch floats modal_channel uses at the start of its work row
CACHE_SIZE = 34  # per channel: (dtau, c), Phi (4x4), Cholesky factor (4x4)

# Modal data of the normalized filters (FIDELITY 2.2, 2.6): poles, chain flags, noise inputs,
# output weights; computed once below from the transfer functions in the module docstring.
SHAPE_MODES = np.array([1, 2, 2, 3], dtype=np.int64)
SHAPE_POLE = np.zeros((4, 3))
SHAPE_CHAIN = np.zeros((4, 3))
SHAPE_BETA = np.zeros((4, 3))
SHAPE_GAMMA = np.zeros((4, 3))
SHAPE_COVARIANCE = np.zeros((4, 3, 3))  # stationary covariance of the stage modes

SHAPE_NUMERATOR = (
    np.array([math.sqrt(2.0)]),
    np.array([math.sqrt(3.0), 1.0]),
    math.sqrt(2.0) * np.array([0.25, 1.0]),
    np.array([0.3398, 2.7478, 1.0]),
)
"""Numerators of H0(S), highest power first (``numpy.polyval`` order)."""
SHAPE_DENOMINATOR = (
    np.array([1.0, 1.0]),
    np.array([1.0, 2.0, 1.0]),
    np.array([0.1987, 1.357, 1.0]),
    np.array([0.1539, 1.9754, 2.9958, 1.0]),
)


def _fill_modal_shapes() -> None:
    """Partial fractions of the normalized filters (import time only)."""
    SHAPE_POLE[SHAPE_OU, 0] = -1.0
    SHAPE_BETA[SHAPE_OU, 0] = 1.0
    SHAPE_GAMMA[SHAPE_OU, 0] = math.sqrt(2.0)
    # (1 + sqrt3 S)/(1 + S)^2 = sqrt3/(1 + S) + (1 - sqrt3)/(1 + S)^2: z1 = n/(1+S), z0 = z1/(1+S).
    SHAPE_POLE[SHAPE_DRYDEN_LATERAL, :2] = -1.0
    SHAPE_CHAIN[SHAPE_DRYDEN_LATERAL, 0] = 1.0
    SHAPE_BETA[SHAPE_DRYDEN_LATERAL, 1] = 1.0
    SHAPE_GAMMA[SHAPE_DRYDEN_LATERAL, :2] = (1.0 - math.sqrt(3.0), math.sqrt(3.0))
    for shape in (SHAPE_VK_LONGITUDINAL, SHAPE_VK_LATERAL):
        num, den = SHAPE_NUMERATOR[shape], SHAPE_DENOMINATOR[shape]
        poles = np.sort(np.roots(den).real)  # real and distinct (checked below)
        if np.any(np.abs(np.roots(den).imag) > 0.0) or np.min(np.diff(poles)) < 0.1:
            raise RuntimeError("von Karman filter poles must be real and distinct")
        residues = np.polyval(num, poles) / np.polyval(np.polyder(den), poles)
        m = poles.size
        SHAPE_POLE[shape, :m] = poles
        SHAPE_BETA[shape, :m] = 1.0
        SHAPE_GAMMA[shape, :m] = residues
    # P_ij = integral_0^inf f_i f_j with f_k(s) = (a_k + b_k s) e^(lam_k s), a = beta, b = the
    # chained mode's beta: int e^(mu s) = 1/(-mu), int s e^(mu s) = 1/mu^2, int s^2 = 2/(-mu)^3.
    for shape in range(4):
        m = SHAPE_MODES[shape]
        lam, a = SHAPE_POLE[shape, :m], SHAPE_BETA[shape, :m]
        b = np.append(SHAPE_CHAIN[shape, : m - 1] * a[1:], 0.0)
        mu = -(lam[:, None] + lam[None, :])
        SHAPE_COVARIANCE[shape, :m, :m] = (
            np.outer(a, a) / mu
            + (np.outer(a, b) + np.outer(b, a)) / mu**2
            + 2 * np.outer(b, b) / mu**3
        )


_fill_modal_shapes()


@jit
def _section_integrals(x, dt, grow, decay):
    """E0 = int_0^dt e^(-c(dt-r)) e^(lam r) dr and E1 = the same with a factor r.

    ``x = (lam + c) dt``, ``grow = e^(lam dt)``, ``decay = e^(-c dt)``. Near ``x = 0`` (a section
    pole meeting a stage pole) the closed forms cancel; the phi-function series is used instead.
    """
    if abs(x) < 0.1:
        term = 1.0
        h0 = 1.0
        h1 = 0.5
        for k in range(1, 16):  # h0 = sum x^k/(k+1)!, h1 = sum x^k/(k! (k+2))
            term *= x / k
            h0 += term / (k + 1)
            h1 += term / (k + 2)
            if abs(term) < 1e-17:
                break
        return dt * decay * h0, dt * dt * decay * h1
    return dt * (grow - decay) / x, dt * dt * (grow * (x - 1.0) + decay) / (x * x)


@jit_outlined
def modal_channel(row, off, shape, dtau, section, c, rng, i, w, init, cache):
    """Advance one filter channel by ``dtau`` (dimensionless time) exactly, in place.

    The stage modes ``z`` (modal form, fixed) and the optional rate section ``x_s`` (physical:
    ``x_s' = c (gamma.z - x_s)``) form ``X``. Its stationary covariance ``P`` is closed form
    (stage: ``P_ij = integral f_i f_j``; section: the Lyapunov blocks ``P_sz = -c gamma^T P_zz
    (J^T - c I)^-1``, ``P_ss = gamma . P_zs``, never singular), its transition ``Phi`` too, and the
    step's noise covariance is ``Q = P - Phi P Phi^T``, drawn by a pivoted Cholesky factor.

    Args:
        row: the vehicle's filter state; stage modes at ``row[off:off + modes]``, the section at
            ``row[off + SECTION]``.
        off: first slot of the channel.
        shape: ``SHAPE_*``.
        dtau: step in units of L/V (>= 0).
        section: include the rate section (pole ``-c``) driven by the output.
        c: section pole (> 0) in units of V/L.
        rng: (N,) uint64 stream states.
        i: this vehicle's index in ``rng``.
        w: (NWORK,) scratch row.
        init: draw the state from its stationary distribution instead of stepping.
        cache: offset in ``w`` of this channel's ``CACHE_SIZE`` floats: the (dtau, c) of the last
            step and its Phi and Cholesky factor, reused while both are unchanged.
    """
    m = SHAPE_MODES[shape]
    n = m + 1 if section else m
    # Scratch: lam 0, gamma 12, X 16, eta 20, done 24, P 28, T 60, S 76; Phi at ph, L at lb.
    ph = cache + 2
    lb = cache + 18
    for k in range(m):
        w[16 + k] = row[off + k]
    if section:
        w[16 + m] = row[off + SECTION]
    if init or w[cache] != dtau or w[cache + 1] != c:
        w[cache] = np.nan if init else dtau  # an init factor (Phi = 0) is never reused
        w[cache + 1] = c
        for a in range(m):
            w[a] = SHAPE_POLE[shape, a]
            w[12 + a] = SHAPE_GAMMA[shape, a]
            for b in range(m):
                w[28 + 4 * a + b] = SHAPE_COVARIANCE[shape, a, b]
        if section:
            # Row vector r with r (J^T - cI) = -c gamma^T P_zz; J^T - cI is lower bidiagonal.
            for k in range(m - 1, -1, -1):
                v = 0.0
                for j in range(m):
                    v -= c * w[12 + j] * w[28 + 4 * j + k]
                if k + 1 < m:
                    v -= w[28 + 4 * m + k + 1] * SHAPE_CHAIN[shape, k]
                w[28 + 4 * m + k] = v / (w[k] - c)
            pss = 0.0
            for k in range(m):
                w[28 + 4 * k + m] = w[28 + 4 * m + k]
                pss += w[12 + k] * w[28 + 4 * m + k]
            w[28 + 5 * m] = pss
        for a in range(n):
            for b in range(n):
                w[ph + 4 * a + b] = 0.0
        if init:
            for a in range(n):
                for b in range(n):
                    w[76 + 4 * a + b] = w[28 + 4 * a + b]
        else:
            for k in range(m):
                e = math.exp(w[k] * dtau)
                w[ph + 5 * k] = e
                if k + 1 < m:
                    w[ph + 5 * k + 1] = SHAPE_CHAIN[shape, k] * dtau * e
            if section:
                decay = math.exp(-c * dtau)
                w[ph + 5 * m] = decay
                for j in range(m):
                    e0, e1 = _section_integrals((w[j] + c) * dtau, dtau, w[ph + 5 * j], decay)
                    value = w[12 + j] * e0
                    if j > 0:
                        value += SHAPE_CHAIN[shape, j - 1] * w[12 + j - 1] * e1
                    w[ph + 4 * m + j] = c * value
            # S = P - Phi P Phi^T (T = P Phi^T first).
            for a in range(n):
                for b in range(n):
                    t = 0.0
                    for d in range(n):
                        t += w[28 + 4 * a + d] * w[ph + 4 * b + d]
                    w[60 + 4 * a + b] = t
            for a in range(n):
                for b in range(n):
                    t = 0.0
                    for d in range(n):
                        t += w[ph + 4 * a + d] * w[60 + 4 * d + b]
                    w[76 + 4 * a + b] = w[28 + 4 * a + b] - t
        # Pivoted outer-product Cholesky S = sum_k l_k l_k^T (largest remaining pivot first), so
        # that pivots lost to rounding at tiny steps (below 1e-15 of the stationary variance) are
        # the ones dropped; their neglect changes the stationary covariance by ~1e-15 / dtau.
        for k in range(n):
            w[24 + k] = 0.0
            for r in range(n):
                w[lb + 4 * r + k] = 0.0
        for k in range(n):
            best = -1
            top = 0.0
            for j in range(n):
                d = w[76 + 5 * j]
                if w[24 + j] == 0.0 and d > 1e-15 * w[28 + 5 * j] and d > top:
                    best = j
                    top = d
            if best < 0:
                break
            w[24 + best] = 1.0
            root = math.sqrt(top)
            for r in range(n):
                w[lb + 4 * r + k] = (
                    w[76 + 4 * r + best] / root if w[24 + r] == 0.0 or r == best else 0.0
                )
            for r in range(n):
                for q in range(n):
                    w[76 + 4 * r + q] -= w[lb + 4 * r + k] * w[lb + 4 * q + k]
    for k in range(n):
        w[20 + k] = next_normal(rng, i)
    for a in range(n):
        value = 0.0
        for b in range(n):
            value += w[ph + 4 * a + b] * w[16 + b] + w[lb + 4 * a + b] * w[20 + b]
        row[off + (a if a < m else SECTION)] = value


@jit
def channel_output(row, off, shape):
    """Unit-sigma output of a channel's stage modes: ``y = gamma . z``."""
    y = 0.0
    for k in range(SHAPE_MODES[shape]):
        y += SHAPE_GAMMA[shape, k] * row[off + k]
    return y
