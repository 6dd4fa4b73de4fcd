"""``TvcEnv``: the TVC-AV as a ``gymnasium.Env``, the N = 1 case of ``engine.Engine``.

>>> import gymnasium as gym, tvc_gym
>>> env = gym.make("TvcGym/AttitudeTracking-v0")
>>> obs, info = env.reset(seed=1)
>>> layout = env.unwrapped.observation_layout
>>> obs[layout["omega_body_rad_s"]]                       # named fields, never bare indices
>>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
>>> reward == sum(info[k] for k in tvc_gym.envs.rewards.REWARD_KEYS)
True

Spaces: actions ``Box(-1, 1, (4,))`` (``tvc``: gimbal pitch, gimbal yaw, roll, throttle) or
``(7,)`` (``direct``: six servos, throttle), see ``tvc_gym.envs.actions``; observations float32
``Box`` with the bounds of ``observation_layout`` (``tvc_gym.envs.layout``).

``info`` at every step: ``state`` (the true (NX,) state, ``tvc_gym.physics.state`` layout),
``time_s``, the ``reward_*`` terms (summing exactly to the reward), ``termination_code`` and
``termination_reason`` (``tvc_gym.envs.termination``). At reset: ``state``, ``time_s`` and
``episode_record``, the record of everything the episode sampled (``info["episode"]`` is left to
gymnasium's and SB3's episode-statistics wrappers); ``reset(options={"replay": record})``
replays it exactly. The time limit (``termination.episode_s``) truncates inside the env (no
``TimeLimit`` wrapper).

Rendering (``tvc_gym.viz``, imported only when asked for): ``render_mode="rgb_array"`` makes
``render()`` return a (480, 640, 3) uint8 frame of the vehicle, its thrust vector, canards and the
reference attitude as a ghost, drawn headless (no display); ``render_mode="human"`` streams every
step to a rerun viewer (spawned, or ``TVC_GYM_RERUN_URL`` to connect to a running one; without a
display, a temporary ``.rrd`` file, with a warning), with the reference, the measured attitude and
the reward terms. Without a render mode nothing of ``tvc_gym.viz`` (or rerun) is imported and
rendering costs nothing.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from tvc_gym.envs.config import EnvConfig, load_env_config
from tvc_gym.envs.engine import Engine, checked_seed
from tvc_gym.envs.rewards import REWARD_KEYS
from tvc_gym.envs.termination import TERMINATION_REASONS

_ROW0 = np.zeros(1, dtype=np.int64)


class TvcEnv(gym.Env):
    """One TVC-AV (module docstring).

    Args:
        config: An ``EnvConfig``, a preset name (``"attitude_tracking"``, ``"hover"``), a YAML
            path or a mapping (``tvc_gym.envs.config.load_env_config``).
        overrides: Mapping deep-merged onto ``config`` (``{"randomization": "train"}``).
        render_mode: ``None``, ``"rgb_array"`` or ``"human"`` (module docstring).
        rerun_recording: for ``"human"``: a ``rerun.RecordingStream`` to stream to (e.g. one
            saving to a file) instead of spawning a viewer.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 100}

    def __init__(
        self,
        config: EnvConfig | str | Path | Mapping[str, Any] | None = None,
        *,
        overrides: Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        rerun_recording=None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None, 'rgb_array' or 'human', got {render_mode!r}"
            )
        self.config = load_env_config(config, overrides)
        self.engine = Engine(self.config, 1)
        self.observation_layout = self.engine.layout
        self.action_names = self.engine.action_names
        self.action_space = gym.spaces.Box(-1.0, 1.0, (len(self.action_names),), np.float32)
        layout = self.observation_layout
        self.observation_space = gym.spaces.Box(layout.low, layout.high, dtype=np.float32)
        self.render_mode = render_mode
        self._renderer = None
        self._live = None
        self._rerun_recording = rerun_recording
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.engine.control_dt_s)}
        self._action_shape = self.action_space.shape
        self._action_buffer = np.zeros((1, *self._action_shape))
        self._bind_views()
        self._dt = self.engine.control_dt_s
        self._ended: str | None = "before the first reset()"  # why step() needs a reset now

    def _bind_views(self) -> None:
        """Row-0 views of the engine's arrays (the step reads and writes through them)."""
        self._reward_view = self.engine.terms[0]
        self._obs_row = self.engine.obs[0]
        self._state_row = self.engine.sim.state[0]
        self._action_row = self._action_buffer[0]

    def __setstate__(self, state: dict[str, Any]) -> None:
        """After ``pickle`` or ``copy.deepcopy`` (which copy a view as a separate array)."""
        self.__dict__.update(state)
        self._bind_views()

    @property
    def control_dt_s(self) -> float:
        """Control step [s]."""
        return self.engine.control_dt_s

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode: sampled from the episode stream, or ``options["replay"]``.

        ``seed``: None or an integer in ``[0, 2**64)``, numpy integers included (the vector env's
        rule, ``tvc_gym.envs.engine.checked_seed``).
        """
        if self._ended == "after close()":
            raise RuntimeError("reset() after close(): make a new env")
        seed = checked_seed(seed)
        super().reset(seed=seed)
        engine = self.engine
        if seed is not None:
            engine.seed(_ROW0, [seed])
        elif not engine.seeded[0]:
            engine.seed(_ROW0, [int(self.np_random.integers(2**63))])
        replay = None
        if options:
            unknown = sorted(set(options) - {"replay"})
            if unknown:
                raise ValueError(f"unknown reset options {unknown}; known: replay")
            replay = options.get("replay")
        engine.reset_rows(_ROW0, None if replay is None else [replay])
        self._ended = None
        info = {
            "state": self._state_row.copy(),
            "time_s": 0.0,
            "episode_record": engine.episode_record(0),
        }
        if self.render_mode == "human":
            self._stream(new_episode=True)
        return self._obs_row.copy(), info

    def step(self, action) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One control step; see the module docstring for ``info``.

        Raises:
            RuntimeError: Before the first ``reset``, after the episode ended (terminated or
                truncated) until the next ``reset``, and after ``close``.
        """
        if self._ended is not None:
            closed = self._ended == "after close()"
            raise RuntimeError(f"step() {self._ended}" + ("" if closed else ": call reset() first"))
        engine = self.engine
        if getattr(action, "shape", None) != self._action_shape:
            shape = np.shape(action)
            if shape != self._action_shape:
                raise ValueError(
                    f"action must have shape {self._action_shape} "
                    f"({', '.join(self.action_names)}), got shape {shape}"
                )
        self._action_row[:] = action  # float64 copy into the engine's (1, A) input
        engine.advance(self._action_buffer)
        code = int(engine.code[0])
        info = dict(zip(REWARD_KEYS, self._reward_view.tolist(), strict=False))  # equal lengths
        info["state"] = self._state_row.copy()
        info["time_s"] = float(engine.steps[0]) * self._dt
        info["termination_code"] = code
        info["termination_reason"] = TERMINATION_REASONS[code]
        if self.render_mode == "human":
            self._stream(new_episode=False)
        truncated = bool(engine.truncated[0])
        if code != 0 or truncated:
            self._ended = "after the episode ended (terminated or truncated)"
        return self._obs_row.copy(), float(engine.reward[0]), code != 0, truncated, info

    def reference_q_body_to_ned(self) -> np.ndarray:
        """(4,) the reference attitude at the current time (scalar-first quaternion)."""
        return self.engine.reference_q_body_to_ned(0)

    def render(self) -> np.ndarray | None:
        """An RGB frame (``"rgb_array"``), or None (``"human"`` streams at every step; no mode)."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            from tvc_gym.viz.geometry import VehicleGeometry
            from tvc_gym.viz.render import Renderer

            self._renderer = Renderer(VehicleGeometry.from_vehicle(self.engine.sim.vehicle))
        return self._renderer.render_simulator(
            self.engine.sim,
            0,
            reference_q_body_to_ned=self.reference_q_body_to_ned(),
            time_s=float(self.engine.steps[0]) * self._dt,
        )

    def _stream(self, new_episode: bool) -> None:
        if self._live is None:
            import os

            from tvc_gym.viz.live import LiveRerun

            self._live = LiveRerun(
                "env",
                recording=self._rerun_recording,
                url=os.environ.get("TVC_GYM_RERUN_URL"),
            )
        if new_episode:
            self._live.end_episode()
        layout = self.observation_layout
        measured = None
        if "q_body_to_ned" in layout:
            measured = self._obs_row[layout["q_body_to_ned"]].astype(np.float64)[None, :]
        terms = (
            None
            if new_episode
            else {key: self._reward_view[j : j + 1].copy() for j, key in enumerate(REWARD_KEYS)}
        )
        self._live.record(
            self.engine.sim,
            reference_q_body_to_ned=self.reference_q_body_to_ned()[None, :],
            estimated_q_body_to_ned=measured,
            reward_terms=terms,
        )

    def close(self) -> None:
        """Close the rerun stream of ``render_mode="human"``, if open; the env steps no more."""
        self._ended = "after close()"
        if self._live is not None:
            self._live.close()
            self._live = None
