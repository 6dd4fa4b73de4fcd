# Tuned PID gains of the tvc-gym baselines (agents/pid.py).
# Written by tvc_gym.agents.tuning: regenerate with the command under provenance.runs.
# A task or vehicle without an entry uses the model-based defaults.
provenance:
  tool: tvc_gym.agents.tuning
  knobs:
    tilt_bandwidth:
    - pitch.attitude_rad_s
    - yaw.attitude_rad_s
    tilt_rate_bandwidth:
    - pitch.rate_rad_s
    - yaw.rate_rad_s
    roll_bandwidth:
    - roll.attitude_rad_s
    - roll.rate_rad_s
    integral:
    - roll.integral_rad_s
    - pitch.integral_rad_s
    - yaw.integral_rad_s
    derivative:
    - roll.derivative_s
    - pitch.derivative_s
    - yaw.derivative_s
    reference_bandwidth:
    - roll.reference_bandwidth_rad_s
    - pitch.reference_bandwidth_rad_s
    - yaw.reference_bandwidth_rad_s
  runs:
    attitude_tracking/tvc_av:
      command: 'python -m tvc_gym.agents.tuning '
      seed: 0
      episodes: 16
      randomization: train
      optimizer: Nelder-Mead
      estimator_initial_attitude_std_deg: 1.0
      budget: 24
      cost_model_based: 22.3976
      cost_tuned: 20.7838
      evaluations: 24
      knobs:
        tilt_bandwidth: 1.0773
        tilt_rate_bandwidth: 0.8898
        roll_bandwidth: 0.6525
        integral: 1.7089
        derivative: 1.3373
        reference_bandwidth: 1.0516
      seconds: 29.1
    hover/tvc_av:
      command: 'python -m tvc_gym.agents.tuning '
      seed: 0
      episodes: 16
      randomization: train
      optimizer: Nelder-Mead
      estimator_initial_attitude_std_deg: 1.0
      budget: 24
      cost_model_based: 14.5121
      cost_tuned: 13.0013
      evaluations: 24
      knobs:
        tilt_bandwidth: 1.3056
        tilt_rate_bandwidth: 0.8187
        roll_bandwidth: 1.3056
        integral: 1.3056
        derivative: 0.5
        reference_bandwidth: 1.3056
      seconds: 31.5
    attitude_tracking/tvc_av_estimated:
      command: python -m tvc_gym.agents.tuning --task attitude_tracking --vehicle tvc_av_estimated --randomization
        none
      seed: 0
      episodes: 16
      randomization: none
      optimizer: Nelder-Mead
      estimator_initial_attitude_std_deg: 1.0
      budget: 24
      cost_model_based: 79.3262
      cost_tuned: 28.7145
      evaluations: 24
      knobs:
        tilt_bandwidth: 1.3216
        tilt_rate_bandwidth: 2.0
        roll_bandwidth: 2.0
        integral: 0.5
        derivative: 0.5
        reference_bandwidth: 0.5768
      seconds: 28.0
gains:
  attitude_tracking:
    tvc_av:
      roll:
        attitude_rad_s: 0.978714
        rate_rad_s: 3.26238
        integral_rad_s: 2.56341
        derivative_s: 0.0267458
        max_rate_deg_s: 90.0
        reference_feedforward: 1.0
        reference_bandwidth_rad_s: 3.15486
      pitch:
        attitude_rad_s: 2.15452
        rate_rad_s: 7.11831
        integral_rad_s: 2.56341
        derivative_s: 0.0267458
        max_rate_deg_s: 90.0
        reference_feedforward: 1.0
        reference_bandwidth_rad_s: 3.15486
      yaw:
        attitude_rad_s: 2.15452
        rate_rad_s: 7.11831
        integral_rad_s: 2.56341
        derivative_s: 0.0267458
        max_rate_deg_s: 90.0
        reference_feedforward: 1.0
        reference_bandwidth_rad_s: 3.15486
      throttle:
        mode: altitude
        speed_weight: 0.5
        airspeed_rad_s: 0.8
        airspeed_integral_rad_s: 0.3
        altitude_rad_s: 1.0
        vertical_speed_rad_s: 3.0
        vertical_integral_rad_s: 0.5
        max_vertical_speed_m_s: 3.0
        min_thrust_ratio: 0.8
        max_thrust_ratio: 2.0
      hover:
        velocity_rad_s: 0.8
        position_rad_s: 0.4
        max_tilt_deg: 6.0
        max_speed_m_s: 2.0
      deceleration_margin: 0.5
      gyroscopic_feedforward: 1.0
      derivative_filter_s: 0.02
      anti_windup_s: 0.1
    tvc_av_estimated:
      roll:
        attitude_rad_s: 3.0
        rate_rad_s: 10.0
        integral_rad_s: 0.75
        derivative_s: 0.01
        max_rate_deg_s: 90.0
        reference_feedforward: 1.0
        reference_bandwidth_rad_s: 1.73026
      pitch:
        attitude_rad_s: 2.64328
        rate_rad_s: 16.0
        integral_rad_s: 0.75
        derivative_s: 0.01
        max_rate_deg_s: 90.0
        reference_feedforward: 1.0
        reference_bandwidth_rad_s: 1.73026
      yaw:
        attitude_rad_s: 2.64328
        rate_rad_s: 16.0
        integral_rad_s: 0.75
        derivative_s: 0.01
        max_rate_deg_s: 90.0
        reference_feedforward: 1.0
        reference_bandwidth_rad_s: 1.73026
      throttle:
        mode: altitude
        speed_weight: 0.5
        airspeed_rad_s: 0.8
        airspeed_integral_rad_s: 0.3
        altitude_rad_s: 1.0
        vertical_speed_rad_s: 3.0
        vertical_integral_rad_s: 0.5
        max_vertical_speed_m_s: 3.0
        min_thrust_ratio: 0.8
        max_thrust_ratio: 2.0
      hover:
        velocity_rad_s: 0.8
        position_rad_s: 0.4
        max_tilt_deg: 6.0
        max_speed_m_s: 2.0
      deceleration_margin: 0.5
      gyroscopic_feedforward: 1.0
      derivative_filter_s: 0.02
      anti_windup_s: 0.1
  hover:
    tvc_av:
      roll:
        attitude_rad_s: 1.95841
        rate_rad_s: 6.52803
        integral_rad_s: 1.95841
        derivative_s: 0.01
        max_rate_deg_s: 90.0
        reference_feedforward: 1.0
        reference_bandwidth_rad_s: 3.91682
      pitch:
        attitude_rad_s: 2.61121
        rate_rad_s: 6.54985
        integral_rad_s: 1.95841
        derivative_s: 0.01
        max_rate_deg_s: 90.0
        reference_feedforward: 1.0
        reference_bandwidth_rad_s: 3.91682
      yaw:
        attitude_rad_s: 2.61121
        rate_rad_s: 6.54985
        integral_rad_s: 1.95841
        derivative_s: 0.01
        max_rate_deg_s: 90.0
        reference_feedforward: 1.0
        reference_bandwidth_rad_s: 3.91682
      throttle:
        mode: altitude
        speed_weight: 0.5
        airspeed_rad_s: 0.8
        airspeed_integral_rad_s: 0.3
        altitude_rad_s: 1.0
        vertical_speed_rad_s: 3.0
        vertical_integral_rad_s: 0.5
        max_vertical_speed_m_s: 3.0
        min_thrust_ratio: 0.8
        max_thrust_ratio: 2.0
      hover:
        velocity_rad_s: 0.8
        position_rad_s: 0.4
        max_tilt_deg: 6.0
        max_speed_m_s: 2.0
      deceleration_margin: 0.5
      gyroscopic_feedforward: 1.0
      derivative_filter_s: 0.02
      anti_windup_s: 0.1
