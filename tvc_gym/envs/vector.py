"""``TvcVectorEnv``: N TVC-AVs as a native ``gymnasium.vector.VectorEnv`` (one engine, no loop).

>>> envs = gym.make_vec("TvcGym/Hover-v0", num_envs=1024)   # the vector_entry_point
>>> obs, infos = envs.reset(seed=0)                          # sub-env i gets seed 0 + i
>>> obs, rewards, terminated, truncated, infos = envs.step(envs.action_space.sample())

Every sub-env is exactly the single env (``TvcEnv``) with the same seed: observations, rewards,
flags and infos equal, bit for bit, those of ``gymnasium.vector.SyncVectorEnv`` over single envs
with the same ``autoreset_mode`` (tested for all three). ``autoreset_mode`` (the constructor's, or
``gym.make_vec(id, num_envs=N, autoreset_mode=...)``, reported in ``metadata["autoreset_mode"]``):

- ``SAME_STEP`` (default): a sub-env that terminates or truncates is reset inside the same
  ``step``; the returned observation is the new episode's first one, the last one is
  ``infos["final_obs"][i]`` and the last step's infos are ``infos["final_info"]`` (with the
  ``_key`` masks of the gymnasium convention). What ``Sb3VecEnv`` needs.
- ``NEXT_STEP`` (gymnasium's default; its vector observation wrappers and RLlib need it): the step
  that ends an episode returns its last observation; the next ``step`` ignores that sub-env's
  action and returns its reset (observation, reward 0, flags false, the reset infos).
- ``DISABLED``: nothing resets by itself; ``reset(options={"reset_mask": mask})`` resets the ended
  sub-envs, and stepping one that ended without that raises.

``reset(options={"reset_mask": mask})`` resets some sub-envs only;
``reset(options={"replay": [record, ...]})`` replays episode records
(``infos["episode_record"]``). ``render_mode="rgb_array"``: ``render()`` returns a tuple of one
frame per sub-env, as gymnasium's vector envs do (drawn only when called).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from tvc_gym.envs.config import EnvConfig, load_env_config
from tvc_gym.envs.engine import Engine, checked_seed
from tvc_gym.envs.rewards import REWARD_KEYS
from tvc_gym.envs.tasks import T_OPERATING_POINT
from tvc_gym.envs.termination import REASON_ARRAY


def _put(infos: dict, key: str, values: np.ndarray, mask: np.ndarray) -> None:
    infos[key] = values
    infos[f"_{key}"] = mask


def _frozen(mask: np.ndarray) -> np.ndarray:
    """``mask`` made read-only (one mask array is shared by the keys of an infos dict)."""
    mask.flags.writeable = False
    return mask


def _masked(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``values`` where ``mask``, zeros (or None for object arrays) elsewhere."""
    if values.dtype == object:
        out = np.full(values.shape, None, dtype=object)
    else:
        out = np.zeros_like(values)
    out[mask] = values[mask]
    return out


def autoreset_mode_of(mode: AutoresetMode | str) -> AutoresetMode:
    """``mode`` as an ``AutoresetMode`` (given as one, or as its value, e.g. ``"NextStep"``)."""
    if isinstance(mode, AutoresetMode):
        return mode
    try:
        return AutoresetMode(mode)
    except ValueError:
        pass
    known = ", ".join(m.value for m in AutoresetMode)
    raise ValueError(f"autoreset_mode must be an AutoresetMode or one of {known}, got {mode!r}")


class TvcVectorEnv(VectorEnv):
    """N TVC-AVs (module docstring).

    Args:
        num_envs: N >= 1.
        config: As for ``TvcEnv``.
        overrides: As for ``TvcEnv``.
        render_mode: ``None`` or ``"rgb_array"`` (one frame per sub-env).
        autoreset_mode: ``SAME_STEP`` (default), ``NEXT_STEP`` or ``DISABLED`` (module docstring).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": ["rgb_array"]}

    def __init__(
        self,
        num_envs: int = 1,
        config: EnvConfig | str | Path | Mapping[str, Any] | None = None,
        *,
        overrides: Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.SAME_STEP,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.autoreset_mode = autoreset_mode_of(autoreset_mode)
        self.config = load_env_config(config, overrides)
        self.engine = Engine(self.config, num_envs)
        self.num_envs = self.engine.num_envs
        self.observation_layout = self.engine.layout
        self.action_names = self.engine.action_names
        layout = self.observation_layout
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (len(self.action_names),), np.float32)
        self.single_observation_space = gym.spaces.Box(layout.low, layout.high, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.render_mode = render_mode
        self._renderer = None
        self.metadata = {
            **self.metadata,
            "render_fps": round(1.0 / self.engine.control_dt_s),
            "autoreset_mode": self.autoreset_mode,
        }
        # NEXT_STEP / DISABLED: the sub-envs whose episode ended on the last step.
        self._ended = np.zeros(self.num_envs, dtype=np.bool_)
        self._all = _frozen(np.ones(self.num_envs, dtype=np.bool_))
        # The step's termination reasons when no sub-env ended (most steps): one shared read-only
        # array, like the masks (indexing the object array costs 16 us at N = 4096).
        self._no_reasons = _frozen(REASON_ARRAY[np.zeros(self.num_envs, dtype=np.int64)])

    @property
    def control_dt_s(self) -> float:
        """Control step [s]."""
        return self.engine.control_dt_s

    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset all sub-envs (or ``options["reset_mask"]``); seed i is ``seed + i``."""
        engine, n = self.engine, self.num_envs
        if isinstance(seed, (int, np.integer)):
            seed = checked_seed(seed)  # the single env's rule (a bool is refused)
            self._np_random, self._np_random_seed = gym.utils.seeding.np_random(seed)
            seeds: list[int | None] = [checked_seed(seed + i) for i in range(n)]
        elif seed is None:
            seeds = [None] * n
        else:
            seeds = [checked_seed(s) for s in seed]
            if len(seeds) != n:
                raise ValueError(f"seed must be an int or {n} seeds, got {len(seeds)}")
        options = {} if options is None else dict(options)
        mask = np.asarray(options.pop("reset_mask", self._all), dtype=np.bool_)
        if mask.shape != (n,):
            raise ValueError(f"reset_mask must have shape ({n},), got {mask.shape}")
        replay = options.pop("replay", None)
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; known: reset_mask, replay")
        rows = np.flatnonzero(mask).astype(np.int64)
        given = [(i, s) for i, s in enumerate(seeds) if s is not None and mask[i]]
        if given:
            engine.seed(np.array([i for i, _ in given], dtype=np.int64), [s for _, s in given])
        fresh = rows[~engine.seeded[rows]]
        if fresh.size:
            engine.seed(fresh, self.np_random.integers(2**63, size=fresh.size).tolist())
        if replay is not None:
            replay = list(replay)
            if len(replay) != rows.size:
                raise ValueError(f"replay needs {rows.size} records (one per reset sub-env)")
        engine.reset_rows(rows, replay)
        self._ended[rows] = False
        infos: dict[str, Any] = {}
        _put(infos, "state", _masked(engine.sim.state, mask), mask.copy())
        _put(infos, "time_s", _masked(engine.time_s(), mask), mask.copy())
        _put(infos, "episode_record", self._episode_infos(rows), mask.copy())
        return engine.obs.copy(), infos

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Step every sub-env; ended ones are reset as ``autoreset_mode`` says (module docstring).

        The returned arrays are fresh every step (the engine's kernel writes them); the ``_key``
        masks of the infos are read-only arrays shared by the keys of one step, and on a step
        where no sub-env ended ``termination_reason`` is one shared read-only array of "none".
        """
        if self.autoreset_mode is not AutoresetMode.SAME_STEP:
            return self._step_later(actions)
        engine = self.engine
        out = engine.new_outputs()
        engine.step(actions, out)
        terminated = out.code != 0
        truncated = out.truncated
        done = terminated | truncated
        step_info = self._step_infos(out)
        infos: dict[str, Any] = {}
        if not done.any():
            for key, value in step_info.items():
                _put(infos, key, value, self._all)
            return out.obs, out.reward, terminated, truncated, infos
        rows = np.flatnonzero(done).astype(np.int64)
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in rows:
            final_obs[i] = out.obs[i].copy()
        done_mask = _frozen(done)
        _put(infos, "final_obs", final_obs, done_mask)
        final_info: dict[str, Any] = {}
        for key, value in step_info.items():
            _put(final_info, key, _masked(value, done), done_mask)
        _put(infos, "final_info", final_info, done_mask)
        self._reset_in_place(rows, done, done_mask, out, step_info, infos)
        return out.obs, out.reward, terminated, truncated, infos

    def _reset_in_place(self, rows, reset, reset_mask, out, step_info, infos) -> None:
        """Reset ``rows`` (mask ``reset``) after a step, their resets replacing the step's outputs.

        Their reset observations, states and infos replace the step's in ``out`` and ``infos``
        (the other rows keep their step keys), as ``SyncVectorEnv`` batches a sub-env's reset
        infos in place of its step infos.
        """
        engine = self.engine
        engine.reset_rows(rows)
        going = ~reset
        if going.any():
            going_mask = _frozen(going)
            for key, value in step_info.items():
                if key not in ("state", "time_s"):
                    _put(infos, key, _masked(value, going), going_mask)
        out.obs[rows] = engine.obs[rows]  # the new episodes' first observations
        out.state[rows] = engine.sim.state[rows]  # the other rows are unchanged since the step
        _put(infos, "state", out.state, self._all)
        _put(infos, "time_s", engine.time_s(), self._all)
        _put(infos, "episode_record", self._episode_infos(rows), reset_mask)

    def _step_later(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """``step`` in ``NEXT_STEP`` and ``DISABLED`` modes.

        In ``NEXT_STEP`` the sub-envs that ended on the last step are stepped once more with a
        zero action (every row is one compiled call) and then reset, which restarts everything of
        theirs from their episode streams, so the extra step leaves no trace: they return their
        reset observation, reward 0, false flags and their reset infos, as ``SyncVectorEnv``'s
        sub-envs do.
        """
        engine = self.engine
        pending = self._ended
        if pending.any():
            if self.autoreset_mode is AutoresetMode.DISABLED:
                rows = np.flatnonzero(pending).tolist()
                raise RuntimeError(
                    f"sub-envs {rows} ended and autoreset_mode is DISABLED: reset them with "
                    "reset(options={'reset_mask': mask}) before the next step"
                )
            actions = np.array(actions, dtype=np.float64)  # their actions are ignored
            if actions.shape == engine.clipped.shape:
                actions[pending] = 0.0
        out = engine.new_outputs()
        engine.step(actions, out)
        terminated = out.code != 0
        truncated = out.truncated
        step_info = self._step_infos(out)
        infos: dict[str, Any] = {}
        if not pending.any():
            for key, value in step_info.items():
                _put(infos, key, value, self._all)
            self._ended = terminated | truncated
            return out.obs, out.reward, terminated, truncated, infos
        rows = np.flatnonzero(pending).astype(np.int64)
        self._reset_in_place(rows, pending, _frozen(pending.copy()), out, step_info, infos)
        out.reward[rows] = 0.0
        terminated[rows] = False
        truncated[rows] = False
        self._ended = terminated | truncated
        return out.obs, out.reward, terminated, truncated, infos

    def _step_infos(self, out) -> dict[str, Any]:
        """The step's infos from its output arrays (views of them where they are not reused)."""
        infos: dict[str, Any] = {key: out.terms[:, k] for k, key in enumerate(REWARD_KEYS)}
        infos["state"] = out.state
        infos["time_s"] = self.engine.time_s()
        infos["termination_code"] = out.code
        infos["termination_reason"] = REASON_ARRAY[out.code] if out.code.any() else self._no_reasons
        return infos

    def _episode_infos(self, rows: np.ndarray) -> dict[str, Any]:
        """``info["episode_record"]`` of ``rows``, batched as gymnasium batches single-env infos."""
        engine, n = self.engine, self.num_envs
        mask = np.zeros(n, dtype=np.bool_)
        mask[rows] = True

        def col(values: np.ndarray) -> np.ndarray:
            return _masked(np.asarray(values), mask)

        out: dict[str, Any] = {}
        seeds = engine.record_seeds
        _put(out, "id", col(seeds[:, 0]), mask.copy())
        point = engine.task[:, T_OPERATING_POINT].astype(np.int64)
        _put(out, "operating_point", col(point), mask.copy())
        parameters: dict[str, Any] = {}
        for j, name in enumerate(engine.sampler.names):
            _put(parameters, name, col(engine.record_parameters[:, j]), mask.copy())
        _put(out, "parameters", parameters, mask.copy())
        _put(out, "initial_state", col(engine.record_initial_state), mask.copy())
        _put(out, "initial_commands", col(engine.record_initial_commands), mask.copy())
        _put(out, "reference", col(engine.reference), mask.copy())
        _put(out, "task", col(engine.task), mask.copy())
        _put(out, "sensor_seed", col(seeds[:, 1]), mask.copy())
        _put(out, "wind_seed", col(seeds[:, 2]), mask.copy())
        if engine.noise_dist is not None:
            _put(out, "sensor_noise_scale", col(engine.record_noise_scale), mask.copy())
        if engine.wind_random is not None:
            wind: dict[str, Any] = {}
            w = engine.record_wind
            _put(wind, "turbulence_model", col(w[:, 0].astype(np.int64)), mask.copy())
            _put(wind, "intensity", col(w[:, 1].astype(np.int64)), mask.copy())
            _put(wind, "steady_speed_m_s", col(w[:, 2]), mask.copy())
            _put(wind, "direction_from_deg", col(w[:, 3]), mask.copy())
            _put(out, "wind", wind, mask.copy())
        return out

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One (480, 640, 3) uint8 frame per sub-env (``"rgb_array"``), else None.

        The frames are those of ``TvcEnv.render`` for each row (the same renderer); nothing of
        ``tvc_gym.viz`` is imported before the first call.
        """
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            from tvc_gym.viz.geometry import VehicleGeometry
            from tvc_gym.viz.render import Renderer

            self._renderer = Renderer(VehicleGeometry.from_vehicle(self.engine.sim.vehicle))
        engine = self.engine
        times = engine.time_s()
        return tuple(
            self._renderer.render_simulator(
                engine.sim,
                i,
                reference_q_body_to_ned=engine.reference_q_body_to_ned(i),
                time_s=float(times[i]),
            )
            for i in range(self.num_envs)
        )
