"""EDF + ESC model: throttle map, spool lag, density, ram drag, voltage sag and rotor torques.

FIDELITY section 4.4. Chain, once per physics substep (the simulator composes it):

1. ``advance_battery`` -> ``voltage_ratio`` = V / V_nominal (1 with an ideal supply);
2. ``rotor_speed_target(throttle, p, voltage_ratio)``: at fixed duty the rotor speed scales with V;
3. ``advance_rotor``: asymmetric first-order spool lag on rotor speed, exact over the substep;
4. ``thrust_from_rotor``: ``T = k w^2`` scaled with density, minus momentum-theory ram drag;
5. ``reaction_torque`` and ``rotor_momentum`` for the body equation.

All functions are scalar numba kernels on one vehicle record ``p`` (``PARAMS_DTYPE``).
"""

from __future__ import annotations

import math

import numpy as np

from tvc_gym.physics.jit import jit

CELL_VOLTAGE_NOMINAL_V = 3.7
"""Nominal LiPo cell voltage [V] (6S = 22.2 V in the Mercury EDF data): ``voltage_ratio`` = 1."""

# LiPo resting (open-circuit) voltage per cell vs state of charge, from ArduPilot
# libraries/SITL/SIM_Battery.cpp ``soc_table`` [C], stored in increasing state of charge.
LIPO_SOC_PCT = np.array(
    [
        0.001, 0.01, 0.2, 0.4, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.5, 2.0, 3.85, 7.69, 11.54,
        15.38, 19.23, 23.08, 26.92, 30.77, 34.62, 38.46, 42.31, 46.15, 50.0, 53.85, 57.69, 61.54,
        65.38, 69.23, 73.08, 76.92, 80.77, 84.62, 88.46, 92.31, 96.15, 100.0,
    ]
)  # fmt: skip
"""State of charge [%] of the rows of ``LIPO_CELL_VOLTAGE_V`` (increasing)."""
LIPO_CELL_VOLTAGE_V = np.array(
    [
        0.001, 0.01, 0.3, 0.6, 1.0, 1.3, 1.6, 1.9, 2.1, 2.3, 2.5, 2.7, 2.8, 2.977, 3.091, 3.165,
        3.218, 3.296, 3.379, 3.462, 3.503, 3.543, 3.588, 3.636, 3.679, 3.715, 3.742, 3.783, 3.801,
        3.833, 3.854, 3.887, 3.908, 3.943, 3.987, 4.039, 4.071, 4.085, 4.112, 4.173,
    ]
)  # fmt: skip
"""Resting cell voltage [V] at ``LIPO_SOC_PCT``."""


@jit
def static_thrust(throttle, thrust_max_n, thrust_expo):
    """Static thrust map ``T = T_max ((1 - e) u + e u^2)`` (ArduPilot ``MOT_THST_EXPO`` form).

    Args:
        throttle: Throttle u [-], clipped to [0, 1].
        thrust_max_n: Static thrust at full throttle T_max [N].
        thrust_expo: Curve expo e [-]: 0 linear, 1 quadratic.

    Returns:
        Thrust [N] at density_ref, nominal voltage, zero airspeed.
    """
    u = throttle
    if u < 0.0:
        u = 0.0
    elif u > 1.0:
        u = 1.0
    return thrust_max_n * ((1.0 - thrust_expo) * u + thrust_expo * u * u)


@jit
def throttle_for_thrust(thrust_n, thrust_max_n, thrust_expo):
    """Inverse of ``static_thrust``: the throttle in [0, 1] whose static thrust is ``thrust_n``.

    Solves ``e u^2 + (1 - e) u - T / T_max = 0`` for its root in [0, 1] (the stable form of the
    quadratic formula); thrusts outside [0, T_max] give 0 or 1.
    """
    ratio = thrust_n / thrust_max_n
    if ratio <= 0.0:
        return 0.0
    if ratio >= 1.0:
        return 1.0
    b = 1.0 - thrust_expo
    # u = 2 c / (b + sqrt(b^2 + 4 e c)), c = T / T_max: no cancellation for small e.
    return 2.0 * ratio / (b + math.sqrt(b * b + 4.0 * thrust_expo * ratio))


@jit
def rotor_speed_target(throttle, p, voltage_ratio):
    """Steady rotor speed for a throttle: ``w = w_max sqrt(T_ss(u) / T_max) (V / V_nom)``.

    With ``T = k w^2``, ``k = T_max / w_max^2``, this makes ``thrust_from_rotor`` at density_ref,
    zero airspeed, thrust_scale = 1 and voltage_ratio = 1 equal ``static_thrust``. At fixed duty
    the rotor speed scales with battery voltage, so thrust scales with ``voltage_ratio^2``.

    Args:
        throttle: Throttle u [-], clipped to [0, 1].
        p: Vehicle record (``PARAMS_DTYPE``).
        voltage_ratio: Battery voltage over nominal [-].

    Returns:
        Target rotor speed [rad/s].
    """
    frac = static_thrust(throttle, 1.0, p["thrust_expo"])
    if frac < 0.0:  # an expo outside [0, 1] can dip below zero at low throttle
        frac = 0.0
    return p["rotor_speed_max_rad_s"] * math.sqrt(frac) * voltage_ratio


@jit
def advance_rotor(omega, omega_target, tau_up_s, tau_down_s, dt_s):
    """Advance the spool lag ``w' = (w_target - w) / tau`` exactly over one substep.

    ``w_new = w_target + (w - w_target) exp(-dt / tau)`` with ``tau = tau_up`` when spooling up
    (``w_target > w``) and ``tau_down`` otherwise; the target is held over the substep.

    Args:
        omega: Rotor speed at the start of the substep [rad/s].
        omega_target: Target rotor speed [rad/s].
        tau_up_s: Spool-up time constant [s].
        tau_down_s: Spool-down time constant [s].
        dt_s: Substep [s].

    Returns:
        (omega_new [rad/s], omega_dot_mean [rad/s^2] = (omega_new - omega) / dt).
    """
    tau = tau_up_s if omega_target > omega else tau_down_s
    omega_new = spool_lag(omega, omega_target, math.exp(-dt_s / tau))
    return omega_new, (omega_new - omega) / dt_s


@jit
def spool_lag(omega, omega_target, decay):
    """``advance_rotor``'s update with its factor ``decay = exp(-dt / tau)`` given [rad/s].

    For callers that take many substeps of one ``dt`` and compute the spool-up and spool-down
    factors once.
    """
    return omega_target + (omega - omega_target) * decay


@jit
def thrust_from_rotor(omega, density_kg_m3, v_axial_m_s, p):
    """Thrust from rotor speed, air density and axial inflow speed.

    Static thrust ``T_s = thrust_scale T_max (w / w_max)^2 (rho / rho_ref)`` (fixed rpm: T ~ rho).
    With ``exit_area_m2 = A > 0``, momentum-theory ram drag at the static mass flow:
    ``mdot = rho A V_e0 = sqrt(rho A T_s)`` (``T_s = mdot V_e0``), ``T = max(T_s - mdot v, 0)``.
    A negative ``v`` (flow entering from behind) adds ``mdot |v|``; momentum theory is crude there.

    Args:
        omega: Rotor speed [rad/s].
        density_kg_m3: Air density [kg/m^3].
        v_axial_m_s: Air-relative velocity component along +u [m/s], positive flying forward.
        p: Vehicle record (``PARAMS_DTYPE``).

    Returns:
        Thrust [N], >= 0, along +u.
    """
    w = omega / p["rotor_speed_max_rad_s"]
    sigma = density_kg_m3 / p["density_ref_kg_m3"]
    t_static = p["thrust_scale"] * p["thrust_max_n"] * w * w * sigma
    area = p["exit_area_m2"]
    if area > 0.0 and t_static > 0.0:
        mdot = math.sqrt(density_kg_m3 * area * t_static)
        thrust = t_static - mdot * v_axial_m_s
        return thrust if thrust > 0.0 else 0.0
    return t_static


@jit
def reaction_torque(thrust_n, ux, uy, uz, p):
    """Residual rotor reaction torque on the body, ``M = -s k_Q T u`` (after the stators).

    Args:
        thrust_n: Thrust [N].
        ux: Unit thrust direction x [-], body axes.
        uy: Unit thrust direction y [-], body axes.
        uz: Unit thrust direction z [-], body axes.
        p: Vehicle record: ``rotor_direction`` s (+1: rotor spins positively about u),
            ``residual_torque_arm_m`` k_Q [m].

    Returns:
        (mx, my, mz) [N m], body axes.
    """
    q = -p["rotor_direction"] * p["residual_torque_arm_m"] * thrust_n
    return q * ux, q * uy, q * uz


@jit
def rotor_momentum(omega, omega_dot, ux, uy, uz, dux, duy, duz, p):
    """Rotor angular momentum ``h = s I_r w u`` and its body-axes rate ``h' = s I_r (w' u + w u')``.

    The body equation adds ``-omega_body x h - h'`` (gyroscopic and spin-up/gimbal-rate reactions).

    Args:
        omega: Rotor speed [rad/s].
        omega_dot: Rotor acceleration [rad/s^2] (e.g. ``advance_rotor``'s mean).
        ux: Unit thrust direction x [-], body axes.
        uy: Unit thrust direction y [-], body axes.
        uz: Unit thrust direction z [-], body axes.
        dux: du/dt x [1/s], body axes (``tvc.thrust_direction_rate``).
        duy: du/dt y [1/s].
        duz: du/dt z [1/s].
        p: Vehicle record: ``rotor_direction``, ``rotor_inertia_kg_m2``.

    Returns:
        (hx, hy, hz) [N m s] and (hdx, hdy, hdz) [N m], body axes.
    """
    k = p["rotor_direction"] * p["rotor_inertia_kg_m2"]
    h = k * omega
    return (
        h * ux,
        h * uy,
        h * uz,
        k * (omega_dot * ux + omega * dux),
        k * (omega_dot * uy + omega * duy),
        k * (omega_dot * uz + omega * duz),
    )


@jit
def lipo_cell_voltage(soc_pct):
    """Resting LiPo cell voltage at a state of charge, linear in the ArduPilot table.

    Args:
        soc_pct: State of charge [%]; clamped to the table ends (0.001 % .. 100 %).

    Returns:
        Open-circuit voltage per cell [V].
    """
    n = LIPO_SOC_PCT.shape[0]
    if soc_pct <= LIPO_SOC_PCT[0]:
        return LIPO_CELL_VOLTAGE_V[0]
    if soc_pct >= LIPO_SOC_PCT[n - 1]:
        return LIPO_CELL_VOLTAGE_V[n - 1]
    i = 1
    while LIPO_SOC_PCT[i] < soc_pct:
        i += 1
    s0 = LIPO_SOC_PCT[i - 1]
    v0 = LIPO_CELL_VOLTAGE_V[i - 1]
    return v0 + (soc_pct - s0) / (LIPO_SOC_PCT[i] - s0) * (LIPO_CELL_VOLTAGE_V[i] - v0)


@jit
def advance_battery(charge_used_c, thrust_n, p, dt_s):
    """Battery sag: terminal voltage for the present load, and the charge drawn over a substep.

    - ``V_oc = cells * V_cell(SoC)``, ``SoC = 1 - charge_used / capacity`` (ArduPilot table).
    - Electrical power ``P = P_max (T / T_max)^1.5``: momentum theory gives ideal power
      ``P = T^1.5 / sqrt(2 rho A)`` (equivalently the fan law ``P ~ w^3`` with ``T ~ w^2``).
    - Terminal voltage with ``I = P / V`` and ``V = V_oc - I R``: ``V^2 - V_oc V + P R = 0``, solved
      exactly, ``V = (V_oc + sqrt(V_oc^2 - 4 P R)) / 2`` (the high-voltage root, continuous with
      ``V = V_oc`` at no load). If ``P > V_oc^2 / (4 R)`` the pack cannot deliver P: it runs at its
      maximum-power point ``V = V_oc / 2``, ``I = V_oc / (2 R)``.
    - Charge ``Q += I dt`` (explicit over the substep). ArduPilot's extra voltage low-pass is left
      out: the spool lag already filters the thrust response.

    Args:
        charge_used_c: Charge drawn so far [C].
        thrust_n: Present thrust [N] (the load; pass the static thrust at the present rotor speed
            to follow the fan law at speed).
        p: Vehicle record (battery fields, ``thrust_max_n``, ``electrical_power_max_w``).
        dt_s: Substep [s].

    Returns:
        (charge_used_new [C], voltage_ratio = V / (cells * 3.7 V) [-]); ``(charge_used_c, 1.0)``
        when ``battery_enabled`` is 0.
    """
    if p["battery_enabled"] == 0:
        return charge_used_c, 1.0
    cells = p["battery_cells"]
    soc_pct = 100.0 * (1.0 - charge_used_c / p["battery_capacity_c"])
    v_oc = cells * lipo_cell_voltage(soc_pct)
    load = thrust_n / p["thrust_max_n"]
    power = p["electrical_power_max_w"] * load * math.sqrt(load) if load > 0.0 else 0.0
    r = p["battery_resistance_ohm"]
    disc = v_oc * v_oc - 4.0 * power * r
    if disc >= 0.0:
        v = 0.5 * (v_oc + math.sqrt(disc))
        current = power / v
    else:
        v = 0.5 * v_oc
        current = v_oc / (2.0 * r)
    return charge_used_c + current * dt_s, v / (cells * CELL_VOLTAGE_NOMINAL_V)


@jit
def _static_thrust_batch(throttle, thrust_max_n, thrust_expo, out):
    """Loop ``static_thrust`` over flat arrays (driver for ``static_thrust_map``)."""
    for i in range(out.shape[0]):
        out[i] = static_thrust(throttle[i], thrust_max_n[i], thrust_expo[i])


def static_thrust_map(
    throttle: np.ndarray | float,
    thrust_max_n: np.ndarray | float,
    thrust_expo: np.ndarray | float,
) -> np.ndarray:
    """Array version of ``static_thrust`` (inputs broadcast together).

    Args:
        throttle: Throttle [-], any shape; clipped to [0, 1].
        thrust_max_n: Full-throttle static thrust [N], broadcastable.
        thrust_expo: Expo [-], broadcastable.

    Returns:
        Static thrust [N], the broadcast shape.
    """
    u, t_max, expo = np.broadcast_arrays(
        *(np.asarray(x, dtype=np.float64) for x in (throttle, thrust_max_n, thrust_expo))
    )
    out = np.empty(u.size)
    _static_thrust_batch(
        np.ascontiguousarray(u).ravel(),
        np.ascontiguousarray(t_max).ravel(),
        np.ascontiguousarray(expo).ravel(),
        out,
    )
    return out.reshape(u.shape)
