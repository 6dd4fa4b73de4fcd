# The default benchmark suite (make demo): attitude tracking, nominal vehicle in still air, and
# eval-set vehicles (wider than training) in moderate Dryden turbulence plus 4 m/s steady wind.
# python scripts/evaluate.py --suite configs/benchmark/default.yaml --agents pid lqr ...
# Keys: docs/benchmark.md (tvc_gym/evaluation/suite.py); unknown keys are errors.
name: default
env: TvcGym/AttitudeTracking-v0
scenarios:
  - {name: nominal, episodes: 16, seed: 1000, wind: none, randomization: none}
  - {name: eval_moderate, episodes: 16, seed: 2000, wind: moderate, randomization: eval}
metrics: {cvar_alpha: 0.9, bootstrap_samples: 2000, confidence: 0.95}
step_plot_episodes: 4
record_episodes: 2
