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
