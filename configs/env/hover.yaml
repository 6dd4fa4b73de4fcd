# TvcGym/Hover-v0 written out in full (tvc_gym.envs.config.PRESETS["hover"]).
# Nose-up TVC hover at zero airspeed: hold the vertical attitude (and optionally the position),
# recover from the initial tilt and rate perturbation and one body-rate kick per episode.
# Sensors, estimator and wind (still air) keep their own defaults. Formulas and units: docs/envs.md.
vehicle: tvc_av
task:
  kind: hover
  altitude_m: 50.0
  hold_position: false
  heading_deg: 0.0
  initial: {attitude_deg: 10.0, rate_deg_s: 20.0, velocity_m_s: 1.0}
  disturbance:
    rate_deg_s: 30.0
    time_s: [2.0, 8.0]
physics: {dt_s: 0.002, substeps: 5, integrator: rk4}
action: {mode: tvc, center: trim}
observation: {source: estimated, fields: null}
reward:
  alive: 1.0
  attitude: 0.5
  attitude_scale_deg: 20.0
  attitude_axis_weights: [0.0, 1.0, 1.0]
  rate: 0.1
  rate_scale_deg_s: 60.0
  airspeed: 0.0
  airspeed_scale_m_s: 5.0
  altitude: 0.2
  altitude_scale_m: 5.0
  position: 0.0
  position_scale_m: 5.0
  velocity: 0.1
  velocity_scale_m_s: 2.0
  effort: 0.02
  smoothness: 0.05
  termination: 10.0
termination:
  episode_s: 10.0
  ground_altitude_m: 0.0
  max_altitude_m: 3000.0
  max_attitude_error_deg: 60.0
  attitude_error_axes: [false, true, true]
  max_rate_deg_s: 720.0
  min_airspeed_m_s: 0.0
  max_airspeed_m_s: 30.0
  max_distance_m: 100.0
randomization: none
