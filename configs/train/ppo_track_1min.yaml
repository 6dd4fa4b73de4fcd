# PPO attitude tracking (TvcGym/AttitudeTracking-v0) in about a minute: the recipe behind
# models/ppo_attitude_track/ (issue 22, goals 1 and 3; docs/training.md section 6.5).
# python scripts/train.py --config configs/train/ppo_track_1min.yaml [--seed S]
# Against ppo_track.yaml (the previous shipped recipe, 6 M steps, ~110 s; comments on each key there):
# - roll attitude weight 0.5 (was 0.25): lower steady-state error, and seed 1 no longer stalls;
# - 3.6 M env steps (was 6 M), batch 4096 x 4 epochs (was 2048 x 5: 8 gradient steps per
#   8192-step rollout instead of 20), lr 6e-4 (was 5e-4) decaying linearly to 0, torch_threads 1
#   (2 threads were slower here: numba's and torch's threads share 2 cores), an evaluation every
#   600 k steps (was 500 k);
# - 51-58 s for the whole command on this 2-core machine (kernels cached), 68-78 k env steps/s;
#   0 failures in the 96 default + unseen suite episodes of each of seeds 0, 1, 2 (seed 2 has a
#   higher RMS error than the classical baselines: docs/training.md section 6.5).
algorithm: ppo
total_steps: 3600000
seed: 0
env:
  id: TvcGym/AttitudeTracking-v0
  num_envs: 256
  overrides:
    randomization: eval
    reward: {attitude: 1.0, attitude_scale_deg: 5.0, attitude_axis_weights: [0.5, 1.0, 1.0], effort: 0.05}
normalize: {observations: true, rewards: true, clip_observations: 10.0, clip_rewards: 10.0}
policy: {net_arch: [64, 64], activation: tanh, log_std_init: -1.5}
augment: {integral_fields: [attitude_error_rad], integral_clip: 0.3}
hyperparameters:
  learning_rate: 6.0e-4
  learning_rate_schedule: linear  # to 0 at the last step
  n_steps: 32           # x 256 envs = 8192 steps per update
  batch_size: 4096
  n_epochs: 4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  max_grad_norm: 0.5
evaluation:
  every_steps: 600000
  episodes: 32
  seed: 100000          # not the benchmark's seeds (1000+, 2000+, 60000+, 70000+)
  best_by: failure_rate # fewest failures, then the highest mean return
  overrides:            # moderate turbulence + 4 m/s steady wind (the eval_moderate scenario's)
    wind:
      steady: {speed_m_s: 4.0, direction_from_deg: 0.0}
      turbulence: {model: dryden, intensity: moderate}
checkpoints: {every_steps: 0, keep: 1}
torch_threads: 1
