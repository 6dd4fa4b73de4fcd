"""Layout of the simulator state array, defined once.

The simulator keeps one float64 array of shape ``(N, NX)`` per batch of ``N`` vehicles. Every module
reads it through the index constants below (integers for numba kernels, slices for numpy code);
nobody writes bare numbers.

Rows hold, in order:

- ``position_ned`` [m], NED world frame (flat earth);
- ``velocity_body`` [m/s], velocity of the CG relative to the ground, body FRD axes;
- ``q_body_to_ned`` [-], Hamilton quaternion, scalar first, body -> NED;
- ``omega_body`` [rad/s], angular velocity of the body relative to NED, body axes;
- ``rotor_speed`` [rad/s], EDF rotor speed;
- ``battery_charge_used`` [C], charge drawn from the battery;
- ``servo_position`` [rad], six servo shaft angles after the servo dynamics (before backlash);
- ``servo_rate`` [rad/s], their rates (used by second-order servos);
- ``servo_output`` [rad], six achieved angles after backlash (what gimbal and canards see).

Servo order (``SERVO_*``): gimbal pitch, gimbal yaw, canards 0-3 (see ``actuators``).
"""

from __future__ import annotations

# Rigid-body block (the 13-state 6-DOF of rigid_body.propagate).
POS_N = 0
POS_E = 1
POS_D = 2
VEL_U = 3
VEL_V = 4
VEL_W = 5
Q0 = 6
Q1 = 7
Q2 = 8
Q3 = 9
OMEGA_P = 10
OMEGA_Q = 11
OMEGA_R = 12
NX_RIGID = 13

ROTOR_SPEED = 13
BATTERY_CHARGE_USED = 14
SERVO_POSITION0 = 15
SERVO_RATE0 = 21
SERVO_OUTPUT0 = 27
NX = 33

NUM_SERVOS = 6
SERVO_GIMBAL_PITCH = 0
SERVO_GIMBAL_YAW = 1
SERVO_CANARD0 = 2
NUM_CANARDS = 4

POSITION_NED = slice(POS_N, POS_D + 1)
VELOCITY_BODY = slice(VEL_U, VEL_W + 1)
Q_BODY_TO_NED = slice(Q0, Q3 + 1)
OMEGA_BODY = slice(OMEGA_P, OMEGA_R + 1)
RIGID = slice(0, NX_RIGID)
SERVO_POSITION = slice(SERVO_POSITION0, SERVO_POSITION0 + NUM_SERVOS)
SERVO_RATE = slice(SERVO_RATE0, SERVO_RATE0 + NUM_SERVOS)
SERVO_OUTPUT = slice(SERVO_OUTPUT0, SERVO_OUTPUT0 + NUM_SERVOS)

SERVO_NAMES = (
    "gimbal_pitch",
    "gimbal_yaw",
    "canard_0",
    "canard_1",
    "canard_2",
    "canard_3",
)

# Command array given to Simulator.step: six servo commands [rad] then throttle [0, 1].
CMD_THROTTLE = NUM_SERVOS
NU = NUM_SERVOS + 1
