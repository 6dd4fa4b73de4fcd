"""Trim, linearization and modal analysis of the simulator's own model (docs/analysis.md).

>>> from tvc_gym.vehicle import load_vehicle
>>> from tvc_gym.analysis import trim_level, linearize, modes_table
>>> vehicle = load_vehicle("tvc_av")
>>> trim = trim_level(vehicle, 18.0, 100.0)
>>> trim.converged
True
>>> print(modes_table(linearize(vehicle, trim, include_actuators=False)))  # doctest: +SKIP
"""

from tvc_gym.analysis.envelope import TrimEnvelope, trim_envelope
from tvc_gym.analysis.linear_model import LinearModel
from tvc_gym.analysis.linearize import linearize
from tvc_gym.analysis.modes import Mode, modes, modes_table
from tvc_gym.analysis.trim import (
    RESIDUAL_TOLERANCE,
    TrimResult,
    trim_climb,
    trim_hover,
    trim_level,
)

__all__ = [
    "RESIDUAL_TOLERANCE",
    "LinearModel",
    "Mode",
    "TrimEnvelope",
    "TrimResult",
    "linearize",
    "modes",
    "modes_table",
    "trim_climb",
    "trim_envelope",
    "trim_hover",
    "trim_level",
]
