"""What the flight computer sees: batched, seeded IMU, magnetometer, barometer and pitot models.

``SensorSuite`` owns the per-vehicle sensor state (turn-on errors, bias processes, lags, delay
lines, random streams) and turns the simulator's true state into ``SensorReadings`` in one
compiled call per control step. The single vehicle is the ``N = 1`` case; vehicle ``i``'s samples
depend only on its seed and configuration, so a batch reproduces single runs bit for bit.

Timing: ``measure`` is called once per control step, after the physics step. A sensor whose
``rate_hz`` is lower samples every ``control_rate / rate_hz`` steps (an integer, checked) and holds
its last sample in between (zero-order hold); ``latency_samples`` delays its output by that many
of its own samples. The first measurement after ``reset`` fills the delay lines (no start-up
transient). Models: ``tvc_gym.physics.sensing.models``; the suite is specified by one
``SENSOR_SPEC_DTYPE`` record per vehicle (``sensing.params``: ``default_sensor_spec()``, or a
configuration packed by the config layer's ``pack_sensors``); ``docs/sensors.md``.

Example:
    >>> from tvc_gym.physics.simulator import Simulator
    >>> from tvc_gym.vehicle import load_vehicle
    >>> sim = Simulator(load_vehicle("tvc_av"), num_vehicles=2)
    >>> suite = SensorSuite(None, num_vehicles=2, control_dt_s=sim.control_dt_s)  # default spec
    >>> suite.reset(seeds=[1, 2])
    >>> sim.step(sim.hold_commands())
    >>> out = sim.outputs()
    >>> readings = suite.measure(sim.time_s, sim.state, out.specific_force_body_m_s2,
    ...                          out.angular_accel_body_rad_s2, sim.wind_ned_m_s)
    >>> readings.gyro_rad_s.shape
    (2, 3)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numba
import numpy as np

from tvc_gym.physics import state as sx
from tvc_gym.physics.atmosphere import atmosphere_scalar
from tvc_gym.physics.frames import rotate_ned_to_body
from tvc_gym.physics.jit import PARALLEL_MIN_VEHICLES, jit, jit_outlined, jit_parallel
from tvc_gym.physics.rng import seed_streams
from tvc_gym.physics.sensing.models import (
    baro_sample,
    delay_fill,
    delay_push,
    draw_turn_on,
    imu_sample,
    mag_sample,
    pitot_sample,
)
from tvc_gym.physics.sensing.params import (
    ACCEL,
    BARO,
    C_COUNT,
    C_STARTED,
    D_BARO_BIAS,
    D_GM,
    D_MATRIX,
    D_PITOT_BIAS,
    D_RW,
    D_TURN_ON,
    GYRO,
    MAG,
    ND,
    NOUT,
    NUM_SENSORS,
    NUM_STREAMS,
    O_ACCEL,
    O_BARO_ALTITUDE,
    O_CAS,
    O_GYRO,
    O_IAS,
    O_IMPACT,
    O_MAG,
    O_NEW,
    O_PRESSURE,
    PITOT,
    SENSOR_NAMES,
    SENSOR_PARAMS_DTYPE,
    WHITE_NOISE_FIELDS,
    as_sensor_spec,
    default_sensor_spec,
    discretize_spec,
    spec_to_dict,
    vehicle_rows,
)

__all__ = [
    "PARALLEL_MIN_VEHICLES",
    "SENSOR_NAMES",
    "SensorArrays",
    "SensorReadings",
    "SensorSuite",
]


class SensorReadings(NamedTuple):
    """One control step's sensor outputs, arrays of N rows (float64, fresh copies).

    Attributes:
        time_s: the ``time_s`` given to ``measure``.
        gyro_rad_s: (N, 3) angular rate, sensor (= body FRD) axes.
        accel_m_s2: (N, 3) specific force at the IMU, body axes (+g0 "up" at rest).
        mag: (N, 3) magnetic field [uT], body axes (also ``mag_ut``).
        baro_altitude_m: (N,) pressure altitude (US76, geometric) of the barometer's reading.
        static_pressure_pa: (N,) the barometer's reading.
        indicated_airspeed_m_s: (N,) IAS (0 below the minimum airspeed).
        calibrated_airspeed_m_s: (N,) CAS: IAS corrected for the installation error.
        impact_pressure_pa: (N,) the pitot's differential (impact) pressure reading.
        new_sample: (N, 5) bool, per sensor (``SENSOR_NAMES`` order): a new sample appeared
            this step (False while a slower sensor holds its last one).
        raw: (N, NOUT) all of the above in one array (columns ``sensors_params.O_*``; the
            other fields are views of it), what ``AttitudeEstimator.update`` reads.
    """

    time_s: float
    gyro_rad_s: np.ndarray
    accel_m_s2: np.ndarray
    mag: np.ndarray
    baro_altitude_m: np.ndarray
    static_pressure_pa: np.ndarray
    indicated_airspeed_m_s: np.ndarray
    calibrated_airspeed_m_s: np.ndarray
    impact_pressure_pa: np.ndarray
    new_sample: np.ndarray
    raw: np.ndarray

    @property
    def mag_ut(self) -> np.ndarray:
        """(N, 3) magnetometer reading [uT] (the same array as ``mag``)."""
        return self.mag


@jit
def air_at(state, i):
    """(static pressure [Pa], speed of sound [m/s]) of the US76 atmosphere at vehicle i's altitude.

    ``measure_vehicle``'s air data, for callers that have not evaluated the atmosphere there.
    """
    _, pressure, _, sound, _ = atmosphere_scalar(-state[i, sx.POS_D], False)
    return pressure, sound


@jit_outlined
def measure_vehicle(
    i, params, dyn, clock, lines, streams, state, force, angular_accel, wind, pressure_pa,
    sound_m_s, out,
):  # fmt: skip
    """One control step of vehicle ``i``'s sensors: sample what is due, delay, write its output.

    Every array is the whole batch, indexed by ``i`` (no per-vehicle views: their reference
    counts would be contended between threads in the parallel driver). The air at the vehicle
    comes from the caller (``air_at``; the env step has it from the IMU inputs' force model).

    Args:
        i: vehicle index.
        params: (N,) ``SENSOR_PARAMS_DTYPE``.
        dyn: (N, ND) float state (advanced in place, as are the next three).
        clock: (N, 2) int state.
        lines: (N, 5, L, 3) delay lines.
        streams: (N, NUM_STREAMS) uint64 random streams.
        state: (N, NX) true state.
        force: (N, 3) specific force at the CG, body axes [m/s^2].
        angular_accel: (N, 3) body axes [rad/s^2].
        wind: (N, 3) NED [m/s].
        pressure_pa: static pressure at vehicle i's altitude [Pa] (``air_at``).
        sound_m_s: speed of sound there [m/s].
        out: (N, NOUT) output rows.
    """
    p = params[i]
    first = clock[i, C_STARTED] == 0
    count = clock[i, C_COUNT]
    for s in range(NUM_SENSORS):
        hold = p["hold_steps"][s]
        take = hold == 1 or count % hold == 0  # (every step by default: no integer division)
        out[i, O_NEW + s] = 1.0 if take else 0.0
        if take:
            delay_push(lines, i, s, first)
    q0, q1, q2, q3 = state[i, sx.Q0], state[i, sx.Q1], state[i, sx.Q2], state[i, sx.Q3]
    wx, wy, wz = state[i, sx.OMEGA_P], state[i, sx.OMEGA_Q], state[i, sx.OMEGA_R]
    # Specific force at the IMU: f_cg + omega_dot x r + omega x (omega x r).
    r = p["lever_arm_m"]
    ax, ay, az = angular_accel[i, 0], angular_accel[i, 1], angular_accel[i, 2]
    cx = wy * r[2] - wz * r[1]
    cy = wz * r[0] - wx * r[2]
    cz = wx * r[1] - wy * r[0]
    fx = force[i, 0] + (ay * r[2] - az * r[1]) + (wy * cz - wz * cy)
    fy = force[i, 1] + (az * r[0] - ax * r[2]) + (wz * cx - wx * cz)
    fz = force[i, 2] + (ax * r[1] - ay * r[0]) + (wx * cy - wy * cx)
    for k in range(2):
        if out[i, O_NEW + k] != 0.0:
            if k == GYRO:
                tx, ty, tz = wx, wy, wz
            else:
                tx, ty, tz = fx, fy, fz
            imu_sample(k, p, dyn, streams, i, tx, ty, tz, lines)
    if out[i, O_NEW + MAG] != 0.0:
        field = p["mag_field_ned_ut"]
        bx, by, bz = rotate_ned_to_body(q0, q1, q2, q3, field[0], field[1], field[2])
        mag_sample(p, streams, i, bx, by, bz, lines)
    baro_due = out[i, O_NEW + BARO] != 0.0
    pitot_due = out[i, O_NEW + PITOT] != 0.0
    if baro_due:
        baro_sample(p, dyn, streams, i, pressure_pa, first, lines)
    if pitot_due:
        wind_x, _, _ = rotate_ned_to_body(q0, q1, q2, q3, wind[i, 0], wind[i, 1], wind[i, 2])
        axial = state[i, sx.VEL_U] - wind_x
        pitot_sample(p, dyn, streams, i, pressure_pa, sound_m_s, axial, lines)
    if first:
        for s in range(NUM_SENSORS):
            delay_fill(lines, i, s)  # every sensor samples on the first step
    delays = p["delay_samples"]
    for j in range(3):
        out[i, O_GYRO + j] = lines[i, GYRO, delays[GYRO], j]
        out[i, O_ACCEL + j] = lines[i, ACCEL, delays[ACCEL], j]
        out[i, O_MAG + j] = lines[i, MAG, delays[MAG], j]
    out[i, O_PRESSURE] = lines[i, BARO, delays[BARO], 0]
    out[i, O_BARO_ALTITUDE] = lines[i, BARO, delays[BARO], 1]
    out[i, O_IMPACT] = lines[i, PITOT, delays[PITOT], 0]
    out[i, O_IAS] = lines[i, PITOT, delays[PITOT], 1]
    out[i, O_CAS] = lines[i, PITOT, delays[PITOT], 2]
    clock[i, C_COUNT] = count + 1
    clock[i, C_STARTED] = 1


@jit
def measure_serial(params, dyn, clock, lines, streams, state, force, angular_accel, wind, out):
    """``measure_vehicle`` for every vehicle (the arrays of ``SensorSuite``)."""
    for i in range(state.shape[0]):
        pressure, sound = air_at(state, i)
        measure_vehicle(i, params, dyn, clock, lines, streams, state, force, angular_accel, wind,
                        pressure, sound, out)  # fmt: skip


@jit_parallel
def measure_parallel(params, dyn, clock, lines, streams, state, force, angular_accel, wind, out):
    """``measure_serial``, threaded (same results, vehicle by vehicle)."""
    for k in numba.prange(state.shape[0]):
        i = np.int64(k)  # prange's index is unsigned: one specialisation for both drivers
        pressure, sound = air_at(state, i)
        measure_vehicle(i, params, dyn, clock, lines, streams, state, force, angular_accel, wind,
                        pressure, sound, out)  # fmt: skip


@jit
def _record(params, dyn, clock, lines, streams, state, force, angular_accel, wind, out, rec):
    for step in range(rec.shape[0]):
        for i in range(state.shape[0]):
            pressure, sound = air_at(state, i)
            measure_vehicle(i, params, dyn, clock, lines, streams, state, force, angular_accel,
                            wind, pressure, sound, out)  # fmt: skip
            for j in range(6):
                rec[step, i, j] = out[i, O_GYRO + j]


@jit
def _reset_rows(params, dyn, clock, lines, streams, rows):
    """Clear the state of ``rows`` and draw their turn-on errors."""
    for i in rows:
        dyn[i, :] = 0.0
        clock[i, :] = 0
        lines[i, :, :, :] = 0.0
        draw_turn_on(params[i], dyn, streams, i)


class SensorArrays(NamedTuple):
    """The arrays ``SensorSuite.measure``'s kernel takes (``SensorSuite.kernel_arrays``).

    The suite's own arrays, not copies. A ``reset`` with longer delay lines reallocates
    ``lines``: fetch them again after one.

    Attributes:
        params: (N,) ``SENSOR_PARAMS_DTYPE`` discretized per-vehicle parameters.
        dyn: (N, ND) float state: biases, scale/misalignment matrices, lags (``D_*``).
        clock: (N, 2) int64: control steps since reset, started flag (``C_*``).
        lines: (N, 5, L, 3) per-sensor delay lines of samples.
        streams: (N, NUM_STREAMS) uint64 random streams (one per sensor, plus turn-on).
    """

    params: np.ndarray
    dyn: np.ndarray
    clock: np.ndarray
    lines: np.ndarray
    streams: np.ndarray


def _rows(name: str, value, n: int, width: int) -> np.ndarray:
    if type(value) is np.ndarray and value.dtype == np.float64 and value.flags.c_contiguous:
        arr = value  # the usual case: no conversion
    else:
        arr = np.ascontiguousarray(value, dtype=np.float64)
    if arr.shape != (n, width):
        raise ValueError(f"{name} must have shape ({n}, {width}), got {arr.shape}")
    return arr


class SensorSuite:
    """The sensors of N vehicles (see the module docstring).

    Args:
        spec: the ``SENSOR_SPEC_DTYPE`` record of every vehicle (``sensing.params``); None: the
            documented defaults, ``default_sensor_spec()``. From a configuration: the config
            layer's ``pack_sensors``. Copied.
        num_vehicles: batch size N >= 1.
        control_dt_s: the interval between ``measure`` calls [s].
        parallel: run the threaded (``prange``) driver; default (None) from N
            (``N >= PARALLEL_MIN_VEHICLES``). Both give identical results.

    Raises:
        ValueError: bad sizes, a spec that is not a ``SENSOR_SPEC_DTYPE`` record, or a sensor
            rate that does not divide the control rate.
    """

    def __init__(
        self,
        spec: np.void | None,
        num_vehicles: int,
        control_dt_s: float,
        *,
        parallel: bool | None = None,
    ) -> None:
        if int(num_vehicles) != num_vehicles or num_vehicles < 1:
            raise ValueError(f"num_vehicles must be an integer >= 1, got {num_vehicles}")
        if not (math.isfinite(control_dt_s) and 0.0 < control_dt_s <= 1.0):
            raise ValueError(f"control_dt_s must be in (0, 1] s, got {control_dt_s}")
        self.num_vehicles = n = int(num_vehicles)
        self.control_dt_s = float(control_dt_s)
        self.spec = default_sensor_spec() if spec is None else as_sensor_spec(spec).copy()
        self.params = np.zeros(n, dtype=SENSOR_PARAMS_DTYPE)
        discretize_spec(self.params[0], self.spec, self.control_dt_s)  # validates the rates
        self.params[1:] = self.params[0]
        self._default_record = self.params[:1].copy()
        self._noise_scale = np.ones(n)
        self._specs = [self.spec] * n
        self._seeds: list[int | None] = [None] * n
        self._ready = False  # every vehicle has been reset at least once
        self._dyn = np.zeros((n, ND))
        self._dyn_at_reset = np.zeros((n, ND))
        self._clock = np.zeros((n, 2), dtype=np.int64)
        self._streams = np.zeros((n, NUM_STREAMS), dtype=np.uint64)
        self._lines = np.zeros((n, NUM_SENSORS, self._line_length(), 3))
        threaded = n >= PARALLEL_MIN_VEHICLES if parallel is None else bool(parallel)
        self._kernel = measure_parallel if threaded else measure_serial

    def kernel_arrays(self) -> SensorArrays:
        """The suite's own arrays, as its measurement kernel takes them (not copies).

        For a caller that runs ``measure_vehicle`` itself (the env engine's one-call step);
        fetch them again after a ``reset`` that may lengthen the delay lines.
        """
        return SensorArrays(self.params, self._dyn, self._clock, self._lines, self._streams)

    def _line_length(self) -> int:
        return int(self.params["delay_samples"].max()) + 1

    def reset(
        self,
        seeds: Sequence[int] | np.ndarray,
        specs: Sequence[np.void] | None = None,
        indices: Sequence[int] | None = None,
        noise_scale: Sequence[float] | np.ndarray | None = None,
    ) -> None:
        """Power the sensors on: draw turn-on errors, clear biases, lags and delay lines.

        Args:
            seeds: one non-negative integer per vehicle reset.
            specs: optional per-vehicle ``SENSOR_SPEC_DTYPE`` records; None: the constructor's.
            indices: which vehicles to reset (default all, in order); ``seeds``, ``specs`` and
                ``noise_scale`` then have one entry per index. The others keep running
                undisturbed.
            noise_scale: optional factor >= 0 per vehicle on every white-noise level (gyro,
                accelerometer and magnetometer densities, barometer and pitot noise: the
                ``WHITE_NOISE_FIELDS``; the ``sensor_noise_scale`` randomization); default 1.
        """
        rows = vehicle_rows(indices, self.num_vehicles)
        k = rows.size
        if len(seeds) != k:
            raise ValueError(f"need {k} seeds, got {len(seeds)}")
        if specs is not None:
            if len(specs) != k:
                raise ValueError(f"need {k} specs, got {len(specs)}")
            specs = [as_sensor_spec(spec, f"specs[{j}]") for j, spec in enumerate(specs)]
        scale = 1.0
        if noise_scale is not None:
            scale = np.asarray(noise_scale, dtype=np.float64)
            if scale.shape != (k,) or not np.all(np.isfinite(scale) & (scale >= 0.0)):
                raise ValueError(
                    f"noise_scale must be {k} finite factors >= 0, got {noise_scale!r}"
                )
        streams = seed_streams(seeds, "sensors", NUM_STREAMS)
        if specs is None and noise_scale is None:
            # The constructor's record as raw bytes: a structured-array assignment copies field
            # by field (~9 us for one row here, a fifth of an env reset; this is ~1 us).
            raw = self.params.view(np.uint8).reshape(self.num_vehicles, -1)
            raw[rows] = self._default_record.view(np.uint8)
        else:
            if specs is None:
                packed = np.repeat(self._default_record, k)
            else:  # validate all before changing anything
                packed = np.zeros(k, dtype=SENSOR_PARAMS_DTYPE)
                for j in range(k):
                    discretize_spec(packed[j], specs[j], self.control_dt_s)
            if noise_scale is not None:
                for name in WHITE_NOISE_FIELDS:
                    column = packed[name]
                    column *= scale.reshape((k,) + (1,) * (column.ndim - 1))
            self.params[rows] = packed
        self._noise_scale[rows] = scale
        for j, i in enumerate(rows.tolist()):
            self._specs[i] = self.spec if specs is None else specs[j].copy()
            self._seeds[i] = int(seeds[j])
        length = self._line_length() if specs is not None else 0  # defaults: the initial size
        if length > self._lines.shape[2]:  # grow; pad with the oldest sample (never read)
            extra = np.repeat(self._lines[:, :, -1:], length - self._lines.shape[2], axis=2)
            self._lines = np.ascontiguousarray(np.concatenate([self._lines, extra], axis=2))
        self._streams[rows] = streams
        _reset_rows(self.params, self._dyn, self._clock, self._lines, self._streams, rows)
        self._dyn_at_reset[rows] = self._dyn[rows]

    def gyro_bias_rad_s(self, indices=None) -> np.ndarray:
        """(k, 3) the gyros' current total bias [rad/s] (turn-on + Gauss-Markov + random walk).

        What a ground alignment at rest estimates; the env's AHRS starts from it (docs/envs.md).
        """
        rows = vehicle_rows(indices, self.num_vehicles)
        dyn = self._dyn[rows]
        g = 3 * GYRO
        return (
            dyn[:, D_TURN_ON + g : D_TURN_ON + g + 3]
            + dyn[:, D_GM + g : D_GM + g + 3]
            + dyn[:, D_RW + g : D_RW + g + 3]
        )

    def _check_ready(self) -> None:
        if not self._ready:
            if any(seed is None for seed in self._seeds):
                raise RuntimeError("SensorSuite.reset(seeds) must be called before measure")
            self._ready = True

    def _inputs(self, state, specific_force_body_m_s2, angular_accel_body_rad_s2, wind_ned_m_s):
        n = self.num_vehicles
        return (
            _rows("state", state, n, sx.NX),
            _rows("specific_force_body_m_s2", specific_force_body_m_s2, n, 3),
            _rows("angular_accel_body_rad_s2", angular_accel_body_rad_s2, n, 3),
            _rows("wind_ned_m_s", wind_ned_m_s, n, 3),
        )

    def measure(
        self,
        time_s: float,
        state: np.ndarray,
        specific_force_body_m_s2: np.ndarray,
        angular_accel_body_rad_s2: np.ndarray,
        wind_ned_m_s: np.ndarray,
    ) -> SensorReadings:
        """Sample every sensor that is due and return all current outputs.

        Args:
            time_s: simulation time [s] (reported back; the schedule counts calls).
            state: (N, NX) true state (``tvc_gym.physics.state`` layout).
            specific_force_body_m_s2: (N, 3) non-gravitational force / mass at the CG, body
                (``FlightOutputs.specific_force_body_m_s2``).
            angular_accel_body_rad_s2: (N, 3) ``d(omega_body)/dt`` (for the lever arm).
            wind_ned_m_s: (N, 3) air-mass velocity at the vehicle, NED (for the pitot).
        """
        self._check_ready()
        inputs = self._inputs(state, specific_force_body_m_s2, angular_accel_body_rad_s2,
                              wind_ned_m_s)  # fmt: skip
        out = np.empty((self.num_vehicles, NOUT))
        self._kernel(self.params, self._dyn, self._clock, self._lines, self._streams, *inputs, out)
        return SensorReadings(  # positional: the fields in order (cheaper than keywords)
            float(time_s),
            out[:, O_GYRO : O_GYRO + 3],
            out[:, O_ACCEL : O_ACCEL + 3],
            out[:, O_MAG : O_MAG + 3],
            out[:, O_BARO_ALTITUDE],
            out[:, O_PRESSURE],
            out[:, O_IAS],
            out[:, O_CAS],
            out[:, O_IMPACT],
            out[:, O_NEW:NOUT] != 0.0,
            out,
        )

    def record_imu(
        self,
        num_steps: int,
        state: np.ndarray,
        specific_force_body_m_s2: np.ndarray,
        angular_accel_body_rad_s2: np.ndarray,
        wind_ned_m_s: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Run ``measure`` ``num_steps`` times on constant inputs, in one compiled loop.

        A static (or constant-rate) lab record for noise characterisation, e.g. Allan
        deviation; it advances the suite exactly as that many ``measure`` calls would.

        Returns:
            ``(gyro_rad_s, accel_m_s2)``, each (num_steps, N, 3).
        """
        self._check_ready()
        inputs = self._inputs(state, specific_force_body_m_s2, angular_accel_body_rad_s2,
                              wind_ned_m_s)  # fmt: skip
        out = np.empty((self.num_vehicles, NOUT))
        rec = np.empty((int(num_steps), self.num_vehicles, 6))
        _record(self.params, self._dyn, self._clock, self._lines, self._streams, *inputs, out, rec)
        return rec[:, :, 0:3], rec[:, :, 3:6]

    def describe(self, i: int) -> dict:
        """Resolved parameters of vehicle ``i``: its seed, spec and turn-on draws.

        Everything needed to replay its sensors (with the same seed and spec: ``"spec"`` is
        ``sensing.params.spec_to_dict`` of it, ``spec_from_dict`` rebuilds the record); plain
        Python types, JSON-serialisable.
        """
        if not 0 <= i < self.num_vehicles:
            raise IndexError(f"vehicle index must be in [0, {self.num_vehicles}), got {i}")
        p, dyn = self.params[i], self._dyn_at_reset[i]
        info = {
            "seed": self._seeds[i],
            "control_dt_s": self.control_dt_s,
            "spec": spec_to_dict(self._specs[i]),
            "noise_scale": float(self._noise_scale[i]),
            "sample_period_s": dict(zip(SENSOR_NAMES, p["sample_period_s"].tolist(), strict=True)),
        }
        for k, name, unit in ((GYRO, "gyro", "rad_s"), (ACCEL, "accel", "m_s2")):
            info[f"{name}_turn_on_bias_{unit}"] = dyn[D_TURN_ON + 3 * k : D_TURN_ON + 3 * k + 3]
            info[f"{name}_initial_gauss_markov_bias_{unit}"] = dyn[D_GM + 3 * k : D_GM + 3 * k + 3]
            matrix = dyn[D_MATRIX + 9 * k : D_MATRIX + 9 * k + 9].reshape(3, 3)
            info[f"{name}_scale_misalignment_matrix"] = matrix
            info[f"{name}_white_noise_std_{unit}"] = p["imu_white_std"][k]
            info[f"{name}_gauss_markov_sigma_{unit}"] = p["imu_gm_sigma"][k]
        info["barometer_turn_on_bias_pa"] = dyn[D_BARO_BIAS]
        info["pitot_turn_on_bias_pa"] = dyn[D_PITOT_BIAS]
        return {key: np.asarray(v).tolist() if isinstance(v, np.ndarray | np.generic) else v
                for key, v in info.items()}  # fmt: skip
