# PPO hover (TvcGym/Hover-v0), the recipe behind models/ppo_hover_track/ (issue 22).
# python scripts/train.py --config configs/train/ppo_hover_track.yaml [--seed S]
# Keys and defaults: docs/training.md (tvc_gym/training/config.py); unknown keys are errors.
# Against configs/train/ppo_hover.yaml (docs/training.md section 6 says why each change):
# - reward (training overrides; the benchmark flies the default hover env): the attitude term
#   Laplacian (attitude_exponent 1: its slope does not vanish at zero error, so the last degree
#   is still paid for) at 10 deg, and the altitude weight x2.5 (0.5 @ 5 m): with the sharper
#   attitude term alone, 5 of 16 nominal episodes slid into the ground;
# - augment: the policy also observes the per-episode integral of its observed attitude error
#   (tvc_gym/training/augment.py; recorded in model.json, applied by tvc_gym.agents.policy.load_policy);
# - 128 rows x 64 steps per rollout (8192, as before) instead of 32 x 256.
algorithm: ppo
total_steps: 2500000
seed: 0
env:
  id: TvcGym/Hover-v0
  num_envs: 128
  overrides:
    randomization: eval
    reward: {attitude: 0.5, attitude_scale_deg: 10.0, attitude_exponent: 1.0, altitude: 0.5}
normalize: {observations: true, rewards: true}
policy: {net_arch: [64, 64], activation: tanh, log_std_init: -1.0}
augment: {integral_fields: [attitude_error_rad], integral_clip: 0.3}
hyperparameters:
  learning_rate: 3.0e-4
  n_steps: 64           # x 128 envs = 8192 steps per update
  batch_size: 2048
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.98
  clip_range: 0.2
evaluation:
  every_steps: 250000
  episodes: 32
  seed: 100000          # not the benchmark's seeds (1000+, 2000+)
  overrides:            # light turbulence + 2 m/s steady wind (the hover suite's eval_light)
    wind:
      steady: {speed_m_s: 2.0, direction_from_deg: 0.0}
      turbulence: {model: dryden, intensity: light}
checkpoints: {every_steps: 0, keep: 1}
torch_threads: 1
