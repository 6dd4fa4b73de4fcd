# PPO hover (TvcGym/Hover-v0): hold the vertical attitude and altitude, reject the rate kick.
# python scripts/train.py --config configs/train/ppo_hover.yaml [--seed S] [--total-steps N]
# The env's own hover reward (altitude and velocity terms on); trained on the eval randomization
# set (its wind included); evaluated on light turbulence + 2 m/s steady wind (the hover suite's
# eval_light scenario). Keys: docs/training.md.
algorithm: ppo
total_steps: 1500000
seed: 0
env:
  id: TvcGym/Hover-v0
  num_envs: 32
  overrides: {randomization: eval}
normalize: {observations: true, rewards: true}
policy: {net_arch: [64, 64], activation: tanh, log_std_init: -1.0}
hyperparameters:
  learning_rate: 3.0e-4
  n_steps: 256
  batch_size: 2048
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.98
  clip_range: 0.2
evaluation:
  every_steps: 250000
  episodes: 16
  seed: 100000
  overrides:
    wind:
      steady: {speed_m_s: 2.0, direction_from_deg: 0.0}
      turbulence: {model: dryden, intensity: light}
checkpoints: {every_steps: 500000, keep: 1}
torch_threads: 1
