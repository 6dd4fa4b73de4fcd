"""The full-vehicle force model and one physics substep of one vehicle, as numba kernels.

This is where the sub-models meet. ``advance_vehicle`` runs one control step of vehicle ``i``:
``substeps`` times, the non-smooth parts (servo chains with their delay lines, rotor spool, battery)
advance once and are held (zero-order, at their mid-substep value) while RK4 or Euler integrates the
13-state rigid body with the aerodynamic, thrust, gravity and rotor-gyroscopic terms evaluated at
every stage (ARCHITECTURE section 2, FIDELITY section 3.3). Atmosphere and wind are evaluated once
per substep: over 2 ms the vehicle moves centimetres, and the density changes by ~1e-7.

``simulator.Simulator`` is the numpy-facing owner of the arrays; nothing here allocates per step.
"""

from __future__ import annotations

import math

from tvc_gym.physics import state as sx
from tvc_gym.physics._jit import jit, jit_outlined
from tvc_gym.physics.actuators import advance_servo, canard_effective, delay_line
from tvc_gym.physics.aero import aero_force_moment
from tvc_gym.physics.atmosphere import atmosphere_scalar
from tvc_gym.physics.frames import normalize_quaternion_inplace, rotate_ned_to_body
from tvc_gym.physics.integrators import INTEGRATOR_RK4, axpy_into, euler_update, rk4_combine
from tvc_gym.physics.propulsion import (
    advance_battery,
    advance_rotor,
    reaction_torque,
    rotor_momentum,
    rotor_speed_target,
    thrust_from_rotor,
)
from tvc_gym.physics.rigid_body import rigid_body_derivative
from tvc_gym.physics.tvc import (
    apply_misalignment,
    limit_gimbal,
    thrust_direction,
    thrust_direction_rate,
    thrust_force_moment_scalar,
)

# Rows of the per-vehicle "held inputs" vector (constant over one substep).
H_RHO = 0
H_SOUND = 1
H_WIND_N = 2  # wind velocity, NED [m/s]
H_WIND_E = 3
H_WIND_D = 4
H_GUST_P = 5  # gust angular rates, body [rad/s]
H_GUST_Q = 6
H_GUST_R = 7
H_UX = 8  # thrust direction, body
H_UY = 9
H_UZ = 10
H_DUX = 11  # its rate
H_DUY = 12
H_DUZ = 13
H_ROTOR = 14  # rotor speed [rad/s]
H_ROTOR_DOT = 15
H_ROLL = 16  # effective canard deflections [rad]
H_PITCH = 17
H_YAW = 18
NH = 19

# Rows of the per-vehicle scratch array (RK4 stages).
SCRATCH_ROWS = 6  # k1..k4, stage state, held inputs


@jit
def thrust_lever_arm(p):
    """Vector from the CG to the thrust line (pivot plus offset), body axes [m]."""
    cg = p["cg_station_m"]
    pv = p["pivot_station_m"]
    off = p["thrust_offset_m"]
    return cg[0] - pv[0] + off[0], pv[1] - cg[1] + off[1], pv[2] - cg[2] + off[2]


@jit
def forces_and_moments(x, held, p, alpha_grid, mach_grid, table):
    """Total external force and moment (gravity excluded) and rotor momentum at state ``x``.

    Args:
        x: (>= 13,) rigid-body state row (``state`` layout).
        held: (NH,) held inputs of the substep.
        p: vehicle parameter record.
        alpha_grid: ``AeroTables.alpha_rad``.
        mach_grid: ``AeroTables.mach``.
        table: ``AeroTables.coefficients``.

    Returns:
        (fx, fy, fz, mx, my, mz, hx, hy, hz, hdx, hdy, hdz, thrust_n): body axes, about the CG.
    """
    q0 = x[sx.Q0]
    q1 = x[sx.Q1]
    q2 = x[sx.Q2]
    q3 = x[sx.Q3]
    wn, we, wd = rotate_ned_to_body(q0, q1, q2, q3, held[H_WIND_N], held[H_WIND_E], held[H_WIND_D])
    u_air = x[sx.VEL_U] - wn
    v_air = x[sx.VEL_V] - we
    w_air = x[sx.VEL_W] - wd
    fx, fy, fz, mx, my, mz = aero_force_moment(
        u_air,
        v_air,
        w_air,
        x[sx.OMEGA_P] - held[H_GUST_P],
        x[sx.OMEGA_Q] - held[H_GUST_Q],
        x[sx.OMEGA_R] - held[H_GUST_R],
        held[H_RHO],
        held[H_SOUND],
        held[H_ROLL],
        held[H_PITCH],
        held[H_YAW],
        alpha_grid,
        mach_grid,
        table,
        p,
    )
    ux = held[H_UX]
    uy = held[H_UY]
    uz = held[H_UZ]
    # Inflow along the thrust axis drives the momentum-theory ram drag.
    v_axial = u_air * ux + v_air * uy + w_air * uz
    thrust = thrust_from_rotor(held[H_ROTOR], held[H_RHO], v_axial, p)
    rx, ry, rz = thrust_lever_arm(p)
    tfx, tfy, tfz, tmx, tmy, tmz = thrust_force_moment_scalar(thrust, ux, uy, uz, rx, ry, rz)
    qx, qy, qz = reaction_torque(thrust, ux, uy, uz, p)
    hx, hy, hz, hdx, hdy, hdz = rotor_momentum(
        held[H_ROTOR],
        held[H_ROTOR_DOT],
        ux,
        uy,
        uz,
        held[H_DUX],
        held[H_DUY],
        held[H_DUZ],
        p,
    )
    return (
        fx + tfx,
        fy + tfy,
        fz + tfz,
        mx + tmx + qx,
        my + tmy + qy,
        mz + tmz + qz,
        hx,
        hy,
        hz,
        hdx,
        hdy,
        hdz,
        thrust,
    )


@jit
def full_derivative(x, held, p, alpha_grid, mach_grid, table, gravity, out):
    """Time derivative of the 13-state rigid body under the full force model (into ``out``)."""
    fx, fy, fz, mx, my, mz, hx, hy, hz, hdx, hdy, hdz, _ = forces_and_moments(
        x, held, p, alpha_grid, mach_grid, table
    )
    rigid_body_derivative(
        x,
        fx,
        fy,
        fz,
        mx,
        my,
        mz,
        p["mass_kg"],
        p["inertia_kg_m2"],
        p["inertia_inv_kg_m2"],
        gravity,
        hx,
        hy,
        hz,
        hdx,
        hdy,
        hdz,
        out,
    )


@jit
def update_held_air(x, held, wind_ned, gust_rates):
    """Atmosphere and wind at the current altitude, held over the substep.

    Returns:
        The static pressure [Pa] at that altitude (for derived outputs).
    """
    _, pressure, rho, sound, _ = atmosphere_scalar(-x[sx.POS_D], False)
    held[H_RHO] = rho
    held[H_SOUND] = sound
    held[H_WIND_N] = wind_ned[0]
    held[H_WIND_E] = wind_ned[1]
    held[H_WIND_D] = wind_ned[2]
    held[H_GUST_P] = gust_rates[0]
    held[H_GUST_Q] = gust_rates[1]
    held[H_GUST_R] = gust_rates[2]
    return pressure


@jit
def set_held_thrust_axis(held, p, pitch, yaw, pitch_rate, yaw_rate):
    """Thrust direction (with misalignment) and its rate from the achieved gimbal angles."""
    order = p["gimbal_order"]
    ux, uy, uz = thrust_direction(pitch, yaw, order)
    mis = p["thrust_misalignment_rad"]
    ux, uy, uz = apply_misalignment(ux, uy, uz, mis[0], mis[1])
    dux, duy, duz = thrust_direction_rate(pitch, yaw, pitch_rate, yaw_rate, order)
    dux, duy, duz = apply_misalignment(dux, duy, duz, mis[0], mis[1])  # linear: exact for du/dt
    held[H_UX] = ux
    held[H_UY] = uy
    held[H_UZ] = uz
    held[H_DUX] = dux
    held[H_DUY] = duy
    held[H_DUZ] = duz


@jit
def advance_actuators(x, commands, p, coeffs, delay_steps, delay_buffer, head, dt):
    """Advance the six servo chains by one substep; return their mid-substep outputs.

    Returns:
        (gimbal_pitch, gimbal_yaw, gimbal_pitch_rate, gimbal_yaw_rate, roll, pitch, yaw): gimbal
        angles after the cone limit [rad], their mean rates [rad/s], effective canard deflections.
    """
    o0 = x[sx.SERVO_OUTPUT0]
    o1 = x[sx.SERVO_OUTPUT0 + 1]
    for s in range(sx.NUM_SERVOS):
        cmd = delay_line(delay_buffer, head, s, commands[s], delay_steps[s])
        pos, rate, out = advance_servo(
            cmd,
            x[sx.SERVO_POSITION0 + s],
            x[sx.SERVO_RATE0 + s],
            x[sx.SERVO_OUTPUT0 + s],
            s,
            p,
            coeffs,
            dt,
        )
        x[sx.SERVO_POSITION0 + s] = pos
        x[sx.SERVO_RATE0 + s] = rate
        x[sx.SERVO_OUTPUT0 + s] = out
    shape = p["gimbal_limit_shape"]
    limit = p["gimbal_limit_rad"]
    # The gimbal's own (cone) limit acts on the achieved angles, before and after the substep.
    o0, o1 = limit_gimbal(o0, o1, shape, limit)
    n0, n1 = limit_gimbal(x[sx.SERVO_OUTPUT0], x[sx.SERVO_OUTPUT0 + 1], shape, limit)
    c = sx.SERVO_OUTPUT0 + sx.SERVO_CANARD0
    roll_eff, pitch_eff, yaw_eff = canard_effective(x[c], x[c + 1], x[c + 2], x[c + 3])
    return (
        0.5 * (o0 + n0),
        0.5 * (o1 + n1),
        (n0 - o0) / dt,
        (n1 - o1) / dt,
        roll_eff,
        pitch_eff,
        yaw_eff,
    )


@jit
def advance_propulsion(x, held, throttle, p, dt):
    """Advance battery and rotor by one substep; hold the mid-substep rotor speed."""
    omega = x[sx.ROTOR_SPEED]
    thrust_now = thrust_from_rotor(omega, held[H_RHO], 0.0, p)
    charge, voltage_ratio = advance_battery(x[sx.BATTERY_CHARGE_USED], thrust_now, p, dt)
    x[sx.BATTERY_CHARGE_USED] = charge
    target = rotor_speed_target(min(1.0, max(0.0, throttle)), p, voltage_ratio)
    omega_new, omega_dot = advance_rotor(
        omega, target, p["spool_up_time_constant_s"], p["spool_down_time_constant_s"], dt
    )
    x[sx.ROTOR_SPEED] = omega_new
    held[H_ROTOR] = 0.5 * (omega + omega_new)
    held[H_ROTOR_DOT] = omega_dot


@jit
def integrate_rigid(x, held, p, alpha_grid, mach_grid, table, gravity, dt, integrator, scratch):
    """One RK4 (or Euler) step of the rigid-body block of ``x`` with the held inputs.

    The four RK4 stages run in a loop so that the (inlined) force model is compiled once.
    """
    n = sx.NX_RIGID
    stage = scratch[4]
    stages = 4 if integrator == INTEGRATOR_RK4 else 1
    for s in range(stages):
        source = x if s == 0 else stage
        full_derivative(source, held, p, alpha_grid, mach_grid, table, gravity, scratch[s])
        if s < stages - 1:
            # Stage points of classical RK4: x + dt/2 k1, x + dt/2 k2, x + dt k3.
            axpy_into(x, scratch[s], dt if s == 2 else 0.5 * dt, stage, n)
    if stages == 4:
        rk4_combine(x, scratch[0], scratch[1], scratch[2], scratch[3], dt, n)
    else:
        euler_update(x, scratch[0], dt, n)
    normalize_quaternion_inplace(x, sx.Q0)


@jit_outlined
def advance_vehicle(
    x,
    commands,
    p,
    alpha_grid,
    mach_grid,
    table,
    coeffs,
    delay_steps,
    delay_buffer,
    head,
    wind_ned,
    gust_rates,
    gravity,
    dt,
    substeps,
    integrator,
    scratch,
):
    """Advance one vehicle by ``substeps`` physics steps of ``dt`` with its commands held.

    Args:
        x: (NX,) state row, updated in place.
        commands: (NU,) six servo commands [rad] and throttle [0, 1] (clipped).
        p: parameter record.
        alpha_grid: ``AeroTables.alpha_rad``.
        mach_grid: ``AeroTables.mach``.
        table: ``AeroTables.coefficients``.
        coeffs: (6, 6) servo discretization (``actuators.servo_discretization``).
        delay_steps: (6,) int transport delays in substeps.
        delay_buffer: (6, L) delay line of this vehicle.
        head: its write index (returned updated).
        wind_ned: (3,) wind velocity, NED [m/s].
        gust_rates: (3,) gust angular rates, body axes [rad/s].
        gravity: [m/s^2] along +z NED.
        dt: physics step [s].
        substeps: physics steps to take.
        integrator: ``integrators.INTEGRATOR_*``.
        scratch: (SCRATCH_ROWS, >= max(13, NH)) work rows.

    Returns:
        (head, status): the new delay-line head; status 0 ok, 1 non-finite state.
    """
    held = scratch[5]
    length = delay_buffer.shape[1]
    throttle = commands[sx.CMD_THROTTLE]
    for _ in range(substeps):
        update_held_air(x, held, wind_ned, gust_rates)
        pitch, yaw, pitch_rate, yaw_rate, roll_eff, pitch_eff, yaw_eff = advance_actuators(
            x, commands, p, coeffs, delay_steps, delay_buffer, head, dt
        )
        head = (head + 1) % length
        held[H_ROLL] = roll_eff
        held[H_PITCH] = pitch_eff
        held[H_YAW] = yaw_eff
        set_held_thrust_axis(held, p, pitch, yaw, pitch_rate, yaw_rate)
        advance_propulsion(x, held, throttle, p, dt)
        integrate_rigid(x, held, p, alpha_grid, mach_grid, table, gravity, dt, integrator, scratch)
    for j in range(sx.NX):
        if not math.isfinite(x[j]):
            return head, 1
    return head, 0
