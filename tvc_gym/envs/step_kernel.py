"""The env control step as one compiled call: actions, wind, physics, sensors, AHRS, observation.

``engine_step(ws, actions)`` runs, on the arrays of one ``workspace`` handle, exactly what the
standalone objects do one after the other (``map_actions``, ``WindField.advance``,
``Simulator.step``, ``Simulator.outputs`` for the IMU inputs, ``SensorSuite.measure``,
``AttitudeEstimator.update``, ``kernels.observe_rows``), calling the same kernels, so the env
equals the composition of the standalone physics bit for bit (tested). Large batches call the
threaded variant of every stage (``ws.parallel``), small ones the serial loops.

One call per step instead of seven saves the Python and argument-typing overhead that dominated
small batches (``docs/architecture.md``, "The env step").
"""

from __future__ import annotations

from tvc_gym.envs import actions as act
from tvc_gym.envs import kernels as kn
from tvc_gym.envs import layout as lay
from tvc_gym.physics import sensors_params as sp
from tvc_gym.physics._jit import jit
from tvc_gym.physics.atmosphere import G0
from tvc_gym.physics.estimator import estimate_parallel, estimate_serial, estimate_vehicle
from tvc_gym.physics.sensors import measure_parallel, measure_serial, measure_vehicle
from tvc_gym.physics.simulator import (
    O_ANGULAR_ACCEL,
    O_LOAD,
    _step_parallel,
    _step_serial,
    flight_output_row,
    flight_outputs_parallel,
    flight_outputs_serial,
)
from tvc_gym.physics.wind import advance_parallel, advance_serial

OK = -1
"""``engine_step``: every row advanced."""
WIND_GUARDED = -2
"""``engine_step``: advanced, and a turbulence filter is on its coarse-step guard (warn once)."""
SOURCE_TRUE, SOURCE_ESTIMATED, SOURCE_SENSORS = (kn.SOURCE_CODES[s] for s in
                                                 ("true", "estimated", "sensors"))  # fmt: skip


@jit
def _physics(ws):
    """Wind at the current state, then the simulator's control step (``Simulator.step``)."""
    guarded = 0
    if ws.has_wind:
        if ws.parallel:
            guarded = advance_parallel(
                ws.state, ws.wind_params, ws.wind_gusts, ws.wind_data, ws.wind_rng, ws.wind_dt,
                ws.wind_flags, ws.wind, ws.gust,
            )  # fmt: skip
        else:
            guarded = advance_serial(
                ws.state, ws.wind_params, ws.wind_gusts, ws.wind_data, ws.wind_rng, ws.wind_dt,
                ws.wind_flags, ws.wind, ws.gust,
            )  # fmt: skip
    if ws.parallel:
        _step_parallel(
            ws.state, ws.commands, ws.params, ws.alpha_grid, ws.mach_grid, ws.table, ws.coeffs,
            ws.delays, ws.buffers, ws.heads, ws.wind, ws.gust, ws.gravity, ws.dt, ws.substeps,
            ws.rigid_substeps, ws.integrator, ws.scratch, ws.trace, ws.diverged,
            ws.last_commands,
        )  # fmt: skip
    else:
        _step_serial(
            ws.state, ws.commands, ws.params, ws.alpha_grid, ws.mach_grid, ws.table, ws.coeffs,
            ws.delays, ws.buffers, ws.heads, ws.wind, ws.gust, ws.gravity, ws.dt, ws.substeps,
            ws.rigid_substeps, ws.integrator, ws.scratch, ws.trace, ws.diverged,
            ws.last_commands,
        )  # fmt: skip
    return guarded


@jit
def _sense(ws):
    """Sensors (and the AHRS) of every row after the physics step; fills ``ws.measured``."""
    if ws.parallel:
        flight_outputs_parallel(
            ws.state, ws.params, ws.alpha_grid, ws.mach_grid, ws.table, ws.wind, ws.gust,
            ws.gravity, ws.scratch, ws.flight,
        )  # fmt: skip
    else:
        flight_outputs_serial(
            ws.state, ws.params, ws.alpha_grid, ws.mach_grid, ws.table, ws.wind, ws.gust,
            ws.gravity, ws.scratch, ws.flight,
        )  # fmt: skip
    # Structref fields are read once into locals: each read is a reference-count round trip.
    n = ws.state.shape[0]
    flight, force, angular_accel = ws.flight, ws.specific_force, ws.angular_accel
    for i in range(n):
        _imu_inputs_row(i, flight, force, angular_accel)
    if ws.parallel:
        measure_parallel(
            ws.sensor_params, ws.sensor_dyn, ws.sensor_clock, ws.sensor_lines, ws.sensor_streams,
            ws.state, force, angular_accel, ws.wind, ws.raw,
        )  # fmt: skip
    else:
        measure_serial(
            ws.sensor_params, ws.sensor_dyn, ws.sensor_clock, ws.sensor_lines, ws.sensor_streams,
            ws.state, force, angular_accel, ws.wind, ws.raw,
        )  # fmt: skip
    estimated = ws.source == SOURCE_ESTIMATED
    if estimated:
        if ws.parallel:
            estimate_parallel(
                ws.est_params, ws.est_state, ws.est_cov, ws.est_work, ws.est_vec, ws.est_ready,
                ws.raw, ws.control_dt, ws.estimate,
            )  # fmt: skip
        else:
            estimate_serial(
                ws.est_params, ws.est_state, ws.est_cov, ws.est_work, ws.est_vec, ws.est_ready,
                ws.raw, ws.control_dt, ws.estimate,
            )  # fmt: skip
    m, raw, estimate = ws.measured, ws.raw, ws.estimate
    for i in range(n):
        _measured_row(i, estimated, raw, estimate, m)


@jit
def _imu_inputs_row(i, flight, force, angular_accel):
    """Row i of ``FlightOutputs.specific_force_body_m_s2`` and ``.angular_accel_body_rad_s2``."""
    for k in range(3):
        force[i, k] = flight[i, O_LOAD + k] * G0
        angular_accel[i, k] = flight[i, O_ANGULAR_ACCEL + k]


@jit
def _measured_row(i, estimated, raw, estimate, m):
    """The measured columns of row i (``sources``) from the sensor sample and the AHRS output."""
    m[i, lay.M_AIRSPEED] = raw[i, sp.O_CAS]
    m[i, lay.M_ALTITUDE] = raw[i, sp.O_BARO_ALTITUDE]
    for k in range(3):
        m[i, lay.M_ACCEL + k] = raw[i, sp.O_ACCEL + k]
        m[i, lay.M_MAG + k] = raw[i, sp.O_MAG + k]
        if not estimated:
            m[i, lay.M_OMEGA + k] = raw[i, sp.O_GYRO + k]
    if estimated:  # AttitudeEstimator.update's output row: q (0:4), omega (7:10)
        for k in range(4):
            m[i, lay.M_Q + k] = estimate[i, k]
        for k in range(3):
            m[i, lay.M_OMEGA + k] = estimate[i, 7 + k]


@jit
def _observe(ws):
    if ws.parallel:
        kn.observe_all_parallel(
            kn.MODE_STEP, ws.state, ws.wind, ws.measured, ws.clipped, ws.previous, ws.reference,
            ws.task, ws.steps, ws.diverged, ws.settings, ws.columns, ws.bounds, ws.features,
            ws.truth, ws.obs, ws.terms, ws.reward, ws.code, ws.truncated,
        )  # fmt: skip
    else:
        kn.observe_rows(
            ws.rows, kn.MODE_STEP, ws.state, ws.wind, ws.measured, ws.clipped, ws.previous,
            ws.reference, ws.task, ws.steps, ws.diverged, ws.settings, ws.columns, ws.bounds,
            ws.features, ws.truth, ws.obs, ws.terms, ws.reward, ws.code, ws.truncated,
        )  # fmt: skip


@jit
def engine_step(ws, actions):
    """One control step of every row of ``ws`` with (N, A) float64 ``actions``.

    Returns:
        The flat index ``i * A + j`` of the first non-finite action (nothing advanced), else
        ``OK`` or ``WIND_GUARDED``.
    """
    bad = act.map_actions(
        actions, ws.mode, ws.center, ws.low, ws.high, ws.roll_range, ws.params, ws.commands,
        ws.clipped,
    )  # fmt: skip
    if bad >= 0:
        return bad
    guarded = _physics(ws)
    if ws.source != SOURCE_TRUE:
        _sense(ws)
    _observe(ws)
    return WIND_GUARDED if guarded > 0 else OK


@jit
def reset_observation(ws, rows):
    """The observation of freshly reset ``rows`` (``kernels.observe_rows`` in reset mode).

    Sensor sources first take the first sensor sample of each reset row at its start state
    (t = 0; the others' sensors are not advanced) and, for ``estimated``, the AHRS (aligned at the
    start attitude by the reset) fuses it without propagation: the reset observation is what the
    flight computer measures at t = 0.
    """
    if ws.source != SOURCE_TRUE:
        estimated = ws.source == SOURCE_ESTIMATED
        state, flight, raw, estimate = ws.state, ws.flight, ws.raw, ws.estimate
        force, angular_accel = ws.specific_force, ws.angular_accel
        est_params = ws.est_params[0]
        for j in range(rows.shape[0]):
            i = rows[j]
            flight_output_row(
                i, state, ws.params, ws.alpha_grid, ws.mach_grid, ws.table, ws.wind, ws.gust,
                ws.gravity, ws.scratch, flight,
            )  # fmt: skip
            _imu_inputs_row(i, flight, force, angular_accel)
            measure_vehicle(
                i, ws.sensor_params, ws.sensor_dyn, ws.sensor_clock, ws.sensor_lines,
                ws.sensor_streams, state, force, angular_accel, ws.wind, raw,
            )  # fmt: skip
            if estimated:
                estimate_vehicle(
                    i, est_params, ws.est_state, ws.est_cov, ws.est_work, ws.est_vec,
                    ws.est_ready, raw, ws.control_dt, estimate,
                )  # fmt: skip
            _measured_row(i, estimated, raw, estimate, ws.measured)
    kn.observe_rows(
        rows, kn.MODE_RESET, ws.state, ws.wind, ws.measured, ws.clipped, ws.previous,
        ws.reference, ws.task, ws.steps, ws.diverged, ws.settings, ws.columns, ws.bounds,
        ws.features, ws.truth, ws.obs, ws.terms, ws.reward, ws.code, ws.truncated,
    )  # fmt: skip
