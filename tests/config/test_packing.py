"""config.packing: the records the physics takes, from configurations.

The physics builds its own defaults without the config layer (``still_air``,
``default_sensor_spec``, ``estimator_record``); they must be exactly what the config layer packs
from its default configurations, or a ``None`` argument and a default config would simulate two
different vehicles' sensors.
"""

from __future__ import annotations

import numpy as np
import pytest

from tvc_gym.config.packing import pack_estimator, pack_sensors, pack_wind
from tvc_gym.config.sensors import EstimatorConfig, SensorsConfig
from tvc_gym.config.wind import WindConfig, parse_wind
from tvc_gym.physics.sensing.estimator import AttitudeEstimator, estimator_record
from tvc_gym.physics.sensing.params import (
    SENSOR_SPEC_DTYPE,
    default_sensor_spec,
    spec_from_dict,
    spec_to_dict,
)
from tvc_gym.physics.sensing.suite import SensorSuite
from tvc_gym.physics.wind.field import WindField
from tvc_gym.physics.wind.params import GUST_COLUMNS, PackedWind, still_air


def _same_record(a: np.void, b: np.void) -> None:
    assert a.dtype == b.dtype
    for name in a.dtype.names:
        assert np.array_equal(a[name], b[name]), name


def test_physics_defaults_equal_the_packed_default_configs():
    _same_record(default_sensor_spec(), pack_sensors(SensorsConfig()))
    _same_record(estimator_record()[0], pack_estimator(EstimatorConfig())[0])
    calm, packed = still_air(), pack_wind(WindConfig())
    _same_record(calm.record, packed.record)
    assert calm.gusts.shape == packed.gusts.shape == (0, GUST_COLUMNS)
    _same_record(pack_wind(None).record, calm.record)
    _same_record(pack_sensors(None), default_sensor_spec())
    _same_record(pack_estimator(None)[0], estimator_record()[0])


def test_none_builds_the_default_records():
    suite = SensorSuite(None, 2, 0.01)
    packed = SensorSuite(pack_sensors(SensorsConfig()), 2, 0.01)
    assert suite.params.tobytes() == packed.params.tobytes()
    est = AttitudeEstimator(None, 1)
    assert est.params.tobytes() == pack_estimator(EstimatorConfig()).tobytes()
    field = WindField(None, 1, 0.01)
    assert field.kernel_arrays().params.tobytes() == still_air().record.tobytes()


def test_pack_wind_fills_gusts_and_shear():
    config = parse_wind(
        {
            "shear": {"w20_m_s": 5.0, "direction_from_deg": 90.0},
            "gusts": [{"start_s": 1.0, "amplitude_m_s": [1.0, 2.0, 3.0], "length_m": [4, 5, 6],
                       "frame": "ned"}],
        }
    )  # fmt: skip
    wind = pack_wind(config)
    assert isinstance(wind, PackedWind)
    assert wind.record["num_gusts"] == 1
    assert wind.gusts.tolist() == [[1.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 1.0]]
    assert wind.record["shear_toward_ned"] == pytest.approx((0.0, -1.0))


def test_spec_round_trip_and_bad_inputs_are_named():
    spec = pack_sensors(SensorsConfig.ideal())
    _same_record(spec_from_dict(spec_to_dict(spec)), spec)
    with pytest.raises(ValueError, match="missing"):
        spec_from_dict({"rate_hz": [0.0] * 5})
    with pytest.raises(ValueError, match="spec must be one SENSOR_SPEC_DTYPE record"):
        SensorSuite(SensorsConfig(), 1, 0.01)
    with pytest.raises(ValueError, match="params must be a \\(1,\\) array"):
        AttitudeEstimator(EstimatorConfig(), 1)
    with pytest.raises(ValueError, match="wind must be a PackedWind"):
        WindField(WindConfig(), 1, 0.01)
    bad = PackedWind(still_air().record, np.zeros((2, GUST_COLUMNS)))
    with pytest.raises(ValueError, match="wind.gusts must be a \\(0, 8\\)"):
        WindField(bad, 1, 0.01)
    assert np.zeros(1, SENSOR_SPEC_DTYPE)[0]["rate_hz"].shape == (5,)
