# PPO attitude tracking (TvcGym/AttitudeTracking-v0), the previous recipe of models/ppo_attitude_track/
# (issue 22: a policy that tracks the references, not only stabilises); the shipped model now comes
# from ppo_track_1min.yaml (docs/training.md section 6.5).
# python scripts/train.py --config configs/train/ppo_track.yaml [--seed S]
# Keys and defaults: docs/training.md (tvc_gym/training/config.py); unknown keys are errors.
# Against configs/train/ppo_attitude.yaml (docs/training.md section 6 has the experiments):
# - reward (training overrides; the benchmark flies the default env): the attitude term weighs
#   as much as staying alive (1.0, was 0.5) and is 4x sharper (5 deg scale, was 20 deg, roll at
#   half that sharpness: axis weights 0.25 / 1 / 1), so a 3 deg error costs ~30 % of the alive
#   reward instead of ~1 %; effort x2.5 of the env's default (was x10);
# - augment: the policy also observes the per-episode integral of its observed attitude error
#   (tvc_gym/training/augment.py; recorded in model.json, applied by tvc_gym.agents.policy.load_policy):
#   integral action against the randomized vehicles' trim offsets;
# - 256 rows x 32 steps per rollout (8192, as before; 512 x 16 left 2 of 3 seeds stuck),
#   5 epochs (was 10), lr 5e-4 decaying linearly to 0,
#   log_std_init -1.5, gamma 0.99 (0.995 gave rise times of ~3 s), lambda 0.95;
# - 6 M env steps: at 3 M (50-120 s here, depending on the other jobs) one or two of three seeds
#   had not converged (docs/training.md section 6.3); 6 M takes ~2-4 min on this machine.
algorithm: ppo
total_steps: 6000000
seed: 0
env:
  id: TvcGym/AttitudeTracking-v0
  num_envs: 256
  overrides:
    randomization: eval
    reward: {attitude: 1.0, attitude_scale_deg: 5.0, attitude_axis_weights: [0.25, 1.0, 1.0], effort: 0.05}
normalize: {observations: true, rewards: true, clip_observations: 10.0, clip_rewards: 10.0}
policy: {net_arch: [64, 64], activation: tanh, log_std_init: -1.5}
augment: {integral_fields: [attitude_error_rad], integral_clip: 0.3}
hyperparameters:
  learning_rate: 5.0e-4
  learning_rate_schedule: linear  # to 0 at 6 M: a constant rate drifted off after 4 M
  n_steps: 32           # x 256 envs = 8192 steps per update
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
