"""Observation and action layouts, defined once.

The engine computes one *feature row* per vehicle (``FEATURES``, every quantity any task may
observe) in a compiled kernel and copies the configured fields into the float32 observation.
``ObservationLayout`` names those fields and their slices, so controllers read
``obs[layout["omega_body_rad_s"]]`` and never index by bare numbers; the bounds of each field are
those of the observation space (values are clipped to them, see ``docs/envs.md``).

Field meanings (``source`` decides where the *measured* ones come from):

- ``attitude_error_rad`` (3): rotation vector of ``q_ref^-1 (x) q`` in body axes: the roll,
  pitch and yaw rotation (about body x, y, z) that takes the reference attitude to the measured
  one. Singularity-free at hover (nose up) unlike ZYX Euler errors.
- ``omega_body_rad_s`` (3): measured body rates (true; estimator bias-corrected gyro).
- ``q_body_to_ned`` (4): measured attitude quaternion, scalar first.
- ``euler_rad`` (3): measured ZYX roll, pitch, yaw (ill-defined at pitch +-90 deg: not for hover).
- ``reference_rad`` (3): the reference offsets (roll, pitch, yaw) from the task's base attitude.
- ``airspeed_m_s`` / ``airspeed_error_m_s`` (1): measured airspeed (true TAS, or the pitot's CAS of
  the axial airspeed) and its difference from the operating point's, in the same terms (the trim's
  TAS, or the CAS of its axial airspeed: ``tasks.T_AIRSPEED_PITOT``).
- ``altitude_error_m`` (1): measured altitude (true, or barometric) minus the target altitude.
- ``position_error_ned_m`` / ``velocity_ned_m_s`` (3): true (GPS-like, noise-free) position minus
  target and ground velocity, NED.
- ``alpha_rad`` / ``beta_rad`` (1): true flow angles (privileged, ``source="true"`` only).
- ``gyro_rad_s`` / ``accel_m_s2`` / ``mag`` (3): raw sensor readings (``source="sensors"``).
- ``previous_action`` (4 or 7): the clipped action applied at the previous step.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from tvc_gym.physics.state import SERVO_NAMES

SOURCES = ("estimated", "sensors", "true")
"""Observation sources: on-board estimate (sensors + AHRS), raw sensors, privileged truth."""


@dataclass(frozen=True)
class FeatureSpec:
    """One observable quantity: its size, bound (the space is ``[-bound, bound]``), sources."""

    name: str
    size: int
    bound: float
    sources: tuple[str, ...]
    unit: str


_ALL = SOURCES
_STATE = ("estimated", "true")
FEATURE_SPECS: tuple[FeatureSpec, ...] = (
    FeatureSpec("attitude_error_rad", 3, np.pi, _STATE, "rad"),
    FeatureSpec("omega_body_rad_s", 3, 30.0, _STATE, "rad/s"),
    FeatureSpec("q_body_to_ned", 4, 1.0, _STATE, "-"),
    FeatureSpec("euler_rad", 3, np.pi, _STATE, "rad"),
    FeatureSpec("reference_rad", 3, np.pi, _ALL, "rad"),
    FeatureSpec("airspeed_m_s", 1, 150.0, _ALL, "m/s"),
    FeatureSpec("airspeed_error_m_s", 1, 150.0, _ALL, "m/s"),
    FeatureSpec("altitude_error_m", 1, 2000.0, _ALL, "m"),
    FeatureSpec("position_error_ned_m", 3, 2000.0, _ALL, "m"),
    FeatureSpec("velocity_ned_m_s", 3, 150.0, _ALL, "m/s"),
    FeatureSpec("alpha_rad", 1, np.pi, ("true",), "rad"),
    FeatureSpec("beta_rad", 1, np.pi, ("true",), "rad"),
    FeatureSpec("gyro_rad_s", 3, 40.0, ("sensors",), "rad/s"),
    FeatureSpec("accel_m_s2", 3, 400.0, ("sensors",), "m/s^2"),
    FeatureSpec("mag", 3, 300.0, ("sensors",), "uT"),
)
"""Every feature, in the order of the feature row (``previous_action`` is appended last)."""

FEATURE_OFFSET: dict[str, int] = {}
_offset = 0
for _spec in FEATURE_SPECS:
    FEATURE_OFFSET[_spec.name] = _offset
    _offset += _spec.size
NUM_STATE_FEATURES = _offset
"""Width of the feature row before ``previous_action``."""

# Feature-row offsets for the kernel (integers; numba reads module globals as constants).
F_ATT_ERR = FEATURE_OFFSET["attitude_error_rad"]
F_OMEGA = FEATURE_OFFSET["omega_body_rad_s"]
F_Q = FEATURE_OFFSET["q_body_to_ned"]
F_EULER = FEATURE_OFFSET["euler_rad"]
F_REF = FEATURE_OFFSET["reference_rad"]
F_AIRSPEED = FEATURE_OFFSET["airspeed_m_s"]
F_AIRSPEED_ERR = FEATURE_OFFSET["airspeed_error_m_s"]
F_ALT_ERR = FEATURE_OFFSET["altitude_error_m"]
F_POS_ERR = FEATURE_OFFSET["position_error_ned_m"]
F_VEL = FEATURE_OFFSET["velocity_ned_m_s"]
F_ALPHA = FEATURE_OFFSET["alpha_rad"]
F_BETA = FEATURE_OFFSET["beta_rad"]
F_GYRO = FEATURE_OFFSET["gyro_rad_s"]
F_ACCEL = FEATURE_OFFSET["accel_m_s2"]
F_MAG = FEATURE_OFFSET["mag"]
F_PREV_ACTION = NUM_STATE_FEATURES

# Columns of the (N, NUM_MEASURED) "measured" array a source adapter fills for the kernel.
M_Q = 0  # 4: attitude quaternion
M_OMEGA = 4  # 3: body rates [rad/s]
M_AIRSPEED = 7  # airspeed [m/s]
M_ALTITUDE = 8  # altitude [m]
M_ACCEL = 9  # 3: specific force [m/s^2]
M_MAG = 12  # 3: magnetometer
NUM_MEASURED = 15

TVC_ACTION_NAMES = ("gimbal_pitch", "gimbal_yaw", "roll", "throttle")
"""``mode="tvc"``: pitch gimbal (+ nose up), yaw gimbal (+ nose right), roll through the canard
mixer (+ right wing down), throttle."""

DIRECT_ACTION_NAMES = (*SERVO_NAMES, "throttle")
"""``mode="direct"``: the six servos in ``tvc_gym.physics.state.SERVO_NAMES`` order, throttle."""

ACTION_NAMES = {"tvc": TVC_ACTION_NAMES, "direct": DIRECT_ACTION_NAMES}
A_PITCH = 0
A_YAW = 1
A_ROLL = 2
A_THROTTLE_TVC = 3
A_THROTTLE_DIRECT = 6


def feature_spec(name: str) -> FeatureSpec:
    """The ``FeatureSpec`` named ``name`` (``KeyError`` listing the names if unknown)."""
    for spec in FEATURE_SPECS:
        if spec.name == name:
            return spec
    raise KeyError(f"unknown observation field {name!r}; fields: {feature_names()}")


def feature_names() -> tuple[str, ...]:
    """Every observation field name, ``previous_action`` included."""
    return (*(spec.name for spec in FEATURE_SPECS), "previous_action")


@dataclass(frozen=True, eq=False)  # eq by identity: the fields hold arrays
class ObservationLayout(Mapping):
    """Named slices of the observation vector (a read-only mapping ``name -> slice``).

    Attributes:
        names: Field names in observation order.
        sizes: Their widths.
        columns: (D,) int64 feature-row column of each observation element (for the kernel).
        low: (D,) float32 lower bounds; ``high = -low``.
        action_names: Names of the ``previous_action`` elements.
    """

    names: tuple[str, ...]
    sizes: tuple[int, ...]
    columns: np.ndarray
    low: np.ndarray
    action_names: tuple[str, ...]

    @classmethod
    def build(
        cls, fields: Sequence[str], source: str, action_names: Sequence[str]
    ) -> ObservationLayout:
        """Layout for ``fields`` under ``source``.

        Raises:
            ValueError: Naming an unknown field, a duplicate, or a field the source cannot give.
        """
        if source not in SOURCES:
            raise ValueError(f"observation source must be one of {SOURCES}, got {source!r}")
        if len(set(fields)) != len(fields):
            raise ValueError(f"observation fields must be unique, got {list(fields)}")
        sizes, columns, bounds = [], [], []
        for name in fields:
            if name == "previous_action":
                size, offset, bound = len(action_names), F_PREV_ACTION, 1.0
            else:
                try:
                    spec = feature_spec(name)
                except KeyError as exc:
                    raise ValueError(exc.args[0]) from None
                if source not in spec.sources:
                    raise ValueError(
                        f"observation field {name!r} is not available from source {source!r} "
                        f"(sources: {', '.join(spec.sources)})"
                    )
                size, offset, bound = spec.size, FEATURE_OFFSET[name], spec.bound
            sizes.append(size)
            columns.extend(range(offset, offset + size))
            bounds.extend([bound] * size)
        return cls(
            names=tuple(fields),
            sizes=tuple(sizes),
            columns=np.asarray(columns, dtype=np.int64),
            low=-np.asarray(bounds, dtype=np.float32),
            action_names=tuple(action_names),
        )

    @property
    def size(self) -> int:
        """Observation length D."""
        return int(self.columns.size)

    @property
    def high(self) -> np.ndarray:
        """(D,) float32 upper bounds."""
        return -self.low

    @property
    def slices(self) -> dict[str, slice]:
        """``{name: slice}`` in observation order."""
        out, start = {}, 0
        for name, size in zip(self.names, self.sizes, strict=True):
            out[name] = slice(start, start + size)
            start += size
        return out

    def __getitem__(self, name: str) -> slice:
        return self.slices[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __len__(self) -> int:
        return len(self.names)

    def unpack(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        """Split observations ``(..., D)`` into ``{name: (..., size)}`` views."""
        return {name: obs[..., sl] for name, sl in self.slices.items()}

    def element_names(self) -> tuple[str, ...]:
        """One label per observation element (``omega_body_rad_s[1]``, ``previous_action.roll``)."""
        labels = []
        for name, size in zip(self.names, self.sizes, strict=True):
            if name == "previous_action":
                labels.extend(f"previous_action.{a}" for a in self.action_names)
            elif size == 1:
                labels.append(name)
            else:
                labels.extend(f"{name}[{k}]" for k in range(size))
        return tuple(labels)
