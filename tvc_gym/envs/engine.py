"""The batched engine shared by the single env (N = 1) and the vector env.

``Engine`` owns the simulator, the measurement source and every per-vehicle array; a control step
is one compiled call, ``engine_step.engine_step`` on a ``workspace`` handle of all of them
(actions, wind, physics, sensors, AHRS, observation, reward, termination). Resets work on any
subset of rows, so the vector env autoresets finished vehicles without touching the others.

Seeding (ARCHITECTURE section 5): ``seed(rows, seeds)`` turns each seed into a vehicle's
*episode stream* (``rng.seed_streams(seed, "episodes")``). Every reset of a row draws
``observe.EPISODE_WORDS`` from it: independent stream seeds for the start state, the parameters,
the reference, the wind and the sensors of that episode. A row's episodes depend only on its
seed, so the vector env with seeds [s0..sN-1] equals N single envs with those seeds bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from tvc_gym.config.base import ReadOnlyMapping
from tvc_gym.config.packing import pack_estimator, pack_sensors, pack_wind
from tvc_gym.config.randomization import applied_wind_choices, wind_config
from tvc_gym.config.wind import WindConfig
from tvc_gym.envs import actions as act
from tvc_gym.envs import observe as kn
from tvc_gym.envs import tasks as tk
from tvc_gym.envs import workspace
from tvc_gym.envs.config import EnvConfig, default_fields
from tvc_gym.envs.engine_step import OK, engine_step, reset_observation, set_outputs
from tvc_gym.envs.layout import ACTION_NAMES, F_PREV_ACTION, NUM_MEASURED, ObservationLayout
from tvc_gym.envs.rewards import NUM_TERMS, W_ATTITUDE_SCALE, weights_vector
from tvc_gym.envs.sampling import ParameterSampler
from tvc_gym.envs.sources import MeasurementSource
from tvc_gym.envs.starts import cached_vehicle, start_points
from tvc_gym.envs.termination import limits_vector
from tvc_gym.physics import state as sx
from tvc_gym.physics.jit import PARALLEL_MIN_VEHICLES, jit
from tvc_gym.physics.rng import next_uniform, seed_streams
from tvc_gym.physics.sensing.estimator import NOUT_ESTIMATE, AttitudeEstimator
from tvc_gym.physics.sensing.params import NOUT
from tvc_gym.physics.sensing.suite import SensorSuite
from tvc_gym.physics.simulator import Simulator
from tvc_gym.physics.wind.field import WindField

MAX_SEED = 2**64
"""Seeds are integers in ``[0, MAX_SEED)`` (the episode streams' 64-bit words)."""


def checked_seed(seed: Any) -> int | None:
    """The one seed rule of the single and the vector env, a valid seed as a Python int.

    None, or an integer (Python or numpy, not bool) in ``[0, MAX_SEED)``.

    Raises:
        TypeError: For a bool, float, text or other non-integer.
        ValueError: For a negative or too large integer.
    """
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed must be None or an integer, got {seed!r} ({type(seed).__name__})")
    if not 0 <= int(seed) < MAX_SEED:
        raise ValueError(f"seed must be in [0, 2**64), got {seed}")
    return int(seed)


class StepOutputs(NamedTuple):
    """Per-step copies of the engine's outputs (``Engine.new_outputs``), written by the step."""

    obs: np.ndarray
    reward: np.ndarray
    terms: np.ndarray
    state: np.ndarray
    code: np.ndarray
    truncated: np.ndarray


WIND_CHOICES = ("turbulence_model", "intensity", "steady_speed_m_s", "direction_from_deg")
"""Columns of a randomized wind choice (``tvc_gym.envs.sampling.ParameterSampler.draw``)."""


@jit
def uniform_rows(states, out):
    """Fill ``out[j]`` with uniforms drawn in order from stream ``states[j]``."""
    for j in range(out.shape[0]):
        for k in range(out.shape[1]):
            out[j, k] = next_uniform(states, j)


class Engine:
    """N vehicles of one ``EnvConfig`` (see the module docstring).

    Attributes:
        config: The configuration.
        num_envs: N.
        layout: The observation layout.
        action_names: Names of the action elements.
        sim: The simulator (``sim.state`` is the true state).
        obs, reward, terms, code, truncated: Outputs of the last step/reset, per row.
        record_*: What each row's current episode sampled (``info["episode_record"]``).
    """

    def __init__(self, config: EnvConfig, num_envs: int) -> None:
        if int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.config = config
        self.num_envs = n = int(num_envs)
        self.vehicle = cached_vehicle(config.vehicle)
        nominal = self.vehicle.params
        self._starts, self._start_commands, self.trims = start_points(config)
        self.sampler = ParameterSampler(config.randomization_config, nominal)
        self._nominal_batch = self.vehicle.batch(n)
        self.noise_dist = config.randomization_config.sensor_noise_scale
        self.wind_random = config.randomization_config.wind
        phys = config.physics
        calm = config.wind == WindConfig() and self.wind_random is None
        self._wind_packed = pack_wind(config.wind)  # the configured wind, packed once
        self.wind = None if calm else WindField(self._wind_packed, n, config.control_dt_s)
        self.sim = Simulator(
            self.vehicle, n, dt_s=phys.dt_s, substeps=phys.substeps, integrator=phys.integrator,
            wind=self.wind,
        )  # fmt: skip
        self.control_dt_s = self.sim.control_dt_s
        source = config.observation.source
        self.source = MeasurementSource(
            source, n, self.control_dt_s, config.sensors, config.estimator,
            align_bias=config.observation.ahrs_alignment == "attitude_and_bias",
        )  # fmt: skip
        self.action_mode = config.action.mode
        self.action_names = ACTION_NAMES[self.action_mode]
        fields = config.observation.fields or default_fields(config)
        self.layout = ObservationLayout.build(fields, source, self.action_names)
        self._mode = act.MODE_DIRECT if self.action_mode == "direct" else act.MODE_TVC
        self._low, self._high, self._roll_range = act.command_limits(self.sim.params)
        self._center = act.zero_center(n)
        width = len(self.action_names)
        # The action map writes the simulator's own record of the held commands (what
        # ``Simulator.step`` would copy there), so the step copies nothing.
        self._commands = self.sim.kernel_arrays().commands
        self.clipped = np.zeros((n, width))
        self._previous = np.zeros((n, width))
        self.reference = np.zeros((n, 3, tk.NR))
        self.task = np.zeros((n, tk.NT))
        self.steps = np.zeros(n, dtype=np.int64)
        self._measured = np.zeros((n, NUM_MEASURED))
        self._features = np.zeros((n, F_PREV_ACTION + width))
        self._truth = np.zeros((n, kn.NX_TRUTH))
        self.obs = np.zeros((n, self.layout.size), dtype=np.float32)
        self.terms = np.zeros((n, NUM_TERMS))
        self.reward = np.zeros(n)
        self.code = np.zeros(n, dtype=np.int64)
        self.truncated = np.zeros(n, dtype=np.bool_)
        self._streams = np.zeros(n, dtype=np.uint64)
        self._seeded = np.zeros(n, dtype=np.bool_)
        self._bounds = self.layout.high.astype(np.float64)
        self._settings = kn.settings_vector(
            self.control_dt_s, config.max_episode_steps, source,
            weights_vector(config.reward), limits_vector(config.termination), self.layout.columns,
        )  # fmt: skip
        self._sampling = tk.sampling_settings(config.task)
        self.rows = np.arange(n, dtype=np.int64)
        self.record_seeds = np.zeros((n, len(kn.RECORD_SEEDS)), dtype=np.int64)
        self.record_parameters = np.zeros((n, self.sampler.size))
        self.record_noise_scale = np.ones(n)
        self.record_initial_state = np.zeros((n, sx.NX))
        self.record_initial_commands = np.zeros((n, sx.NU))
        self.record_wind = np.full((n, len(WIND_CHOICES)), np.nan)
        # Kernel arguments bound once (every array is owned for the engine's life and written in
        # place), so a step does no attribute lookups.
        sim = self.sim.kernel_arrays()
        self._sensing = source != "true"
        self._randomized = bool(
            self.sampler.size or self.noise_dist is not None or self.wind_random is not None
        )
        self._commit_args = (
            sim.params, sim.state, sim.buffers, sim.heads, sim.commands, sim.diverged,
            self.steps, sim.wind, sim.gust, self._center,
            config.action.center == "trim", self.record_initial_state,
            self.record_initial_commands,
        )  # fmt: skip
        self._imu_inputs = np.zeros((2, n, 3))  # specific force, angular acceleration
        self._raw = np.zeros((n, NOUT))
        self._estimate = np.zeros((n, NOUT_ESTIMATE))
        self._reset_once = np.zeros(n, dtype=np.bool_)
        self._all_reset = False
        self._ws = None
        self._ws_owned = ()
        self._bind_workspace()

    def __getstate__(self) -> dict[str, Any]:
        """Pickle and ``copy.deepcopy`` without the compiled handle (it does not pickle)."""
        state = self.__dict__.copy()
        state["_ws"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore, then rebind the handle to the restored arrays (the copy's own)."""
        self.__dict__.update(state)
        self._copying = False  # the new handle writes the engine's own outputs
        self._bind_workspace()

    def _owned_arrays(self) -> tuple:
        """The owners' arrays that a reset may reallocate (the workspace holds them)."""
        wind, suite = self.wind, self.source.suite
        wind_arrays = None if wind is None else wind.kernel_arrays()
        return (
            None if wind is None else wind_arrays.gusts,
            None if wind is None else wind_arrays.data,
            None if suite is None else suite.kernel_arrays().lines,
            self.sim.kernel_arrays().buffers,
        )

    def _bind_workspace(self) -> None:
        """(Re)build the ``workspace`` handle of every array ``engine_step`` uses.

        Each owner hands over its own arrays through its public ``kernel_arrays()``; a source
        without wind, sensors or AHRS gets a one-vehicle stand-in (never run: the step's flags
        skip it) so that the handle is typed the same for every configuration.
        """
        n = self.num_envs
        sim = self.sim.kernel_arrays()
        wind = self.wind if self.wind is not None else WindField(None, 1, self.control_dt_s)
        source = self.source
        suite = source.suite
        if suite is None:
            suite = SensorSuite(pack_sensors(self.config.sensors), 1, self.control_dt_s)
        estimator = source.estimator
        if estimator is None:
            estimator = AttitudeEstimator(pack_estimator(self.config.estimator), 1)
        wind, suite, estimator = (
            wind.kernel_arrays(),
            suite.kernel_arrays(),
            estimator.kernel_arrays(),
        )
        values = {
            "parallel": n >= PARALLEL_MIN_VEHICLES,
            "source": kn.SOURCE_CODES[self.config.observation.source],
            "has_wind": self.wind is not None,
            "mode": self._mode, "center": self._center, "low": self._low, "high": self._high,
            "roll_range": self._roll_range, "commands": self._commands, "clipped": self.clipped,
            "state": sim.state, "params": sim.params,
            "alpha_grid": sim.alpha_grid, "mach_grid": sim.mach_grid, "table": sim.table,
            "coeffs": sim.coeffs, "delays": sim.delays, "buffers": sim.buffers,
            "heads": sim.heads, "wind": sim.wind, "gust": sim.gust,
            "gravity": sim.gravity, "dt": sim.dt, "substeps": sim.substeps,
            "rigid_substeps": sim.rigid_substeps, "integrator": sim.integrator,
            "scratch": sim.scratch, "trace": sim.trace, "diverged": sim.diverged,
            "wind_params": wind.params, "wind_gusts": wind.gusts, "wind_data": wind.data,
            "wind_rng": wind.rng, "wind_dt": wind.dt, "wind_flags": wind.flags,
            "sensor_params": suite.params, "sensor_dyn": suite.dyn,
            "sensor_clock": suite.clock, "sensor_lines": suite.lines,
            "sensor_streams": suite.streams, "specific_force": self._imu_inputs[0],
            "angular_accel": self._imu_inputs[1], "raw": self._raw,
            "est_params": estimator.params, "est_state": estimator.est,
            "est_cov": estimator.cov, "est_work": estimator.work, "est_vec": estimator.vec,
            "est_ready": estimator.ready, "control_dt": self.control_dt_s,
            "estimate": self._estimate,
            "measured": self._measured, "previous": self._previous, "reference": self.reference,
            "task": self.task, "steps": self.steps, "settings": self._settings,
            "columns": self.layout.columns, "bounds": self._bounds, "features": self._features,
            "truth": self._truth, "obs": self.obs, "terms": self.terms, "reward": self.reward,
            "code": self.code, "truncated": self.truncated, "copy_out": False,
            **{f"out_{name}": a for name, a in self._own_outputs()._asdict().items()},
        }  # fmt: skip
        self._ws = workspace.build(values)
        self._arrays = ReadOnlyMapping(
            {
                **values,
                "sampling": self._sampling,
                "starts": self._starts,
                "start_commands": self._start_commands,
            }
        )
        self._copying = False
        self._ws_owned = self._owned_arrays()

    def kernel_arrays(self) -> Mapping[str, Any]:
        """Every array (and flag) the compiled step works on, by its ``workspace`` field name.

        A read-only view of the same objects the step's handle holds (plus the episode
        sampler's ``sampling``, ``starts`` and ``start_commands``), for code that composes the
        step from its stages, e.g. the tests that check the one-call step against the standalone
        objects bit for bit. Rebuilt when a reset reallocates an array.
        """
        return self._arrays

    # -- seeding and resets -----------------------------------------------------------------

    def seed(self, rows: np.ndarray, seeds: Sequence[int]) -> None:
        """Start the episode streams of ``rows`` from ``seeds`` (non-negative integers)."""
        self._streams[rows] = seed_streams([int(s) for s in seeds], "episodes")
        self._seeded[rows] = True

    @property
    def seeded(self) -> np.ndarray:
        """(N,) bool: rows whose episode stream was started."""
        return self._seeded

    def reset_rows(self, rows: np.ndarray, replay: Sequence[Mapping] | None = None) -> None:
        """Start a new episode on ``rows`` (int64 indices): sampled, or replayed from records.

        Args:
            rows: (k,) distinct vehicle indices.
            replay: optional k ``info["episode_record"]`` records to replay instead of sampling (the
                episode streams are not advanced for them).
        """
        k = rows.size
        start = np.zeros((k, sx.NX))
        start_cmd = np.zeros((k, sx.NU))
        if replay is None:
            words = np.zeros((k, kn.NUM_WORDS), dtype=np.uint64)
            kn.begin_episodes(
                rows, self._streams, words, self._sampling, self._starts, self._start_commands,
                start, start_cmd, self.reference, self.task, self.record_seeds,
            )  # fmt: skip
            if self._randomized:
                values, noise, winds = self._sample_parameters(words[:, kn.W_PARAMETERS].copy())
                self.record_parameters[rows] = values
                self.record_noise_scale[rows] = noise
                self.record_wind[rows] = applied_wind_choices(self.config.wind, winds)
        else:
            self._unpack(rows, replay, start, start_cmd)
        values = self.record_parameters[rows]
        steady = self._wind_rows(rows, None if replay else start)
        if self.sampler.size:
            self._set_parameters(rows, values)
        kn.commit_rows(rows, start, start_cmd, *self._commit_args)
        if steady is not None:
            self.sim.wind_ned_m_s[rows] = steady
        if self._sensing:
            scale = None if self.noise_dist is None else self.record_noise_scale[rows]
            self.source.reset_rows(
                rows, self.record_seeds[rows, 1], scale, start[:, sx.Q_BODY_TO_NED]
            )
        owned = self._owned_arrays()
        if any(a is not b for a, b in zip(owned, self._ws_owned, strict=True)):
            self._bind_workspace()
        reset_observation(self._ws, rows)
        if not self._all_reset:
            self._reset_once[rows] = True
            self._all_reset = bool(self._reset_once.all())

    def _sample_parameters(self, states: np.ndarray):
        """Parameters, sensor-noise scale and wind choice from the parameters streams."""
        draws = np.zeros((states.size, self.sampler.num_draws))
        uniform_rows(states, draws)
        return self.sampler.draw(draws)

    def _wind_rows(self, rows: np.ndarray, start: np.ndarray | None) -> np.ndarray | None:
        """Restart the wind of ``rows``; start ground velocities carry the steady wind.

        Returns:
            (k, 3) steady wind NED [m/s] to hold until the first step (None without a field).
        """
        if self.wind is None:
            return None
        configs = [self.config.wind] * rows.size
        winds = [self._wind_packed] * rows.size
        if self.wind_random is not None:
            configs = [wind_config(self.config.wind, choice) for choice in self.record_wind[rows]]
            winds = [pack_wind(c) for c in configs]
        self.wind.reset(self.record_seeds[rows, 2].tolist(), winds, indices=rows)
        steady = np.array([c.steady.velocity_ned_m_s for c in configs], dtype=np.float64)
        if start is not None:  # a replayed start state already carries it
            kn.add_wind_to_velocity(start, steady)
        return steady

    def _set_parameters(self, rows: np.ndarray, values: np.ndarray) -> None:
        params = self._nominal_batch[: rows.size].copy()
        self.sampler.apply(params, values)
        # The set (servo dynamics included, delays excluded) was checked at build.
        self.sim.set_rows(rows, params, servo_dynamics=self.sampler.servo_dynamics)

    def _unpack(self, rows, records: Sequence[Mapping], start, start_cmd) -> None:
        """Write replay records into the row arrays and the staging start arrays."""
        if len(records) != rows.size:
            raise ValueError(f"replay needs {rows.size} records, got {len(records)}")
        for j, rec in enumerate(records):
            i = rows[j]
            try:
                start[j] = np.asarray(rec["initial_state"], dtype=np.float64).reshape(sx.NX)
                start_cmd[j] = np.asarray(rec["initial_commands"], dtype=np.float64)
                self.reference[i] = np.asarray(rec["reference"], dtype=np.float64)
                self.task[i] = np.asarray(rec["task"], dtype=np.float64)
                self.record_parameters[i] = self.sampler.from_record(rec["parameters"])[0]
                self.record_noise_scale[i] = float(rec.get("sensor_noise_scale", 1.0))
                self.record_seeds[i] = [int(rec[name]) for name in kn.RECORD_SEEDS]
                if self.wind_random is not None:
                    self.record_wind[i] = [float(rec["wind"][name]) for name in WIND_CHOICES]
            except (KeyError, TypeError, ValueError) as exc:
                raise ValueError(
                    f"bad replay record {j}: {exc!r} (pass info['episode_record'])"
                ) from exc

    # -- stepping -----------------------------------------------------------------------------

    def step(self, actions: np.ndarray, outputs: StepOutputs | None = None) -> None:
        """Advance every row one control step with (N, A) actions; outputs in the arrays.

        Args:
            actions: (N, A) actions.
            outputs: optional fresh arrays (``new_outputs``) that also receive the step's
                observations, rewards, reward terms, states, termination codes and truncation
                flags (before any reset).

        Raises:
            ValueError: wrong shape, or a NaN/inf action (naming the env and the action).
        """
        a = np.ascontiguousarray(actions, dtype=np.float64)
        if a.shape != self.clipped.shape:
            raise ValueError(
                f"actions must have shape {self.clipped.shape} "
                f"({', '.join(self.action_names)}), got {np.shape(actions)}"
            )
        self.advance(a, outputs)

    def new_outputs(self) -> StepOutputs:
        """Uninitialised arrays for ``step(actions, outputs)``, shaped as the engine's own."""
        return StepOutputs(
            np.empty_like(self.obs), np.empty_like(self.reward), np.empty_like(self.terms),
            np.empty_like(self.sim.state), np.empty_like(self.code),
            np.empty_like(self.truncated),
        )  # fmt: skip

    def _own_outputs(self) -> StepOutputs:
        """The workspace's ``out_*`` arrays when the step copies nothing: the engine's own."""
        return StepOutputs(
            self.obs, self.reward, self.terms, self.sim.state, self.code, self.truncated
        )

    def advance(self, actions: np.ndarray, outputs: StepOutputs | None = None) -> None:
        """``step`` with (N, A) actions already C-contiguous float64 of the right shape."""
        if not self._all_reset:
            raise RuntimeError("every row must be reset before the first step")
        if outputs is not None:
            set_outputs(self._ws, True, *outputs)
            self._copying = True
        elif self._copying:
            set_outputs(self._ws, False, *self._own_outputs())
            self._copying = False
        result = engine_step(self._ws, actions)
        if result != OK:
            if result >= 0:
                self._bad_action(actions, result)
            self.wind.warn_coarse_step()  # the field's own warn-once (as WindField.advance)
        self.sim.time_s += self.control_dt_s

    def _bad_action(self, a: np.ndarray, bad: int) -> None:
        i, j = divmod(bad, a.shape[1])
        where = f"env {i}, " if self.num_envs > 1 else ""
        raise ValueError(
            f"action {self.action_names[j]!r} ({where}index {j}) is {a[i, j]}: actions must "
            "be finite (values outside [-1, 1] are clipped); nothing was advanced"
        )

    # -- reports ------------------------------------------------------------------------------

    def episode_record(self, i: int) -> dict:
        """Row i's ``info["episode_record"]``: everything its episode sampled, replayable."""
        record = {
            "id": int(self.record_seeds[i, 0]),
            "operating_point": int(self.task[i, tk.T_OPERATING_POINT]),
            "parameters": {
                name: float(self.record_parameters[i, j])
                for j, name in enumerate(self.sampler.names)
            },
            "initial_state": self.record_initial_state[i].copy(),
            "initial_commands": self.record_initial_commands[i].copy(),
            "reference": self.reference[i].copy(),
            "task": self.task[i].copy(),
            "sensor_seed": int(self.record_seeds[i, 1]),
            "wind_seed": int(self.record_seeds[i, 2]),
        }
        if self.noise_dist is not None:
            record["sensor_noise_scale"] = float(self.record_noise_scale[i])
        if self.wind_random is not None:
            w = self.record_wind[i]
            record["wind"] = {
                "turbulence_model": int(w[0]),
                "intensity": int(w[1]),
                "steady_speed_m_s": float(w[2]),
                "direction_from_deg": float(w[3]),
            }
        return record

    def time_s(self) -> np.ndarray:
        """(N,) episode time of each row [s]."""
        return self.steps * self.control_dt_s

    def reference_q_body_to_ned(self, i: int) -> np.ndarray:
        """(4,) row i's reference attitude at its current time (scalar-first quaternion)."""
        t = float(self.steps[i]) * self.control_dt_s
        return np.array(tk.reference_attitude(self.reference[i], self.task[i], t, np.zeros(3)))

    def attitude_reward_scale_rad(self) -> float:
        """The attitude reward term's scale s [rad] the compiled step uses now."""
        return float(self._settings[kn.E_WEIGHTS + W_ATTITUDE_SCALE])

    def set_attitude_reward_scale(self, scale_rad: float) -> None:
        """Change the attitude reward term's scale s [rad] from the next step on (a curriculum).

        The compiled step reads it from the engine's settings vector, so no rebuild is needed;
        every other reward weight stays as configured.
        """
        if not (math.isfinite(scale_rad) and scale_rad > 0.0):
            raise ValueError(f"attitude reward scale must be finite and > 0 rad, got {scale_rad}")
        self._settings[kn.E_WEIGHTS + W_ATTITUDE_SCALE] = scale_rad
