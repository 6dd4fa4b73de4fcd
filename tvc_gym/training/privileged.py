"""Asymmetric actor-critic: a critic that sees the true state, an actor that flies on sensors.

PPO's critic only serves training: it estimates the value behind every advantage and is thrown
away at deployment. So it may see what no flight computer has (Pinto et al., *Asymmetric Actor
Critic for Image-Based Robot Learning*, RSS 2018): here the true vehicle state and the episode's
randomized parameters, while the actor keeps the observation it flies on (``source`` sensors or
estimate, plus the integral of ``augment``). A better value estimate gives less noisy
advantages; the actor's inputs, and so the deployed policy, are unchanged.

The training observation is ``[actor block, privileged block]``. The privileged block is, per
row, from the vector env's ``info["state"]`` (``tvc_gym.physics.state``) and the episode record
``info["episode_record"]["parameters"]``:

    altitude [m] (-position_d), velocity_body [m/s] (3), q_body_to_ned (4), omega_body [rad/s]
    (3), rotor_speed [rad/s], servo_output [rad] (6), then each randomized parameter
    (``episode_record.parameters``, in the env's order; none without randomization).

A finished row's ``terminal_observation`` carries the block of its terminal state
(``info["final_info"]["state"]``) and of the episode that ended, so a truncated episode is
bootstrapped from the right state. ``PrivilegedActorCriticPolicy`` feeds the actor network the
first ``actor_size`` columns only and the critic all of them; ``PrivilegedSpec.pad`` appends a
zero block to an actor observation so that a saved model is flown with its actor alone (the
zeros never reach the actor: tested).

>>> spec = PrivilegedSpec(names=PRIVILEGED_STATE_NAMES)
>>> # venv = PrivilegedVecEnv(IntegralVecEnv(VecMonitor(sb3), ...), sb3, spec)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env.base_vec_env import VecEnvWrapper
from torch import nn

from tvc_gym.physics import state as sx

__all__ = [
    "PRIVILEGED_STATE_NAMES",
    "PrivilegedActorCriticPolicy",
    "PrivilegedSpec",
    "PrivilegedVecEnv",
    "SplitMlpExtractor",
    "privileged_state",
]

PRIVILEGED_STATE_NAMES: tuple[str, ...] = (
    "altitude_m",
    "velocity_body_u_m_s", "velocity_body_v_m_s", "velocity_body_w_m_s",
    "q0", "q1", "q2", "q3",
    "omega_p_rad_s", "omega_q_rad_s", "omega_r_rad_s",
    "rotor_speed_rad_s",
    *(f"servo_output_{k}_rad" for k in range(sx.NUM_SERVOS)),
)  # fmt: skip
"""The state part of the privileged block, in order (``privileged_state``)."""


def privileged_state(state: np.ndarray) -> np.ndarray:
    """(N, len(PRIVILEGED_STATE_NAMES)) block of true states (N, NX) (module docstring)."""
    state = np.asarray(state, dtype=np.float64)
    return np.concatenate(
        [
            -state[:, sx.POS_D : sx.POS_D + 1],
            state[:, sx.VELOCITY_BODY],
            state[:, sx.Q_BODY_TO_NED],
            state[:, sx.OMEGA_BODY],
            state[:, sx.ROTOR_SPEED : sx.ROTOR_SPEED + 1],
            state[:, sx.SERVO_OUTPUT],
        ],
        axis=1,
    )


@dataclass(frozen=True)
class PrivilegedSpec:
    """The privileged block: its column ``names`` (state names, then ``parameter:<name>``)."""

    names: tuple[str, ...]

    @property
    def size(self) -> int:
        """Width of the block."""
        return len(self.names)

    @classmethod
    def for_env(cls, env: Any) -> PrivilegedSpec:
        """The block of a ``TvcVectorEnv`` (its randomized parameters appended)."""
        engine = getattr(env, "unwrapped", env).engine
        params = tuple(f"parameter:{n}" for n in engine.sampler.names)
        return cls(names=PRIVILEGED_STATE_NAMES + params)

    def pad(self, obs: np.ndarray) -> np.ndarray:
        """``[obs, 0]``: an actor observation in the training layout (the actor ignores the 0s)."""
        obs = np.asarray(obs, dtype=np.float32)
        return np.concatenate([obs, np.zeros((obs.shape[0], self.size), np.float32)], axis=1)

    def to_json(self) -> dict[str, Any]:
        """The ``model.json`` record (``critic``)."""
        return {"privileged": list(self.names)}

    @classmethod
    def from_json(cls, record: Mapping[str, Any] | None) -> PrivilegedSpec | None:
        """Inverse of ``to_json`` (None: a critic on the actor's observation).

        Raises:
            ValueError: Naming the key that is missing or wrong.
        """
        if not record:
            return None
        names = record.get("privileged") if isinstance(record, Mapping) else None
        if not isinstance(names, Sequence) or isinstance(names, str) or not names:
            raise ValueError(
                f"critic.privileged: expected a non-empty list of names, got {record!r}"
            )
        return cls(names=tuple(str(n) for n in names))


class PrivilegedVecEnv(VecEnvWrapper):
    """SB3 ``VecEnvWrapper`` appending the privileged block to every observation.

    Args:
        venv: The SB3 chain up to here (e.g. ``IntegralVecEnv(VecMonitor(sb3))``).
        source: The ``Sb3VecEnv`` at its bottom (its ``last_infos`` are the vector env's infos).
        spec: ``PrivilegedSpec.for_env`` of the vector env.
    """

    def __init__(self, venv: Any, source: Any, spec: PrivilegedSpec) -> None:
        self.source = source
        self.spec = spec
        self._parameters = tuple(n.removeprefix("parameter:") for n in spec.names
                                 if n.startswith("parameter:"))  # fmt: skip
        self._episode_parameters = np.zeros((venv.num_envs, len(self._parameters)))
        space = venv.observation_space
        inf = np.full(spec.size, np.inf, dtype=np.float32)
        widened = gym.spaces.Box(
            np.concatenate([space.low, -inf]).astype(np.float32),
            np.concatenate([space.high, inf]).astype(np.float32),
            dtype=np.float32,
        )
        super().__init__(venv, observation_space=widened)

    def _block(self, state: np.ndarray, parameters: np.ndarray) -> np.ndarray:
        return np.concatenate([privileged_state(state), parameters], axis=1)

    def _new_episodes(self, infos: Mapping[str, Any]) -> None:
        """Keep the randomized parameters of the episodes that start in ``infos``."""
        if not self._parameters:
            return
        episode = infos["episode_record"]
        started = np.asarray(episode["_parameters"], dtype=bool)
        for j, name in enumerate(self._parameters):
            values = np.asarray(episode["parameters"][name], dtype=np.float64)
            self._episode_parameters[started, j] = values[started]

    def reset(self) -> np.ndarray:
        """Reset every row; the block of the first states."""
        obs = self.venv.reset()
        infos = self.source.last_infos
        self._new_episodes(infos)
        return self._append(obs, self._block(infos["state"], self._episode_parameters))

    def step_wait(self):
        """Step; a finished row's terminal observation gets its terminal state's block."""
        obs, rewards, dones, infos = self.venv.step_wait()
        raw = self.source.last_infos
        if np.any(dones):
            rows = np.flatnonzero(dones)
            final = self._block(raw["final_info"]["state"][rows], self._episode_parameters[rows])
            for k, i in enumerate(rows):
                terminal = infos[i].get("terminal_observation")
                if terminal is not None:
                    infos[i]["terminal_observation"] = self._append(
                        terminal[None, :], final[k : k + 1]
                    )[0]
            self._new_episodes(raw)
        block = self._block(raw["state"], self._episode_parameters)
        return self._append(obs, block), rewards, dones, infos

    @staticmethod
    def _append(obs: np.ndarray, block: np.ndarray) -> np.ndarray:
        return np.concatenate([obs, block], axis=1).astype(np.float32)


class SplitMlpExtractor(nn.Module):
    """SB3 ``mlp_extractor``: actor MLP on the first ``actor_size`` features, critic MLP on all.

    Args:
        actor_size: Width of the actor block.
        feature_size: Width of the whole observation.
        net_arch: Hidden sizes (both MLPs).
        activation: torch activation class.
    """

    def __init__(self, actor_size: int, feature_size: int, net_arch: Sequence[int],
                 activation: type[nn.Module]) -> None:  # fmt: skip
        super().__init__()
        self.actor_size = int(actor_size)
        self.policy_net = _mlp(self.actor_size, net_arch, activation)
        self.value_net = _mlp(int(feature_size), net_arch, activation)
        self.latent_dim_pi = self.latent_dim_vf = int(net_arch[-1])

    def forward(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(actor latent, critic latent)."""
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features: torch.Tensor) -> torch.Tensor:
        """The actor's latent, from its block alone."""
        return self.policy_net(features[:, : self.actor_size])

    def forward_critic(self, features: torch.Tensor) -> torch.Tensor:
        """The critic's latent, from every column."""
        return self.value_net(features)


def _mlp(width: int, net_arch: Sequence[int], activation: type[nn.Module]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for size in net_arch:
        layers += [nn.Linear(width, int(size)), activation()]
        width = int(size)
    return nn.Sequential(*layers)


class PrivilegedActorCriticPolicy(ActorCriticPolicy):
    """SB3 ``ActorCriticPolicy`` whose actor sees only the first ``actor_size`` columns.

    Args:
        actor_size: Width of the actor block (the observation the deployed policy gets).
        net_arch: Hidden sizes of both MLPs (the same for actor and critic).
        *args, **kwargs: As for ``ActorCriticPolicy``.
    """

    def __init__(self, *args: Any, actor_size: int, net_arch: Sequence[int] = (64, 64),
                 **kwargs: Any) -> None:  # fmt: skip
        self.actor_size = int(actor_size)
        self.hidden_sizes = tuple(int(n) for n in net_arch)
        super().__init__(*args, net_arch=list(self.hidden_sizes), **kwargs)

    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = SplitMlpExtractor(
            self.actor_size, self.features_dim, self.hidden_sizes, self.activation_fn
        )

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(actor_size=self.actor_size, net_arch=list(self.hidden_sizes))
        return data
