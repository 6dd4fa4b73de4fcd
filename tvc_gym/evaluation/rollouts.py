"""Scenario runner: every agent flies the same seeded episodes of a vector env, once each.

A scenario is ``episodes`` rows of ``gym.make_vec(env_id, num_envs=episodes, overrides=...)``,
reset with ``seed`` (row i gets ``seed + i``). Each row's first episode is recorded until it
terminates or truncates; the vector env's same-step autoreset starts a new episode on that row,
which is ignored (its actions are computed but not recorded). Before each agent the env is reset
with the same seed, which restarts every row's episode stream (``tvc_gym.envs.engine``): start
state, reference, sampled vehicle, wind and sensor noise are identical for every agent, bit for
bit (tested).

The attitude error is recomputed on the **true** state (``info["state"]``, or
``info["final_info"]["state"]`` on the step a row ends), against the episode's reference
(``tvc_gym.envs.tasks.reference_attitude``), so agents observing estimated attitudes are scored on
what the vehicle really did. Error: the rotation vector of ``q_ref^-1 (x) q`` in body axes
(``docs/envs.md`` section 3); the achieved offset on an axis is ``reference + error``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
from scipy.spatial.transform import Rotation

from tvc_gym.envs import tasks as tk
from tvc_gym.physics import frames
from tvc_gym.physics import state as sx

__all__ = [
    "Agent",
    "EpisodeBatch",
    "attitude_error",
    "make_scenario_env",
    "reference_attitudes",
    "run_agent",
]


class Agent(Protocol):
    """The batched controller interface of ``tvc_gym.agents.base`` (``reset``, ``act``)."""

    def reset(self, num_envs: int, info: Mapping[str, Any] | None = None) -> None:
        """Clear the internal state of every row."""

    def act(self, observation: np.ndarray, info: Mapping[str, Any] | None = None) -> np.ndarray:
        """(N, A) actions in [-1, 1]."""


@dataclass(frozen=True, eq=False)
class EpisodeBatch:
    """The first episode of each of N rows, one agent, time first (T = the step limit).

    Attributes:
        agent: Agent name.
        scenario: Scenario name.
        control_dt_s: Control step [s].
        time_s: (T + 1,) time of each row [s] (row 0: the reset).
        error_rad: (T + 1, N, 3) true attitude error (roll, pitch, yaw body axes) [rad]; NaN past
            a row's end.
        reference_rad: (T + 1, N, 3) reference offsets from the base attitude [rad] (the whole
            episode length, also past a row's end).
        actions: (T, N, A) clipped actions in [-1, 1]; NaN past the end.
        rewards: (T, N) rewards; NaN past the end.
        lengths: (N,) steps flown.
        failed: (N,) True where the episode terminated (not truncated by the time limit).
        reasons: (N,) termination reason ("" for a time-limit end).
        reference_rows: (N, 3, NR) the episodes' reference parameters (``tvc_gym.envs.tasks``).
        axes: (3,) bool: the attitude-error components the task counts (termination config).
        seeds: (N,) the rows' seeds.
    """

    agent: str
    scenario: str
    control_dt_s: float
    time_s: np.ndarray
    error_rad: np.ndarray
    reference_rad: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    lengths: np.ndarray
    failed: np.ndarray
    reasons: np.ndarray
    reference_rows: np.ndarray
    axes: np.ndarray
    seeds: np.ndarray

    @property
    def num_episodes(self) -> int:
        """N."""
        return int(self.lengths.shape[0])

    @property
    def achieved_rad(self) -> np.ndarray:
        """(T + 1, N, 3) achieved attitude offsets, ``reference + error`` [rad]."""
        return self.reference_rad + self.error_rad


def make_scenario_env(
    env_id: str,
    episodes: int,
    overrides: Mapping[str, Any],
    env_config: str | None = None,
) -> gym.vector.VectorEnv:
    """The vector env of a scenario (``episodes`` rows).

    Raises:
        ValueError: If ``env_id`` is not a registered gymnasium id.
    """
    if env_id not in gym.registry:
        known = ", ".join(sorted(k for k in gym.registry if k.startswith("TvcGym/")))
        raise ValueError(f"env {env_id!r} is not registered; allowed {known}")
    kwargs: dict[str, Any] = {"overrides": dict(overrides)}
    if env_config is not None:
        kwargs["config"] = env_config
    return gym.make_vec(env_id, num_envs=episodes, **kwargs)


def reference_attitudes(
    rows: np.ndarray, task: np.ndarray, t: float
) -> tuple[np.ndarray, np.ndarray]:
    """(N, 4) reference quaternions (body -> NED, scalar first) and (N, 3) offsets [rad] at t.

    Args:
        rows: (N, 3, NR) the episodes' reference parameters (the engine's ``reference``, copied
            at the reset).
        task: (N, NT) the episodes' task rows (the engine's ``task``).
        t: Episode time [s].
    """
    n = rows.shape[0]
    q_ref = np.empty((n, 4))
    offsets = np.empty((n, 3))
    for i in range(n):
        q_ref[i] = tk.reference_attitude(rows[i], task[i], t, offsets[i])
    return q_ref, offsets


def attitude_error(q_ref: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(N, 3) rotation vector of ``q_ref^-1 (x) q`` [rad] (body axes, angle <= pi).

    Computed with scipy's ``Rotation.as_rotvec`` (an implementation independent of the env's
    kernel, so the benchmark also cross-checks the env's own error).
    """
    relative = frames.quaternion_multiply(frames.quaternion_conjugate(q_ref), q)
    return Rotation.from_quat(relative, scalar_first=True).as_rotvec()


def run_agent(
    env: gym.vector.VectorEnv,
    agent: Agent,
    *,
    seed: int,
    agent_name: str = "agent",
    scenario: str = "scenario",
    on_step: Callable[[dict[str, Any]], None] | None = None,
) -> EpisodeBatch:
    """Fly each row's first episode with ``agent`` (module docstring).

    Args:
        env: A scenario env (``make_scenario_env``); the TVC vector env.
        agent: The controller (``reset(n, info)``, ``act(obs, info)``).
        seed: Row 0's seed (row i: ``seed + i``).
        agent_name: Label stored in the result.
        scenario: Label stored in the result.
        on_step: Called after the reset and after every step with ``{"k", "obs", "info",
            "done", "q_ref", "alive"}`` (recording hooks; ``done`` is None at the reset).

    Returns:
        The recorded batch.
    """
    engine = env.unwrapped.engine if hasattr(env, "unwrapped") else env.engine
    n = env.num_envs
    steps = int(engine.config.max_episode_steps)
    dt = float(env.unwrapped.control_dt_s)
    obs, info = env.reset(seed=seed)
    agent.reset(n, info)
    rows = engine.reference.copy()
    task = engine.task.copy()
    width = env.single_action_space.shape[0]
    error = np.full((steps + 1, n, 3), np.nan)
    reference = np.full((steps + 1, n, 3), np.nan)
    actions = np.full((steps, n, width), np.nan)
    rewards = np.full((steps, n), np.nan)
    lengths = np.full(n, steps, dtype=np.int64)
    failed = np.zeros(n, dtype=np.bool_)
    reasons = np.full(n, "", dtype=object)
    alive = np.ones(n, dtype=np.bool_)
    q_ref, offsets = reference_attitudes(rows, task, 0.0)
    error[0] = attitude_error(q_ref, np.asarray(info["state"])[:, sx.Q_BODY_TO_NED])
    reference[0] = offsets
    if on_step is not None:
        on_step({"k": 0, "obs": obs, "info": info, "done": None, "q_ref": q_ref, "alive": alive})
    for k in range(steps):
        action = np.asarray(agent.act(obs, info), dtype=np.float64)
        obs, reward, terminated, truncated, info = env.step(action)
        done = terminated | truncated
        state = np.array(info["state"], dtype=np.float64)
        if done.any():
            final = info["final_info"]
            state[done] = np.stack(list(final["state"][done]))
        live = alive.copy()
        actions[k, live] = np.clip(action[live], -1.0, 1.0)
        rewards[k, live] = reward[live]
        q_ref, offsets = reference_attitudes(rows, task, (k + 1) * dt)
        err = attitude_error(q_ref, state[:, sx.Q_BODY_TO_NED])
        error[k + 1, live] = err[live]
        reference[k + 1] = offsets
        ended = live & done
        if ended.any():
            lengths[ended] = k + 1
            failed[ended] = terminated[ended]
            for i in np.flatnonzero(ended & terminated):
                reasons[i] = str(info["final_info"]["termination_reason"][i])
        if on_step is not None:
            on_step({"k": k + 1, "obs": obs, "info": info, "done": done, "q_ref": q_ref,
                     "alive": live})  # fmt: skip
        alive &= ~done
        if not alive.any():
            break
    for j in range(k + 1, steps):  # the references past the last end (plots)
        reference[j + 1] = reference_attitudes(rows, task, (j + 1) * dt)[1]
    axes = np.asarray(engine.config.termination.attitude_error_axes, dtype=np.bool_)
    return EpisodeBatch(
        agent=agent_name, scenario=scenario, control_dt_s=dt,
        time_s=np.arange(steps + 1) * dt, error_rad=error, reference_rad=reference,
        actions=actions, rewards=rewards, lengths=lengths, failed=failed, reasons=reasons,
        reference_rows=rows, axes=axes, seeds=seed + np.arange(n),
    )  # fmt: skip
