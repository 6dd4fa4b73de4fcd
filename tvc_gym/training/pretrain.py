"""Warm start: behaviour cloning of a classical controller, then reinforcement learning.

A PPO run from a random policy spends its first 1-2 M env steps learning not to crash
(``docs/training.md`` section 6) before the tracking reward can shape anything. A warm start
gives it a policy that already flies: the recipe's ``pretrain`` section names a *teacher*, a
registered benchmark controller (``pid``, ``lqr``: ``tvc_gym.evaluation.registry``), which flies
``rows`` episodes of the training env; the actor's mean is fitted to the teacher's actions by
least squares on the actor's own inputs (the observation the deployed policy gets, with the
integral of ``augment``), then PPO trains as usual from there. This is the warm start of
*kickstarting* and DAPG (Rajeswaran et al., *Learning Complex Dexterous Manipulation with Deep
Reinforcement Learning and Demonstrations*, RSS 2018): a supervised initialization, not an RL
algorithm of its own; the RL algorithm is SB3's PPO.

- **Data.** Each row flies one episode (seeds ``seed + i``, the recipe's seed offset by
  ``SEED_OFFSET``, so not the training episodes); the teacher's action is the label, and the
  env is driven by that action plus Gaussian noise of ``noise_std`` (DART: Laskey et al.,
  *DART: Noise Injection for Robust Imitation Learning*, CoRL 2017), so the data also covers
  the small deviations the student will make. Steps after a row's episode ended are dropped.
- **Normalization.** The training env's ``VecNormalize`` observation statistics are set from the
  data and then *held* for the actor's columns (``HeldRunningMeanStd``): the fitted actor keeps
  seeing the inputs it was fitted on. (Left running, the statistics drift with the student's
  own, noisier flights, the same weights see other inputs, fly worse, and the drift feeds on
  itself: runs with running statistics crashed every evaluation episode within 0.6 M steps,
  with the actor still frozen. ``docs/training.md``.) Columns after the actor's (a privileged
  critic's block) keep running.
- **Fit.** Adam on the mean squared error between the actor's mean and the teacher's clipped
  action, ``epochs`` passes of ``batch_size``, from the recipe's seed (reproducible).
- **Critic warm-up.** The critic is untrained at the start of PPO; its first advantages would
  push the fitted actor anywhere. For the first ``critic_warmup_updates`` PPO updates the
  actor's parameters (and its log-std) are frozen, so only the critic learns.

The teacher is looked up by name in the benchmark registry; ``tvc-train`` (and
``scripts/train.py``) register the project's controllers first (``tvc_gym.agents.cli``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.running_mean_std import RunningMeanStd

from tvc_gym.training.augment import policy_inputs

__all__ = [
    "SEED_OFFSET",
    "CriticWarmup",
    "Demonstrations",
    "HeldRunningMeanStd",
    "behaviour_clone",
    "collect_demonstrations",
]

SEED_OFFSET = 500_000
"""Demonstration episode i uses seed ``recipe seed + SEED_OFFSET + i``."""


@dataclass(frozen=True)
class Demonstrations:
    """Actor inputs ``x`` (M, D) and teacher actions ``y`` (M, A) in [-1, 1]."""

    x: np.ndarray
    y: np.ndarray
    episodes: int
    failed: int


def collect_demonstrations(
    env: Any, teacher: Any, *, seed: int, noise_std: float, integrator: Any | None = None
) -> Demonstrations:
    """Fly one episode per row of ``env`` with ``teacher`` (module docstring, "Data").

    Args:
        env: A gymnasium vector env of the task (same-step autoreset).
        teacher: A controller (``reset(n, info)``, ``act(obs, info)``).
        seed: Row 0's seed.
        noise_std: Std of the Gaussian noise added to the applied action [action units].
        integrator: The recipe's ``Integrator`` (``tvc_gym.training.augment``) or None; the
            student's inputs are ``integrator.update(obs)``.
    """
    rng = np.random.default_rng(seed)
    n = env.num_envs
    steps = int(env.unwrapped.engine.config.max_episode_steps)
    obs, info = env.reset(seed=seed)
    teacher.reset(n, info)
    if integrator is not None:
        integrator.reset(n)
    alive = np.ones(n, dtype=np.bool_)
    failed = np.zeros(n, dtype=np.bool_)
    xs, ys = [], []
    for _ in range(steps):
        x = policy_inputs(obs, integrator)
        action = np.clip(np.asarray(teacher.act(obs, info), dtype=np.float64), -1.0, 1.0)
        xs.append(x[alive])
        ys.append(action[alive].astype(np.float32))
        applied = np.clip(action + rng.normal(0.0, noise_std, action.shape), -1.0, 1.0)
        obs, _, terminated, truncated, info = env.step(applied)
        failed |= alive & terminated
        alive &= ~(terminated | truncated)
        if not alive.any():
            break
    return Demonstrations(np.concatenate(xs), np.concatenate(ys), n, int(failed.sum()))


def behaviour_clone(
    model: Any, demos: Demonstrations, *, epochs: int, batch_size: int, learning_rate: float,
    seed: int,
) -> list[float]:  # fmt: skip
    """Fit ``model``'s actor mean to ``demos`` (module docstring); the loss of each epoch.

    ``model.get_env()`` must be the training ``VecNormalize``: its observation statistics are
    set from ``demos.x`` first. A privileged critic's block (``training.privileged``) is not in
    the demonstrations: its statistics keep their start values.
    """
    import torch

    venv = model.get_env()
    x = demos.x.astype(np.float64)
    width = x.shape[1]
    padded = np.concatenate(
        [x, np.zeros((x.shape[0], model.observation_space.shape[0] - width))], axis=1
    )
    rms = getattr(venv, "obs_rms", None)
    inputs = padded
    if rms is not None and getattr(venv, "norm_obs", False):
        held = HeldRunningMeanStd(width, shape=rms.mean.shape)
        held.mean[:width] = x.mean(axis=0)
        held.var[:width] = x.var(axis=0)
        held.count = float(x.shape[0])
        venv.obs_rms = held
        inputs = venv.normalize_obs(padded)
    policy = model.policy
    params = [p for name, p in policy.named_parameters() if _actor_parameter(name)]
    optimizer = torch.optim.Adam(params, lr=learning_rate)
    generator = torch.Generator().manual_seed(int(seed))
    xt = torch.as_tensor(inputs, dtype=torch.float32)
    yt = torch.as_tensor(demos.y, dtype=torch.float32)
    losses = []
    policy.set_training_mode(True)
    for _ in range(int(epochs)):
        order = torch.randperm(xt.shape[0], generator=generator)
        total, count = 0.0, 0
        for start in range(0, xt.shape[0], int(batch_size)):
            batch = order[start : start + int(batch_size)]
            mean = policy.get_distribution(xt[batch]).distribution.mean
            loss = torch.mean((mean - yt[batch]) ** 2)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += float(loss.detach()) * batch.numel()
            count += batch.numel()
        losses.append(total / count)
    policy.set_training_mode(False)
    return losses


class HeldRunningMeanStd(RunningMeanStd):
    """SB3 ``RunningMeanStd`` whose first ``held`` columns never change (the others run).

    Picklable like its base, so ``vecnormalize.pkl`` saves and reloads it.
    """

    def __init__(self, held: int, epsilon: float = 1e-4, shape: tuple[int, ...] = ()) -> None:
        super().__init__(epsilon, shape)
        self.held = int(held)

    def update_from_moments(self, batch_mean, batch_var, batch_count) -> None:
        """The running update for the columns after ``held``."""
        mean, var = self.mean[: self.held].copy(), self.var[: self.held].copy()
        super().update_from_moments(batch_mean, batch_var, batch_count)
        self.mean[: self.held], self.var[: self.held] = mean, var

    def copy(self) -> HeldRunningMeanStd:
        """A copy (the same held columns)."""
        new = HeldRunningMeanStd(self.held, shape=self.mean.shape)
        new.mean, new.var, new.count = self.mean.copy(), self.var.copy(), float(self.count)
        return new


def _actor_parameter(name: str) -> bool:
    """The parameters of the actor mean (SB3 ``ActorCriticPolicy`` names; log_std excluded)."""
    return name.startswith(("mlp_extractor.policy_net.", "action_net.")) or (
        name.startswith(("features_extractor.", "pi_features_extractor."))
    )


class CriticWarmup(BaseCallback):
    """Freeze the actor (mean and log-std) for the first ``updates`` PPO updates."""

    def __init__(self, updates: int) -> None:
        super().__init__()
        self.updates = int(updates)
        self.done = 0

    def _actor(self) -> list[Any]:
        return [p for name, p in self.model.policy.named_parameters()
                if _actor_parameter(name) or name == "log_std"]  # fmt: skip

    def _on_training_start(self) -> None:
        if self.done < self.updates:
            for p in self._actor():
                p.requires_grad_(False)

    def _on_rollout_end(self) -> None:
        # Called before each update: the update after the ``updates``-th rollout trains the actor.
        self.done += 1
        if self.done > self.updates:
            for p in self._actor():
                p.requires_grad_(True)

    def _on_step(self) -> bool:
        return True


def warm_start(config: Any, model: Any, log: Any) -> dict[str, Any]:
    """The recipe's ``pretrain`` on a fresh ``model`` (module docstring); its summary record.

    Raises:
        tvc_gym.evaluation.registry.AgentError: If the teacher's name is not registered.
    """
    import time

    from tvc_gym.evaluation.registry import parse_agent
    from tvc_gym.training.augment import Integrator
    from tvc_gym.training.factory import integral_spec, make_vector_env

    section = config.pretrain
    started = time.perf_counter()
    env = make_vector_env(config, section.rows)
    try:
        teacher = parse_agent(section.teacher).build(env)
        spec = integral_spec(config, env)
        layout = env.unwrapped.observation_layout
        integrator = None if spec is None else Integrator.for_layout(spec, layout)
        demos = collect_demonstrations(
            env, teacher, seed=config.seed + SEED_OFFSET, noise_std=section.noise_std,
            integrator=integrator,
        )  # fmt: skip
    finally:
        env.close()
    collected = time.perf_counter() - started
    losses = behaviour_clone(
        model, demos, epochs=section.epochs, batch_size=section.batch_size,
        learning_rate=section.learning_rate, seed=config.seed,
    )  # fmt: skip
    record = {
        "teacher": section.teacher,
        "episodes": demos.episodes,
        "teacher_failed": demos.failed,
        "samples": int(demos.x.shape[0]),
        "loss_first_epoch": round(losses[0], 6),
        "loss_last_epoch": round(losses[-1], 6),
        "collect_s": round(collected, 2),
        "fit_s": round(time.perf_counter() - started - collected, 2),
    }
    log(
        f"pretrain: {section.teacher} flew {demos.episodes} episodes ({demos.failed} failed), "
        f"{record['samples']} samples; actor fitted in {record['fit_s']} s, "
        f"MSE {losses[0]:.4f} -> {losses[-1]:.4f}"
    )
    return record
