# SAC attitude tracking (TvcGym/AttitudeTracking-v0).
# python scripts/train.py --config configs/train/sac_attitude.yaml [--seed S] [--total-steps N]
# Off-policy: far fewer env steps per second than PPO (gradient steps dominate on one CPU
# thread), far fewer env steps needed. The env overrides are the PPO recipe's (docs/training.md
# section 4: why the airspeed term is off and the altitude term on). Keys: docs/training.md.
algorithm: sac
total_steps: 200000
seed: 0
env:
  id: TvcGym/AttitudeTracking-v0
  num_envs: 8
  overrides:
    randomization: eval
    reward: {effort: 0.2}  # the env default otherwise (airspeed 0, altitude 0.2 / 20 m)
normalize: {observations: true, rewards: false, clip_observations: 10.0}
policy: {net_arch: [64, 64], activation: relu}  # 256x256: 4x slower per step on 1 thread
hyperparameters:
  learning_rate: 3.0e-4
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.995           # the altitude consequences take seconds (as in the PPO recipe)
  train_freq: 1         # vector steps (8 env steps) per update
  gradient_steps: 4     # 1 gradient step per 2 env steps
  ent_coef: auto_0.1    # start at 0.1 (1.0 makes the unstable vehicle crash for long)
evaluation:
  every_steps: 20000
  episodes: 16
  seed: 100000
  overrides:            # moderate turbulence + 4 m/s steady wind (the eval_moderate scenario's)
    wind:
      steady: {speed_m_s: 4.0, direction_from_deg: 0.0}
      turbulence: {model: dryden, intensity: moderate}
checkpoints: {every_steps: 50000, keep: 1, replay_buffer: false}
torch_threads: 1
