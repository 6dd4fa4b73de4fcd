"""Tabulated slender-body and canard aerodynamics: air data, coefficients, body forces and moments.

The vehicle is treated as axisymmetric (a round body with a cruciform canard set), so the static
coefficients are tabulated in the *incidence plane*, the plane holding the body axis and the
air-relative velocity, as functions of the total angle of attack ``alpha_t`` and the Mach number
(the Missile-DATCOM structure, FIDELITY section 5.1). Angle of attack and sideslip enter through
``alpha_t = atan2(sqrt(v^2 + w^2), u)`` and the incidence roll angle ``phi' = atan2(v, w)``; the
lateral derivatives follow by symmetry (``C_Y_beta = -C_N_alpha``, ``C_n_beta = -C_m_alpha``,
``C_n_r = C_m_q``).

Tables cover ``alpha_t`` in [0, 90] deg. Beyond 90 deg (flow from the tail, e.g. a hover sinking
tail first) they are extended by reflection, ``alpha' = 180 deg - alpha_t``: the normal force and
pitching moment keep their incidence-plane value and the axial force changes sign (so tables must
have ``CA(90 deg) = 0`` to stay continuous, which ``validate_tables`` checks). This is the usual
reverse-flow approximation; no reverse-flow data exist for this vehicle.

Coefficients (index constants below), reference area ``S``, length ``d``, dynamic pressure ``qbar``:

- ``CA``: axial force, ``F_x = -CA qbar S`` (positive aft);
- ``CN``: normal force in the incidence plane, pushing the body away from the crossflow:
  ``F_y = -CN qbar S sin(phi')``, ``F_z = -CN qbar S cos(phi')``;
- ``CM``: incidence-plane pitching moment about the tables' reference station, positive when it
  increases ``alpha_t``: ``M = CM qbar S d (0, cos(phi'), -sin(phi'))``;
- ``CL_DELTA``: rolling moment per radian of effective roll canard deflection;
- ``CLP``, ``CMQ``: roll and pitch (and yaw) damping per nondimensional rate ``p d / (2 V)``;
- ``CN_DELTA``, ``CM_DELTA``: normal force and moment (about the reference) per radian of effective
  pitch or yaw canard deflection (positive pitch deflection pitches the nose up, positive yaw
  deflection yaws it right).

Moments are transferred from the reference station to the current CG of each vehicle.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from tvc_gym.physics.elementary import atan2
from tvc_gym.physics.jit import jit
from tvc_gym.physics.params import (
    AERO_SCALE_AXIAL,
    AERO_SCALE_CANARD,
    AERO_SCALE_DAMPING,
    AERO_SCALE_MOMENT,
    AERO_SCALE_NORMAL,
)

CA = 0
CN = 1
CM = 2
CL_DELTA = 3
CLP = 4
CMQ = 5
CN_DELTA = 6
CM_DELTA = 7
NUM_COEFFICIENTS = 8

COEFFICIENT_NAMES = ("CA", "CN", "Cm", "Cl_delta", "Clp", "Cmq", "CN_delta", "Cm_delta")
"""Names of the table rows, in index order (the keys used in vehicle YAML files)."""

HALF_PI = 0.5 * math.pi


class AeroTables(NamedTuple):
    """Aerodynamic coefficient tables shared by every vehicle of a batch.

    Attributes:
        alpha_rad: (NA,) strictly increasing total angles of attack [rad], from 0 to pi/2.
        mach: (NM,) strictly increasing Mach numbers [-]; values outside are clamped.
        coefficients: (NUM_COEFFICIENTS, NA, NM) coefficient values, rows in ``COEFFICIENT_NAMES``
            order, about the reference station; per radian for derivatives.
    """

    alpha_rad: np.ndarray
    mach: np.ndarray
    coefficients: np.ndarray


def validate_tables(tables: AeroTables) -> AeroTables:
    """Check shapes, grids and continuity of ``tables`` and return them as contiguous float64.

    Raises:
        ValueError: naming the offending grid or coefficient.
    """
    alpha = np.ascontiguousarray(tables.alpha_rad, dtype=np.float64)
    mach = np.ascontiguousarray(tables.mach, dtype=np.float64)
    coeffs = np.ascontiguousarray(tables.coefficients, dtype=np.float64)
    for name, grid in (("alpha", alpha), ("mach", mach)):
        if grid.ndim != 1 or grid.size < 2:
            raise ValueError(
                f"aero table {name} grid must be 1-D with >= 2 points, got {grid.shape}"
            )
        if not np.all(np.isfinite(grid)) or np.any(np.diff(grid) <= 0.0):
            raise ValueError(f"aero table {name} grid must be finite and strictly increasing")
    if abs(alpha[0]) > 1e-12 or abs(alpha[-1] - HALF_PI) > 1e-9:
        raise ValueError(
            f"aero table alpha grid must span [0, 90] deg, got "
            f"[{np.degrees(alpha[0]):.6g}, {np.degrees(alpha[-1]):.6g}] deg"
        )
    if mach[0] < 0.0:
        raise ValueError(f"aero table mach grid must be >= 0, got {mach[0]}")
    expected = (NUM_COEFFICIENTS, alpha.size, mach.size)
    if coeffs.shape != expected:
        raise ValueError(f"aero coefficients must have shape {expected}, got {coeffs.shape}")
    for k, name in enumerate(COEFFICIENT_NAMES):
        if not np.all(np.isfinite(coeffs[k])):
            raise ValueError(f"aero coefficient {name} has non-finite values")
    if np.max(np.abs(coeffs[CA, -1, :])) > 1e-9:
        raise ValueError(
            "aero coefficient CA must be 0 at alpha = 90 deg (reverse-flow reflection)"
        )
    return AeroTables(alpha, mach, coeffs)


@jit
def grid_interval(grid, x):
    """Locate ``x`` in a strictly increasing ``grid`` (clamped at both ends).

    Returns:
        (i, w): the left index and the weight of ``grid[i + 1]``, so that
        ``f(x) = (1 - w) f[i] + w f[i + 1]``.
    """
    n = grid.shape[0]
    first = grid[0]
    last = grid[n - 1]
    if x != x:  # NaN: a NaN weight carries it into the result (the simulator flags divergence)
        return 0, x
    if x <= first:
        return 0, 0.0
    if x >= last:
        return n - 2, 1.0
    # Guess the cell as if the grid were uniform (exact for uniform grids, O(1)), then walk. The
    # scale depends on the grid only, so its division runs beside the chain from x, which has a
    # multiplication (the walk makes the index exact whatever the guess's rounding).
    scale = (n - 1) / (last - first)
    i = int((x - first) * scale)
    i = min(max(i, 0), n - 2)
    while i > 0 and grid[i] > x:
        i -= 1
    while i < n - 2 and grid[i + 1] <= x:
        i += 1
    return i, (x - grid[i]) / (grid[i + 1] - grid[i])


@jit
def table_value(table, k, i, wi, j, wj):
    """Bilinear interpolation of coefficient ``k`` at the located (alpha, Mach) cell."""
    c = table[k]
    return (1.0 - wi) * ((1.0 - wj) * c[i, j] + wj * c[i, j + 1]) + wi * (
        (1.0 - wj) * c[i + 1, j] + wj * c[i + 1, j + 1]
    )


@jit
def airspeed_crossflow(u_air, v_air, w_air):
    """(airspeed, crossflow speed sqrt(v^2 + w^2)) [m/s] from the air-relative body velocity."""
    cross = math.sqrt(v_air * v_air + w_air * w_air)
    return math.sqrt(u_air * u_air + cross * cross), cross


@jit
def incidence(u_air, v_air, w_air):
    """Incidence-plane flow geometry from the air-relative velocity in body axes [m/s].

    Returns:
        (airspeed_m_s, alpha_total_rad in [0, pi], sin_phi, cos_phi) with the incidence roll angle
        ``phi' = atan2(v, w)`` given by its sine and cosine (no trigonometry; phi' = 0 when the
        crossflow vanishes).
    """
    airspeed, cross = airspeed_crossflow(u_air, v_air, w_air)
    alpha_total = atan2(cross, u_air)
    if cross > 0.0:
        return airspeed, alpha_total, v_air / cross, w_air / cross
    return airspeed, alpha_total, 0.0, 1.0


@jit
def air_data(u_air, v_air, w_air):
    """Airspeed and flow angles from the air-relative velocity in body axes [m/s].

    Returns:
        (airspeed_m_s, alpha_total_rad in [0, pi], phi_incidence_rad, alpha_rad, beta_rad), with
        ``alpha = atan2(w, u)`` and ``beta = asin(v / V)`` (both 0 at zero airspeed).
    """
    airspeed, alpha_total, _, _ = incidence(u_air, v_air, w_air)
    phi_incidence = math.atan2(v_air, w_air)
    alpha = math.atan2(w_air, u_air)
    beta = 0.0
    if airspeed > 0.0:
        beta = math.asin(min(1.0, max(-1.0, v_air / airspeed)))
    return airspeed, alpha_total, phi_incidence, alpha, beta


@jit
def coefficients_at(alpha_grid, mach_grid, table, alpha_total, mach):
    """All coefficients at a total angle of attack [rad, 0..pi] and Mach number.

    Applies the reverse-flow reflection above 90 deg (module docstring).

    Returns:
        Tuple of ``NUM_COEFFICIENTS`` floats in ``COEFFICIENT_NAMES`` order.
    """
    axial_sign = 1.0
    a = alpha_total
    if a > HALF_PI:
        a = math.pi - a
        axial_sign = -1.0
    i, wi = grid_interval(alpha_grid, a)
    j, wj = grid_interval(mach_grid, mach)
    return (
        axial_sign * table_value(table, CA, i, wi, j, wj),
        table_value(table, CN, i, wi, j, wj),
        table_value(table, CM, i, wi, j, wj),
        table_value(table, CL_DELTA, i, wi, j, wj),
        table_value(table, CLP, i, wi, j, wj),
        table_value(table, CMQ, i, wi, j, wj),
        table_value(table, CN_DELTA, i, wi, j, wj),
        table_value(table, CM_DELTA, i, wi, j, wj),
    )


@jit
def aero_force_moment(
    u_air,
    v_air,
    w_air,
    p_air,
    q_air,
    r_air,
    density,
    speed_of_sound,
    roll_deflection,
    pitch_deflection,
    yaw_deflection,
    alpha_grid,
    mach_grid,
    table,
    p,
):
    """Aerodynamic force and moment about the CG, body axes.

    Args:
        u_air: air-relative velocity of the CG along body x [m/s] (ground velocity - wind).
        v_air: same, along body y [m/s].
        w_air: same, along body z [m/s].
        p_air: air-relative roll rate [rad/s] (omega - gust rate).
        q_air: air-relative pitch rate [rad/s].
        r_air: air-relative yaw rate [rad/s].
        density: air density [kg/m^3].
        speed_of_sound: [m/s].
        roll_deflection: effective roll canard deflection [rad] (``actuators.canard_effective``).
        pitch_deflection: effective pitch canard deflection [rad].
        yaw_deflection: effective yaw canard deflection [rad].
        alpha_grid: ``AeroTables.alpha_rad``.
        mach_grid: ``AeroTables.mach``.
        table: ``AeroTables.coefficients``.
        p: the vehicle's parameter record (``PARAMS_DTYPE``).

    Returns:
        (fx, fy, fz, mx, my, mz) [N], [N m]; all zero at zero airspeed.
    """
    airspeed, alpha_total, sin_phi, cos_phi = incidence(u_air, v_air, w_air)
    if airspeed <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    mach = airspeed / speed_of_sound
    c_a, c_n, c_m, c_l_delta, c_lp, c_mq, c_n_delta, c_m_delta = coefficients_at(
        alpha_grid, mach_grid, table, alpha_total, mach
    )
    scale = p["aero_scale"]
    c_a *= scale[AERO_SCALE_AXIAL]
    c_n *= scale[AERO_SCALE_NORMAL]
    c_m *= scale[AERO_SCALE_MOMENT]
    c_lp *= scale[AERO_SCALE_DAMPING]
    c_mq *= scale[AERO_SCALE_DAMPING]
    c_n_delta *= scale[AERO_SCALE_CANARD]
    c_m_delta *= scale[AERO_SCALE_CANARD]
    c_l_delta *= scale[AERO_SCALE_CANARD]
    area = p["reference_area_m2"]
    length = p["reference_length_m"]
    qbar_s = 0.5 * density * airspeed * airspeed * area
    qbar_sd = qbar_s * length
    # qbar S d times the nondimensional rate x d / (2 V), written without dividing by V.
    rate_factor = 0.25 * density * airspeed * area * length * length

    fx = -c_a * qbar_s
    fy = -c_n * qbar_s * sin_phi + c_n_delta * qbar_s * yaw_deflection
    fz = -c_n * qbar_s * cos_phi - c_n_delta * qbar_s * pitch_deflection
    mx = c_l_delta * qbar_sd * roll_deflection + c_lp * rate_factor * p_air
    my = c_m * qbar_sd * cos_phi + c_m_delta * qbar_sd * pitch_deflection
    my += c_mq * rate_factor * q_air
    mz = -c_m * qbar_sd * sin_phi + c_m_delta * qbar_sd * yaw_deflection
    mz += c_mq * rate_factor * r_air

    # Transfer from the reference station to the CG: M_cg = M_ref + r x F, r = ref - cg (body).
    cg = p["cg_station_m"]
    rx = cg[0] - p["aero_reference_station_m"]
    ry = -cg[1]
    rz = -cg[2]
    mx += ry * fz - rz * fy
    my += rz * fx - rx * fz
    mz += rx * fy - ry * fx
    return fx, fy, fz, mx, my, mz


def normal_axial_to_lift_drag(normal, axial, alpha_rad):
    """Rotate pitch-plane normal/axial components into lift/drag (the paper's eqs. 27-28).

    ``L = N cos(alpha) - A sin(alpha)``, ``D = N sin(alpha) + A cos(alpha)``; works on forces or
    coefficients alike, arrays broadcasting together.
    """
    cos, sin = np.cos(alpha_rad), np.sin(alpha_rad)
    return normal * cos - axial * sin, normal * sin + axial * cos


def lift_drag_coefficients(
    tables: AeroTables, alpha_rad: np.ndarray, mach: float | np.ndarray = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Wind-axis lift and drag coefficients in the pitch plane (zero sideslip).

    ``CL = CN cos(alpha) - CA sin(alpha)``, ``CD = CN sin(alpha) + CA cos(alpha)``: the inverse of
    the paper's wind-tunnel reduction (eqs. 27-28), for comparison with Tables 6 and 7.

    Args:
        tables: validated ``AeroTables``.
        alpha_rad: angles of attack [rad], any shape, in [0, pi].
        mach: Mach number(s), broadcastable against ``alpha_rad``.

    Returns:
        (CL, CD) arrays of the broadcast shape.
    """
    alpha, mach_b = np.broadcast_arrays(
        np.asarray(alpha_rad, dtype=np.float64), np.asarray(mach, dtype=np.float64)
    )
    c_normal = np.empty(alpha.shape)
    c_axial = np.empty(alpha.shape)
    for idx in np.ndindex(alpha.shape):
        coeffs = coefficients_at(
            tables.alpha_rad,
            tables.mach,
            tables.coefficients,
            float(alpha[idx]),
            float(mach_b[idx]),
        )
        c_axial[idx], c_normal[idx] = coeffs[CA], coeffs[CN]
    return normal_axial_to_lift_drag(c_normal, c_axial, alpha)
