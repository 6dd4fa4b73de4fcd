"""Packed per-vehicle parameters for the numba kernels, defined once.

A batch of ``N`` vehicles carries one record per vehicle in a numpy structured array of dtype
``PARAMS_DTYPE``, so randomized vehicles can differ in every field. Kernels read fields by
subscript, ``p["mass_kg"]`` (attribute access breaks under ``NUMBA_DISABLE_JIT=1``).
``tvc_gym.vehicle.pack_params`` fills the records from a validated configuration; the fields hold
SI units and radians only.

Frames: the *structural* frame has its origin at the nose tip, x aft along the body axis, y right,
z down (the same y and z as body FRD). A point at structural coordinates ``s`` sits at body-frame
offset ``(cg_station[0] - s[0], s[1] - cg_station[1], s[2] - cg_station[2])`` from the CG.

Servo arrays are indexed by ``tvc_gym.physics.state.SERVO_*`` (gimbal pitch, gimbal yaw, canards).
"""

from __future__ import annotations

import numpy as np

F8 = np.float64
I8 = np.int64

GIMBAL_ORDER_PITCH_YAW = 0  # pitch ring outer (on the airframe), yaw ring inner
GIMBAL_ORDER_YAW_PITCH = 1  # yaw ring outer, pitch ring inner
GIMBAL_LIMIT_BOX = 0  # each axis limited by its servo range
GIMBAL_LIMIT_CONE = 1  # total deflection limited to gimbal_limit_rad (plus the servo box)

# Columns of ``aero_scale``: multipliers of groups of table coefficients (for randomization).
AERO_SCALE_AXIAL = 0  # C_A
AERO_SCALE_NORMAL = 1  # body C_N
AERO_SCALE_MOMENT = 2  # static C_m about the reference station
AERO_SCALE_DAMPING = 3  # C_lp and C_mq
AERO_SCALE_CANARD = 4  # canard control derivatives C_N_delta, C_m_delta, C_l_delta
AERO_SCALE_NAMES = ("axial", "normal", "moment", "damping", "canard")

PARAMS_DTYPE = np.dtype(
    [
        # Mass properties.
        ("mass_kg", F8),
        ("inertia_kg_m2", F8, (3, 3)),  # about the CG, body axes, full tensor
        ("inertia_inv_kg_m2", F8, (3, 3)),  # its inverse (derived at pack time)
        ("cg_station_m", F8, (3,)),  # structural frame
        # Aerodynamic reference quantities.
        ("reference_area_m2", F8),
        ("reference_length_m", F8),
        ("aero_reference_station_m", F8),  # x (structural) of the tables' moment reference
        (
            "aero_scale",
            F8,
            (5,),
        ),  # multipliers of the table coefficients, AERO_SCALE_* (1: nominal)
        # Thrust-vector control.
        ("pivot_station_m", F8, (3,)),  # gimbal pivot, structural frame
        ("gimbal_order", I8),  # GIMBAL_ORDER_*
        ("gimbal_limit_shape", I8),  # GIMBAL_LIMIT_*
        ("gimbal_limit_rad", F8),  # cone half-angle (used with GIMBAL_LIMIT_CONE)
        ("thrust_misalignment_rad", F8, (2,)),  # fixed rotation of the thrust line about body y, z
        ("thrust_offset_m", F8, (3,)),  # thrust-line offset from the pivot, body axes
        # Propulsion (EDF + ESC).
        ("thrust_max_n", F8),  # static thrust at full throttle, density_ref, nominal voltage
        ("thrust_expo", F8),  # static map T = T_max ((1 - e) u + e u^2)
        ("thrust_scale", F8),  # multiplier for randomization (1 nominal)
        ("rotor_speed_max_rad_s", F8),  # rotor speed at full throttle, nominal voltage
        ("spool_up_time_constant_s", F8),
        ("spool_down_time_constant_s", F8),
        ("rotor_inertia_kg_m2", F8),  # about the rotor axis
        ("rotor_direction", F8),  # +1: rotor spins positively about the thrust axis, -1 opposite
        ("residual_torque_arm_m", F8),  # residual reaction torque = arm * thrust (after stators)
        ("exit_area_m2", F8),  # duct exit area for momentum-theory ram drag; 0 disables it
        ("density_ref_kg_m3", F8),  # density at which thrust_max_n was measured
        ("battery_enabled", I8),  # 0: ideal supply; 1: voltage sag model
        ("battery_cells", F8),  # LiPo cells in series
        ("battery_capacity_c", F8),  # [C] (Ah * 3600)
        ("battery_resistance_ohm", F8),  # internal resistance of the pack
        ("electrical_power_max_w", F8),  # electrical power at full static thrust
        # Servos (SERVO_* order).
        ("servo_order", I8, (6,)),  # 1: first-order lag, 2: second-order position loop
        ("servo_time_constant_s", F8, (6,)),  # first-order
        ("servo_natural_frequency_rad_s", F8, (6,)),  # second-order
        ("servo_damping_ratio", F8, (6,)),  # second-order
        ("servo_rate_limit_rad_s", F8, (6,)),
        ("servo_min_rad", F8, (6,)),
        ("servo_max_rad", F8, (6,)),
        ("servo_deadband_rad", F8, (6,)),  # full width, on the command error
        ("servo_backlash_rad", F8, (6,)),  # full width of the play
        ("servo_delay_s", F8, (6,)),  # transport delay (a multiple of the physics step)
        ("servo_quantization_rad", F8, (6,)),  # command resolution; 0 disables
        ("servo_bias_rad", F8, (6,)),  # additive offset of the achieved angle
        # Canard mixer: canard commands = canard_mix @ (roll, pitch, yaw).
        ("canard_mix", F8, (4, 3)),
    ]
)


def empty_params(num_vehicles: int) -> np.ndarray:
    """Return a zero-filled parameter array of ``num_vehicles`` records (for tests and packing)."""
    return np.zeros(num_vehicles, dtype=PARAMS_DTYPE)
