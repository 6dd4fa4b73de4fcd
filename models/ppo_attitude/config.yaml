algorithm: ppo
total_steps: 3000000
seed: 0
env:
  id: TvcGym/AttitudeTracking-v0
  config: null
  num_envs: 32
  overrides:
    randomization: eval
    reward:
      effort: 0.2
normalize:
  observations: true
  rewards: true
  clip_observations: 10.0
  clip_rewards: 10.0
policy:
  net_arch:
  - 64
  - 64
  activation: tanh
  log_std_init: -1.0
hyperparameters:
  learning_rate: 0.0003
  n_steps: 256
  batch_size: 2048
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.98
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  target_kl: null
evaluation:
  every_steps: 250000
  episodes: 32
  seed: 100000
  overrides:
    wind:
      steady:
        speed_m_s: 4.0
        direction_from_deg: 0.0
      turbulence:
        model: dryden
        intensity: moderate
  best_by: failure_rate
  record_every: 0
  record_episodes: 1
checkpoints:
  every_steps: 500000
  keep: 1
  replay_buffer: true
torch_threads: 1
device: cpu
