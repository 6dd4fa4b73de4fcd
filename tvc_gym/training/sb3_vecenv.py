"""Stable-Baselines3 adapter: a same-step-autoreset gymnasium ``VectorEnv`` as an SB3 ``VecEnv``.

SB3 expects the old vector API: ``step_wait() -> (obs, rewards, dones, infos)`` with ``infos`` a
list of per-env dicts, the last observation of a finished episode in
``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]`` true when it ended by
the time limit rather than a termination (so PPO bootstraps it). A gymnasium vector env with
``AutoresetMode.SAME_STEP`` already returns the new episode's first observation and the old one in
``infos["final_obs"]``, so the adapter only reshapes (the SB3 anchor is
``DummyVecEnv.step_wait``; IsaacLab's ``isaaclab_rl/sb3.py`` does the same for its vector envs).

>>> import gymnasium as gym, tvc_gym
>>> from stable_baselines3 import PPO
>>> from stable_baselines3.common.vec_env import VecMonitor
>>> venv = VecMonitor(Sb3VecEnv(gym.make_vec("TvcGym/Hover-v0", num_envs=64)))
>>> model = PPO("MlpPolicy", venv).learn(100_000)

Per-env info dicts stay small (they are built every step): only finished envs get
``terminal_observation`` and ``TimeLimit.truncated`` (SB3 reads them only for finished envs),
plus the keys named in ``info_keys`` for every env. The vector env's own (batched) infos of the
last reset or step stay readable as ``last_infos`` (e.g. for ``training.privileged``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

__all__ = ["Sb3VecEnv"]


class Sb3VecEnv(VecEnv):
    """SB3 view of a gymnasium vector env with same-step autoreset.

    Args:
        venv: e.g. ``gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=N)``.
        info_keys: vector-info keys copied into every env's dict (e.g. ``("reward_attitude",)``).

    Raises:
        ValueError: If ``venv`` does not declare ``metadata["autoreset_mode"]`` = SAME_STEP.
    """

    def __init__(self, venv: gym.vector.VectorEnv, info_keys: Sequence[str] = ()) -> None:
        mode = venv.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise ValueError(
                "Sb3VecEnv needs a vector env with metadata['autoreset_mode'] = "
                f"AutoresetMode.SAME_STEP, got {mode!r}"
            )
        self.venv = venv
        self.info_keys = tuple(info_keys)
        self.step_seconds = 0.0  # wall-clock spent in step_wait (training's time split)
        self.last_infos: dict[str, Any] = {}  # the vector env's infos of the last reset or step
        self._actions: np.ndarray | None = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self.reset_infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]

    def reset(self) -> np.ndarray:
        """Reset every env (with the seeds given to ``seed``, used once)."""
        seeds = self._seeds
        seed = None if all(s is None for s in seeds) else seeds
        options = self._options[0] if self._options and self._options[0] else None
        obs, infos = self.venv.reset(seed=seed, options=options)
        self.last_infos = infos
        self.reset_infos = self._per_env(infos, np.ones(self.num_envs, dtype=np.bool_))
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions of the next ``step_wait``."""
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        """Step the vector env; convert to SB3's (obs, rewards, dones, infos)."""
        started = time.perf_counter()
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        self.last_infos = infos
        dones = terminated | truncated
        out = self._per_env(infos, dones)
        if dones.any():
            final_obs = infos["final_obs"]
            for i in np.flatnonzero(dones):
                out[i]["terminal_observation"] = final_obs[i]
                out[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        self.step_seconds += time.perf_counter() - started
        return obs, rewards.astype(np.float32), dones, out

    def _per_env(self, infos: dict[str, Any], dones: np.ndarray) -> list[dict[str, Any]]:
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for key in self.info_keys:
            if key in infos:
                values = infos[key]
                for i in range(self.num_envs):
                    out[i][key] = values[i]
        return out

    def close(self) -> None:
        """Close the vector env."""
        self.venv.close()

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The vector env's attribute, once per requested env (one engine serves them all)."""
        value = getattr(self.venv, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute of the vector env (shared by every env: ``indices`` must be all)."""
        if len(self._indices(indices)) != self.num_envs:
            raise ValueError("Sb3VecEnv.set_attr sets the shared vector env: use indices=None")
        setattr(self.venv, attr_name, value)

    def env_method(
        self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        """Call a method of the vector env once; its result is returned per requested env."""
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None):
        """Sub-envs of a native vector env are never wrapped."""
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """One frame per env of an ``"rgb_array"`` vector env (``VecVideoRecorder`` tiles them)."""
        frames = self.venv.render() if self.venv.render_mode == "rgb_array" else None
        if frames is None:
            return [None for _ in range(self.num_envs)]
        return list(frames)
