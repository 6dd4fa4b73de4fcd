"""Observation sources: what the flight computer measures, filled into the engine's array.

``MeasurementSource`` owns the sensors and the AHRS of a source and does their resets; the step
runs them inside ``engine_step.engine_step``, which fills the (N, ``layout.NUM_MEASURED``)
``measured`` array:

- ``true``: nothing to do; the kernel reads the true state (privileged).
- ``estimated`` (default): ``SensorSuite`` + ``AttitudeEstimator``: attitude and bias-corrected
  rates from the AHRS, calibrated airspeed from the pitot, barometric altitude.
- ``sensors``: raw gyro, accelerometer and magnetometer, pitot and baro.

At reset the sensors of the reset rows are powered on and take their first sample at the start
state (t = 0), and the AHRS, aligned at the true start attitude as after a ground alignment, fuses
it (with the gyros' true bias by default: ``observation.ahrs_alignment``): the reset observation is
the first measurement (``engine_step.reset_observation``); the other rows of a vector env are not
advanced.
"""

from __future__ import annotations

import numpy as np

from tvc_gym.config.packing import pack_estimator, pack_sensors
from tvc_gym.config.sensors import EstimatorConfig, SensorsConfig
from tvc_gym.physics.sensing.estimator import AttitudeEstimator
from tvc_gym.physics.sensing.suite import SensorSuite


class MeasurementSource:
    """Sensors and AHRS of N vehicles for one observation source.

    Args:
        source: ``"true"``, ``"estimated"`` or ``"sensors"``.
        num: N.
        control_dt_s: control step [s].
        sensors: sensor configuration of every vehicle (``reset_rows`` scales its white noise).
        estimator: AHRS tuning.
        align_bias: a reset's ground alignment also gives the AHRS the gyros' true bias.
    """

    def __init__(
        self,
        source: str,
        num: int,
        control_dt_s: float,
        sensors: SensorsConfig,
        estimator: EstimatorConfig,
        align_bias: bool = True,
    ) -> None:
        self.source = source
        self.align_bias = align_bias
        self.suite = None
        if source != "true":
            self.suite = SensorSuite(pack_sensors(sensors), num, control_dt_s)
        self.estimator = None
        if source == "estimated":
            self.estimator = AttitudeEstimator(pack_estimator(estimator), num)

    def reset_rows(self, rows, seeds, noise_scale, q_body_to_ned: np.ndarray) -> None:
        """Power on the sensors of ``rows`` and align their AHRS at ``q``.

        Args:
            rows: (k,) int64 vehicle indices.
            seeds: (k,) sensor seeds.
            noise_scale: (k,) white-noise factors, or None (1).
            q_body_to_ned: (k, 4) true attitudes.
        """
        if self.suite is None:
            return
        self.suite.reset(seeds, None, indices=rows, noise_scale=noise_scale)
        if self.estimator is not None:
            bias = self.suite.gyro_bias_rad_s(rows) if self.align_bias else None
            self.estimator.reset(q_body_to_ned, indices=rows, gyro_bias_rad_s=bias)

    def describe(self, i: int) -> dict | None:
        """The sensor suite's record of vehicle i (seed, spec, turn-on draws)."""
        return None if self.suite is None else self.suite.describe(i)
