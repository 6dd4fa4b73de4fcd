"""Training with Stable-Baselines3: recipe schema, algorithm factory, callbacks, runs.

``docs/training.md`` documents the recipes, the run directory and the callbacks. Modules:
``config`` (``TrainConfig``), ``factory`` (env chain and PPO/SAC/TD3), ``callbacks`` (evaluation,
checkpoints, progress, rerun recording), ``run`` (``train``, ``resume``), ``curves`` (learning-curve
figures from ``metrics.csv``).
"""

from tvc_gym.training.config import TrainConfig, load_train_config, parse_train_config

__all__ = ["TrainConfig", "load_train_config", "parse_train_config"]
