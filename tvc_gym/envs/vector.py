"""``TvcVectorEnv``: N TVC-AVs as a native ``gymnasium.vector.VectorEnv`` (one engine, no loop).

>>> envs = gym.make_vec("TvcGym/Hover-v0", num_envs=1024)   # the vector_entry_point
>>> obs, infos = envs.reset(seed=0)                          # sub-env i gets seed 0 + i
>>> obs, rewards, terminated, truncated, infos = envs.step(envs.action_space.sample())

Every sub-env is exactly the single env (``TvcEnv``) with the same seed: observations, rewards,
flags and infos equal, bit for bit, those of ``gymnasium.vector.SyncVectorEnv`` over single envs
with ``autoreset_mode=SAME_STEP`` (tested). Autoreset is same-step
(``metadata["autoreset_mode"] = AutoresetMode.SAME_STEP``): a sub-env that terminates or truncates
is reset inside the same ``step``; the returned observation is the new episode's first one, the
last one is ``infos["final_obs"][i]`` and the last step's infos are ``infos["final_info"]`` (with
the ``_key`` masks of the gymnasium convention). ``reset(options={"reset_mask": mask})`` resets
some sub-envs only; ``reset(options={"replay": [record, ...]})`` replays N episode records.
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


class TvcVectorEnv(VectorEnv):
    """N TVC-AVs (module docstring).

    Args:
        num_envs: N >= 1.
        config: As for ``TvcEnv``.
        overrides: As for ``TvcEnv``.
        render_mode: Only ``None``.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        config: EnvConfig | str | Path | Mapping[str, Any] | None = None,
        *,
        overrides: Mapping[str, Any] | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode must be None (no renderer), got {render_mode!r}")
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
        self.render_mode = None
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.engine.control_dt_s)}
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
        infos: dict[str, Any] = {}
        _put(infos, "state", _masked(engine.sim.state, mask), mask.copy())
        _put(infos, "time_s", _masked(engine.time_s(), mask), mask.copy())
        _put(infos, "episode", self._episode_infos(rows), mask.copy())
        return engine.obs.copy(), infos

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Step every sub-env; finished ones are reset in the same call (module docstring).

        The returned arrays are fresh every step (the engine's kernel writes them); the ``_key``
        masks of the infos are read-only arrays shared by the keys of one step, and on a step
        where no sub-env ended ``termination_reason`` is one shared read-only array of "none".
        """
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
        engine.reset_rows(rows)
        going = ~done
        if going.any():
            going_mask = _frozen(going)
            for key, value in step_info.items():
                if key not in ("state", "time_s"):
                    _put(infos, key, _masked(value, going), going_mask)
        out.obs[rows] = engine.obs[rows]  # the new episodes' first observations
        out.state[rows] = engine.sim.state[rows]  # the other rows are unchanged since the step
        _put(infos, "state", out.state, self._all)
        _put(infos, "time_s", engine.time_s(), self._all)
        _put(infos, "episode", self._episode_infos(rows), done_mask)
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
        """``info["episode"]`` of ``rows``, batched as gymnasium batches single-env infos."""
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

    def render(self) -> None:
        """No renderer."""
        return None
