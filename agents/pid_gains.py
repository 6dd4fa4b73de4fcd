"""Gains of the cascaded PID (``tvc_gym.agents.pid``), validated.

``configs/agents/pid.yaml`` holds the tuned values per task and vehicle (``tvc_gym.agents.tuning``).

Gains are per unit of the *allocated* plant (``w' = alpha_c``: the allocation divides by the
model's control effectiveness), so bandwidths are in rad/s whatever the vehicle's inertia or the
canards' dynamic pressure.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from tvc_gym.config.base import FrozenModel

__all__ = ["AxisGains", "HoverGains", "PIDGains", "ThrottleGains"]


class AxisGains(FrozenModel):
    """Gains of one body axis (units on the allocated plant ``w' = alpha_c``)."""

    attitude_rad_s: float = Field(2.0, ge=0.0, le=50.0, description="[1/s] K_a")
    rate_rad_s: float = Field(8.0, ge=0.0, le=200.0, description="[1/s] K_r")
    integral_rad_s: float = Field(1.5, ge=0.0, le=50.0, description="[rad/s] w_i = K_i / K_r")
    derivative_s: float = Field(
        0.02,
        ge=0.0,
        le=1.0,
        description="[s] T_d = K_d / K_r: rate lead for the servo lag (+5 deg phase margin)",
    )
    max_rate_deg_s: float = Field(90.0, gt=0.0, le=720.0, description="[deg/s] |w_c| limit")
    reference_feedforward: float = Field(1.0, ge=0.0, le=2.0, description="[-] w_ref gain")
    reference_bandwidth_rad_s: float = Field(
        3.0, gt=0.0, le=50.0, description="[rad/s] critically damped reference prefilter"
    )


class ThrottleGains(FrozenModel):
    """Throttle loop: forward flight holds an energy height or the airspeed (``mode``).

    Hover always holds the altitude.
    """

    mode: Literal["airspeed", "altitude"] = "altitude"
    speed_weight: float = Field(
        0.5,
        ge=0.0,
        le=2.0,
        description="[-] altitude mode: weight of the kinetic-energy height (V^2 - V0^2) / 2g",
    )

    airspeed_rad_s: float = Field(0.8, ge=0.0, le=20.0, description="[1/s] accel per m/s")
    airspeed_integral_rad_s: float = Field(0.3, ge=0.0, le=20.0, description="[rad/s]")
    altitude_rad_s: float = Field(1.0, ge=0.0, le=20.0, description="[1/s] vz command per m")
    vertical_speed_rad_s: float = Field(3.0, ge=0.0, le=50.0, description="[1/s] accel per m/s")
    vertical_integral_rad_s: float = Field(0.5, ge=0.0, le=20.0, description="[rad/s]")
    max_vertical_speed_m_s: float = Field(3.0, gt=0.0, le=20.0, description="[m/s]")
    min_thrust_ratio: float = Field(
        0.8, ge=0.0, le=1.0, description="[-] lowest thrust / trim thrust (TVC authority)"
    )
    max_thrust_ratio: float = Field(
        2.0, ge=1.0, le=5.0, description="[-] highest thrust / trim thrust the gimbal may ask"
    )


class HoverGains(FrozenModel):
    """Hover: horizontal velocity (and position, if observed) hold through small tilts.

    The GPS-like ``velocity_ned_m_s`` holds the vehicle still even when the AHRS's vertical is a few
    degrees off: the tilt that accelerates it is the tilt to remove.
    """

    velocity_rad_s: float = Field(0.8, ge=0.0, le=20.0, description="[1/s] accel per m/s")
    position_rad_s: float = Field(0.4, ge=0.0, le=20.0, description="[1/s] speed per m")
    max_tilt_deg: float = Field(6.0, ge=0.0, le=30.0, description="[deg] tilt command limit")
    max_speed_m_s: float = Field(2.0, gt=0.0, le=20.0, description="[m/s] from the position")


class PIDGains(FrozenModel):
    """All gains of the PID (defaults: the model-based design before tuning)."""

    roll: AxisGains = Field(default_factory=lambda: AxisGains(attitude_rad_s=1.5, rate_rad_s=5.0))
    pitch: AxisGains = Field(default_factory=AxisGains)
    yaw: AxisGains = Field(default_factory=AxisGains)
    throttle: ThrottleGains = Field(default_factory=ThrottleGains)
    hover: HoverGains = Field(default_factory=HoverGains)
    deceleration_margin: float = Field(
        0.5,
        gt=0.0,
        le=2.0,
        description="[-] share of the available angular acceleration the attitude loop may plan "
        "to decelerate with (rate command <= sqrt(2 margin a |e|))",
    )
    gyroscopic_feedforward: float = Field(
        1.0,
        ge=0.0,
        le=2.0,
        description="[-] share of the rotor's gimbal-rate reaction cancelled by feedforward",
    )
    derivative_filter_s: float = Field(0.02, gt=0.0, le=1.0, description="[s] T_f")
    anti_windup_s: float = Field(0.1, gt=0.0, le=10.0, description="[s] T_t back-calculation")
