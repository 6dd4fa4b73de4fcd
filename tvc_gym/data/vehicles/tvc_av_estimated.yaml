# tvc_av with estimated inertia and first-principles aerodynamics: the same airframe as tvc_av.yaml
# (keep the two in step), with the inertia of a component build-up instead of the paper's
# pendulum values, and tables from body + canard theory (tvc_av_estimated_aero.yaml).
# Every number has a source; docs/vehicle.md tabulates them (paper value | value used | why).
# "est." marks an engineering estimate where the paper is silent; docs/vehicle.md gives the reasoning.
name: tvc_av_estimated
description: >-
  TVC-AV airframe of the paper with a physically estimated inertia (thin-walled tube + point
  masses: Ixx about 140x smaller than the paper's 0.345) and first-principles aerodynamics
  (Jorgensen body + Barrowman canards; the finless body is statically unstable). A harder,
  physically consistent variant of tvc_av.

geometry:
  body_length_m: {value: 1.20, source: "paper Table 1 'fuselage length 1200 cm': a typo for 120 cm (a 10 cm body 12 m long is absurd; FIDELITY preset table)"}
  body_diameter_m: {value: 0.10, source: "paper Table 1 (body diameter 10 cm)"}
  nose_length_m: {value: 0.30, source: "paper Table 1 (nose length 30 cm)"}
  nose_shape: {value: ogive, source: "est.: paper Fig. 3 shows a curved pointed nose; shape not stated (tangent ogive)"}
  canard:
    count: {value: 4, source: "paper sec. 4.1 and 4.3 (four canards, four canard servos)"}
    root_chord_m: {value: 0.12, source: "paper Table 1 (canard root chord 12 cm)"}
    tip_chord_m: {value: 0.06, source: "paper Table 1 (canard tip chord 6 cm)"}
    semi_span_m: {value: 0.12, source: "paper Table 1 (canard semi-span 12 cm), taken as the exposed span"}
    leading_edge_station_m: {value: 0.32, source: "est.: canard section just aft of the 30 cm nose (paper Fig. 3); not dimensioned in the paper"}
    leading_edge_sweep_deg: {value: 26.565, source: "est.: unswept trailing edge, atan((12 - 6) / 12) from Table 1 chords and span"}
    thickness_ratio: {value: 0.06, source: "paper Table 1 (NACA 0006: 6 % thick)"}
    airfoil: {value: NACA 0006, source: "paper Table 1"}

mass:
  mass_kg: {value: 2.80, source: "est.: component budget, docs/vehicle.md (paper gives none; FIDELITY: 2.5-3.5 kg; T/W = 2.07 at 56.9 N)"}
  cg_station_m: {value: [0.60, 0.0, 0.0], source: "est.: component budget with 0.43 kg nose ballast, docs/vehicle.md; on the axis by the paper's symmetry (sec. 4.2)"}
  inertia_kg_m2:
    ixx: {value: 0.0025, source: "est.: component build-up, docs/vehicle.md (paper Table 3 gives 0.345, about 140x more: implausible for a 10 cm body, FIDELITY)"}
    iyy: {value: 0.289, source: "est.: component build-up about the CG at 0.60 m, docs/vehicle.md (paper Table 3: 0.746)"}
    izz: {value: 0.289, source: "est.: axisymmetric build-up, Izz = Iyy (paper Table 3: 0.876)"}
    ixy: {value: 0.0, source: "paper sec. 4.2: symmetric about x-z and x-y, products neglected"}
    ixz: {value: 0.0, source: "paper sec. 4.2: symmetric about x-z and x-y, products neglected"}
    iyz: {value: 0.0, source: "paper sec. 4.2: symmetric about x-z and x-y, products neglected"}

tvc:
  pivot_station_m: {value: [1.05, 0.0, 0.0], source: "est.: ball joint in the rear (TVC) section, paper Figs. 3-4, 15 cm ahead of the base; arm 0.45 m to the CG"}
  order: {value: pitch_yaw, source: "est.: pitch ring on the airframe (not stated; yaw_pitch differs at 2nd order only)"}
  limit_shape: {value: cone, source: "paper sec. 4.1 ball-joint TVC: the socket rim bounds the total deflection"}
  limit_deg: {value: 15.0, source: "est.: +-15 deg, the range of the FIDELITY 6.2 trim scan (paper gives no limit)"}
  misalignment_deg: {value: [0.0, 0.0], source: "nominal: none (randomize 0.1-0.5 deg, FIDELITY 4.2)"}
  thrust_offset_m: {value: [0.0, 0.0, 0.0], source: "nominal: none (randomize ~1 mm, FIDELITY 4.2)"}

propulsion:
  thrust_max_n: {value: 56.88, source: "paper Table 8: 5.8 kgf max = 56.88 N (5.2 kgf = 51.0 N continuous)"}
  thrust_expo: {value: 0.8, source: "est.: EDF thrust curve nearly quadratic in throttle, e = 0.7-1 (FIDELITY 4.4)"}
  rotor_speed_max_rad_s: {value: 3950.0, source: "est.: Kv ~1700 rpm/V (6S 104 mm EDF class) x 22.2 V (Table 8) = 37.7 krpm"}
  spool_up_time_constant_s: {value: 0.10, source: "est.: 90-120 mm EDF 0.05-0.2 s (FIDELITY 4.4); paper identifies a black box only"}
  spool_down_time_constant_s: {value: 0.15, source: "est.: slower than spool-up (no active braking), FIDELITY 4.4"}
  rotor_inertia_kg_m2: {value: 6.0e-5, source: "est.: 11-blade aluminium rotor ~40 g at r_g 35 mm + motor rotor (FIDELITY 4.4: 3-10e-5)"}
  rotor_direction: {value: 1, source: "est.: not stated; +1 = rotor spins positively about +x_body"}
  residual_torque_arm_m: {value: 1.0e-3, source: "est.: residual swirl torque after two stator sets (Table 8 text), k_Q <= 1e-3 m (FIDELITY 4.4)"}
  exit_area_m2: {value: 0.0050, source: "est.: 104 mm duct (Table 8) minus 50 mm hub = 65 cm^2 swept, ~77 % exit nozzle = 50 cm^2 (FIDELITY 4.4)"}
  density_ref_kg_m3: {value: 1.225, source: "est.: Table 8 thrust taken as ISA sea level"}
  battery:
    enabled: false           # ideal supply by default
    cells: {value: 6, source: "paper Table 8 (6S LiPo)"}
    capacity_ah: {value: 4.0, source: "est.: Table 8 recommends >= 3000 mAh 35C; 4000 mAh chosen"}
    resistance_ohm: {value: 0.015, source: "est.: 6S 35C pack 10-20 mOhm (FIDELITY 4.4)"}
    electrical_power_max_w: {value: 2250.0, source: "paper Table 8 (2250 W; 115 A at 22.2 V = 2553 W peak)"}

actuators:
  gimbal_pitch: &tvc_servo
    order: {value: 1, source: "paper Table 4: 1st-order TF fits the TVC servo 67.23 % (2nd order 67.02 %)"}
    time_constant_s: {value: 0.05, source: "est.: not printed in the paper; 20-50 ms hobby servo (FIDELITY 4.3), slow end for the gimbal load"}
    natural_frequency_rad_s: {value: 28.0, source: "est.: 2nd-order alternative with the same mean delay 2 zeta / wn = 0.05 s"}
    damping_ratio: {value: 0.7, source: "est.: 0.6-0.8 (FIDELITY 4.3)"}
    rate_limit_deg_s: {value: 600.0, source: "est.: hobby digital servo 0.1 s / 60 deg = 10.5 rad/s (FIDELITY 4.3)"}
    min_deg: {value: -15.0, source: "est.: +-15 deg gimbal range (FIDELITY 6.2)"}
    max_deg: {value: 15.0, source: "est.: +-15 deg gimbal range (FIDELITY 6.2)"}
    deadband_deg: {value: 0.2, source: "est.: ~2 us servo deadband at 1000 us / 90 deg (FIDELITY 4.3: 0.1-0.4 deg)"}
    backlash_deg: {value: 0.2, source: "est.: gear + pushrod play at the gimbal (FIDELITY 4.3: 0.1-0.5 deg)"}
    delay_s: {value: 0.010, source: "est.: half a 50 Hz PWM frame + processing; a multiple of 1 ms and 2 ms steps"}
    quantization_deg: {value: 0.09, source: "est.: 1 us PWM resolution at 1000 us / 90 deg"}
    bias_deg: {value: 0.0, source: "nominal: trimmed (randomize)"}
  gimbal_yaw: *tvc_servo
  canards:
    order: {value: 1, source: "paper Table 4: 1st-order TF fits the canard servo 74.4 % (2nd order 74.47 %)"}
    time_constant_s: {value: 0.04, source: "est.: not printed in the paper; 20-50 ms (FIDELITY 4.3), lighter load than the gimbal"}
    natural_frequency_rad_s: {value: 35.0, source: "est.: 2nd-order alternative with the same mean delay 2 zeta / wn = 0.04 s"}
    damping_ratio: {value: 0.7, source: "est.: 0.6-0.8 (FIDELITY 4.3)"}
    rate_limit_deg_s: {value: 600.0, source: "est.: hobby digital servo 0.1 s / 60 deg = 10.5 rad/s (FIDELITY 4.3)"}
    min_deg: {value: -20.0, source: "est.: +-20 deg canards (FIDELITY 6.2 scan); NACA 0006 stalls near 10-12 deg, the tables decide authority"}
    max_deg: {value: 20.0, source: "est.: +-20 deg canards (FIDELITY 6.2 scan)"}
    deadband_deg: {value: 0.2, source: "est.: ~2 us servo deadband (FIDELITY 4.3: 0.1-0.4 deg)"}
    backlash_deg: {value: 0.2, source: "est.: servo gear play (FIDELITY 4.3: 0.1-0.5 deg)"}
    delay_s: {value: 0.010, source: "est.: half a 50 Hz PWM frame + processing; a multiple of 1 ms and 2 ms steps"}
    quantization_deg: {value: 0.09, source: "est.: 1 us PWM resolution at 1000 us / 90 deg"}
    bias_deg: {value: 0.0, source: "nominal: trimmed (randomize)"}

# canard_mixer omitted: tvc_gym.physics.actuators.DEFAULT_CANARD_MIX.

aerodynamics:
  table_file: tvc_av_estimated_aero.yaml
