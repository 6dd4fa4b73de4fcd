"""Turbulence models of a vehicle: MIL scales by altitude, continuous filters, discrete Dryden.

FIDELITY sections 2.1-2.6. The continuous models (Dryden, von Karman) run the normalized filters
of ``turbulence_filters`` (exact discretization) with the clock ``d tau = V dt / L`` and scale
their outputs by the altitude's sigmas; a change of airspeed or altitude only changes the clock
and sigma, so the filter state keeps its meaning and stationary distribution.

Rotational gusts (body axes, FRD, acting as ``omega_air = omega - omega_gust``):

- ``p_g``: first order, ``tau_p = 4b/(pi V)``, ``sigma_p^2 = sigma_w^2 0.8 pi^2
  (pi L_w/(4b))^(1/3) / (8 b L_w)`` (the integral of the MIL spectrum Phi_p);
- ``q_g = -(s/V) / (1 + (4b/(pi V)) s) w_g``, ``r_g = +(s/V) / (1 + (3b/(pi V)) s) v_g``: the
  frozen-field gradients ``q_g = -dw_g/dx``, ``r_g = +dv_g/dx`` (a vertical gust growing toward the
  nose acts like a nose-up body rate) low-passed over the span b; the MIL-F-8785C sign variation.
  Each is a first-order section on the w (v) filter output, ``x_s' = c (y - x_s)`` in tau with
  ``c = pi L_w / (4 b)`` (``pi L_v / (3 b)``), ``q_g = -(pi sigma_w / (4 b)) (y_w - x_s)``.

**Discrete Dryden** (``dryden_discrete``): Yeager's first-order recursions (NASA CR-1998-206937
eqs. 30-35, JSBSim ``ttMilspec``, FIDELITY 2.5 A), an Euler discretization valid for
``T << tau``; wherever a coefficient's ``T/tau`` exceeds ``YEAGER_GUARD_RATIO`` the exact
first-order coefficient ``e^(-T/tau)`` (and its matching noise gain) replaces it, and the step
is counted so the caller can warn.
"""

from __future__ import annotations

import math

import numpy as np

from tvc_gym.physics.jit import jit, jit_outlined
from tvc_gym.physics.rng import next_normal
from tvc_gym.physics.wind.filters import (
    CACHE_SIZE,
    SCRATCH,
    SECTION,
    SHAPE_DRYDEN_LATERAL,
    SHAPE_OU,
    SHAPE_VK_LATERAL,
    SHAPE_VK_LONGITUDINAL,
    channel_output,
    modal_channel,
)
from tvc_gym.physics.wind.mil import FT_M, turbulence_scales_ft

MODEL_NONE = 0
MODEL_DRYDEN = 1
MODEL_DRYDEN_DISCRETE = 2
MODEL_VON_KARMAN = 3
MODELS = {"none": 0, "dryden": 1, "dryden_discrete": 2, "von_karman": 3}

YEAGER_GUARD_RATIO = 0.1
"""``T/tau`` above which the discrete Dryden uses the exact first-order coefficient. Below it the
Euler recursion's variance is ``sigma^2 / (1 - T/(2 tau))``, at most 5 % high (2.6 % in sigma)."""

# Filter-state slots of one vehicle (one row of ``NS`` floats). Continuous models: stage modes of
# u (2), v (3) + r section, w (3) + q section, p. Discrete model: u, v, w, p, q, r in U, V, W, P,
# Q (= W + 3), R (= V + 3).
SLOT_U = 0
SLOT_V = 2
SLOT_W = 6
SLOT_P = 10
NS = 12

OUT = SCRATCH  # the six outputs, after modal_channel's scratch
CACHE0 = SCRATCH + 8  # first channel cache
NWORK = CACHE0 + 4 * CACHE_SIZE
"""Persistent per-vehicle scratch floats (modal_channel temporaries, outputs, channel caches)."""


@jit
def turbulence_scales(p, h_agl_m):
    """Intensities [m/s] and MIL-F-8785C-convention scale lengths [m] of a vehicle at ``h_agl_m``.

    Returns:
        (sigma_u, sigma_v, sigma_w, L_u, L_v, L_w): from the altitude rule (FIDELITY 2.3), with
        the configured explicit values in their place where given.
    """
    su, sv, sw, lu, lv, lw = turbulence_scales_ft(
        h_agl_m / FT_M, p["turb_w20_m_s"] / FT_M, p["turb_severity"]
    )
    su *= FT_M
    sv *= FT_M
    sw *= FT_M
    lu *= FT_M
    lv *= FT_M
    lw *= FT_M
    if p["turb_sigma_fixed"] != 0:
        sigma = p["turb_sigma_m_s"]
        su, sv, sw = sigma[0], sigma[1], sigma[2]
    if p["turb_length_fixed"] != 0:
        length = p["turb_length_m"]
        lu, lv, lw = length[0], length[1], length[2]
    return su, sv, sw, lu, lv, lw


@jit
def rotational_sigma_p(sigma_w, length_w, span):
    """Sigma of the continuous p gust [rad/s]: the integral of Phi_p (FIDELITY 2.1)."""
    ratio = math.pi * length_w / (4.0 * span)
    return sigma_w * math.sqrt(
        0.8 * math.pi * math.pi * ratio ** (1.0 / 3.0) / (8.0 * span * length_w)
    )


@jit
def _continuous_output(row, p, su, sv, sw, lw, out):
    vk = p["turb_model"] == MODEL_VON_KARMAN
    shape_u = SHAPE_VK_LONGITUDINAL if vk else SHAPE_OU
    shape_lat = SHAPE_VK_LATERAL if vk else SHAPE_DRYDEN_LATERAL
    y_v = channel_output(row, SLOT_V, shape_lat)
    y_w = channel_output(row, SLOT_W, shape_lat)
    out[0] = su * channel_output(row, SLOT_U, shape_u)
    out[1] = sv * y_v
    out[2] = sw * y_w
    out[3] = 0.0
    out[4] = 0.0
    out[5] = 0.0
    if p["turb_rates"] != 0:
        b = p["turb_wingspan_m"]
        out[3] = rotational_sigma_p(sw, lw, b) * channel_output(row, SLOT_P, SHAPE_OU)
        out[4] = -(math.pi * sw / (4.0 * b)) * (y_w - row[SLOT_W + SECTION])
        out[5] = (math.pi * sv / (3.0 * b)) * (y_v - row[SLOT_V + SECTION])


@jit
def _continuous_advance(row, p, lu, lv, lw, airspeed, dt, rng, i, w, init):
    vk = p["turb_model"] == MODEL_VON_KARMAN
    b = p["turb_wingspan_m"]
    rates = p["turb_rates"] != 0
    distance = airspeed * dt
    channels = 4 if rates else 3
    for ch in range(channels):  # one call site for the four channels
        if ch == 0:
            off, shape, length, section, c = SLOT_U, SHAPE_OU, lu, False, 0.0
            if vk:
                shape = SHAPE_VK_LONGITUDINAL
        elif ch == 1:
            off, shape, length, section, c = SLOT_V, SHAPE_DRYDEN_LATERAL, lv, rates, 0.0
            c = math.pi * lv / (3.0 * b)
        elif ch == 2:
            off, shape, length, section, c = SLOT_W, SHAPE_DRYDEN_LATERAL, lw, rates, 0.0
            c = math.pi * lw / (4.0 * b)
        else:
            off, shape, length, section, c = SLOT_P, SHAPE_OU, 4.0 * b / math.pi, False, 0.0
        if vk and (ch == 1 or ch == 2):
            shape = SHAPE_VK_LATERAL
        cache = CACHE0 + CACHE_SIZE * ch
        modal_channel(row, off, shape, distance / length, section, c, rng, i, w, init, cache)


YEAGER_SLOTS = np.array([SLOT_U, SLOT_V, SLOT_W, SLOT_P], dtype=np.int64)


@jit
def _yeager_step(row, p, su, sv, sw, lu, lv, lw, airspeed, dt, rng, i, init, w):
    """Output the discrete-Dryden state into ``w[OUT:OUT + 6]``, then advance it (FIDELITY 2.5 A).

    Scratch ``w[0:16]``: ratios T/tau, sigmas, coefficients a, noise gains g.
    """
    b = p["turb_wingspan_m"]
    rates = p["turb_rates"] != 0
    distance = airspeed * dt  # T V: the ratios T/tau = T V / L without dividing by V
    lp = math.sqrt(lw * b) / 2.6  # Yeager eq. 10
    w[0], w[1], w[2], w[3] = distance / lu, 2.0 * distance / lv, 2.0 * distance / lw, distance / lp
    w[4], w[5], w[6], w[7] = su, sv, sw, 1.9 * sw / math.sqrt(lw * b)  # sigma_p: eq. 8
    channels = 4 if rates else 3
    guarded = 0
    for k in range(channels):
        ratio, sigma = w[k], w[4 + k]
        if ratio > YEAGER_GUARD_RATIO:  # exact first-order coefficient and its noise gain
            a = math.exp(-ratio)
            gain = sigma * math.sqrt(1.0 - a * a)
            guarded += 1
        else:  # Yeager eqs. 30-33: 1 - T/tau, sigma sqrt(2 T/tau)
            a = 1.0 - ratio
            gain = sigma * math.sqrt(2.0 * ratio)
        w[8 + k] = a
        w[12 + k] = gain
        if init:  # stationary variance of the recursion, g^2 / (1 - a^2) (sigma^2 as a -> 1)
            var = gain * gain / (1.0 - a * a) if a < 1.0 else sigma * sigma
            row[YEAGER_SLOTS[k]] = math.sqrt(var) * next_normal(rng, i)
    if init:  # q, r start at rest: they settle within tau_q, tau_r (tens of ms)
        row[SLOT_W + SECTION] = 0.0
        row[SLOT_V + SECTION] = 0.0
    w[OUT] = row[SLOT_U]
    w[OUT + 1] = row[SLOT_V]
    w[OUT + 2] = row[SLOT_W]
    w[OUT + 3] = row[SLOT_P] if rates else 0.0
    w[OUT + 4] = row[SLOT_W + SECTION] if rates else 0.0
    w[OUT + 5] = row[SLOT_V + SECTION] if rates else 0.0
    v_old = row[SLOT_V]
    w_old = row[SLOT_W]
    for k in range(channels):
        slot = YEAGER_SLOTS[k]
        row[slot] = w[8 + k] * row[slot] + w[12 + k] * next_normal(rng, i)
    if rates:  # eqs. 34-35, sign as the continuous forms (q_g = -dw_g/dx; JSBSim adds w to q)
        for k in range(2):
            ratio = distance * math.pi / ((4.0 if k == 0 else 3.0) * b)
            a = math.exp(-ratio) if ratio > YEAGER_GUARD_RATIO else 1.0 - ratio
            guarded += ratio > YEAGER_GUARD_RATIO
            if k == 0:
                drive = -math.pi / (4.0 * b) * (row[SLOT_W] - w_old)
                row[SLOT_W + SECTION] = a * row[SLOT_W + SECTION] + drive
            else:
                drive = math.pi / (3.0 * b) * (row[SLOT_V] - v_old)
                row[SLOT_V + SECTION] = a * row[SLOT_V + SECTION] + drive
    return guarded


@jit_outlined
def turbulence_step(p, row, w, rng, i, h_agl_m, airspeed, dt, init, diag):
    """Write the turbulence at the current state into ``w[OUT:OUT + 6]``, then advance it.

    Args:
        p: wind parameter record (``wind_params.WIND_DTYPE``).
        row: (NS,) filter state of the vehicle.
        w: (NWORK,) scratch; ``w[OUT:OUT + 3]`` = (u, v, w) [m/s] in the turbulence frame,
            ``w[OUT + 3:OUT + 6]`` = (p, q, r) [rad/s] body axes.
        rng: (N,) uint64 stream states.
        i: the vehicle's index in ``rng``.
        h_agl_m: height above ground [m].
        airspeed: airspeed of the frozen-field clock [m/s] (already clamped, >= 0).
        dt: step [s].
        init: draw the state from its stationary distribution first (after a reset).
        diag: (>= 6,) receives sigma_u, sigma_v, sigma_w [m/s], L_u, L_v, L_w [m] (8785C).

    Returns:
        Number of discrete-Dryden coefficients that needed the coarse-step guard (0 otherwise).
    """
    model = p["turb_model"]
    for k in range(6):
        w[OUT + k] = 0.0
    if model == MODEL_NONE:
        return 0
    su, sv, sw, lu, lv, lw = turbulence_scales(p, h_agl_m)
    diag[0] = su
    diag[1] = sv
    diag[2] = sw
    diag[3] = lu
    diag[4] = lv
    diag[5] = lw
    if model == MODEL_DRYDEN_DISCRETE:
        return _yeager_step(row, p, su, sv, sw, lu, lv, lw, airspeed, dt, rng, i, init, w)
    # Phase 0 (after a reset only) draws the stationary state; phase 1 outputs, then steps. One
    # call site keeps the inlined filter code compiled once.
    for phase in range(0 if init else 1, 2):
        if phase == 1:
            _continuous_output(row, p, su, sv, sw, lw, w[OUT : OUT + 6])
        _continuous_advance(row, p, lu, lv, lw, airspeed, dt, rng, i, w, phase == 0)
    return 0
