# Randomization set 'eval' (tvc_gym.config.randomization.RANDOMIZATION_SETS['eval']), written out.
# Use by name (randomization: eval) or paste under `randomization:` and edit.
# Inertia: the paper's Table 3 standard deviations as relative spreads (0.04/0.345,
# 0.0545/0.746, 0.025/0.876), truncated at 1.5 sigma; modes: scale (x nominal), offset
# (+ nominal), absolute (SI). Ranges and sources: docs/envs.md.
parameters:
  mass_kg: {distribution: truncated_normal, mode: scale, low: 0.85, high: 1.15, mean: 1.0, std: 0.045}
  inertia_xx_kg_m2: {distribution: truncated_normal, mode: scale, low: 0.8260869565217391, high: 1.173913043478261,
    mean: 1.0, std: 0.11594202898550726}
  inertia_yy_kg_m2: {distribution: truncated_normal, mode: scale, low: 0.8904155495978552, high: 1.1095844504021448,
    mean: 1.0, std: 0.07305630026809652}
  inertia_zz_kg_m2: {distribution: truncated_normal, mode: scale, low: 0.9571917808219178, high: 1.0428082191780823,
    mean: 1.0, std: 0.02853881278538813}
  cg_x_m: {distribution: uniform, mode: offset, low: -0.015, high: 0.015}
  pivot_arm_m: {distribution: uniform, mode: scale, low: 0.955, high: 1.045}
  thrust_scale: {distribution: uniform, mode: scale, low: 0.925, high: 1.075}
  spool_up_time_constant_s: {distribution: log_uniform, mode: scale, low: 0.5714285714285714, high: 1.75}
  spool_down_time_constant_s: {distribution: log_uniform, mode: scale, low: 0.5714285714285714, high: 1.75}
  gimbal_servo_time_constant_s: {distribution: log_uniform, mode: scale, low: 0.625, high: 1.6}
  canard_servo_time_constant_s: {distribution: log_uniform, mode: scale, low: 0.625, high: 1.6}
  gimbal_servo_rate_limit_rad_s: {distribution: uniform, mode: scale, low: 0.7, high: 1.3}
  canard_servo_rate_limit_rad_s: {distribution: uniform, mode: scale, low: 0.7, high: 1.3}
  thrust_misalignment_pitch_rad: {distribution: uniform, mode: offset, low: -0.007853981633974482, high: 0.007853981633974482}
  thrust_misalignment_yaw_rad: {distribution: uniform, mode: offset, low: -0.007853981633974482, high: 0.007853981633974482}
sensor_noise_scale: {distribution: log_uniform, mode: scale, low: 0.5714285714285714, high: 1.75}
wind:
  turbulence_models: {none: 1.0, dryden: 1.0}
  intensities: {light: 1.0, moderate: 1.0}
  steady_speed_m_s: {distribution: uniform, mode: absolute, low: 0.0, high: 3.0}
