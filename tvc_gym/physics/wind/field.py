"""Wind at each vehicle: steady wind + log shear + 1-cosine gusts + turbulence, batched.

``WindField`` owns the per-vehicle wind state (packed parameters, filter states, random streams,
gust distances, clocks) and fills, once per control step, the air-mass velocity (NED) and the gust
angular rates (body) that ``Simulator`` hands to the aerodynamics as ``v_air = v - wind`` and
``omega_air = omega - omega_gust`` (``model.forces_and_moments``). Components add:

- steady wind, NED, and the MIL-F-8785C log shear ``W20 ln(h/z0)/ln(20/z0)`` (``wind_mil``);
- discrete 1-cosine gusts per axis, distance-based (``x = integral V dt`` from the gust's start
  time), in body or NED axes;
- turbulence (``turbulence``): Dryden (exact discretization), discrete Dryden (Yeager) or von
  Karman, MIL-F-8785C or MIL-HDBK-1797, intensity and scale lengths by altitude; (u, v, w) in the
  turbulence frame (u_g horizontal along the mean wind, w_g down), rotated to NED; (p, q, r) in
  body axes.

The frozen-field clock and the gust distance use the airspeed relative to the mean wind (steady +
shear), clamped below at ``airspeed_min_m_s``: at hover the turbulence keeps evolving with
correlation times ``L / airspeed_min`` instead of freezing or blowing up (FIDELITY 2.9.1).
Altitudes are heights above ground, ``-position_d - ground_altitude_m``.

Randomness: one SplitMix64 stream per vehicle (``rng.seed_streams(seeds, "wind")``), so vehicle i's
wind depends only on ``seeds[i]`` and its packed wind, and a batch equals N single runs.

Each vehicle's wind is a ``PackedWind`` (``wind.params``): a ``WIND_DTYPE`` record and its gust
rows. ``still_air()`` is the default; the config layer packs a ``WindConfig`` into one
(``pack_wind`` in ``config/packing.py``).

Example:
    >>> from tvc_gym.physics.wind.params import fill_turbulence, still_air
    >>> wind = still_air()
    >>> wind.record["steady_ned_m_s"] = (0.0, -3.0, 0.0)  # 3 m/s from the east
    >>> fill_turbulence(wind.record, "dryden", "MIL-F-8785C", "moderate", None, None, None,
    ...                 0.34, True, 3.0, (0.0, -1.0))
    >>> from tvc_gym.physics import state as sx
    >>> field = WindField(wind, num_vehicles=2, control_dt_s=0.01)
    >>> field.reset(seeds=[1, 2])
    >>> state = np.zeros((2, sx.NX))
    >>> state[:, sx.Q0], state[:, sx.VEL_U], state[:, sx.POS_D] = 1.0, 15.0, -50.0
    >>> wind, rates = np.zeros((2, 3)), np.zeros((2, 3))
    >>> field.advance(state, wind, rates)  # wind (NED) and gust rates (body) of both
    >>> t = generate_turbulence("dryden", 50.0, 15.0, 10.0, 0.01, "light", seed=3)
    >>> t.velocity_m_s.shape
    (1000, 3)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numba
import numpy as np

from tvc_gym.physics import state as sx
from tvc_gym.physics.frames import rotate_body_to_ned, rotate_ned_to_body
from tvc_gym.physics.jit import PARALLEL_MIN_VEHICLES, jit, jit_outlined, jit_parallel
from tvc_gym.physics.rng import seed_streams
from tvc_gym.physics.wind.mil import log_shear_speed, one_minus_cosine
from tvc_gym.physics.wind.params import (
    GUST_AMPLITUDE,
    GUST_COLUMNS,
    GUST_FRAME,
    GUST_FRAME_BODY,
    GUST_LENGTH,
    GUST_START,
    NDIAG,
    STREAM,
    WIND_DTYPE,
    PackedWind,
    check_packed,
    describe_record,
    still_air,
)
from tvc_gym.physics.wind.sampling import Turbulence, coarse_step_warning, generate_turbulence
from tvc_gym.physics.wind.turbulence import MODEL_NONE, NS, NWORK, OUT, turbulence_step

__all__ = ["PackedWind", "Turbulence", "WindArrays", "WindField", "generate_turbulence"]


# Columns of the per-vehicle float state (one row per vehicle: one kernel argument).
D_FILTER = 0  # NS filter states
D_TIME = NS  # wind clock [s], time since reset
D_DIAG = NS + 1  # NDIAG diagnostics
D_WORK = D_DIAG + NDIAG  # NWORK persistent scratch (outputs, discretization caches)
D_GUST = D_WORK + NWORK  # then one distance [m] per gust slot


@jit
def mean_wind_ned(x, p):
    """Steady wind plus log shear at the vehicle's height above ground: (n, e, d) [m/s], h [m]."""
    h_agl = -x[sx.POS_D] - p["ground_altitude_m"]
    steady = p["steady_ned_m_s"]
    wn, we, wd = steady[0], steady[1], steady[2]
    if p["shear_w20_m_s"] > 0.0:
        speed = log_shear_speed(h_agl, p["shear_w20_m_s"], p["shear_z0_ft"])
        toward = p["shear_toward_ned"]
        wn += speed * toward[0]
        we += speed * toward[1]
    return wn, we, wd, h_agl


@jit_outlined
def wind_vehicle(x, p, gusts, data, rng, i, dt, flags, out_wind, out_rates):
    """Wind of one vehicle at its current state, then advance its wind state by ``dt``.

    Args:
        x: (NX,) simulator state row.
        p: ``WIND_DTYPE`` record.
        gusts: (G, GUST_COLUMNS) gust rows (``p["num_gusts"]`` used).
        data: (NDATA + G,) the vehicle's float state (``D_*`` layout): filter states, wind clock
            [s], diagnostics (clock airspeed, h_agl, scales), scratch and caches, and the distance
            travelled into each gust [m]; advanced in place.
        rng: (N,) uint64 stream states.
        i: the vehicle's index in ``rng``.
        dt: step [s].
        flags: (2,) int64: [pending stationary initialization, guard count of the step].
        out_wind: (3,) receives the air-mass velocity, NED [m/s].
        out_rates: (3,) receives the gust angular rates, body axes [rad/s].
    """
    row = data[D_FILTER : D_FILTER + NS]
    w = data[D_WORK : D_WORK + NWORK]
    diag = data[D_DIAG : D_DIAG + NDIAG]
    time_s = data[D_TIME]
    q0, q1, q2, q3 = x[sx.Q0], x[sx.Q1], x[sx.Q2], x[sx.Q3]
    wn, we, wd, h_agl = mean_wind_ned(x, p)
    bx, by, bz = rotate_ned_to_body(q0, q1, q2, q3, wn, we, wd)
    du = x[sx.VEL_U] - bx
    dv = x[sx.VEL_V] - by
    dw = x[sx.VEL_W] - bz
    clock = max(math.sqrt(du * du + dv * dv + dw * dw), p["turb_airspeed_min_m_s"])
    guarded = 0
    if p["turb_model"] != MODEL_NONE:
        init = flags[0] != 0
        guarded = turbulence_step(p, row, w, rng, i, h_agl, clock, dt, init, diag[2:])
        axis = p["turb_axis_ned"]
        tu, tv = w[OUT], w[OUT + 1]
        wn += axis[0] * tu - axis[1] * tv
        we += axis[1] * tu + axis[0] * tv
        wd += w[OUT + 2]
    else:
        for k in range(6):
            w[OUT + k] = 0.0
    diag[0] = clock
    diag[1] = h_agl
    t_next = time_s + dt
    for g in range(p["num_gusts"]):
        gust = gusts[g]
        x_g = data[D_GUST + g]
        gx = one_minus_cosine(x_g, gust[GUST_AMPLITUDE], gust[GUST_LENGTH])
        gy = one_minus_cosine(x_g, gust[GUST_AMPLITUDE + 1], gust[GUST_LENGTH + 1])
        gz = one_minus_cosine(x_g, gust[GUST_AMPLITUDE + 2], gust[GUST_LENGTH + 2])
        if gust[GUST_FRAME] == GUST_FRAME_BODY:
            gx, gy, gz = rotate_body_to_ned(q0, q1, q2, q3, gx, gy, gz)
        wn += gx
        we += gy
        wd += gz
        start = gust[GUST_START]
        if t_next > start:  # x = V (t - start) exactly for a constant V
            data[D_GUST + g] = x_g + clock * (t_next - max(time_s, start))
    data[D_TIME] = t_next
    flags[0] = 0
    flags[1] = guarded
    out_wind[0] = wn
    out_wind[1] = we
    out_wind[2] = wd
    out_rates[0] = w[OUT + 3]
    out_rates[1] = w[OUT + 4]
    out_rates[2] = w[OUT + 5]


@jit
def advance_serial(state, params, gusts, data, rng, dt, flags, out_wind, out_rates):
    """``wind_vehicle`` for every vehicle; returns how many are on the coarse-step guard."""
    guarded = 0
    for i in range(state.shape[0]):
        wind_vehicle(
            state[i], params[i], gusts[i], data[i], rng, i, dt, flags[i], out_wind[i], out_rates[i]
        )
        guarded += flags[i, 1]
    return guarded


@jit_parallel
def advance_parallel(state, params, gusts, data, rng, dt, flags, out_wind, out_rates):
    """``advance_serial``, threaded (same results, vehicle by vehicle)."""
    for j in numba.prange(state.shape[0]):
        i = np.int64(j)  # prange counts in uint64: one compiled signature for all callers
        wind_vehicle(
            state[i], params[i], gusts[i], data[i], rng, i, dt, flags[i], out_wind[i], out_rates[i]
        )
    return flags[:, 1].sum()


class WindArrays(NamedTuple):
    """The arrays and step ``WindField.advance``'s kernel takes (``WindField.kernel_arrays``).

    The field's own arrays, not copies. A ``reset`` with more gusts than before reallocates
    ``gusts`` and ``data``: fetch them again after one.

    Attributes:
        params: (N,) ``WIND_DTYPE`` per-vehicle records.
        gusts: (N, G, GUST_COLUMNS) gust rows (``params["num_gusts"]`` used per vehicle).
        data: (N, D_GUST + G) per-vehicle float state (``D_*`` layout of ``wind_vehicle``).
        rng: (N,) uint64 random streams.
        dt: the control step [s].
        flags: (N, 2) int64: pending stationary initialization, guard count of the step.
    """

    params: np.ndarray
    gusts: np.ndarray
    data: np.ndarray
    rng: np.ndarray
    dt: float
    flags: np.ndarray


class WindField:
    """Wind and gust rates of N vehicles, advanced once per control step.

    Args:
        wind: the default ``PackedWind`` of every vehicle (None: ``still_air()``). Copied.
        num_vehicles: batch size N >= 1.
        control_dt_s: the step of ``advance`` [s] (the simulator's control step).
        parallel: run the threaded (``prange``) driver; default (None) from N
            (``N >= PARALLEL_MIN_VEHICLES``). Both give identical results.

    The field starts reset with seeds 0..N-1; call ``reset`` with the episode's seeds.
    """

    def __init__(
        self,
        wind: PackedWind | None,
        num_vehicles: int,
        control_dt_s: float,
        *,
        parallel: bool | None = None,
    ) -> None:
        if int(num_vehicles) != num_vehicles or num_vehicles < 1:
            raise ValueError(f"num_vehicles must be an integer >= 1, got {num_vehicles}")
        if not (math.isfinite(control_dt_s) and control_dt_s > 0.0):
            raise ValueError(f"control_dt_s must be > 0, got {control_dt_s}")
        n = int(num_vehicles)
        if wind is None:
            wind = still_air()
        else:
            record, gusts = check_packed(wind)
            wind = PackedWind(record.copy(), gusts.copy())
        self.wind = wind
        self.num_vehicles = n
        self.control_dt_s = float(control_dt_s)
        self._params = np.zeros(n, dtype=WIND_DTYPE)
        self._gusts = np.zeros((n, 1, GUST_COLUMNS))
        self._data = np.zeros((n, D_GUST + 1))
        self._flags = np.zeros((n, 2), dtype=np.int64)  # pending initialization, guard count
        self._rng = np.zeros(n, dtype=np.uint64)
        self._seeds = [0] * n
        self._warned = False
        threaded = n >= PARALLEL_MIN_VEHICLES if parallel is None else bool(parallel)
        self._kernel = advance_parallel if threaded else advance_serial
        self.reset(range(n))

    def kernel_arrays(self) -> WindArrays:
        """The field's own arrays and step, as its kernel takes them (not copies).

        For a caller that runs ``wind_vehicle`` itself (the env engine's one-call step); fetch
        them again after a ``reset`` that may add gust slots.
        """
        return WindArrays(
            self._params, self._gusts, self._data, self._rng, self.control_dt_s, self._flags
        )

    def warn_coarse_step(self) -> None:
        """Warn, once per field, that the coarse-step guard of the turbulence filters acted.

        ``advance`` calls it when its kernel reports guarded vehicles; a caller that runs the
        kernel itself (the env engine) calls it on the same report.
        """
        if not self._warned:
            self._warned = True
            coarse_step_warning("WindField.advance", self.control_dt_s)

    @property
    def time_s(self) -> np.ndarray:
        """(N,) time since each vehicle's last reset [s] (a copy)."""
        return self._data[:, D_TIME].copy()

    def reset(
        self,
        seeds: Sequence[int],
        winds: Sequence[PackedWind | None] | None = None,
        *,
        indices: Sequence[int] | None = None,
    ) -> None:
        """Restart the wind of every vehicle (or of ``indices``) with new seeds and winds.

        Args:
            seeds: one non-negative integer per vehicle reset.
            winds: optional per-vehicle ``PackedWind`` (None entries: ``still_air()``); default:
                the field's ``wind``. Vehicle i's wind depends only on ``seeds[i]`` and
                ``winds[i]``; an object given for several vehicles is checked once.
            indices: the vehicles to reset (default all, in order); ``seeds`` and ``winds``
                then give one entry per index.
        """
        idx = np.arange(self.num_vehicles) if indices is None else np.asarray(indices, dtype=int)
        if idx.ndim != 1 or np.any((idx < 0) | (idx >= self.num_vehicles)):
            raise ValueError(f"indices must be vehicle indices in [0, {self.num_vehicles})")
        seeds = list(seeds)
        if len(seeds) != idx.size:
            raise ValueError(f"need {idx.size} seeds, got {len(seeds)}")
        if winds is None:
            winds = [self.wind] * idx.size
        winds = list(winds)
        if len(winds) != idx.size:
            raise ValueError(f"need {idx.size} winds, got {len(winds)}")
        packed: dict[int, PackedWind] = {}
        for j, wind in enumerate(winds):
            if id(wind) not in packed:
                packed[id(wind)] = (
                    still_air() if wind is None else check_packed(wind, f"winds[{j}]")
                )
        width = max([self._gusts.shape[1]] + [gusts.shape[0] for _, gusts in packed.values()])
        if width > self._gusts.shape[1]:
            grown = np.zeros((self.num_vehicles, width, GUST_COLUMNS))
            grown[:, : self._gusts.shape[1]] = self._gusts
            self._gusts = grown
            data = np.zeros((self.num_vehicles, D_GUST + width))
            data[:, : self._data.shape[1]] = self._data
            self._data = data
        self._rng[idx] = seed_streams(seeds, STREAM)
        for i, seed, wind in zip(idx, seeds, winds, strict=True):
            record, gusts = packed[id(wind)]
            self._params[i] = record
            self._gusts[i] = 0.0
            self._gusts[i, : gusts.shape[0]] = gusts
            self._seeds[i] = int(seed)
        self._data[idx] = 0.0
        self._data[np.ix_(idx, np.arange(D_WORK, D_WORK + NWORK))] = np.nan  # no cached factors
        self._flags[idx] = (1, 0)

    def advance(
        self,
        state: np.ndarray,
        out_wind_ned_m_s: np.ndarray,
        out_gust_rates_body_rad_s: np.ndarray,
    ) -> None:
        """Fill the wind at the current state, then advance the wind by one control step.

        Args:
            state: (N, NX) simulator state (``tvc_gym.physics.state`` layout).
            out_wind_ned_m_s: (N, 3) float64, receives the air-mass velocity, NED [m/s].
            out_gust_rates_body_rad_s: (N, 3) float64, receives the gust rates, body [rad/s].
        """
        n = self.num_vehicles
        if state.shape != (n, sx.NX) or out_wind_ned_m_s.shape != (n, 3):
            raise ValueError(f"state must be ({n}, {sx.NX}) and outputs ({n}, 3)")
        if out_gust_rates_body_rad_s.shape != (n, 3):
            raise ValueError(f"out_gust_rates_body_rad_s must be ({n}, 3)")
        guarded = self._kernel(
            state, self._params, self._gusts, self._data, self._rng, self.control_dt_s,
            self._flags, out_wind_ned_m_s, out_gust_rates_body_rad_s,
        )  # fmt: skip
        if guarded:
            self.warn_coarse_step()

    def describe(self, i: int) -> dict[str, Any]:
        """Vehicle ``i``'s resolved wind parameters and current turbulence scales (plain types).

        Returns:
            ``{"seed", "ground_altitude_m", "steady_ned_m_s", "shear", "gusts", "turbulence",
            "current"}`` (``wind_params.describe_record``); ``current`` (None before the first
            ``advance`` after a reset) holds the clock airspeed, height above ground, sigmas and
            scale lengths in the spec's convention at the last ``advance``.
        """
        i = int(i)
        p = self._params[i]
        diag = None if self._flags[i, 0] else self._data[i, D_DIAG : D_DIAG + NDIAG]
        return describe_record(p, self._gusts[i, : int(p["num_gusts"])], self._seeds[i], diag)
