# TvcGym/AttitudeTracking-v0 written out in full (tvc_gym.envs.config.PRESETS["attitude_tracking"]).
# Forward flight from the trim of the nominal vehicle at each operating point; track roll, pitch
# and yaw references (offsets from the trim attitude). Sections left out take these defaults;
# sensors, estimator and wind (still air) keep their own defaults (docs/sensors.md, docs/wind.md).
# Load: gym.make("TvcGym/AttitudeTracking-v0", config="configs/env/attitude_tracking.yaml").
# Formulas and units: docs/envs.md.
vehicle: tvc_av
task:
  kind: attitude_tracking
  operating_points:
  - {airspeed_m_s: 17.0, altitude_m: 100.0}
  reference:
    kinds: {step: 1.0, doublet: 1.0, '3211': 1.0, smooth: 1.0}
    amplitude_deg: [20.0, 8.0, 8.0]
    start_s: [0.5, 3.0]
    pulse_s: [0.5, 1.5]
    smooth_max_frequency_hz: 0.5
  initial: {attitude_deg: 2.0, rate_deg_s: 5.0, velocity_m_s: 0.5}
physics: {dt_s: 0.002, substeps: 5, integrator: rk4}
action: {mode: tvc, center: trim}
observation: {source: estimated, fields: null}
reward:
  alive: 1.0
  attitude: 0.5
  attitude_scale_deg: 20.0
  attitude_axis_weights: [1.0, 1.0, 1.0]
  rate: 0.1
  rate_scale_deg_s: 60.0
  airspeed: 0.0
  airspeed_scale_m_s: 5.0
  altitude: 0.2
  altitude_scale_m: 20.0
  position: 0.0
  position_scale_m: 10.0
  velocity: 0.0
  velocity_scale_m_s: 5.0
  effort: 0.02
  smoothness: 0.05
  termination: 10.0
termination:
  episode_s: 10.0
  ground_altitude_m: 0.0
  max_altitude_m: 3000.0
  max_attitude_error_deg: 60.0
  attitude_error_axes: [true, true, true]
  max_rate_deg_s: 720.0
  min_airspeed_m_s: 5.0
  max_airspeed_m_s: 60.0
  max_distance_m: 5000.0
randomization: none
