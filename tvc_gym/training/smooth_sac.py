"""SAC with the CAPS smoothness regularizers on the actor (Mysore et al. 2021).

"Regularizing Action Policies for Smooth Control with Reinforcement Learning" adds to the actor
loss a spatial term ``lambda_S * mean ||mu(s) - mu(s + eps)||_2``, ``eps ~ N(0, sigma^2)``, and a
temporal term ``lambda_T * mean ||mu(s_t) - mu(s_{t+1})||_2``, where ``mu`` is the deterministic
(tanh-squashed mean) action: nearby and successive states must map to nearby actions, which damps
the step-to-step chatter an unregularized SAC actor learns. Observations are the
``VecNormalize``-scaled ones the actor sees, so ``sigma`` is in normalized units (about standard
deviations of each observation).

Spatial term: on the replay batch of the actor's own gradient step. Temporal term: with
``n_steps > 1`` the batch's ``next_observations`` are ``n_steps`` steps ahead
(``NStepReplayBuffer``), not the next step, so the pairs ``(s_t, s_{t+1})`` are drawn separately
(as many as the batch, uniformly, with replacement) from the buffer's raw storage, whose
``observations[i]`` and ``next_observations[i]`` are always one step apart within one episode (the
terminal observation at an episode's end).

Hook (no copy of SB3's ``SAC.train``): while ``train`` runs with a weight > 0, the replay buffer's
``sample`` is wrapped to remember the batch it returns, and a step pre-hook on the actor's
optimizer back-propagates the weighted regularizers into the gradients SB3's actor loss left
there, just before the optimizer step. With both weights 0 nothing is wrapped and no random number
is drawn: the model trains exactly like ``stable_baselines3.SAC``.

A saved model is an ordinary SAC zip (``SAC.load`` reads it; the extra attributes ride along).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3 import SAC

__all__ = ["SmoothSAC", "spatial_smoothness", "temporal_smoothness"]


def spatial_smoothness(actor: Any, observations: Any, sigma: float) -> Any:
    """Mean over the batch of ``||mu(s) - mu(s + eps)||_2``, ``eps ~ N(0, sigma^2)`` (a tensor).

    Args:
        actor: An SB3 SAC actor; ``actor(obs, deterministic=True)`` is the tanh-squashed mean.
        observations: (B, obs_dim) tensor of (normalized) observations.
        sigma: Standard deviation of the perturbation, in the observations' units.

    Returns:
        A scalar tensor, differentiable in the actor's parameters (both branches).
    """
    import torch as th

    noisy = observations + sigma * th.randn_like(observations)
    return temporal_smoothness(actor, observations, noisy)  # the same distance, to s + eps


def temporal_smoothness(actor: Any, observations: Any, next_observations: Any) -> Any:
    """Mean over the batch of ``||mu(s_t) - mu(s_{t+1})||_2`` (a differentiable scalar tensor)."""
    import torch as th

    mu = actor(observations, deterministic=True)
    mu_next = actor(next_observations, deterministic=True)
    return th.linalg.vector_norm(mu - mu_next, dim=-1).mean()


class SmoothSAC(SAC):
    """``stable_baselines3.SAC`` plus the CAPS terms in the actor loss (module docstring).

    Args:
        *args: ``SAC``'s positional arguments.
        caps_spatial: Weight ``lambda_S`` of the spatial term (0: off).
        caps_sigma: ``sigma`` of the spatial term's observation perturbation (normalized units).
        caps_temporal: Weight ``lambda_T`` of the temporal term (0: off).
        **kwargs: ``SAC``'s keyword arguments.

    Raises:
        ValueError: If a weight is negative or ``caps_sigma`` is not positive.
    """

    def __init__(self, *args: Any, caps_spatial: float = 0.0, caps_sigma: float = 0.05,
                 caps_temporal: float = 0.0, **kwargs: Any) -> None:  # fmt: skip
        for name, value in (("caps_spatial", caps_spatial), ("caps_temporal", caps_temporal)):
            if not value >= 0.0:
                raise ValueError(f"{name}: must be >= 0, got {value!r}")
        if not caps_sigma > 0.0:
            raise ValueError(f"caps_sigma: must be > 0, got {caps_sigma!r}")
        self.caps_spatial = float(caps_spatial)
        self.caps_sigma = float(caps_sigma)
        self.caps_temporal = float(caps_temporal)
        super().__init__(*args, **kwargs)

    def _consecutive_pairs(self, size: int) -> tuple[Any, Any]:
        """``size`` normalized ``(s_t, s_{t+1})`` pairs from the raw replay storage (tensors)."""
        buffer = self.replay_buffer
        high = buffer.buffer_size if buffer.full else buffer.pos
        # SB3's replay sampling stream (the global one its ``set_random_seed`` seeds), as ``sample``
        rows = np.random.randint(0, high, size=size)  # noqa: NPY002
        envs = np.random.randint(0, buffer.n_envs, size=size)  # noqa: NPY002
        env = self.get_vec_normalize_env()  # what SB3's own sampling normalizes with
        obs, next_obs = buffer.observations[rows, envs], buffer.next_observations[rows, envs]
        if env is not None:
            obs, next_obs = env.normalize_obs(obs), env.normalize_obs(next_obs)
        return buffer.to_torch(obs), buffer.to_torch(next_obs)

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """SB3's ``SAC.train`` with the regularizers' gradients added at each actor step."""
        if self.caps_spatial <= 0.0 and self.caps_temporal <= 0.0:
            super().train(gradient_steps, batch_size)
            return
        buffer = self.replay_buffer
        sample = buffer.sample
        batch: list[Any] = []
        spatial: list[float] = []
        temporal: list[float] = []

        def remembering_sample(*args: Any, **kwargs: Any) -> Any:
            data = sample(*args, **kwargs)
            batch[:] = [data]
            return data

        def add_regularizers(_optimizer: Any, _args: Any, _kwargs: Any) -> None:
            observations = batch[0].observations
            loss = 0.0
            if self.caps_spatial > 0.0:
                smooth = spatial_smoothness(self.actor, observations, self.caps_sigma)
                loss = loss + self.caps_spatial * smooth
                spatial.append(smooth.item())
            if self.caps_temporal > 0.0:
                obs, next_obs = self._consecutive_pairs(len(observations))
                smooth = temporal_smoothness(self.actor, obs, next_obs)
                loss = loss + self.caps_temporal * smooth
                temporal.append(smooth.item())
            loss.backward()

        buffer.sample = remembering_sample  # an instance attribute shadows the method
        handle = self.actor.optimizer.register_step_pre_hook(add_regularizers)
        try:
            super().train(gradient_steps, batch_size)
        finally:
            handle.remove()
            del buffer.sample
        if spatial:
            self.logger.record("train/caps_spatial", np.mean(spatial))
        if temporal:
            self.logger.record("train/caps_temporal", np.mean(temporal))
