"""Observation sources: what the flight computer measures, filled into the engine's array.

``MeasurementSource`` owns the sensors and the AHRS of a source and does their resets; the step
runs them inside ``step_kernel.engine_step``, which fills the (N, ``layout.NUM_MEASURED``)
``measured`` array:

- ``true``: nothing to do; the kernel reads the true state (privileged).
- ``estimated`` (default): ``SensorSuite`` + ``AttitudeEstimator``: attitude and bias-corrected
  rates from the AHRS, calibrated airspeed from the pitot, barometric altitude.
- ``sensors``: raw gyro, accelerometer and magnetometer, pitot and baro.

At reset the sensors have not sampled yet (sampling advances every vehicle of a suite, and a
reset of some vehicles of a vector env must not disturb the others), so the *reset* observation
uses noise-free values of the same quantities (true attitude and rates, CAS, altitude, specific
force, the magnetometer's field model) and the AHRS starts aligned at the true attitude, as after
a ground alignment. The first step's observation is the first sensor sample.
"""

from __future__ import annotations

import numpy as np

from tvc_gym.config_sensors import EstimatorConfig, SensorsConfig
from tvc_gym.envs import layout as lay
from tvc_gym.physics import state as sx
from tvc_gym.physics._jit import jit
from tvc_gym.physics.estimator import AttitudeEstimator
from tvc_gym.physics.frames import rotate_ned_to_body
from tvc_gym.physics.sensors import SensorSuite

NOISE_FIELDS = (
    ("imu", "gyro", "noise_density_deg_s_rthz"),
    ("imu", "accel", "noise_density_m_s2_rthz"),
    ("magnetometer", "noise_density_ut_rthz"),
    ("barometer", "noise_std_pa"),
    ("pitot", "noise_std_pa"),
)
"""White-noise fields scaled by the ``sensor_noise_scale`` randomization."""


def scaled_noise(config: SensorsConfig, scale: float) -> SensorsConfig:
    """``config`` with every white-noise level multiplied by ``scale`` (validated anew)."""
    data = config.model_dump()
    for path in NOISE_FIELDS:
        node = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = node[path[-1]] * float(scale)
    return SensorsConfig.model_validate(data)


@jit
def rotate_field(states, field_ned, out):
    """The NED vector ``field_ned`` (3,) in the body axes of each state row: ``out`` (k, 3)."""
    for j in range(states.shape[0]):
        x = states[j]
        out[j, 0], out[j, 1], out[j, 2] = rotate_ned_to_body(
            x[sx.Q0], x[sx.Q1], x[sx.Q2], x[sx.Q3], field_ned[0], field_ned[1], field_ned[2]
        )


class MeasurementSource:
    """Sensors and AHRS of N vehicles for one observation source.

    Args:
        source: ``"true"``, ``"estimated"`` or ``"sensors"``.
        num: N.
        control_dt_s: control step [s].
        sensors: sensor configuration (every vehicle, unless ``reset_rows`` gets per-row ones).
        estimator: AHRS tuning.
    """

    def __init__(
        self,
        source: str,
        num: int,
        control_dt_s: float,
        sensors: SensorsConfig,
        estimator: EstimatorConfig,
    ) -> None:
        self.source = source
        self.control_dt_s = control_dt_s
        self.config = sensors
        self.suite = None if source == "true" else SensorSuite(sensors, num, control_dt_s)
        self.estimator = AttitudeEstimator(estimator, num) if source == "estimated" else None
        self._field_ned = np.array(sensors.magnetometer.field_ned_ut)

    def reset_rows(self, rows, seeds, configs, q_body_to_ned: np.ndarray) -> None:
        """Power on the sensors of ``rows`` (one seed each) and align their AHRS at ``q``."""
        if self.suite is None:
            return
        self.suite.reset(seeds, configs, indices=rows)
        if self.estimator is not None:
            self.estimator.reset(q_body_to_ned, indices=rows)

    def ideal_rows(self, sim, rows: np.ndarray, measured: np.ndarray) -> None:
        """Noise-free measurements of ``rows`` (the reset observation, module docstring)."""
        if self.suite is None:
            return
        out = sim.outputs()
        x = sim.state[rows]
        m = measured[rows]
        m[:, lay.M_Q : lay.M_Q + 4] = x[:, sx.Q_BODY_TO_NED]
        m[:, lay.M_OMEGA : lay.M_OMEGA + 3] = x[:, sx.OMEGA_BODY]
        m[:, lay.M_AIRSPEED] = out.calibrated_airspeed_m_s[rows]
        m[:, lay.M_ALTITUDE] = out.altitude_m[rows]
        m[:, lay.M_ACCEL : lay.M_ACCEL + 3] = out.specific_force_body_m_s2[rows]
        field_body = np.empty((rows.size, 3))
        rotate_field(x, self._field_ned, field_body)
        m[:, lay.M_MAG : lay.M_MAG + 3] = field_body
        measured[rows] = m

    def describe(self, i: int) -> dict | None:
        """The sensor suite's record of vehicle i (seed, configuration, turn-on draws)."""
        return None if self.suite is None else self.suite.describe(i)
