algorithm: ppo
total_steps: 3600000
seed: 0
env:
  id: TvcGym/AttitudeTracking-v0
  config: null
  num_envs: 256
  overrides:
    randomization: eval
    reward:
      attitude: 1.0
      attitude_scale_deg: 5.0
      attitude_axis_weights:
      - 0.5
      - 1.0
      - 1.0
      effort: 0.05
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
  log_std_init: -1.5
augment:
  integral_fields:
  - attitude_error_rad
  integral_clip: 0.3
curriculum:
  attitude_scale_start_deg: 20.0
  steps: 0
hyperparameters:
  learning_rate: 0.0006
  learning_rate_schedule: linear
  n_steps: 32
  batch_size: 4096
  n_epochs: 4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  target_kl: null
evaluation:
  every_steps: 600000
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
  every_steps: 0
  keep: 1
  replay_buffer: true
torch_threads: 1
device: cpu
