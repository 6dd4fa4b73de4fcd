# Tuned LQR gains of the tvc-gym baselines (agents/lqr.py).
# Written by tvc_gym.agents.tuning: regenerate with the command under provenance.runs.
# A task or vehicle without an entry uses the model-based defaults.
provenance:
  tool: tvc_gym.agents.tuning
  knobs:
    attitude_max:
    - weights.attitude_deg
    rate_max:
    - weights.rate_deg_s
    integral_max:
    - weights.integral_deg_s
    deflection_max:
    - weights.gimbal_deg
    - weights.canard_deg
    throttle_max:
    - weights.throttle
  runs:
    attitude_tracking/tvc_av:
      command: 'python -m tvc_gym.agents.tuning '
      seed: 0
      episodes: 16
      randomization: train
      optimizer: Nelder-Mead
      estimator_initial_attitude_std_deg: 1.0
      budget: 24
      cost_model_based: 13.2472
      cost_tuned: 12.1564
      evaluations: 24
      knobs:
        attitude_max: 2.0
        rate_max: 1.2748
        integral_max: 0.7217
        deflection_max: 0.5
        throttle_max: 1.5202
      seconds: 40.3
    hover/tvc_av:
      command: 'python -m tvc_gym.agents.tuning '
      seed: 0
      episodes: 16
      randomization: train
      optimizer: Nelder-Mead
      estimator_initial_attitude_std_deg: 1.0
      budget: 24
      cost_model_based: 11.335
      cost_tuned: 9.4216
      evaluations: 24
      knobs:
        attitude_max: 2.0
        rate_max: 1.969
        integral_max: 1.09
        deflection_max: 0.5
        throttle_max: 1.3678
      seconds: 28.4
    attitude_tracking/tvc_av_estimated:
      command: python -m tvc_gym.agents.tuning --task attitude_tracking --vehicle tvc_av_estimated --randomization
        none
      seed: 0
      episodes: 16
      randomization: none
      optimizer: Nelder-Mead
      estimator_initial_attitude_std_deg: 1.0
      budget: 24
      cost_model_based: 14.1108
      cost_tuned: 11.9088
      evaluations: 24
      knobs:
        attitude_max: 2.0
        rate_max: 2.0
        integral_max: 1.9551
        deflection_max: 0.5
        throttle_max: 0.5
      seconds: 31.1
gains:
  attitude_tracking:
    tvc_av:
      weights:
        attitude_deg:
        - 8.0
        - 6.0
        - 6.0
        rate_deg_s:
        - 38.245
        - 38.245
        - 38.245
        integral_deg_s:
        - 2.88681
        - 2.1651
        - 2.1651
        velocity_m_s: 3.0
        altitude_m: 10.0
        gimbal_deg: 3.0
        canard_deg: 5.0
        throttle: 0.228024
        gust_m_s: 1.5
        gust_time_s: 1.0
        angular_noise_rad_s2: 0.5
        attitude_noise_deg: 0.5
        rate_noise_deg_s: 0.3
        airspeed_noise_m_s: 0.3
        altitude_noise_m: 0.5
        velocity_noise_m_s: 0.1
        hover_integral_leak_s: 20.0
      reference_bandwidth_rad_s:
      - 2.0
      - 3.0
      - 3.0
      max_reference_rate_deg_s:
      - 30.0
      - 60.0
      - 60.0
      anti_windup_s: 0.1
      min_thrust_ratio: 0.8
    tvc_av_estimated:
      weights:
        attitude_deg:
        - 8.0
        - 6.0
        - 6.0
        rate_deg_s:
        - 60.0
        - 60.0
        - 60.0
        integral_deg_s:
        - 7.82056
        - 5.86542
        - 5.86542
        velocity_m_s: 3.0
        altitude_m: 10.0
        gimbal_deg: 3.0
        canard_deg: 5.0
        throttle: 0.075
        gust_m_s: 1.5
        gust_time_s: 1.0
        angular_noise_rad_s2: 0.5
        attitude_noise_deg: 0.5
        rate_noise_deg_s: 0.3
        airspeed_noise_m_s: 0.3
        altitude_noise_m: 0.5
        velocity_noise_m_s: 0.1
        hover_integral_leak_s: 20.0
      reference_bandwidth_rad_s:
      - 2.0
      - 3.0
      - 3.0
      max_reference_rate_deg_s:
      - 30.0
      - 60.0
      - 60.0
      anti_windup_s: 0.1
      min_thrust_ratio: 0.8
  hover:
    tvc_av:
      weights:
        attitude_deg:
        - 8.0
        - 6.0
        - 6.0
        rate_deg_s:
        - 59.0696
        - 59.0696
        - 59.0696
        integral_deg_s:
        - 4.35992
        - 3.26994
        - 3.26994
        velocity_m_s: 3.0
        altitude_m: 10.0
        gimbal_deg: 3.0
        canard_deg: 5.0
        throttle: 0.20517
        gust_m_s: 1.5
        gust_time_s: 1.0
        angular_noise_rad_s2: 0.5
        attitude_noise_deg: 0.5
        rate_noise_deg_s: 0.3
        airspeed_noise_m_s: 0.3
        altitude_noise_m: 0.5
        velocity_noise_m_s: 0.1
        hover_integral_leak_s: 20.0
      reference_bandwidth_rad_s:
      - 2.0
      - 3.0
      - 3.0
      max_reference_rate_deg_s:
      - 30.0
      - 60.0
      - 60.0
      anti_windup_s: 0.1
      min_thrust_ratio: 0.8
