# Held-out check of learned policies (issue 22): 32 episodes per scenario on seeds that no
# recipe trains or evaluates on (training rows use seed + i for small seeds, evaluation 100000+),
# eval-set vehicles in still air and in moderate turbulence.
# python scripts/evaluate.py --suite configs/benchmark/unseen.yaml --agents pid lqr zero ...
name: unseen
env: TvcGym/AttitudeTracking-v0
scenarios:
  - {name: eval_none, episodes: 32, seed: 60000, wind: none, randomization: eval}
  - {name: eval_moderate, episodes: 32, seed: 70000, wind: moderate, randomization: eval}
metrics: {cvar_alpha: 0.9, bootstrap_samples: 2000, confidence: 0.95}
step_plot_episodes: 4
record_episodes: 1
