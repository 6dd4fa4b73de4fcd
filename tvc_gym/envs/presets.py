"""Task defaults and presets of the env configuration (data only; schema in ``envs.config``).

A configuration names its task by ``task.kind`` and is merged onto ``TASK_DEFAULTS[kind]``;
``configs/env/<preset>.yaml`` spell the presets out (a test keeps them equal). Reward and
termination values are discussed in docs/envs.md sections 6 and 7.
"""

from __future__ import annotations

from typing import Any

_COMMON = {
    "physics": {"dt_s": 0.002, "substeps": 5, "integrator": "rk4"},
    "action": {"mode": "tvc", "center": "trim"},
    "observation": {"source": "estimated", "fields": None},
}
TASK_DEFAULTS: dict[str, dict[str, Any]] = {
    "attitude_tracking": {
        **_COMMON,
        "task": {
            "kind": "attitude_tracking",
            "operating_points": [{"airspeed_m_s": 17.0, "altitude_m": 100.0}],
            "reference": {},
            "initial": {"attitude_deg": 2.0, "rate_deg_s": 5.0, "velocity_m_s": 0.5},
        },
        "reward": {
            "alive": 1.0, "attitude": 0.5, "attitude_scale_deg": 20.0,
            "attitude_axis_weights": [1.0, 1.0, 1.0], "rate": 0.1, "rate_scale_deg_s": 60.0,
            "airspeed": 0.0, "airspeed_scale_m_s": 5.0, "altitude": 0.2, "altitude_scale_m": 20.0,
            "position": 0.0, "position_scale_m": 10.0, "velocity": 0.0, "velocity_scale_m_s": 5.0,
            "effort": 0.02, "smoothness": 0.05, "termination": 10.0,
        },
        "termination": {
            "episode_s": 10.0, "ground_altitude_m": 0.0, "max_altitude_m": 3000.0,
            "max_attitude_error_deg": 60.0, "attitude_error_axes": [True, True, True],
            "max_rate_deg_s": 720.0, "min_airspeed_m_s": 5.0, "max_airspeed_m_s": 60.0,
            "max_distance_m": 5000.0,
        },
    },
    "hover": {
        **_COMMON,
        "task": {
            "kind": "hover",
            "altitude_m": 50.0,
            "hold_position": False,
            "heading_deg": 0.0,
            "initial": {"attitude_deg": 10.0, "rate_deg_s": 20.0, "velocity_m_s": 1.0},
            "disturbance": {"rate_deg_s": 30.0, "time_s": [2.0, 8.0]},
        },
        "reward": {
            "alive": 1.0, "attitude": 0.5, "attitude_scale_deg": 20.0,
            "attitude_axis_weights": [0.0, 1.0, 1.0], "rate": 0.1, "rate_scale_deg_s": 60.0,
            "airspeed": 0.0, "airspeed_scale_m_s": 5.0, "altitude": 0.2, "altitude_scale_m": 5.0,
            "position": 0.0, "position_scale_m": 5.0, "velocity": 0.1, "velocity_scale_m_s": 2.0,
            "effort": 0.02, "smoothness": 0.05, "termination": 10.0,
        },
        "termination": {
            "episode_s": 10.0, "ground_altitude_m": 0.0, "max_altitude_m": 3000.0,
            "max_attitude_error_deg": 60.0, "attitude_error_axes": [False, True, True],
            "max_rate_deg_s": 720.0, "min_airspeed_m_s": 0.0, "max_airspeed_m_s": 30.0,
            "max_distance_m": 100.0,
        },
    },
}  # fmt: skip
"""Per task kind, the defaults a configuration is merged onto."""

PRESETS = {"attitude_tracking": {"task": {"kind": "attitude_tracking"}},
           "hover": {"task": {"kind": "hover"}}}  # fmt: skip
"""Built-in configurations (``configs/env/<name>.yaml`` spell them out)."""
