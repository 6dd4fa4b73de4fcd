"""Rerun recordings of benchmark episodes (``docs/viz.md`` section 5).

``EpisodeRecorder`` plugs into ``runner.run_agent(on_step=...)``: it records the scenario env's
simulator after the reset and after every step with the reference attitude, the on-board estimate
(when the observation carries ``q_body_to_ned`` from the ``estimated`` source) and the reward
terms. A row's episode is ended *before* the step on which it finishes is recorded, because the
vector env has already reset that row (same-step autoreset): the recording stops at the last
state of the episode that precedes the end. ``save_recordings`` writes every agent's rollout to
one ``.rrd`` file, the same episodes overlaid (``tvc_gym.viz.rerun.save_rollouts``).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from tvc_gym.envs.rewards import REWARD_KEYS

__all__ = ["EpisodeRecorder", "save_recordings"]


class EpisodeRecorder:
    """Records one agent's run of a scenario (module docstring).

    Args:
        env: The scenario vector env (``runner.make_scenario_env``).
        agent: Agent name (kept in the rollout's metadata).
    """

    def __init__(self, env: Any, agent: str) -> None:
        from tvc_gym.viz.rollout import RolloutRecorder  # no import cost unless recording

        inner = env.unwrapped
        self.sim = inner.engine.sim
        self.recorder = RolloutRecorder.for_simulator(self.sim)
        layout = inner.observation_layout
        estimated = inner.config.observation.source == "estimated"
        self._q_slice = (
            layout["q_body_to_ned"] if estimated and "q_body_to_ned" in layout.names else None
        )
        self.agent = agent

    def __call__(self, step: Mapping[str, Any]) -> None:
        """The ``on_step`` hook."""
        done = step["done"]
        if done is not None and np.any(done):
            self.recorder.end(np.asarray(done, dtype=np.bool_))
        if self.recorder.all_ended:
            return
        obs, info = step["obs"], step["info"]
        estimated = None
        if self._q_slice is not None:
            estimated = np.asarray(obs[:, self._q_slice], dtype=np.float64)
        terms = None
        if done is not None:
            terms = {k.removeprefix("reward_"): np.asarray(info[k], float) for k in REWARD_KEYS
                     if k in info}  # fmt: skip
        self.recorder.record(
            self.sim,
            reference_q_body_to_ned=np.asarray(step["q_ref"], dtype=np.float64),
            estimated_q_body_to_ned=estimated,
            reward_terms=terms or None,
        )

    def rollout(self) -> Any:
        """The recorded ``tvc_gym.viz.rollout.Rollout``."""
        return self.recorder.rollout()


def save_recordings(path: str | Path, rollouts: Mapping[str, Any], episodes: int) -> Path:
    """Write the first ``episodes`` vehicles of every agent's rollout to one ``.rrd`` file."""
    from tvc_gym.viz.rerun import save_rollouts

    first = next(iter(rollouts.values()))
    vehicles = list(range(min(episodes, first.num_vehicles)))
    return save_rollouts(path, dict(rollouts), vehicles=vehicles, recording_id="tvc_gym_benchmark")
