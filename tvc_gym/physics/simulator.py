"""Batched open-loop simulator: N vehicles, K physics substeps per control step.

``Simulator`` owns the arrays (state, per-vehicle parameters, delay lines, scratch) and calls the
compiled kernels of ``tvc_gym.physics.model`` once per control step. The single vehicle is the
``N = 1`` case of the same code. Small batches run a serial kernel (no thread start-up cost), large
ones a ``prange`` kernel over vehicles; both give identical results, vehicle by vehicle.

Example:
    >>> from tvc_gym.vehicle import load_vehicle
    >>> sim = Simulator(load_vehicle("tvc_av"), num_vehicles=4)
    >>> sim.reset(position_ned=(0.0, 0.0, -50.0), velocity_body=(15.0, 0.0, 0.0), throttle=0.6)
    >>> commands = sim.hold_commands()  # (4, 7): six servo angles [rad] + throttle
    >>> sim.step(commands)
    >>> sim.outputs().airspeed_m_s.shape
    (4,)
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numba
import numpy as np

from tvc_gym.physics import model
from tvc_gym.physics import state as sx
from tvc_gym.physics.actuators import discretize_servos, servo_delay_steps, servo_discretization
from tvc_gym.physics.aero import air_data
from tvc_gym.physics.atmosphere import (
    G0,
    calibrated_airspeed_scalar,
    impact_pressure_scalar,
)
from tvc_gym.physics.frames import euler_zyx_from_quaternion_scalar, rotate_ned_to_body
from tvc_gym.physics.integrators import integrator_id
from tvc_gym.physics.jit import (
    PARALLEL_MIN_VEHICLES,
    jit,
    jit_no_refcount,
    jit_parallel,
    jit_parallel_no_refcount,
)
from tvc_gym.physics.params import PARAMS_DTYPE
from tvc_gym.physics.propulsion import rotor_speed_target

if TYPE_CHECKING:
    from tvc_gym.physics.wind.field import WindField


@jit
def _commands_finite(commands):
    for i in range(commands.shape[0]):
        for j in range(commands.shape[1]):
            if not math.isfinite(commands[i, j]):
                return False
    return True


@jit
def _copy_2d(source, target):
    """``target[:] = source`` for 2-D arrays, element by element.

    A slice assignment would need numba's runtime, which the drivers below run without.
    """
    for i in range(source.shape[0]):
        for j in range(source.shape[1]):
            target[i, j] = source[i, j]


@jit_no_refcount
def _step_serial(
    state, commands, params, alpha, mach, table, coeffs, delays, buffers, heads, wind, gust,
    gravity, dt, substeps, rigid_substeps, integrator, scratch, trace, status, last_commands,
):  # fmt: skip
    if not _commands_finite(commands):
        return -1
    _copy_2d(commands, last_commands)
    diverged = 0
    for i in range(state.shape[0]):
        heads[i], status[i] = model.advance_vehicle(
            state[i], commands[i], params[i], alpha, mach, table, coeffs[i], delays[i],
            buffers[i], heads[i], wind[i], gust[i], gravity, dt, substeps, rigid_substeps,
            integrator, scratch[i], trace[i],
        )  # fmt: skip
        diverged += status[i]
    return diverged


@jit_parallel_no_refcount
def _step_parallel(
    state, commands, params, alpha, mach, table, coeffs, delays, buffers, heads, wind, gust,
    gravity, dt, substeps, rigid_substeps, integrator, scratch, trace, status, last_commands,
):  # fmt: skip
    if not _commands_finite(commands):
        return -1
    _copy_2d(commands, last_commands)
    for i in numba.prange(state.shape[0]):
        heads[i], status[i] = model.advance_vehicle(
            state[i], commands[i], params[i], alpha, mach, table, coeffs[i], delays[i],
            buffers[i], heads[i], wind[i], gust[i], gravity, dt, substeps, rigid_substeps,
            integrator, scratch[i], trace[i],
        )  # fmt: skip
    diverged = 0
    for i in range(state.shape[0]):  # (an array reduction would allocate)
        diverged += status[i]
    return diverged


class FlightOutputs(NamedTuple):
    """Derived flight quantities of every vehicle, each an array of shape (N,) unless noted."""

    time_s: float
    altitude_m: np.ndarray  # above the NED origin's datum (= -position_d)
    airspeed_m_s: np.ndarray  # true airspeed
    calibrated_airspeed_m_s: np.ndarray
    mach: np.ndarray
    dynamic_pressure_pa: np.ndarray
    alpha_rad: np.ndarray  # atan2(w, u), air-relative
    beta_rad: np.ndarray  # asin(v / V)
    alpha_total_rad: np.ndarray
    euler_rad: np.ndarray  # (N, 3) roll, pitch, yaw (ZYX)
    thrust_n: np.ndarray
    gimbal_rad: np.ndarray  # (N, 2) achieved pitch, yaw (after the gimbal limit)
    canard_rad: np.ndarray  # (N, 4) achieved canard angles
    load_factor_body: np.ndarray  # (N, 3) specific force / g0, body axes
    load_factor: np.ndarray  # -n_z: +1 in level flight on a wing-like lift
    specific_force_body_m_s2: np.ndarray  # (N, 3) non-gravitational force / mass (what an
    # accelerometer at the CG senses)
    angular_accel_body_rad_s2: np.ndarray  # (N, 3) d(omega_body)/dt


# Columns of the (N, NOUT_FLIGHT) array of ``flight_outputs`` (``FlightOutputs`` is built on it).
O_ALTITUDE, O_AIRSPEED, O_CAS, O_MACH, O_QBAR, O_ALPHA, O_BETA, O_ALPHA_TOTAL = range(8)
O_EULER = 8  # 3: roll, pitch, yaw
O_THRUST = 11
O_GIMBAL = 12  # 2: pitch, yaw
O_LOAD = 14  # 3: specific force / g0, body axes
O_ANGULAR_ACCEL = 17  # 3: d(omega_body)/dt
NOUT_FLIGHT = 20


@jit
def _forces_row(i, state, params, alpha, mach, table, wind, gust, gravity, scratch):
    """Vehicle ``i``'s force model at its state, its effectors held where they are.

    Returns:
        (static pressure [Pa], gimbal pitch, yaw [rad] after the limit, non-gravitational body
        force fx, fy, fz [N], thrust [N]); the rigid-body derivative is left in ``scratch[i, 0]``
        (its angular acceleration in the omega rows).
    """
    x = state[i]
    held = scratch[i, 5]
    pressure, pitch, yaw = model.set_held_from_state(
        x, held, params[i], wind[i], gust[i], 0.0, 0.0, 0.0
    )
    fx, fy, fz, thrust = model.full_derivative(
        x, held, params[i], alpha, mach, table, gravity, scratch[i, 0]
    )
    return pressure, pitch, yaw, fx, fy, fz, thrust


@jit
def imu_inputs_row(i, state, params, alpha, mach, table, wind, gust, gravity, scratch, force,
                   angular_accel):  # fmt: skip
    """Row i of ``FlightOutputs.specific_force_body_m_s2`` and ``.angular_accel_body_rad_s2``.

    The same numbers as ``flight_output_row``'s ``O_LOAD`` (times g0) and ``O_ANGULAR_ACCEL``
    columns, without the air data and Euler angles nothing downstream of an IMU needs.

    Returns:
        (static pressure [Pa], speed of sound [m/s]) at the vehicle, which the force model
        evaluated (``sensors.air_at``'s numbers, for ``measure_vehicle``).
    """
    pressure, _, _, fx, fy, fz, _ = _forces_row(
        i, state, params, alpha, mach, table, wind, gust, gravity, scratch
    )
    weight = params[i]["mass_kg"] * G0
    rates = scratch[i, 0]
    force[i, 0] = fx / weight * G0
    force[i, 1] = fy / weight * G0
    force[i, 2] = fz / weight * G0
    angular_accel[i, 0] = rates[sx.OMEGA_P]
    angular_accel[i, 1] = rates[sx.OMEGA_Q]
    angular_accel[i, 2] = rates[sx.OMEGA_R]
    return pressure, scratch[i, 5, model.H_SOUND]


@jit
def flight_output_row(i, state, params, alpha, mach, table, wind, gust, gravity, scratch, out):
    """Vehicle ``i``'s derived flight quantities into ``out[i]`` (columns ``O_*``)."""
    x = state[i]
    p = params[i]
    pressure, pitch, yaw, fx, fy, fz, thrust = _forces_row(
        i, state, params, alpha, mach, table, wind, gust, gravity, scratch
    )
    held = scratch[i, 5]
    rates = scratch[i, 0]
    wn, we, wd = rotate_ned_to_body(
        x[sx.Q0], x[sx.Q1], x[sx.Q2], x[sx.Q3], wind[i, 0], wind[i, 1], wind[i, 2]
    )
    airspeed, alpha_t, _, alpha_r, beta_r = air_data(
        x[sx.VEL_U] - wn, x[sx.VEL_V] - we, x[sx.VEL_W] - wd
    )
    rho = held[model.H_RHO]
    mach_number = airspeed / held[model.H_SOUND]
    roll, pitch_angle, yaw_angle = euler_zyx_from_quaternion_scalar(
        x[sx.Q0], x[sx.Q1], x[sx.Q2], x[sx.Q3]
    )
    weight = p["mass_kg"] * G0
    row = out[i]
    row[O_ALTITUDE] = -x[sx.POS_D]
    row[O_AIRSPEED] = airspeed
    row[O_CAS] = calibrated_airspeed_scalar(impact_pressure_scalar(pressure, mach_number))
    row[O_MACH] = mach_number
    row[O_QBAR] = 0.5 * rho * airspeed * airspeed
    row[O_ALPHA] = alpha_r
    row[O_BETA] = beta_r
    row[O_ALPHA_TOTAL] = alpha_t
    row[O_EULER] = roll
    row[O_EULER + 1] = pitch_angle
    row[O_EULER + 2] = yaw_angle
    row[O_THRUST] = thrust
    row[O_GIMBAL] = pitch
    row[O_GIMBAL + 1] = yaw
    row[O_LOAD] = fx / weight
    row[O_LOAD + 1] = fy / weight
    row[O_LOAD + 2] = fz / weight
    row[O_ANGULAR_ACCEL] = rates[sx.OMEGA_P]
    row[O_ANGULAR_ACCEL + 1] = rates[sx.OMEGA_Q]
    row[O_ANGULAR_ACCEL + 2] = rates[sx.OMEGA_R]


@jit
def flight_outputs_serial(state, params, alpha, mach, table, wind, gust, gravity, scratch, out):
    """``flight_output_row`` for every vehicle."""
    for i in range(state.shape[0]):
        flight_output_row(i, state, params, alpha, mach, table, wind, gust, gravity, scratch, out)


@jit_parallel
def flight_outputs_parallel(state, params, alpha, mach, table, wind, gust, gravity, scratch, out):
    """``flight_output_row`` for every vehicle, threaded (same results, vehicle by vehicle)."""
    for k in numba.prange(state.shape[0]):
        flight_output_row(
            np.int64(k), state, params, alpha, mach, table, wind, gust, gravity, scratch, out
        )


class SimulatorArrays(NamedTuple):
    """The arrays and constants ``Simulator.step``'s kernel takes (``Simulator.kernel_arrays``).

    Every array is the simulator's own (not a copy): a kernel that writes them advances the
    simulator. ``set_params`` reallocates ``coeffs``, ``delays``, ``buffers`` and ``heads``, so
    a holder of these arrays must fetch them again after it.

    Attributes:
        state: (N, NX) float64 state (``tvc_gym.physics.state`` layout).
        params: (N,) ``PARAMS_DTYPE`` per-vehicle records.
        alpha_grid: (A,) total angle-of-attack breakpoints of the aero tables [rad].
        mach_grid: (M,) Mach breakpoints of the aero tables.
        table: (A, M, C) aero coefficient tables (``tvc_gym.physics.aero``).
        coeffs: (N, 6, 6) per-vehicle exact servo discretization (``servo_discretization``).
        delays: (N, 6) int64 servo transport delays [substeps].
        buffers: (N, 6, L) servo delay lines [rad].
        heads: (N,) int64 delay-line write positions.
        commands: (N, 7) the held commands: six servo angles [rad], throttle [0, 1].
        wind: (N, 3) air-mass velocity at each vehicle, NED [m/s].
        gust: (N, 3) gust angular rates, body axes [rad/s].
        gravity: gravitational acceleration along +z NED [m/s^2].
        dt: physics substep [s].
        substeps: physics substeps per control step.
        rigid_substeps: physics substeps per rigid-body integration step.
        integrator: ``integrators.integrator_id`` of the integrator.
        scratch: (N, SCRATCH_ROWS, W) per-vehicle scratch of the step.
        trace: (N, NE, rigid_substeps + 1) per-vehicle effector samples of a step.
        diverged: (N,) int64, 1 where the state became non-finite.
    """

    state: np.ndarray
    params: np.ndarray
    alpha_grid: np.ndarray
    mach_grid: np.ndarray
    table: np.ndarray
    coeffs: np.ndarray
    delays: np.ndarray
    buffers: np.ndarray
    heads: np.ndarray
    commands: np.ndarray
    wind: np.ndarray
    gust: np.ndarray
    gravity: float
    dt: float
    substeps: int
    rigid_substeps: int
    integrator: int
    scratch: np.ndarray
    trace: np.ndarray
    diverged: np.ndarray


class Simulator:
    """N TVC vehicles integrated in lock-step, open loop.

    Args:
        vehicle: a ``tvc_gym.vehicle.Vehicle`` (its aerodynamic tables are shared by the batch).
        num_vehicles: batch size N >= 1.
        dt_s: physics step [s] of the servo, spool and battery models (default 2 ms, 500 Hz).
        substeps: physics steps per ``step`` call (default 5: a 100 Hz control step).
        integrator: ``"rk4"`` (default) or ``"euler"`` (the paper's Simulink choice; use
            ``dt_s=0.01, substeps=1`` to reproduce it).
        gravity_m_s2: gravitational acceleration along +z NED.
        params: optional (N,) array of ``PARAMS_DTYPE`` records (e.g. randomized vehicles);
            default: N copies of ``vehicle.params``.
        rigid_substeps: physics steps per rigid-body integration step, dividing ``substeps``
            (default: all of them, one RK4 step per control step; 1 integrates the rigid body
            every ``dt_s``, 2.8x slower and ~15x more accurate: see ``model`` for the figures).
            The rigid step ``rigid_substeps * dt_s`` may not exceed 0.05 s.
        wind: optional ``tvc_gym.physics.wind.field.WindField`` for the same N and control
            step. Each ``step`` first has it fill ``wind_ned_m_s`` and
            ``gust_rates_body_rad_s`` at the current state; without it those arrays keep
            whatever the caller puts there (zeros: still air).
        parallel: run the threaded (``prange``) driver; default (None) from N
            (``N >= jit.PARALLEL_MIN_VEHICLES``). Both drivers give identical results; the
            choice is for measurements (``benchmarks/bench_wind.py``).

    The wind is held over the substeps of a control step (zero-order hold of exact samples).
    That is adequate: only the part of the gust spectrum above the control Nyquist frequency
    (50 Hz at 100 Hz) is folded and held, and that part is small for the linear gusts (Dryden w:
    a fraction ``3 V / (pi L_w w_N)`` of the variance, 0.1 % at 50 m and 20 m/s, 4 % at the 10 ft
    floor and 40 m/s) and far above the airframe's response; see docs/wind.md.

    Commands, given to ``step`` as an (N, 7) float64 array, are the six servo angle commands [rad]
    in ``state.SERVO_NAMES`` order and the throttle in [0, 1] (clipped). They are held over the
    substeps and pass through the servo and spool dynamics. Non-finite commands raise ValueError
    before anything advances.
    """

    def __init__(
        self,
        vehicle,
        num_vehicles: int = 1,
        *,
        dt_s: float = 0.002,
        substeps: int = 5,
        integrator: str = "rk4",
        gravity_m_s2: float = G0,
        params: np.ndarray | None = None,
        rigid_substeps: int | None = None,
        wind: WindField | None = None,
        parallel: bool | None = None,
    ) -> None:
        if int(num_vehicles) != num_vehicles or num_vehicles < 1:
            raise ValueError(f"num_vehicles must be an integer >= 1, got {num_vehicles}")
        if not (math.isfinite(dt_s) and 0.0 < dt_s <= 0.05):
            raise ValueError(f"dt_s must be in (0, 0.05] s, got {dt_s}")
        if int(substeps) != substeps or substeps < 1:
            raise ValueError(f"substeps must be an integer >= 1, got {substeps}")
        rigid_substeps = substeps if rigid_substeps is None else rigid_substeps
        if int(rigid_substeps) != rigid_substeps or rigid_substeps < 1 or substeps % rigid_substeps:
            raise ValueError(
                f"rigid_substeps must be an integer >= 1 dividing substeps={substeps}, "
                f"got {rigid_substeps}"
            )
        if rigid_substeps * dt_s > 0.05 + 1e-12:
            raise ValueError(
                f"the rigid-body step rigid_substeps * dt_s must be <= 0.05 s, "
                f"got {rigid_substeps} * {dt_s} s"
            )
        if not (math.isfinite(gravity_m_s2) and gravity_m_s2 >= 0.0):
            raise ValueError(f"gravity_m_s2 must be finite and >= 0, got {gravity_m_s2}")
        self.vehicle = vehicle
        self.num_vehicles = int(num_vehicles)
        self.dt_s = float(dt_s)
        self.substeps = int(substeps)
        self.rigid_substeps = int(rigid_substeps)
        self.integrator = integrator
        self._integrator_id = integrator_id(integrator)
        self.gravity_m_s2 = float(gravity_m_s2)
        tables = vehicle.aero
        self._alpha = tables.alpha_rad
        self._mach = tables.mach
        self._table = tables.coefficients
        n = self.num_vehicles
        self.state = np.zeros((n, sx.NX))
        self.wind_ned_m_s = np.zeros((n, 3))
        self.gust_rates_body_rad_s = np.zeros((n, 3))
        self.diverged = np.zeros(n, dtype=np.int64)
        self._scratch = np.zeros((n, model.SCRATCH_ROWS, max(sx.NX_RIGID, model.NH)))
        self._commands = np.zeros((n, sx.NU))
        self._trace = np.zeros((n, model.NE, self.rigid_substeps + 1))
        threaded = n >= PARALLEL_MIN_VEHICLES if parallel is None else bool(parallel)
        self._kernel = _step_parallel if threaded else _step_serial
        self._outputs_kernel = flight_outputs_parallel if threaded else flight_outputs_serial
        self.time_s = 0.0
        if wind is not None:
            if wind.num_vehicles != n:
                raise ValueError(f"wind has {wind.num_vehicles} vehicles, the simulator {n}")
            if abs(wind.control_dt_s - self.dt_s * self.substeps) > 1e-12:
                raise ValueError(
                    f"wind.control_dt_s = {wind.control_dt_s} s must equal dt_s * substeps = "
                    f"{self.dt_s * self.substeps} s"
                )
        self.wind = wind
        self.set_params(vehicle.batch(n) if params is None else params)

    @property
    def control_dt_s(self) -> float:
        """Duration of one ``step`` call [s]."""
        return self.dt_s * self.substeps

    def set_params(self, params: np.ndarray) -> None:
        """Replace the per-vehicle parameters (e.g. after randomization); derived arrays follow."""
        params = np.ascontiguousarray(params)
        if params.dtype != PARAMS_DTYPE or params.shape != (self.num_vehicles,):
            raise ValueError(
                f"params must be a ({self.num_vehicles},) array of PARAMS_DTYPE, "
                f"got shape {params.shape} dtype {params.dtype}"
            )
        self.params = params
        self._coeffs = servo_discretization(params, self.dt_s)
        self._delays = servo_delay_steps(params, self.dt_s)
        length = int(self._delays.max()) + 1
        self._buffers = np.zeros((self.num_vehicles, sx.NUM_SERVOS, length))
        self._heads = np.zeros(self.num_vehicles, dtype=np.int64)

    def set_rows(self, rows: np.ndarray, params: np.ndarray, *, servo_dynamics: bool) -> None:
        """Replace the records of ``rows`` in place (an env reset of randomized vehicles).

        Unlike ``set_params`` nothing is reallocated and nothing is checked beyond the shapes:
        the records must come from a validated set (e.g. a randomization whose servo parameters
        were checked with ``servo_discretization`` and whose delays do not vary).

        Args:
            rows: (k,) int64 distinct vehicle indices.
            params: (k,) ``PARAMS_DTYPE`` records for them.
            servo_dynamics: re-derive the servo discretization of ``rows`` (``coeffs``) from the
                new records; False keeps it (the records' servo dynamics are the old ones).
        """
        if params.dtype != PARAMS_DTYPE or params.shape != rows.shape:
            raise ValueError(
                f"params must be a {rows.shape} array of PARAMS_DTYPE, "
                f"got shape {params.shape} dtype {params.dtype}"
            )
        self.params[rows] = params
        if servo_dynamics:
            coeffs = np.empty((rows.size, sx.NUM_SERVOS, 6))
            discretize_servos(params, self.dt_s, coeffs)
            self._coeffs[rows] = coeffs

    def kernel_arrays(self) -> SimulatorArrays:
        """The simulator's own arrays and constants, as its step kernel takes them.

        For a caller that runs the per-vehicle step kernels itself (the env engine's one-call
        step, ``tvc_gym.envs.engine_step``); fetch them again after ``set_params``.
        """
        return SimulatorArrays(
            self.state, self.params, self._alpha, self._mach, self._table, self._coeffs,
            self._delays, self._buffers, self._heads, self._commands, self.wind_ned_m_s,
            self.gust_rates_body_rad_s, self.gravity_m_s2, self.dt_s, self.substeps,
            self.rigid_substeps, self._integrator_id, self._scratch, self._trace, self.diverged,
        )  # fmt: skip

    def hold_commands(self) -> np.ndarray:
        """Commands that hold the current servo positions and throttle: an (N, 7) array copy."""
        return self._commands.copy()

    def reset(
        self,
        *,
        position_ned=(0.0, 0.0, -100.0),
        velocity_body=(0.0, 0.0, 0.0),
        q_body_to_ned=(1.0, 0.0, 0.0, 0.0),
        omega_body=(0.0, 0.0, 0.0),
        throttle=0.0,
        servo_rad=(0.0,) * sx.NUM_SERVOS,
    ) -> None:
        """Set a consistent initial state for every vehicle (arguments broadcast over N).

        The rotor starts at the steady speed of ``throttle``, the servos at rest at ``servo_rad``
        (inside their limits) with their delay lines filled with that command, the battery full.

        Args:
            position_ned: (3,) or (N, 3) [m].
            velocity_body: (3,) or (N, 3) [m/s], ground-relative, body axes.
            q_body_to_ned: (4,) or (N, 4), normalized here (must be nonzero).
            omega_body: (3,) or (N, 3) [rad/s].
            throttle: scalar or (N,) in [0, 1].
            servo_rad: (6,) or (N, 6) servo angles [rad].
        """
        n = self.num_vehicles
        pos = _broadcast("position_ned", position_ned, (n, 3))
        vel = _broadcast("velocity_body", velocity_body, (n, 3))
        quat = _broadcast("q_body_to_ned", q_body_to_ned, (n, 4))
        omega = _broadcast("omega_body", omega_body, (n, 3))
        thr = _broadcast("throttle", throttle, (n,))
        servo = _broadcast("servo_rad", servo_rad, (n, sx.NUM_SERVOS))
        norm = np.linalg.norm(quat, axis=1)
        if np.any(norm < 1e-9):
            raise ValueError("q_body_to_ned must be a nonzero quaternion")
        if np.any((thr < 0.0) | (thr > 1.0)):
            raise ValueError(f"throttle must be in [0, 1], got {thr}")
        servo = np.clip(servo, self.params["servo_min_rad"], self.params["servo_max_rad"])
        self.state[:] = 0.0
        self.state[:, sx.POSITION_NED] = pos
        self.state[:, sx.VELOCITY_BODY] = vel
        self.state[:, sx.Q_BODY_TO_NED] = quat / norm[:, None]
        self.state[:, sx.OMEGA_BODY] = omega
        self.state[:, sx.ROTOR_SPEED] = [
            rotor_speed_target(float(t), p, 1.0) for t, p in zip(thr, self.params, strict=True)
        ]
        self.state[:, sx.SERVO_POSITION] = servo
        self.state[:, sx.SERVO_OUTPUT] = servo + self.params["servo_bias_rad"]
        self._buffers[:] = servo[:, :, None]
        self._heads[:] = 0
        self._commands[:, : sx.NUM_SERVOS] = servo
        self._commands[:, sx.CMD_THROTTLE] = thr
        self.diverged[:] = 0
        self.time_s = 0.0

    def step(self, commands: np.ndarray) -> None:
        """Advance every vehicle by one control step (``substeps`` physics steps).

        Args:
            commands: (N, 7) float64: servo angle commands [rad] (``state.SERVO_NAMES`` order)
                and throttle [0, 1], held over the control step.

        Raises:
            ValueError: wrong shape, or a NaN/inf command (nothing is advanced).

        Vehicles whose state became non-finite are flagged in ``self.diverged`` (1).
        """
        if commands.shape != self._commands.shape or commands.dtype != np.float64:
            commands = np.ascontiguousarray(commands, dtype=np.float64)
            if commands.shape != self._commands.shape:
                raise ValueError(
                    f"commands must have shape {self._commands.shape}, got {commands.shape}"
                )
        if self.wind is not None:
            if not _commands_finite(commands):  # nothing advances, the wind included
                raise ValueError("commands contain NaN or inf; nothing was advanced")
            self.wind.advance(self.state, self.wind_ned_m_s, self.gust_rates_body_rad_s)
        result = self._kernel(
            self.state, commands, self.params, self._alpha, self._mach, self._table,
            self._coeffs, self._delays, self._buffers, self._heads, self.wind_ned_m_s,
            self.gust_rates_body_rad_s, self.gravity_m_s2, self.dt_s, self.substeps,
            self.rigid_substeps, self._integrator_id, self._scratch, self._trace, self.diverged,
            self._commands,
        )  # fmt: skip
        if result < 0:
            raise ValueError("commands contain NaN or inf; nothing was advanced")
        self.time_s += self.dt_s * self.substeps

    def outputs(self) -> FlightOutputs:
        """Derived flight quantities at the current state (alpha, beta, CAS, Mach, load factor)."""
        out = np.empty((self.num_vehicles, NOUT_FLIGHT))
        self._outputs_kernel(
            self.state, self.params, self._alpha, self._mach, self._table, self.wind_ned_m_s,
            self.gust_rates_body_rad_s, self.gravity_m_s2, self._scratch, out,
        )  # fmt: skip
        load = out[:, O_LOAD : O_LOAD + 3]
        return FlightOutputs(
            time_s=self.time_s,
            altitude_m=out[:, O_ALTITUDE],
            airspeed_m_s=out[:, O_AIRSPEED],
            calibrated_airspeed_m_s=out[:, O_CAS],
            mach=out[:, O_MACH],
            dynamic_pressure_pa=out[:, O_QBAR],
            alpha_rad=out[:, O_ALPHA],
            beta_rad=out[:, O_BETA],
            alpha_total_rad=out[:, O_ALPHA_TOTAL],
            euler_rad=out[:, O_EULER : O_EULER + 3],
            thrust_n=out[:, O_THRUST],
            gimbal_rad=out[:, O_GIMBAL : O_GIMBAL + 2],
            canard_rad=self.state[:, sx.SERVO_OUTPUT][:, sx.SERVO_CANARD0 :].copy(),
            load_factor_body=load,
            load_factor=-out[:, O_LOAD + 2],
            specific_force_body_m_s2=load * G0,
            angular_accel_body_rad_s2=out[:, O_ANGULAR_ACCEL : O_ANGULAR_ACCEL + 3],
        )


def _broadcast(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    try:
        arr = np.broadcast_to(arr, shape).copy()
    except ValueError:
        raise ValueError(f"{name} must broadcast to {shape}, got shape {arr.shape}") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value}")
    return arr
