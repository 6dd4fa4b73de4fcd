"""One handle on every array of an engine, so that a control step is one compiled call.

numba checks the type of each argument of every call from Python (~65 ns per array on this
machine): the env step's ~70 arrays would cost ~4.5 us per call, more than the physics of one
vehicle. A ``numba.experimental.structref`` bundles them: one argument, typed once per call
(~0.6 us for the whole bundle, measured), its fields read as attributes inside the kernel, and
kernels that take it are cached like any other.

``FIELDS`` names every field once; ``build(values)`` makes the handle from a mapping of them. The
arrays are the owners' own (simulator, wind field, sensors, estimator, engine): the kernel writes
them in place, so the Python objects see every step. An owner that reallocates an array (the
wind field and the sensors grow theirs when a reset needs longer delay lines or more gusts) makes
the handle stale: ``Engine`` rebuilds it when an identity changed (``stale``).

Under ``NUMBA_DISABLE_JIT=1`` the handle is a plain namespace with the same attributes, and the
kernels run as Python.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import SimpleNamespace

import numba
from numba.core import types
from numba.experimental import structref

FIELDS = (
    # control
    "parallel", "source", "has_wind",
    # action map (tvc_gym.envs.actions.map_actions)
    "mode", "center", "low", "high", "roll_range", "commands", "clipped",
    # simulator (tvc_gym.physics.simulator)
    "state", "params", "alpha_grid", "mach_grid", "table", "coeffs", "delays",
    "buffers", "heads", "wind", "gust", "gravity", "dt", "substeps", "rigid_substeps",
    "integrator", "scratch", "trace", "diverged",
    # wind field (tvc_gym.physics.wind.field)
    "wind_params", "wind_gusts", "wind_data", "wind_rng", "wind_dt", "wind_flags",
    # sensors (tvc_gym.physics.sensing.suite) and their inputs
    "sensor_params", "sensor_dyn", "sensor_clock", "sensor_lines", "sensor_streams",
    "specific_force", "angular_accel", "raw",
    # estimator (tvc_gym.physics.sensing.estimator)
    "est_params", "est_state", "est_cov", "est_work", "est_vec", "est_ready", "control_dt",
    "estimate",
    # observation, reward, termination (tvc_gym.envs.observe.observe_rows)
    "measured", "previous", "reference", "task", "steps", "settings", "columns", "bounds",
    "features", "truth", "obs", "terms", "reward", "code", "truncated",
    # per-step copies of the outputs (tvc_gym.envs.engine_step.set_outputs)
    "copy_out", "out_obs", "out_reward", "out_terms", "out_state", "out_code", "out_truncated",
)  # fmt: skip
"""Every field of the handle, in constructor order."""


@structref.register
class WorkspaceType(types.StructRef):
    """numba type of ``Workspace`` (fields typed by their values, literals widened)."""

    def preprocess_fields(self, fields):
        """Widen literal field types (an int field must accept any int)."""
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class Workspace(structref.StructRefProxy):
    """The Python proxy: attributes read the fields (``FIELDS``)."""


structref.define_proxy(Workspace, WorkspaceType, list(FIELDS))


def build(values: Mapping[str, object]):
    """The handle of ``values`` (every name of ``FIELDS``, nothing else)."""
    missing = [name for name in FIELDS if name not in values]
    extra = sorted(set(values) - set(FIELDS))
    if missing or extra:
        raise ValueError(f"workspace fields: missing {missing}, unknown {extra}")
    if numba.config.DISABLE_JIT:
        return SimpleNamespace(**values)
    return Workspace(*(values[name] for name in FIELDS))
