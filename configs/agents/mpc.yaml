# Linear MPC of the tvc-gym baselines (agents/mpc.py, docs/baselines.md section 11).
# weights, reference_* , anti_windup_s, min_thrust_ratio: the LQR's tuned values, copied from
# configs/agents/lqr.yaml (same weights: the unconstrained MPC is that LQR; tests/agents/test_mpc.py
# checks they agree). The rest: horizon and move blocking, constraint polygon, soft bounds, OSQP.
provenance:
  weights: configs/agents/lqr.yaml (tvc_gym.agents.tuning)
  mpc: model-based, docs/baselines.md section 11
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
      horizon_steps: 80
      blocks:
      - 1
      - 1
      - 2
      - 2
      - 4
      - 6
      - 8
      - 16
      - 40
      rate_reference: false
      cone_faces: 16
      soft_attitude_deg: 20.0
      soft_rate_deg_s: 120.0
      slack_linear: 10.0
      slack_quadratic: 10.0
      solver:
        eps_abs: 1.0e-05
        eps_rel: 1.0e-05
        max_iter: 1000
        rho: 0.1
        adaptive_rho_interval: 25
        polishing: false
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
      horizon_steps: 80
      blocks:
      - 1
      - 1
      - 2
      - 2
      - 4
      - 6
      - 8
      - 16
      - 40
      rate_reference: false
      cone_faces: 16
      soft_attitude_deg: 20.0
      soft_rate_deg_s: 120.0
      slack_linear: 10.0
      slack_quadratic: 10.0
      solver:
        eps_abs: 1.0e-05
        eps_rel: 1.0e-05
        max_iter: 1000
        rho: 0.1
        adaptive_rho_interval: 25
        polishing: false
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
      horizon_steps: 80
      blocks:
      - 1
      - 1
      - 2
      - 2
      - 4
      - 6
      - 8
      - 16
      - 40
      rate_reference: false
      cone_faces: 16
      soft_attitude_deg: 20.0
      soft_rate_deg_s: 120.0
      slack_linear: 10.0
      slack_quadratic: 10.0
      solver:
        eps_abs: 1.0e-05
        eps_rel: 1.0e-05
        max_iter: 1000
        rho: 0.1
        adaptive_rho_interval: 25
        polishing: false
