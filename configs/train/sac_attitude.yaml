# SAC attitude tracking (TvcGym/AttitudeTracking-v0).
# python scripts/train.py --config configs/train/sac_attitude.yaml [--seed S] [--total-steps N]
# Off-policy: far fewer env steps per second than PPO (gradient steps dominate on one CPU
# thread), far fewer env steps needed. The env overrides are the PPO recipe's (docs/training.md
# section 4: why the airspeed term is off and the altitude term on) and the default observation
# without previous_action. Keys: docs/training.md.
# Why (docs/training.md section 4.4): at 100 Hz a one-step critic target carries the rewards of
# a 200-step horizon (gamma 0.995) back one step per update, too slowly for the ~100 k gradient
# steps of a 10-minute run; with 16-step returns and lr 1e-3 no default-suite episode fails, the
# RMS error falls from 17 to 10 deg (one-step: 2 of 32 failed). gSDE, a smoothness weight: no gain.
# The model observes 15 values where the default env gives 19: model.json records its fields,
# and scripts/evaluate.py feeds it those from the benchmark's default env (docs/training.md 2).
algorithm: sac
total_steps: 200000
seed: 0
env:
  id: TvcGym/AttitudeTracking-v0
  num_envs: 8
  overrides:
    randomization: eval
    reward: {effort: 0.2}  # the env default otherwise (airspeed 0, altitude 0.2 / 20 m)
    # The default fields less previous_action: observing its own last action, the actor learnt
    # a_k = f(s_k, a_k-1) with d f / d a_k-1 near -1 (most negative eigenvalue -0.86 median,
    # below -1 in a third of the steps), a period-2 oscillation (actuator rate 50-65 /s).
    # Without it: 7-10.5 /s, 0 of 96 default-suite episodes failed over 3 seeds (the previous
    # recipe: 2), effort 0.16-0.25 instead of 0.31-0.32 (docs/training.md section 4.4).
    observation:
      fields: [attitude_error_rad, omega_body_rad_s, q_body_to_ned, reference_rad,
               airspeed_error_m_s, altitude_error_m]
normalize: {observations: true, rewards: false, clip_observations: 10.0}
policy: {net_arch: [64, 64], activation: relu}  # 256x256: ~3x slower per gradient step
hyperparameters:
  learning_rate: 1.0e-3  # with n_steps 16: lower RMS error than 3e-4 (10 against 12 deg)
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256       # 512: 12 % slower per gradient step
  tau: 0.005
  gamma: 0.995           # the altitude consequences take seconds (as in the PPO recipe)
  train_freq: 1         # vector steps (8 env steps) per update
  gradient_steps: 4     # 1 gradient step per 2 env steps
  n_steps: 16           # 16-step returns for the critic (0.16 s; 8: 2 of 32 failed; 32: 13 deg)
  ent_coef: auto_0.1    # start at 0.1 (1.0 makes the unstable vehicle crash for long)
  # caps_temporal 0 (off): 0.1 and 0.3 on top of this observation: rate 9 / 7 /s, RMS +2-3 deg
evaluation:
  every_steps: 20000
  episodes: 32          # a checkpoint with 0 of 16 failed here failed 2 of 32 on the suite
  seed: 100000
  overrides:            # moderate turbulence + 4 m/s steady wind (the eval_moderate scenario's)
    wind:
      steady: {speed_m_s: 4.0, direction_from_deg: 0.0}
      turbulence: {model: dryden, intensity: moderate}
checkpoints: {every_steps: 50000, keep: 1, replay_buffer: false}
torch_threads: 1
