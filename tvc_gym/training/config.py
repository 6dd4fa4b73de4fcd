"""Training recipe schema (``configs/train/*.yaml``): frozen pydantic models, unknown keys rejected.

A recipe names the algorithm (``ppo``, ``sac``, ``td3``), the env, the budget and seed, the
observation/reward normalization, the network, the algorithm's hyperparameters (validated by the
algorithm's own model: a PPO key in a SAC recipe is an error), and the evaluation and checkpoint
schedules. Every problem is reported at once in one ``ConfigError`` line
``<dotted.key>: <what is wrong>, allowed <range>, got <value>``. The whole recipe is checked when
it is read, before a run folder is written: the env id, and the training and the evaluation env
configurations with ``env.overrides`` and ``evaluation.overrides`` merged on (a typo there is
named ``env.overrides.<key>`` or ``evaluation.overrides.<key>``).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, Strict

from tvc_gym.config.base import FrozenModel, parse_model
from tvc_gym.config.reading import ConfigError, format_problem, load_yaml

__all__ = [
    "ALGORITHMS",
    "AugmentSection",
    "CurriculumSection",
    "EnvSection",
    "EvaluationSection",
    "PPOParams",
    "SACParams",
    "TD3Params",
    "TrainConfig",
    "load_train_config",
    "parse_train_config",
]

Int = Annotated[int, Strict()]
Real = Annotated[float, Strict()]
Rate = Annotated[float, Strict(), Field(gt=0.0, le=1.0)]
Discount = Annotated[float, Strict(), Field(gt=0.0, le=1.0)]


class EnvSection(FrozenModel):
    """The training env: ``gym.make_vec(id, num_envs, config=config, overrides=overrides)``."""

    id: str = Field(default="TvcGym/AttitudeTracking-v0", min_length=1)
    config: str | None = Field(default=None, description="env preset or YAML (default: the id's)")
    num_envs: Int = Field(default=16, ge=1, le=4096, description="vector-env rows")
    overrides: dict[str, Any] = Field(
        default_factory=dict, json_schema_extra={"allowed": "a mapping of env keys"}
    )


class NormalizeSection(FrozenModel):
    """``VecNormalize`` settings (observations are in SI units: normalization matters)."""

    observations: bool = True
    rewards: bool = True
    clip_observations: Real = Field(default=10.0, gt=0.0, le=1000.0)
    clip_rewards: Real = Field(default=10.0, gt=0.0, le=1000.0)


class PolicySection(FrozenModel):
    """MLP policy (and value/critic) network."""

    net_arch: tuple[Annotated[int, Strict(), Field(ge=1, le=4096)], ...] = Field(
        default=(64, 64), min_length=1, max_length=8
    )
    activation: Literal["tanh", "relu", "elu"] = "tanh"
    log_std_init: Real = Field(default=-0.5, ge=-5.0, le=2.0, description="PPO only")
    critic: Literal["observed", "privileged"] = Field(
        default="observed",
        description="PPO only. privileged: the critic also sees the true state and the episode's "
        "randomized parameters (asymmetric actor-critic, tvc_gym.training.privileged)",
    )


class PPOParams(FrozenModel):
    """``stable_baselines3.PPO`` hyperparameters (SB3 names and meanings)."""

    learning_rate: Real = Field(default=3e-4, gt=0.0, le=1.0)
    learning_rate_schedule: Literal["constant", "linear"] = Field(
        default="constant", description="linear: learning_rate decays linearly to 0 at the end"
    )
    n_steps: Int = Field(default=256, ge=2, le=100000, description="rollout steps per env")
    batch_size: Int = Field(default=1024, ge=2, le=1_000_000)
    n_epochs: Int = Field(default=10, ge=1, le=100)
    gamma: Discount = 0.99
    gae_lambda: Rate = 0.95
    clip_range: Rate = 0.2
    ent_coef: Real = Field(default=0.0, ge=0.0, le=1.0)
    vf_coef: Real = Field(default=0.5, ge=0.0, le=10.0)
    max_grad_norm: Real = Field(default=0.5, gt=0.0, le=100.0)
    target_kl: Real | None = Field(default=None, gt=0.0, le=10.0)
    use_sde: bool = Field(
        default=False, description="generalized state-dependent exploration (temporally correlated)"
    )
    sde_sample_freq: Int = Field(
        default=-1, ge=-1, le=100000, description="steps between gSDE noise draws (-1: per rollout)"
    )


class _OffPolicyParams(FrozenModel):
    learning_rate: Real = Field(default=3e-4, gt=0.0, le=1.0)
    buffer_size: Int = Field(default=1_000_000, ge=100, le=100_000_000)
    learning_starts: Int = Field(default=10_000, ge=0, le=10_000_000)
    batch_size: Int = Field(default=256, ge=2, le=1_000_000)
    tau: Rate = 0.005
    gamma: Discount = 0.99
    train_freq: Int = Field(default=1, ge=1, le=100000, description="vector steps per update")
    gradient_steps: Int = Field(default=1, ge=-1, le=10000, description="-1: as many as steps")
    n_steps: Int = Field(default=1, ge=1, le=1000, description="n-step returns for the critic")


class SACParams(_OffPolicyParams):
    """``stable_baselines3.SAC`` hyperparameters."""

    ent_coef: str | Real = Field(default="auto", description="'auto', 'auto_0.1' or a number")
    target_entropy: Literal["auto"] | Real = Field(
        default="auto", description="'auto' (-action dimension) or a number"
    )
    use_sde: bool = Field(default=False, description="generalized state-dependent exploration")
    sde_sample_freq: Int = Field(
        default=-1, ge=-1, le=100000, description="steps between gSDE noise draws (-1: per rollout)"
    )
    caps_spatial: Real = Field(
        default=0.0, ge=0.0, le=100.0,
        description="CAPS weight of mean ||mu(s) - mu(s + eps)|| in the actor loss (0: off)",
    )  # fmt: skip
    caps_sigma: Real = Field(
        default=0.05, gt=0.0, le=10.0, description="CAPS eps standard deviation [normalized obs]"
    )
    caps_temporal: Real = Field(
        default=0.0, ge=0.0, le=100.0,
        description="CAPS weight of mean ||mu(s_t) - mu(s_t+1)|| in the actor loss (0: off)",
    )  # fmt: skip


class TD3Params(_OffPolicyParams):
    """``stable_baselines3.TD3`` hyperparameters (Gaussian exploration ``action_noise_std``)."""

    policy_delay: Int = Field(default=2, ge=1, le=100)
    target_policy_noise: Real = Field(default=0.2, ge=0.0, le=1.0)
    target_noise_clip: Real = Field(default=0.5, ge=0.0, le=1.0)
    action_noise_std: Real = Field(default=0.1, ge=0.0, le=1.0, description="[-] action units")


ALGORITHMS: dict[str, type[FrozenModel]] = {"ppo": PPOParams, "sac": SACParams, "td3": TD3Params}
"""Algorithm name -> its hyperparameter model."""


class AugmentSection(FrozenModel):
    """Policy-side observation augmentation (``tvc_gym.training.augment``).

    The per-episode integral of observed fields, appended to the observation (empty
    ``integral_fields``: off).
    """

    integral_fields: tuple[str, ...] = Field(
        default=(), max_length=8, description="observation fields integrated (attitude_error_rad)"
    )
    integral_clip: Real = Field(default=0.5, gt=0.0, le=1000.0, description="[unit s] bound")
    integral_gate: Real | None = Field(
        default=None, gt=0.0, le=1000.0,
        description="[unit] integrate only errors with |e| <= gate (conditional integration)",
    )  # fmt: skip


class PretrainSection(FrozenModel):
    """Warm start by behaviour cloning of a registered controller (``tvc_gym.training.pretrain``).

    ``teacher`` null: off (the default).
    """

    teacher: str | None = Field(default=None, description="a registered agent name (pid, lqr)")
    rows: Int = Field(default=256, ge=1, le=65536, description="demonstration episodes")
    noise_std: Real = Field(default=0.05, ge=0.0, le=1.0, description="[-] applied-action noise")
    epochs: Int = Field(default=10, ge=1, le=1000)
    batch_size: Int = Field(default=4096, ge=1, le=1_000_000)
    learning_rate: Real = Field(default=1e-3, gt=0.0, le=1.0)
    critic_warmup_updates: Int = Field(
        default=10, ge=0, le=100_000, description="PPO updates with the actor frozen"
    )


class CurriculumSection(FrozenModel):
    """Reward curriculum (``tvc_gym.training.curriculum``).

    The training env's attitude scale narrows linearly from ``attitude_scale_start_deg`` to the
    recipe's ``reward.attitude_scale_deg`` over ``steps`` env steps (0: off).
    """

    attitude_scale_start_deg: Real = Field(default=20.0, gt=0.0, le=180.0)
    steps: Int = Field(default=0, ge=0, le=10_000_000_000, description="0: off")


class EvaluationSection(FrozenModel):
    """Periodic evaluation on fixed seeds; the best model (``best_by``) is kept in ``best/``."""

    every_steps: Int = Field(default=50_000, ge=0, le=1_000_000_000, description="0: never")
    episodes: Int = Field(default=16, ge=1, le=1024)
    seed: Int = Field(default=100_000, ge=0, le=2**62, description="row 0's seed")
    overrides: dict[str, Any] = Field(
        default_factory=dict,
        json_schema_extra={"allowed": "a mapping of env keys (deep-merged onto env.overrides)"},
    )
    best_by: Literal["failure_rate", "return"] = Field(
        default="failure_rate",
        description="failure_rate: fewest failures, ties by mean return; return: mean return",
    )
    record_every: Int = Field(
        default=0, ge=0, le=10000, description="write a rerun file every n-th evaluation (0: no)"
    )
    record_episodes: Int = Field(default=1, ge=1, le=64)


class CheckpointSection(FrozenModel):
    """Periodic checkpoints (model, normalization, replay buffer, counters)."""

    every_steps: Int = Field(default=100_000, ge=0, le=1_000_000_000, description="0: never")
    keep: Int = Field(default=3, ge=1, le=1000, description="most recent checkpoints kept")
    replay_buffer: bool = Field(default=True, description="SAC/TD3: save the replay buffer too")


class TrainConfig(FrozenModel):
    """A training recipe (module docstring)."""

    algorithm: Literal["ppo", "sac", "td3"]
    total_steps: Int = Field(ge=1, le=10_000_000_000, description="env steps (all rows)")
    seed: Int = Field(default=0, ge=0, le=2**31 - 1)
    env: EnvSection = EnvSection()
    normalize: NormalizeSection = NormalizeSection()
    policy: PolicySection = PolicySection()
    augment: AugmentSection = AugmentSection()
    curriculum: CurriculumSection = CurriculumSection()
    pretrain: PretrainSection = PretrainSection()
    hyperparameters: dict[str, Any] = Field(
        default_factory=dict, json_schema_extra={"allowed": "the algorithm's hyperparameters"}
    )
    evaluation: EvaluationSection = EvaluationSection()
    checkpoints: CheckpointSection = CheckpointSection()
    torch_threads: Int = Field(default=1, ge=1, le=256, description="torch.set_num_threads")
    device: Literal["cpu", "cuda", "auto"] = "cpu"

    @property
    def params(self) -> PPOParams | SACParams | TD3Params:
        """The validated hyperparameters of ``algorithm``."""
        return ALGORITHMS[self.algorithm].model_validate(self.hyperparameters)


def parse_train_config(data: Any, origin: str | Path | None = None) -> TrainConfig:
    """Validate parsed YAML (a mapping) into a ``TrainConfig``.

    Raises:
        ConfigError: Listing every problem by dotted key (hyperparameters included).
    """
    config = parse_model(TrainConfig, data, origin, expected="a recipe mapping")
    if config.pretrain.teacher is not None and config.algorithm != "ppo":
        problem = format_problem(
            "pretrain.teacher", f"a warm start needs algorithm ppo (got {config.algorithm})",
            "null", config.pretrain.teacher,
        )  # fmt: skip
        raise ConfigError([problem], origin)
    if config.policy.critic != "observed" and config.algorithm != "ppo":
        problem = format_problem(
            "policy.critic", f"a privileged critic needs algorithm ppo (got {config.algorithm})",
            "'observed'", config.policy.critic,
        )  # fmt: skip
        raise ConfigError([problem], origin)
    algorithm = ALGORITHMS[config.algorithm]
    parse_model(algorithm, config.hyperparameters, origin, prefix="hyperparameters")
    problems = env_problems(config)
    if problems:
        raise ConfigError(problems, origin)
    return config


def env_problems(config: TrainConfig) -> list[str]:
    """Problem lines of the recipe's training and evaluation env configurations."""
    from tvc_gym.envs.checking import env_config_problems

    env = config.env
    train_layer = [("env.overrides", env.overrides)]
    problems = env_config_problems(env.id, env.config, train_layer, label="env.id")
    if problems and problems[0].startswith("env.id: env id"):
        return problems
    eval_layer = [("evaluation.overrides", config.evaluation.overrides)]
    # evaluation.overrides on its own (its typos are reported even when env.overrides has some:
    # a model validator runs only once its fields validate), then both merged, as evaluated
    alone = env_config_problems(env.id, env.config, eval_layer, label="env.config")
    found = [line for line in alone if line.startswith("evaluation.overrides")]
    if not problems:
        found += env_config_problems(env.id, env.config, train_layer + eval_layer, "env.config")
    return problems + [line for line in dict.fromkeys(found) if line not in problems]


def load_train_config(path: str | Path, overrides: Mapping[str, Any] | None = None) -> TrainConfig:
    """Read a recipe file; ``overrides`` (e.g. ``{"seed": 3}``) replace top-level keys.

    Raises:
        FileNotFoundError: If the file does not exist.
        ConfigError: For invalid YAML or an invalid recipe.
    """
    data = load_yaml(path)
    if isinstance(data, Mapping) and overrides:
        data = {**data, **overrides}
    return parse_train_config(data, origin=path)
