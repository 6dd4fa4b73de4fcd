# PPO attitude tracking in under a minute (issue 22's goal 3): ppo_track.yaml at 512 rows x 16
# steps and 3 M env steps. 50-55 s on this 2-core machine in a quiet minute (55 k env steps/s,
# two thirds of it in the learner), 90+ s when other jobs share it. Not the shipped recipe: seed
# 0 tracks (docs/training.md section 6.3, run fast9), seeds 1 and 2 had not converged at 3 M
# (25 and 1 of 32 evaluation episodes failing). Comments on each key: ppo_track.yaml.
algorithm: ppo
total_steps: 3000000
seed: 0
env:
  id: TvcGym/AttitudeTracking-v0
  num_envs: 512
  overrides:
    randomization: eval
    reward: {attitude: 1.0, attitude_scale_deg: 5.0, attitude_axis_weights: [0.25, 1.0, 1.0], effort: 0.05}
normalize: {observations: true, rewards: true, clip_observations: 10.0, clip_rewards: 10.0}
policy: {net_arch: [64, 64], activation: tanh, log_std_init: -1.5}
augment: {integral_fields: [attitude_error_rad], integral_clip: 0.3}
hyperparameters:
  learning_rate: 5.0e-4
  n_steps: 16           # x 512 envs = 8192 steps per update
  batch_size: 2048
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  max_grad_norm: 0.5
evaluation:
  every_steps: 500000
  episodes: 32
  seed: 100000          # not the benchmark's seeds (1000+, 2000+, 60000+, 70000+)
  best_by: failure_rate # fewest failures, then the highest mean return
  overrides:            # moderate turbulence + 4 m/s steady wind (the eval_moderate scenario's)
    wind:
      steady: {speed_m_s: 4.0, direction_from_deg: 0.0}
      turbulence: {model: dryden, intensity: moderate}
checkpoints: {every_steps: 0, keep: 1}
torch_threads: 1
