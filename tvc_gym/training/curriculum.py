"""Training curriculum on the attitude reward's sharpness (``curriculum`` in a recipe).

A sharp attitude term (a few degrees of scale) is what makes a policy track, but far from the
reference it is saturated: ``-w (1 - exp(-e^2 / s^2))`` is flat for ``e >> s``, so a young policy
that still flies 10-20 deg off gets no gradient towards the reference and can settle in a
"survive but do not track" optimum (one of three seeds did, docs/training.md section 6). The
curriculum starts the training env with a broad scale ``start_deg`` and narrows it linearly to
the recipe's ``reward.attitude_scale_deg`` over ``steps`` env steps (all rows counted), so the
early gradient comes from the broad cost and the late one from the sharp cost.

The schedule is a function of the step count alone (deterministic; a resumed run continues it).
It writes the scale into the training env's settings vector (the array the compiled step reads),
at the start of every rollout; the evaluation env keeps the recipe's scale throughout.
"""

from __future__ import annotations

import math
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

__all__ = ["RewardCurriculum", "scheduled_scale_deg"]


def scheduled_scale_deg(step: int, start_deg: float, end_deg: float, steps: int) -> float:
    """The attitude scale at env step ``step``: linear from ``start_deg`` to ``end_deg``."""
    if steps <= 0 or step >= steps:
        return float(end_deg)
    frac = max(0.0, step / steps)
    return float(start_deg + (end_deg - start_deg) * frac)


def _engine(venv: Any) -> Any:
    """The tvc-gym ``Engine`` under an SB3 wrapper chain (``VecNormalize(...(Sb3VecEnv))``)."""
    node = venv
    for _ in range(16):
        if hasattr(node, "engine"):
            return node.engine
        inner = getattr(node, "venv", None)
        if inner is None:
            inner = getattr(node, "unwrapped", None)
            if inner is node:
                inner = None
        if inner is None:
            break
        node = inner
    raise ValueError("curriculum: the training env is not a tvc-gym vector env (no engine found)")


class RewardCurriculum(BaseCallback):
    """Narrow the training env's attitude scale from ``start_deg`` to ``end_deg`` (docstring).

    Args:
        start_deg: Scale at step 0 [deg].
        steps: Env steps over which it narrows.
        end_deg: Final scale [deg]; None: the training env's ``reward.attitude_scale_deg``.
    """

    def __init__(self, start_deg: float, steps: int, end_deg: float | None = None) -> None:
        super().__init__()
        self.start_deg = float(start_deg)
        self.end_deg = end_deg
        self.steps = int(steps)
        self.scale_deg = float(start_deg)
        self._engine = None

    def _on_training_start(self) -> None:
        self._engine = _engine(self.model.get_env())
        if self.end_deg is None:
            self.end_deg = float(self._engine.config.reward.attitude_scale_deg)
        self._apply()

    def _apply(self) -> None:
        self.scale_deg = scheduled_scale_deg(
            self.num_timesteps, self.start_deg, self.end_deg, self.steps
        )
        self._engine.set_attitude_reward_scale(math.radians(self.scale_deg))

    def _on_rollout_start(self) -> None:
        self._apply()
        self.logger.record("curriculum/attitude_scale_deg", self.scale_deg)

    def _on_step(self) -> bool:
        return True
