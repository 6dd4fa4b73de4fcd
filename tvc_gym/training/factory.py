"""SB3 algorithm factory: PPO, SAC or TD3 on the native vector env, from a ``TrainConfig``.

The env chain is ``VecNormalize(VecMonitor(Sb3VecEnv(gym.make_vec(id, num_envs))))``: one compiled
engine steps every row (``tvc_gym.training.sb3_vecenv``), ``VecMonitor`` keeps the episode
statistics and ``VecNormalize`` scales observations (SI units) and rewards. Row i is seeded
``seed + i`` once, at the first reset; later episodes continue each row's episode stream.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from tvc_gym.config.merge import deep_merge
from tvc_gym.training.config import TrainConfig

__all__ = [
    "env_overrides",
    "make_model",
    "make_training_env",
    "privileged_spec",
    "training_privileged_spec",
]


def env_overrides(config: TrainConfig, evaluation: bool = False) -> dict[str, Any]:
    """The env overrides of training (or of evaluation: ``evaluation.overrides`` merged on)."""
    extra = config.evaluation.overrides if evaluation else {}
    return deep_merge(config.env.overrides, extra)


def make_vector_env(config: TrainConfig, num_envs: int, evaluation: bool = False):
    """The raw gymnasium vector env of the recipe."""
    kwargs: dict[str, Any] = {"overrides": env_overrides(config, evaluation)}
    if config.env.config is not None:
        kwargs["config"] = config.env.config
    return gym.make_vec(config.env.id, num_envs=num_envs, **kwargs)


def integral_spec(config: TrainConfig, env: Any):
    """The recipe's ``IntegralSpec`` for ``env`` (None if ``augment.integral_fields`` is empty)."""
    from tvc_gym.training.augment import IntegralSpec

    aug = config.augment
    if not aug.integral_fields:
        return None
    dt = float(getattr(env, "unwrapped", env).control_dt_s)
    return IntegralSpec(fields=tuple(aug.integral_fields), clip=aug.integral_clip, dt=dt,
                        gate=aug.integral_gate)  # fmt: skip


def privileged_spec(config: TrainConfig, env: Any):
    """The recipe's ``PrivilegedSpec`` for ``env`` (None unless ``policy.critic: privileged``)."""
    if config.policy.critic != "privileged":
        return None
    from tvc_gym.training.privileged import PrivilegedSpec

    return PrivilegedSpec.for_env(env)


def make_training_env(config: TrainConfig):
    """``VecNormalize(VecMonitor(Sb3VecEnv(...)))`` seeded with ``config.seed``.

    With ``augment.integral_fields``, ``IntegralVecEnv`` sits between monitor and normalization;
    with ``policy.critic: privileged``, ``PrivilegedVecEnv`` after it (the block comes last).
    """
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from tvc_gym.training.augment import IntegralVecEnv
    from tvc_gym.training.sb3_vecenv import Sb3VecEnv

    env = make_vector_env(config, config.env.num_envs)
    venv = Sb3VecEnv(env)
    venv.seed(config.seed)
    norm = config.normalize
    gamma = getattr(config.params, "gamma", 0.99)
    monitored = VecMonitor(venv)
    spec = integral_spec(config, env)
    if spec is not None:
        layout = getattr(env, "unwrapped", env).observation_layout
        monitored = IntegralVecEnv(monitored, spec, layout)
    privileged = privileged_spec(config, env)
    if privileged is not None:
        from tvc_gym.training.privileged import PrivilegedVecEnv

        monitored = PrivilegedVecEnv(monitored, venv, privileged)
    return VecNormalize(
        monitored, norm_obs=norm.observations, norm_reward=norm.rewards,
        clip_obs=norm.clip_observations, clip_reward=norm.clip_rewards, gamma=gamma,
    )  # fmt: skip


_ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU"}


class _linear:
    """SB3 schedule ``progress_remaining -> rate * progress_remaining`` (1 at start, 0 at end).

    A class, not a closure, so a saved model's schedule pickles and reloads.
    """

    def __init__(self, rate: float) -> None:
        self.rate = float(rate)

    def __call__(self, progress_remaining: float) -> float:
        return self.rate * progress_remaining


def make_model(config: TrainConfig, venv: Any, tensorboard_log: str | None = None) -> Any:
    """A fresh SB3 model of ``config.algorithm`` on ``venv``."""
    import torch
    from stable_baselines3 import PPO, TD3
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.common.vec_env import unwrap_vec_wrapper

    from tvc_gym.training.smooth_sac import SmoothSAC

    params = config.params.model_dump()
    if params.pop("learning_rate_schedule", "constant") == "linear":
        params["learning_rate"] = _linear(params["learning_rate"])
    policy = config.policy
    activation = getattr(torch.nn, _ACTIVATIONS[policy.activation])
    common = {
        "seed": config.seed, "device": config.device, "tensorboard_log": tensorboard_log,
        "verbose": 0,
    }  # fmt: skip
    if config.algorithm == "ppo":
        kwargs = {"activation_fn": activation, "log_std_init": policy.log_std_init}
        if policy.critic == "privileged":
            from tvc_gym.training.privileged import PrivilegedActorCriticPolicy, PrivilegedVecEnv

            wrapper = unwrap_vec_wrapper(venv, PrivilegedVecEnv)
            if wrapper is None:
                raise ValueError("policy.critic: privileged needs make_training_env's env chain")
            block = wrapper.spec.size
            kwargs.update(net_arch=list(policy.net_arch),
                          actor_size=venv.observation_space.shape[0] - block)  # fmt: skip
            return PPO(PrivilegedActorCriticPolicy, venv, policy_kwargs=kwargs, **params, **common)
        kwargs["net_arch"] = {"pi": list(policy.net_arch), "vf": list(policy.net_arch)}
        return PPO("MlpPolicy", venv, policy_kwargs=kwargs, **params, **common)
    kwargs = {"net_arch": list(policy.net_arch), "activation_fn": activation}
    if config.algorithm == "sac":
        return SmoothSAC("MlpPolicy", venv, policy_kwargs=kwargs, **params, **common)
    std = params.pop("action_noise_std")
    size = venv.action_space.shape[0]
    noise = NormalActionNoise(np.zeros(size), std * np.ones(size)) if std > 0 else None
    return TD3("MlpPolicy", venv, policy_kwargs=kwargs, action_noise=noise, **params, **common)


def training_privileged_spec(model: Any) -> Any | None:
    """The ``PrivilegedSpec`` of ``model``'s training env (None: its critic is not privileged)."""
    from stable_baselines3.common.vec_env import unwrap_vec_wrapper

    from tvc_gym.training.privileged import PrivilegedVecEnv

    wrapper = unwrap_vec_wrapper(model.get_env(), PrivilegedVecEnv)
    return None if wrapper is None else wrapper.spec


def load_model(config: TrainConfig, path: str, venv: Any, tensorboard_log: str | None = None):
    """Load a checkpointed model of ``config.algorithm`` onto ``venv``."""
    from stable_baselines3 import PPO, TD3

    from tvc_gym.training.smooth_sac import SmoothSAC

    cls = {"ppo": PPO, "sac": SmoothSAC, "td3": TD3}[config.algorithm]
    return cls.load(path, env=venv, device=config.device, tensorboard_log=tensorboard_log)
