"""tvc-gym: a testbed for thrust-vector-controlled aerial vehicles.

Importing the package registers the Gymnasium ids ``TvcGym/AttitudeTracking-v0`` and
``TvcGym/Hover-v0`` (``tvc_gym.envs.registration``); the environments themselves load lazily.

It also sets ``OMP_WAIT_POLICY=PASSIVE`` unless the variable is already set: numba's OpenMP
threading layer otherwise spin-waits between parallel kernels, and an env step interleaves several
(physics, sensors, AHRS) with Python, which on a loaded 2-core machine slowed a 64-vehicle step
from 0.3 ms to 13-18 ms (measured, benchmarks/README.md). Set it before importing to override.
"""

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"

from tvc_gym.envs.registration import register_envs  # noqa: E402

register_envs()

__all__ = ["Simulator", "Vehicle", "__version__", "load_vehicle", "register_envs"]


def __getattr__(name: str):
    """The public API, imported on first use (PEP 562): ``import tvc_gym`` stays ~0.1 s.

    ``tvc_gym.load_vehicle``, ``tvc_gym.Vehicle`` (``tvc_gym.vehicle``) and ``tvc_gym.Simulator``
    (``tvc_gym.physics.simulator``) are the objects of those modules, not copies.
    """
    if name in ("load_vehicle", "Vehicle"):
        from tvc_gym import vehicle

        return getattr(vehicle, name)
    if name == "Simulator":
        from tvc_gym.physics.simulator import Simulator

        return Simulator
    raise AttributeError(f"module 'tvc_gym' has no attribute {name!r}")
