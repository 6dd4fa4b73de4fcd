"""The full-vehicle force model and one control step of one vehicle, as numba kernels.

This is where the sub-models meet. ``advance_vehicle`` runs one control step of one vehicle,
multirate (ARCHITECTURE section 2, FIDELITY section 3.3):

- the non-smooth parts (six servo chains with their delay lines, deadband, backlash, rate limits;
  rotor spool; battery) advance exactly every physics substep ``dt`` (2 ms by default);
- the 13-state rigid body takes one classical RK4 step (or Euler) every ``rigid_substeps``
  substeps (by default one per 10 ms control step) with the aerodynamic, thrust, gravity and
  rotor-gyroscopic terms evaluated at every stage, each stage reading the effector values
  (achieved gimbal angles, canards, rotor speed) interpolated at its own time from the substep
  samples, and the mean gimbal and rotor rates over the step (so the momentum change of the
  gimballed rotor integrates exactly).

Why: the rigid body is smooth and slow next to the servos (its fastest mode here is below
20 rad/s, so h lambda < 0.2 at h = 10 ms), while the servo and spool chains are where the
non-smoothness is. Measured against a 0.25 ms reference over a 4 s doublet + roll + throttle
manoeuvre: attitude error 1.0e-3 deg (tvc_av) and 1.4e-2 deg over 2 s (the unstable
tvc_av_estimated), against 8e-5 and 5e-4 deg for RK4 every 2 ms (``rigid_substeps=1``), for
2.8 times the throughput. The errors are second order in h, set by the kinks of the bilinear
aerodynamic tables. Atmosphere and wind are held over a rigid step: over 10 ms the vehicle moves
decimetres and the density changes by ~1e-6.

``simulator.Simulator`` is the numpy-facing owner of the arrays; nothing here allocates per step.
"""

from __future__ import annotations

import math

from tvc_gym.physics import state as sx
from tvc_gym.physics.actuators import advance_servo, canard_effective, delay_line
from tvc_gym.physics.aero import aero_force_moment
from tvc_gym.physics.atmosphere import atmosphere_scalar
from tvc_gym.physics.frames import normalize_quaternion_inplace, rotate_ned_to_body
from tvc_gym.physics.integrators import INTEGRATOR_RK4, axpy_into, euler_update, rk4_combine
from tvc_gym.physics.jit import jit, jit_outlined
from tvc_gym.physics.propulsion import (
    advance_battery,
    reaction_torque,
    rotor_momentum,
    rotor_speed_target,
    spool_lag,
    thrust_from_rotor,
)
from tvc_gym.physics.rigid_body import rigid_body_derivative
from tvc_gym.physics.tvc import (
    limit_gimbal,
    misalignment_cos_sin,
    rotate_misaligned,
    thrust_direction_and_rate,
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

# Rows of the per-vehicle scratch array: RK4 stages k1..k4 (0-3), the stage state (4), and the
# held inputs at the start (also used by the outputs kernel), midpoint and end of a rigid step.
ROW_HELD = 5
ROW_HELD_MID = 6
ROW_HELD_END = 7
SCRATCH_ROWS = 8

# Rows of the per-vehicle effector trace (one column per substep sample of a rigid step).
E_GIMBAL_PITCH = 0  # achieved, after the gimbal limit [rad]
E_GIMBAL_YAW = 1
E_ROLL = 2  # effective canard deflections [rad]
E_PITCH = 3
E_YAW = 4
E_ROTOR = 5  # rotor speed [rad/s]
NE = 6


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
    """Time derivative of the 13-state rigid body under the full force model (into ``out``).

    Returns:
        (fx, fy, fz, thrust): the non-gravitational body force [N] and the thrust [N] it used.
    """
    fx, fy, fz, mx, my, mz, hx, hy, hz, hdx, hdy, hdz, thrust = forces_and_moments(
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
    return fx, fy, fz, thrust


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
def misalignment(p):
    """The vehicle's thrust misalignment as ``set_held_thrust_axis`` takes it (cosines, sines)."""
    mis = p["thrust_misalignment_rad"]
    return misalignment_cos_sin(mis[0], mis[1])


@jit
def set_held_thrust_axis(held, p, pitch, yaw, pitch_rate, yaw_rate, mis):
    """Thrust direction (with misalignment) and its rate from the achieved gimbal angles.

    ``mis`` is ``misalignment(p)``, computed once by callers that fill several rows.
    """
    order = p["gimbal_order"]
    cy, sy, cz, sz = mis
    ux, uy, uz, dux, duy, duz = thrust_direction_and_rate(pitch, yaw, pitch_rate, yaw_rate, order)
    ux, uy, uz = rotate_misaligned(ux, uy, uz, cy, sy, cz, sz)
    dux, duy, duz = rotate_misaligned(dux, duy, duz, cy, sy, cz, sz)  # linear: exact for du/dt
    held[H_UX] = ux
    held[H_UY] = uy
    held[H_UZ] = uz
    held[H_DUX] = dux
    held[H_DUY] = duy
    held[H_DUZ] = duz


@jit
def set_held_from_state(x, held, p, wind_ned, gust_rates, pitch_rate, yaw_rate, rotor_dot):
    """Fill ``held`` from a state: the inputs of a vehicle at rest in its own effector positions.

    Air and wind at the state's altitude, its achieved gimbal angles (after the gimbal limit) and
    canards, its rotor speed; the effector rates as given. Used wherever the force model is
    evaluated outside a step (derived outputs, trim, linearization).

    Returns:
        (static pressure [Pa] at the state's altitude, achieved gimbal pitch, yaw [rad]).
    """
    pressure = update_held_air(x, held, wind_ned, gust_rates)
    o = sx.SERVO_OUTPUT0
    pitch, yaw = limit_gimbal(x[o], x[o + 1], p["gimbal_limit_shape"], p["gimbal_limit_rad"])
    c = o + sx.SERVO_CANARD0
    held[H_ROLL], held[H_PITCH], held[H_YAW] = canard_effective(x[c], x[c + 1], x[c + 2], x[c + 3])
    set_held_thrust_axis(held, p, pitch, yaw, pitch_rate, yaw_rate, misalignment(p))
    held[H_ROTOR] = x[sx.ROTOR_SPEED]
    held[H_ROTOR_DOT] = rotor_dot
    return pressure, pitch, yaw


@jit
def advance_actuators(x, commands, coeffs, delay_steps, delay_buffer, head, p, dt):
    """Advance the six servo chains (delay line, dynamics, limits) by one substep of ``dt``."""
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


@jit
def advance_propulsion(x, throttle, rho, p, dt, decay_up, decay_down, steady_target):
    """Advance battery and rotor spool by one substep of ``dt`` (target held over it).

    ``decay_up`` and ``decay_down`` are ``exp(-dt / tau)`` of the spool-up and spool-down time
    constants (``advance_rotor``'s factors, computed once per control step), ``steady_target``
    the target rotor speed at nominal voltage (used when the battery model is off).
    """
    omega = x[sx.ROTOR_SPEED]
    target = steady_target
    if p["battery_enabled"] != 0:
        thrust_now = thrust_from_rotor(omega, rho, 0.0, p)
        charge, voltage_ratio = advance_battery(x[sx.BATTERY_CHARGE_USED], thrust_now, p, dt)
        x[sx.BATTERY_CHARGE_USED] = charge
        target = rotor_speed_target(min(1.0, max(0.0, throttle)), p, voltage_ratio)
    x[sx.ROTOR_SPEED] = spool_lag(omega, target, decay_up if target > omega else decay_down)


@jit
def sample_effectors(x, p, out, k):
    """Record the achieved effector values of state ``x`` in column ``k`` of ``out`` (NE, > k).

    Rows: gimbal pitch and yaw after the gimbal's own (cone) limit, the effective canard roll,
    pitch and yaw deflections, and the rotor speed (``E_*``).
    """
    o = sx.SERVO_OUTPUT0
    out[E_GIMBAL_PITCH, k], out[E_GIMBAL_YAW, k] = limit_gimbal(
        x[o], x[o + 1], p["gimbal_limit_shape"], p["gimbal_limit_rad"]
    )
    c = o + sx.SERVO_CANARD0
    out[E_ROLL, k], out[E_PITCH, k], out[E_YAW, k] = canard_effective(
        x[c], x[c + 1], x[c + 2], x[c + 3]
    )
    out[E_ROTOR, k] = x[sx.ROTOR_SPEED]


@jit
def _interpolate(trace, row, k0, k1, weight, span):
    """(value at k0 + weight (k1 - k0), slope over [k0, k1]) of one trace row.

    The value does not go through the slope: a caller that uses one of the two pays no
    division for the other (18 of the 27 divisions of a control step's held rows).
    """
    change = trace[row, k1] - trace[row, k0]
    return trace[row, k0] + weight * change, change / span


@jit
def set_held_effectors(held, p, trace, k0, weight, m, dt, mis):
    """Effector inputs at the stage time ``(k0 + weight) dt`` from the samples in ``trace``.

    Values are interpolated linearly between samples ``k0`` and ``k0 + 1``. Rates (gimbal and
    rotor accelerations, which enter only through the change of the rotor's angular momentum) are
    the mean over the whole rigid step, ``(v(m) - v(0)) / (m dt)``, so that the RK4 quadrature of
    the momentum change over the step is exact however sharply the servo moved inside it. ``mis``
    is ``misalignment(p)``.
    """
    step = m * dt
    pitch, _ = _interpolate(trace, E_GIMBAL_PITCH, k0, k0 + 1, weight, dt)
    yaw, _ = _interpolate(trace, E_GIMBAL_YAW, k0, k0 + 1, weight, dt)
    _, pitch_rate = _interpolate(trace, E_GIMBAL_PITCH, 0, m, 0.0, step)
    _, yaw_rate = _interpolate(trace, E_GIMBAL_YAW, 0, m, 0.0, step)
    set_held_thrust_axis(held, p, pitch, yaw, pitch_rate, yaw_rate, mis)
    held[H_ROLL], _ = _interpolate(trace, E_ROLL, k0, k0 + 1, weight, dt)
    held[H_PITCH], _ = _interpolate(trace, E_PITCH, k0, k0 + 1, weight, dt)
    held[H_YAW], _ = _interpolate(trace, E_YAW, k0, k0 + 1, weight, dt)
    held[H_ROTOR], _ = _interpolate(trace, E_ROTOR, k0, k0 + 1, weight, dt)
    _, held[H_ROTOR_DOT] = _interpolate(trace, E_ROTOR, 0, m, 0.0, step)


@jit
def integrate_rigid(x, p, alpha_grid, mach_grid, table, gravity, step, integrator, scratch):
    """One RK4 (or Euler) step of length ``step`` of the rigid-body block of ``x``.

    Each stage reads the held inputs at its own time: stage 1 the start row (``ROW_HELD``),
    stages 2 and 3 the midpoint row, stage 4 the end row. The stages run in a loop so that the
    (inlined) force model is compiled once.
    """
    n = sx.NX_RIGID
    stage = scratch[4]
    stages = 4 if integrator == INTEGRATOR_RK4 else 1
    for s in range(stages):
        source = x if s == 0 else stage
        held = scratch[ROW_HELD if s == 0 else (ROW_HELD_END if s == 3 else ROW_HELD_MID)]
        full_derivative(source, held, p, alpha_grid, mach_grid, table, gravity, scratch[s])
        if s < stages - 1:
            # Stage points of classical RK4: x + h/2 k1, x + h/2 k2, x + h k3.
            axpy_into(x, scratch[s], step if s == 2 else 0.5 * step, stage, n)
    if stages == 4:
        rk4_combine(x, scratch[0], scratch[1], scratch[2], scratch[3], step, n)
    else:
        euler_update(x, scratch[0], step, n)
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
    rigid_substeps,
    integrator,
    scratch,
    trace,
):
    """Advance one vehicle by ``substeps`` physics steps of ``dt`` with its commands held.

    Multirate: the servo chains, spool and battery advance exactly every ``dt``; the rigid body
    takes one RK4 (or Euler) step every ``rigid_substeps`` substeps, its stages reading the
    effector values (gimbal angles and rates, canards, rotor speed and acceleration) interpolated
    at their own times from the substep samples. Atmosphere and wind are held over a rigid step.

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
        dt: physics (actuator) substep [s].
        substeps: substeps to take (a multiple of ``rigid_substeps``).
        rigid_substeps: substeps per rigid-body step m >= 1.
        integrator: ``integrators.INTEGRATOR_*``.
        scratch: (SCRATCH_ROWS, >= max(13, NH)) work rows.
        trace: (NE, >= m + 1) work array for the effector samples of one rigid step.

    Returns:
        (head, status): the new delay-line head; status 0 ok, 1 non-finite state.
    """
    m = rigid_substeps
    length = delay_buffer.shape[1]
    throttle = commands[sx.CMD_THROTTLE]
    held = scratch[ROW_HELD]
    # The spool's per-substep factors and (battery off) its target, once per control step.
    decay_up = math.exp(-dt / p["spool_up_time_constant_s"])
    decay_down = math.exp(-dt / p["spool_down_time_constant_s"])
    steady_target = rotor_speed_target(min(1.0, max(0.0, throttle)), p, 1.0)
    mis = misalignment(p)  # the stage rows' thrust axes share it
    for _ in range(substeps // m):
        update_held_air(x, held, wind_ned, gust_rates)
        for j in range(H_GUST_R + 1):
            scratch[ROW_HELD_MID, j] = held[j]
            scratch[ROW_HELD_END, j] = held[j]
        for k in range(m + 1):
            if k > 0:
                advance_actuators(x, commands, coeffs, delay_steps, delay_buffer, head, p, dt)
                head = (head + 1) % length
                advance_propulsion(
                    x, throttle, held[H_RHO], p, dt, decay_up, decay_down, steady_target
                )
            sample_effectors(x, p, trace, k)
        # Stage times 0, m dt / 2 and m dt: rows start, midpoint (a sample for even m, halfway
        # between two samples for odd m) and end.
        for r in range(3):
            k0, weight = 0, 0.0
            if r == 1:
                k0, weight = m // 2, 0.0 if m % 2 == 0 else 0.5
            elif r == 2:
                k0, weight = m - 1, 1.0
            set_held_effectors(scratch[ROW_HELD + r], p, trace, k0, weight, m, dt, mis)
        integrate_rigid(x, p, alpha_grid, mach_grid, table, gravity, m * dt, integrator, scratch)
    for j in range(sx.NX):
        if not math.isfinite(x[j]):
            return head, 1
    return head, 0
