"""First-principles aerodynamic estimates for a slender body with a cruciform canard set.

Pure functions with explicit geometry arguments (SI units, radians, numpy-broadcasting), used by
``tvc_gym.data.aero_build`` to write the coefficient tables. Conventions are those of
``tvc_gym.physics.aero``: incidence-plane coefficients on ``S_ref = pi d^2 / 4`` and ``l_ref = d``;
stations ``x`` from the nose tip, aft positive; pitching moments positive nose-up, so a normal
force acting at station ``x_cp`` gives ``Cm = CN (x_ref - x_cp) / d`` about ``x_ref``; rates
non-dimensionalized as ``q d / (2 V)``.

Sources:

- Body: L. H. Jorgensen, NASA TR R-474 (1977), eq. (2.12) and its ``eta(L/d)`` curve
  (closed-form fit of the digitized curve as published in AeroSandbox's ``jorgensen_eta``).
- Fins: J. S. Barrowman, "The practical calculation of the aerodynamic characteristics of slender
  finned vehicles" (1967), with the Diederich planform correlation as written in RocketPy
  ``Fins.evaluate_single_fin_lift_coefficient``; roll forcing/damping and the interference factors
  K_f, K_d as in RocketPy ``TrapezoidalFins.evaluate_geometrical_parameters`` / ``roll_parameters``.
- Drag: turbulent flat plate ``Cf = (1.50 ln Re - 5.6)^-2`` (S. Niskanen, OpenRocket technical
  documentation, 2013, eq. 3.81), Hoerner's form factors (Fluid-Dynamic Drag, 1965, ch. 6), base
  drag 0.159 (MIL-HDBK-762 Fig. 5-140, subsonic plateau, as fitted in AeroSandbox).
"""

from __future__ import annotations

import math

import numpy as np

from tvc_gym.physics.atmosphere import MU0, RHO0

NU0_M2_S = MU0 / RHO0
"""ISA sea-level kinematic viscosity [m^2/s] (1.4607e-5)."""

CROSSFLOW_DRAG_SUBCRITICAL = 1.2
"""Jorgensen's subcritical crossflow drag coefficient of a circular cylinder (TR R-474, Table I)."""

FLAT_PLATE_DRAG_90 = 1.17
"""Normal-force coefficient of a low-aspect-ratio flat plate broadside (Hoerner 1965, ch. 3)."""

BASE_DRAG_SUBSONIC = 0.159
"""Base drag of a cylindrical base, plume off, M < 0.6 (MIL-HDBK-762 Fig. 5-140; AeroSandbox)."""

SATURATION_POWER = 6.0
"""Exponent of the smooth canard saturation ``x / (1 + x^p)^(1/p)`` (sharp knee, C-infinity)."""

MAX_POWER = 12.0
"""Exponent of the p-norm smooth maximum of attached and flat-plate panel forces (<= 6 % above
the larger of two equal terms)."""

DIFFERENCE_STEP_RAD = 1e-6
"""Step of the central difference ``c_n'(a)`` in ``canard_effectiveness``; it divides the last-bit
differences of ``c_n`` between machines by 1e-6 (``aero_build.REBUILD_RTOL``)."""


def prandtl_glauert_beta(mach):
    """Compressibility factor ``beta = sqrt(1 - M^2)`` (subsonic only).

    Raises:
        ValueError: If any Mach number is outside [0, 0.8] (the methods here are subsonic).
    """
    mach = np.asarray(mach, dtype=float)
    if np.any(mach < 0.0) or np.any(mach > 0.8):
        raise ValueError(f"Mach number must be in [0, 0.8] for these estimates, got {mach}")
    return np.sqrt(1.0 - mach * mach)


def jorgensen_eta(fineness_ratio):
    """Crossflow drag proportionality factor ``eta(L/d)`` of a finite body (Jorgensen 1977).

    Fit of TR R-474's curve: ``1 - 23.009/(x + 122.769) - (13.006/(x + 24.368))^2``
    (AeroSandbox ``fuselage_aerodynamics_utilities.jorgensen_eta``); 0.7014 at ``L/d = 12``.
    """
    x = np.asarray(fineness_ratio, dtype=float)
    return (
        1.0
        - 23.009059965179222 / (x + 122.76900250914575)
        - (13.006453125841258 / (x + 24.367562906887436)) ** 2
    )


def crossflow_drag_coefficient(crossflow_mach):
    """Crossflow drag coefficient ``C_dc`` of the body, subcritical crossflow Reynolds number.

    Jorgensen (TR R-474, Fig. 1 and Table I) gives 1.2 up to a crossflow Mach number of about 0.4.
    The drag crisis (crossflow ``Re_d > 2e5``, i.e. ``V sin(alpha) > 30 m/s`` for d = 0.1 m) is not
    modelled: above it the real value drops towards 0.3-0.5, so this errs on the high side.

    Raises:
        ValueError: If the crossflow Mach number exceeds 0.4 (outside the plateau).
    """
    mc = np.asarray(crossflow_mach, dtype=float)
    if np.any(mc > 0.4):
        raise ValueError(f"crossflow Mach must be <= 0.4 (subcritical plateau), got {mc.max()}")
    return np.full(mc.shape, CROSSFLOW_DRAG_SUBCRITICAL)


def body_normal_force(alpha, base_area, planform_area, reference_area, eta, cdc):
    """Jorgensen body normal force ``C_N = (S_b/S) sin 2a cos(a/2) + eta C_dc (S_p/S) sin^2 a``.

    Args:
        alpha: Total angle of attack [rad], 0..pi/2.
        base_area: Base area ``S_b`` [m^2].
        planform_area: Planform (side-view) area ``S_p`` [m^2].
        reference_area: ``S`` [m^2].
        eta: Crossflow factor (``jorgensen_eta``).
        cdc: Crossflow drag coefficient (``crossflow_drag_coefficient``).

    Returns:
        (CN_potential, CN_crossflow): the two terms (their sum is ``C_N``).
    """
    alpha = np.asarray(alpha, dtype=float)
    potential = base_area / reference_area * np.sin(2.0 * alpha) * np.cos(0.5 * alpha)
    crossflow = eta * cdc * planform_area / reference_area * np.sin(alpha) ** 2
    return potential, crossflow


def potential_center_station(body_length, body_volume, base_area):
    """Station of the potential (slender-body) normal force, ``l - V / S_b`` (TR R-474 eq. 2.13).

    For a nose + cylinder this is the slender-body nose centre of pressure (``L_n - V_nose/S``):
    2/3 L_n for a cone, 0.466 L_n for a 3-calibre tangent ogive (Barrowman), L_n/3 for an ellipsoid.
    """
    return body_length - body_volume / base_area


def fin_planform(root_chord, tip_chord, semi_span, le_sweep):
    """Geometry of one trapezoidal panel.

    Args:
        root_chord: Chord at the body surface [m].
        tip_chord: Chord at the tip [m].
        semi_span: Exposed span, body surface to tip [m].
        le_sweep: Leading-edge sweep [rad], aft positive.

    Returns:
        dict with ``area`` [m^2], ``aspect_ratio`` ``2 s^2 / A``, ``tip_le_offset`` (root LE to
        tip LE, axial) [m], ``midchord_sweep`` [rad], ``y_mac`` (spanwise station of the mean
        aerodynamic chord = area centroid, from the root) [m], ``taper`` ``Ct/Cr``.
    """
    area = 0.5 * (root_chord + tip_chord) * semi_span
    tip_le = semi_span * math.tan(le_sweep)
    midchord = math.atan((tip_le + 0.5 * tip_chord - 0.5 * root_chord) / semi_span)
    y_mac = semi_span / 3.0 * (root_chord + 2.0 * tip_chord) / (root_chord + tip_chord)
    return {
        "area": area,
        "aspect_ratio": 2.0 * semi_span**2 / area,
        "tip_le_offset": tip_le,
        "midchord_sweep": midchord,
        "y_mac": y_mac,
        "taper": tip_chord / root_chord,
    }


def fin_normal_force_slope(root_chord, tip_chord, semi_span, le_sweep, reference_area, mach):
    """Normal-force slope of ONE panel on ``reference_area``, Barrowman with Diederich [1/rad].

    ``CNa1 = 2 pi AR (A_f/S) / (2 + sqrt(4 + (beta AR / cos(Gamma_c))^2))``, ``Gamma_c`` the
    mid-chord sweep; the 2-D slope ``2 pi / beta`` carries the Prandtl-Glauert factor. A set of
    four in a "+" has ``(n/2) K_fb CNa1`` in any plane (two effective panels).
    """
    geo = fin_planform(root_chord, tip_chord, semi_span, le_sweep)
    beta = prandtl_glauert_beta(mach)
    ar = geo["aspect_ratio"]
    return (
        2.0
        * math.pi
        * ar
        * geo["area"]
        / reference_area
        / (2.0 + np.sqrt(4.0 + (beta * ar / math.cos(geo["midchord_sweep"])) ** 2))
    )


def fin_body_interference(body_radius, semi_span):
    """Barrowman's fin-body interference factor ``K_fb = 1 + r / (s + r)``."""
    return 1.0 + body_radius / (semi_span + body_radius)


def fin_center_of_pressure(root_chord, tip_chord, tip_le_offset):
    """Barrowman fin centre of pressure, aft of the root leading edge [m].

    ``x = (x_t/3) (Cr + 2Ct)/(Cr + Ct) + (1/6) (Cr + Ct - Cr Ct/(Cr + Ct))``.
    """
    cr, ct, xt = root_chord, tip_chord, tip_le_offset
    return xt / 3.0 * (cr + 2.0 * ct) / (cr + ct) + (cr + ct - cr * ct / (cr + ct)) / 6.0


def fin_area_centroid(root_chord, tip_chord, tip_le_offset):
    """Chordwise area centroid of a trapezoidal panel, aft of the root leading edge [m]."""
    cr, ct, xt = root_chord, tip_chord, tip_le_offset
    return (cr * cr + cr * ct + ct * ct + xt * (cr + 2.0 * ct)) / (3.0 * (cr + ct))


def roll_forcing_interference(tau):
    """Roll-forcing interference factor K_f(tau), ``tau = (s + r) / r`` (Barrowman; RocketPy)."""
    t = tau
    asn = math.asin((t * t - 1.0) / (t * t + 1.0))
    q = (t * t + 1.0) ** 2 / (t * t * (t - 1.0) ** 2)
    return (
        math.pi**2 / 4.0 * (t + 1.0) ** 2 / t**2
        + math.pi * q * asn
        - 2.0 * math.pi * (t + 1.0) / (t * (t - 1.0))
        + q * asn**2
        - 4.0 * (t + 1.0) / (t * (t - 1.0)) * asn
        + 8.0 / (t - 1.0) ** 2 * math.log((t * t + 1.0) / (2.0 * t))
    ) / math.pi**2


def roll_damping_interference(tau, taper):
    """Roll-damping interference factor K_d(tau, lambda) (Barrowman; RocketPy)."""
    t, lam = tau, taper
    num = (t - lam) / t - (1.0 - lam) / (t - 1.0) * math.log(t)
    den = (t + 1.0) * (t - lam) / 2.0 - (1.0 - lam) * (t**3 - 1.0) / (3.0 * (t - 1.0))
    return 1.0 + num / den


def roll_geometry_integral(root_chord, tip_chord, semi_span, body_radius):
    """``Lambda = int_r^(r+s) c(y) y^2 dy`` of one trapezoidal panel [m^4]."""
    cr, ct, s, r = root_chord, tip_chord, semi_span, body_radius
    return (
        (cr + 3.0 * ct) * s**3 + 4.0 * (cr + 2.0 * ct) * r * s**2 + 6.0 * (cr + ct) * s * r**2
    ) / 12.0


def roll_forcing_coefficient(cna1, count, y_mac, body_radius, reference_length, k_f):
    """Rolling moment per radian of (all-panel) roll deflection, ``K_f n (y_mac + r) CNa1 / d``."""
    return k_f * count * (y_mac + body_radius) * cna1 / reference_length


def roll_damping_coefficient(
    cna1,
    count,
    fin_area,
    geometry_integral,
    reference_area,
    reference_length,
    k_d,
    rocketpy_form=False,
):
    """Roll damping ``C_lp`` per ``p d / (2V)`` (negative): strip theory over the panels.

    Each strip at radius y sees ``p y / V`` of incidence, so ``C_lp = -2 K_d n a Lambda / (S d^2)``
    with ``a = CNa1 S / A_f`` the panel's slope on its own area. RocketPy (``roll_parameters``)
    puts ``CNa1`` itself (referred to ``S``) in place of ``a``: that is the form for
    ``rocketpy_form=True``, smaller than the consistent one by ``A_f / S`` (0.229 for FIDELITY's
    small canards, 1.375 for the paper's).
    """
    slope = cna1 if rocketpy_form else cna1 * reference_area / fin_area
    return -2.0 * k_d * count * slope * geometry_integral / (reference_area * reference_length**2)


def smooth_saturation(x, power=SATURATION_POWER):
    """``x / (1 + x^p)^(1/p)``: identity for small x, 1 for large x, monotone (x >= 0)."""
    x = np.asarray(x, dtype=float)
    return x / (1.0 + x**power) ** (1.0 / power)


def canard_panel_normal_force(alpha_local, slope, alpha_saturation, cd90=FLAT_PLATE_DRAG_90):
    """Normal force of a canard panel on its own area, attached -> saturated -> flat plate.

    ``c_att = c_max sat(slope sin a cos a / c_max)``, ``c_max = slope sin(a_sat)``: linear at
    small incidence, saturating smoothly at the stall value (no post-stall drop, whose size and
    hysteresis are not known for these panels), and fading at high incidence, where the flat-plate
    normal force ``cd90 sin a`` takes over (p-norm smooth maximum, ``MAX_POWER``). The result
    rises linearly to about 17 deg and stays within a few per cent of ``max(c_max, cd90)`` above
    (low-aspect-ratio plates: CN ~ 1.1-1.2 from 30 to 90 deg, Hoerner).

    Args:
        alpha_local: Panel incidence [rad], 0..pi/2.
        slope: Attached normal-force slope on the panel area, interference included [1/rad].
        alpha_saturation: Incidence at which the linear force reaches its cap [rad].
        cd90: Flat-plate normal-force coefficient at 90 deg.

    Returns:
        (c_n, flat_plate_weight): the coefficient and the share of the flat-plate term (0..1),
        used to move the centre of pressure to the panel centroid.
    """
    alpha_local = np.asarray(alpha_local, dtype=float)
    sin_a = np.sin(alpha_local)
    c_max = slope * math.sin(alpha_saturation)
    attached = c_max * smooth_saturation(slope * sin_a * np.cos(alpha_local) / c_max)
    plate = cd90 * sin_a
    total = (attached**MAX_POWER + plate**MAX_POWER) ** (1.0 / MAX_POWER)
    safe = np.where(total > 0.0, total, 1.0)
    return total, np.where(total > 0.0, (plate / safe) ** MAX_POWER, 0.0)


def canard_effectiveness(alpha, slope, alpha_saturation, step=DIFFERENCE_STEP_RAD):
    """Incidence-plane-averaged effectiveness of the canard derivatives at total incidence ``a``.

    With a "+" set and the incidence plane through one pair, that pair works at local incidence
    ``a``; the other pair is edge-on, the crossflow along its span, and sees only the chordwise
    speed ``V cos a``. A deflection turns a panel in a fixed flow: ``c_n'(a)`` for the first pair,
    ``cos^2 a`` for the second. A rate adds a normal velocity ``v_n`` at fixed chordwise speed:
    ``d(V^2 c_n)/d v_n`` gives ``2 sin(a) c_n(a) + cos(a) c_n'(a)`` (flat-plate drag damping at
    90 deg) and ``cos a``. The tables hold one value per ``alpha_t`` for both axes: the means.

    Returns:
        (deflection, rate): effectiveness relative to ``a = 0`` (1 there); deflection 0 at 90 deg.
    """
    alpha = np.asarray(alpha, dtype=float)
    lo_alpha = np.maximum(alpha - step, 0.0)
    c_n, _ = canard_panel_normal_force(alpha, slope, alpha_saturation)
    hi, _ = canard_panel_normal_force(alpha + step, slope, alpha_saturation)
    lo, _ = canard_panel_normal_force(lo_alpha, slope, alpha_saturation)
    derivative = (hi - lo) / (alpha + step - lo_alpha) / slope  # c_n'(0) = slope
    cos_a, sin_a = np.cos(alpha), np.sin(alpha)
    # The few-per-cent dip where the attached term hands over to the flat plate (60-80 deg) is an
    # artefact of the blend, not a control reversal: no negative increments are credited.
    deflection = 0.5 * (np.maximum(derivative, 0.0) + cos_a**2)
    rate = 0.5 * (2.0 * sin_a * c_n / slope + cos_a * derivative + cos_a)
    return deflection, rate


def turbulent_skin_friction(reynolds):
    """Turbulent flat-plate skin friction ``Cf = (1.50 ln Re - 5.6)^-2`` (Niskanen eq. 3.81)."""
    re = np.asarray(reynolds, dtype=float)
    return 1.0 / (1.50 * np.log(re) - 5.6) ** 2


def body_form_factor(fineness_ratio):
    """Hoerner's body form factor ``1 + 1.5 (d/l)^1.5 + 7 (d/l)^3``."""
    r = 1.0 / fineness_ratio
    return 1.0 + 1.5 * r**1.5 + 7.0 * r**3


def fin_form_factor(thickness_ratio):
    """Hoerner's section form factor ``1 + 2 (t/c) + 60 (t/c)^4``."""
    t = thickness_ratio
    return 1.0 + 2.0 * t + 60.0 * t**4


def point_force_pitch_damping(cn_alpha, station, reference_station, reference_length):
    """Point-force pitch damping ``C_mq = -2 CN_alpha ((x_ref - x) / d)^2`` (FIDELITY 5.2).

    A rate ``q`` changes the incidence at station x by ``-q (x_ref - x) / V``; the force it adds,
    times its arm, per ``q d / (2V)``.
    """
    return -2.0 * cn_alpha * ((reference_station - station) / reference_length) ** 2


def crossflow_pitch_damping(
    alpha, eta, cdc, radius_arm2_integral, reference_area, reference_length
):
    """Pitch damping of the body's viscous crossflow, ``-8 eta C_dc sin(a) I / (S d^2)``.

    The crossflow force per length ``eta C_dc rho w_c |w_c| r`` with ``w_c = V sin a - q l``,
    differentiated at ``q = 0`` and integrated with arm ``l = x_ref - x``;
    ``I = int r(x) l^2 dx`` [m^4]. Zero at ``a = 0`` (the crossflow drag is quadratic).
    """
    alpha = np.asarray(alpha, dtype=float)
    return (
        -8.0
        * eta
        * cdc
        * np.sin(alpha)
        * radius_arm2_integral
        / (reference_area * reference_length**2)
    )


def nose_radius(x, nose_length, radius, shape):
    """Nose radius [m] at ``x`` in [0, L_n] from the tip, and ``r dr/dx``, for a nose shape.

    Shapes: ``cone``; ``ogive`` (tangent ogive, ``rho = (R^2 + L^2) / (2R)``); ``ellipsoid``
    (half prolate spheroid). ``r dr/dx`` stays finite at the tip, so the wetted area integrand
    ``sqrt(r^2 + (r r')^2)`` is regular for all three.
    """
    x = np.asarray(x, dtype=float)
    ln, big_r = nose_length, radius
    if shape == "cone":
        r = big_r * x / ln
        return r, r * big_r / ln
    if shape == "ogive":
        rho = (big_r**2 + ln**2) / (2.0 * big_r)
        root = np.sqrt(rho**2 - (ln - x) ** 2)
        r = root + big_r - rho
        return r, r * (ln - x) / root
    if shape == "ellipsoid":
        u = 1.0 - x / ln
        r = big_r * np.sqrt(np.clip(1.0 - u * u, 0.0, None))
        return r, big_r**2 * u / ln
    raise ValueError(f"nose_shape must be 'ogive', 'cone' or 'ellipsoid', got {shape!r}")


def body_integrals(length, diameter, nose_length, nose_shape, reference_station, nodes=256):
    """Integral properties of a nose + cylinder body of revolution (open, full-section base).

    Gauss-Legendre quadrature on the nose (``nodes`` points), closed form on the cylinder.

    Returns:
        dict of ``volume`` [m^3], ``planform_area`` ``int 2r dx`` [m^2], ``planform_centroid``
        station [m], ``wetted_area`` (lateral, base excluded) [m^2], ``base_area`` [m^2] and
        ``radius_arm2`` ``int r (x_ref - x)^2 dx`` [m^4].
    """
    big_r = 0.5 * diameter
    t, w = np.polynomial.legendre.leggauss(nodes)
    x = 0.5 * nose_length * (t + 1.0)
    w = 0.5 * nose_length * w
    r, rr = nose_radius(x, nose_length, big_r, nose_shape)
    cyl = length - nose_length
    x_mid = nose_length + 0.5 * cyl
    volume = math.pi * np.dot(w, r * r) + math.pi * big_r**2 * cyl
    planform = 2.0 * np.dot(w, r) + diameter * cyl
    moment = 2.0 * np.dot(w, r * x) + diameter * cyl * x_mid
    wetted = 2.0 * math.pi * np.dot(w, np.sqrt(r * r + rr * rr)) + math.pi * diameter * cyl
    xr = reference_station
    arm2_cylinder = big_r / 3.0 * ((xr - nose_length) ** 3 - (xr - length) ** 3)
    arm2 = np.dot(w, r * (xr - x) ** 2) + arm2_cylinder
    return {
        "volume": float(volume),
        "planform_area": float(planform),
        "planform_centroid": float(moment / planform),
        "wetted_area": float(wetted),
        "base_area": math.pi * big_r**2,
        "radius_arm2": float(arm2),
    }
