"""The env control step as one compiled call: actions, wind, physics, sensors, AHRS, observation.

``engine_step(ws, actions)`` runs, on the arrays of one ``workspace`` handle, exactly what the
standalone objects do one after the other (``map_actions``, ``WindField.advance``,
``Simulator.step``, the IMU inputs of ``Simulator.outputs``, ``SensorSuite.measure``,
``AttitudeEstimator.update``, ``observe.observe_rows``), calling the same per-vehicle kernels, so
the env equals the composition of the standalone physics bit for bit (tested).

After the action map, every stage runs vehicle by vehicle (``_vehicles``): one vehicle's wind,
physics, sensors, AHRS and observation back to back while its arrays are in cache, in one loop
over the batch: serial for small batches, threaded (``prange``) for large ones (``ws.parallel``).
The vehicles are independent, so the order changes nothing; one loop instead of one per stage
saves the threads' wake-ups and the second pass over ~5 kB per vehicle (docs/architecture.md,
"The env step").
"""

from __future__ import annotations

import types

import numba
import numpy as np

from tvc_gym.envs import actions as act
from tvc_gym.envs import layout as lay
from tvc_gym.envs import observe as kn
from tvc_gym.physics.jit import jit, jit_no_refcount, jit_parallel_no_refcount
from tvc_gym.physics.model import advance_vehicle
from tvc_gym.physics.sensing import params as sp
from tvc_gym.physics.sensing.estimator import estimate_vehicle
from tvc_gym.physics.sensing.suite import measure_vehicle
from tvc_gym.physics.simulator import imu_inputs_row
from tvc_gym.physics.wind.field import wind_vehicle

OK = -1
"""``engine_step``: every row advanced."""
WIND_GUARDED = -2
"""``engine_step``: advanced, and a turbulence filter is on its coarse-step guard (warn once)."""
SOURCE_TRUE, SOURCE_ESTIMATED, SOURCE_SENSORS = (kn.SOURCE_CODES[s] for s in
                                                 ("true", "estimated", "sensors"))  # fmt: skip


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
def _copy_row(i, obs, reward, terms, state, code, truncated, out_obs, out_reward, out_terms,
              out_state, out_code, out_truncated):  # fmt: skip
    """Row i of the step's outputs into the ``out_*`` arrays."""
    for j in range(obs.shape[1]):
        out_obs[i, j] = obs[i, j]
    for j in range(terms.shape[1]):
        out_terms[i, j] = terms[i, j]
    for j in range(state.shape[1]):
        out_state[i, j] = state[i, j]
    out_reward[i] = reward[i]
    out_code[i] = code[i]
    out_truncated[i] = truncated[i]


def _vehicles(
    has_wind, source, state, commands, params, alpha, mach, table, coeffs, delays, buffers,
    heads, wind, gust, gravity, dt, substeps, rigid_substeps, integrator, scratch, trace,
    diverged, wind_params, wind_gusts, wind_data, wind_rng, wind_dt, wind_flags, sensor_params,
    sensor_dyn, sensor_clock, sensor_lines, sensor_streams, force, angular_accel, raw,
    est_params, est_state, est_cov, est_work, est_vec, est_ready, control_dt, estimate,
    measured, clipped, previous, reference, task, steps, settings, columns, bounds, features,
    truth, obs, terms, reward, code, truncated, copy_out, out_obs, out_reward, out_terms,
    out_state, out_code, out_truncated,
):  # fmt: skip
    """Wind, physics, sensors, AHRS and observation of every vehicle (module docstring).

    The arguments are the ``workspace`` fields of the same names (``_arguments``). With
    ``copy_out``, each vehicle's observation, reward, reward terms, state, termination code and
    truncation flag are also copied into the ``out_*`` arrays (a caller's fresh arrays,
    ``set_outputs``) while its rows are in cache. Compiled twice from this one source, without
    reference counting (``physics.jit``; nothing here allocates): ``_vehicles_serial``
    (``prange`` is ``range`` there) and ``_vehicles_parallel``.

    Returns:
        How many vehicles' turbulence filters are on their coarse-step guard.
    """
    sensing = source != SOURCE_TRUE
    estimated = source == SOURCE_ESTIMATED
    for k in numba.prange(state.shape[0]):
        i = np.int64(k)  # prange counts in uint64: the same index type in both variants
        if has_wind:  # WindField.advance at the current state
            wind_vehicle(
                state[i], wind_params[i], wind_gusts[i], wind_data[i], wind_rng, i, wind_dt,
                wind_flags[i], wind[i], gust[i],
            )  # fmt: skip
        heads[i], diverged[i] = advance_vehicle(  # Simulator.step
            state[i], commands[i], params[i], alpha, mach, table, coeffs[i], delays[i],
            buffers[i], heads[i], wind[i], gust[i], gravity, dt, substeps, rigid_substeps,
            integrator, scratch[i], trace[i],
        )  # fmt: skip
        if sensing:  # SensorSuite.measure, then AttitudeEstimator.update
            pressure, sound = imu_inputs_row(
                i, state, params, alpha, mach, table, wind, gust, gravity, scratch, force,
                angular_accel,
            )  # fmt: skip
            measure_vehicle(
                i, sensor_params, sensor_dyn, sensor_clock, sensor_lines, sensor_streams, state,
                force, angular_accel, wind, pressure, sound, raw,
            )  # fmt: skip
            if estimated:
                estimate_vehicle(
                    i, est_params[0], est_state, est_cov, est_work, est_vec, est_ready, raw,
                    control_dt, estimate, False,
                )  # fmt: skip
            _measured_row(i, estimated, raw, estimate, measured)
        kn.observe_row(
            i, kn.MODE_STEP, state, wind, measured, clipped, previous, reference, task, steps,
            diverged, settings, columns, bounds, features, truth, obs, terms, reward, code,
            truncated,
        )  # fmt: skip
        if copy_out:
            _copy_row(i, obs, reward, terms, state, code, truncated, out_obs, out_reward,
                      out_terms, out_state, out_code, out_truncated)  # fmt: skip
    guarded = 0
    if has_wind:
        for i in range(state.shape[0]):
            guarded += wind_flags[i, 1]
    return guarded


def _variant(name: str):
    """A copy of ``_vehicles`` named ``name`` (numba caches each variant under its own name)."""
    fn = types.FunctionType(_vehicles.__code__, _vehicles.__globals__, name)
    fn.__qualname__ = name
    fn.__doc__ = _vehicles.__doc__
    return fn


_vehicles_serial = jit_no_refcount(_variant("_vehicles_serial"))
_vehicles_parallel = jit_parallel_no_refcount(_variant("_vehicles_parallel"))


@jit
def _arguments(ws):
    """``_vehicles``' arguments: the handle's fields, read once (each read is a refcount trip)."""
    return (
        ws.has_wind, ws.source, ws.state, ws.commands, ws.params, ws.alpha_grid, ws.mach_grid,
        ws.table, ws.coeffs, ws.delays, ws.buffers, ws.heads, ws.wind, ws.gust, ws.gravity,
        ws.dt, ws.substeps, ws.rigid_substeps, ws.integrator, ws.scratch, ws.trace,
        ws.diverged, ws.wind_params, ws.wind_gusts, ws.wind_data, ws.wind_rng, ws.wind_dt,
        ws.wind_flags, ws.sensor_params, ws.sensor_dyn, ws.sensor_clock, ws.sensor_lines,
        ws.sensor_streams, ws.specific_force, ws.angular_accel, ws.raw, ws.est_params,
        ws.est_state, ws.est_cov, ws.est_work, ws.est_vec, ws.est_ready, ws.control_dt,
        ws.estimate, ws.measured, ws.clipped, ws.previous, ws.reference, ws.task, ws.steps,
        ws.settings, ws.columns, ws.bounds, ws.features, ws.truth, ws.obs, ws.terms, ws.reward,
        ws.code, ws.truncated, ws.copy_out, ws.out_obs, ws.out_reward, ws.out_terms,
        ws.out_state, ws.out_code, ws.out_truncated,
    )  # fmt: skip


@jit
def engine_step(ws, actions):
    """One control step of every row of ``ws`` with (N, A) float64 ``actions``.

    With ``ws.copy_out`` (``set_outputs``), each row's observation, reward, reward terms,
    state, termination code and truncation flag are also written into the ``ws.out_*`` arrays.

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
    if ws.parallel:
        guarded = _vehicles_parallel(*_arguments(ws))
    else:
        guarded = _vehicles_serial(*_arguments(ws))
    return WIND_GUARDED if guarded > 0 else OK


@jit
def set_outputs(ws, copy_out, obs, reward, terms, state, code, truncated):
    """Point ``ws``'s step outputs (``ws.out_*``) at these arrays; ``copy_out`` turns them on.

    The vector env gives every step fresh arrays of the engine's shapes, which the vehicle loop
    fills while each row is in cache: that saves a serial copy of every output after the step.
    A separate call, not arguments of ``engine_step``: that kernel stays the only caller of the
    vehicle loops (one compiled entry point; docs/architecture.md, "The env step").
    """
    ws.copy_out = copy_out
    ws.out_obs = obs
    ws.out_reward = reward
    ws.out_terms = terms
    ws.out_state = state
    ws.out_code = code
    ws.out_truncated = truncated


@jit
def reset_observation(ws, rows):
    """The observation of freshly reset ``rows`` (``observe.observe_rows`` in reset mode).

    Sensor sources first take the first sensor sample of each reset row at its start state
    (t = 0; the others' sensors are not advanced) and, for ``estimated``, the AHRS (aligned at the
    start attitude by the reset) fuses it without propagation: the reset observation is what the
    flight computer measures at t = 0.
    """
    if ws.source != SOURCE_TRUE:
        estimated = ws.source == SOURCE_ESTIMATED
        state, raw, estimate = ws.state, ws.raw, ws.estimate
        force, angular_accel = ws.specific_force, ws.angular_accel
        est_params = ws.est_params[0]
        for j in range(rows.shape[0]):
            i = rows[j]
            pressure, sound = imu_inputs_row(
                i, state, ws.params, ws.alpha_grid, ws.mach_grid, ws.table, ws.wind, ws.gust,
                ws.gravity, ws.scratch, force, angular_accel,
            )  # fmt: skip
            measure_vehicle(
                i, ws.sensor_params, ws.sensor_dyn, ws.sensor_clock, ws.sensor_lines,
                ws.sensor_streams, state, force, angular_accel, ws.wind, pressure, sound, raw,
            )  # fmt: skip
            if estimated:
                estimate_vehicle(
                    i, est_params, ws.est_state, ws.est_cov, ws.est_work, ws.est_vec,
                    ws.est_ready, raw, ws.control_dt, estimate, False,
                )  # fmt: skip
            _measured_row(i, estimated, raw, estimate, ws.measured)
    kn.observe_rows(
        rows, kn.MODE_RESET, ws.state, ws.wind, ws.measured, ws.clipped, ws.previous,
        ws.reference, ws.task, ws.steps, ws.diverged, ws.settings, ws.columns, ws.bounds,
        ws.features, ws.truth, ws.obs, ws.terms, ws.reward, ws.code, ws.truncated,
    )  # fmt: skip
