"""``model_copy(update=...)`` of every configuration model validates (``tvc_gym.config.base``)."""

from __future__ import annotations

import math

import pytest
from pydantic import ValidationError

from tvc_gym.config.sensors import EstimatorConfig, GyroConfig, parse_sensors
from tvc_gym.config.wind import SteadyWindConfig, WindConfig
from tvc_gym.envs.config import load_env_config
from tvc_gym.training.config import TrainConfig


def test_derived_property_follows_the_update():
    """A cached conversion read before the copy is recomputed for the copy (was stale)."""
    base = EstimatorConfig()
    assert base.mag_noise_rad == pytest.approx(math.radians(base.mag_noise_deg), rel=1e-15)
    copy = base.model_copy(update={"mag_noise_deg": 5.0})
    assert copy.mag_noise_rad == pytest.approx(math.radians(5.0), rel=1e-15)
    assert base.mag_noise_rad == pytest.approx(math.radians(base.mag_noise_deg), rel=1e-15)


@pytest.mark.parametrize(
    ("model", "update", "key"),
    [
        (EstimatorConfig(), {"mag_noise_deg": -5.0}, "mag_noise_deg"),
        (GyroConfig(), {"range_deg_s": math.inf}, "range_deg_s"),
        (GyroConfig(), {"rate_hz": "fast"}, "rate_hz"),
        (GyroConfig(), {"no_such_key": 1.0}, "no_such_key"),
    ],
)
def test_bad_update_is_rejected_naming_the_key(model, update, key):
    with pytest.raises(ValidationError, match=key):
        model.model_copy(update=update)


def test_unset_fields_stay_unset_and_plain_copies_are_unchanged():
    gyro = GyroConfig(rate_hz=50.0)
    copy = gyro.model_copy(update={"latency_samples": 1})
    assert copy.model_fields_set == {"rate_hz", "latency_samples"}
    assert copy.model_dump() == {**gyro.model_dump(), "latency_samples": 1}
    assert gyro.model_copy() == gyro
    assert gyro.model_copy(deep=True) == gyro


def test_provenance_drops_only_the_updated_sections():
    data = {
        "imu": {"gyro": {"rate_hz": {"value": 50.0, "source": "datasheet"}}},
        "barometer": {"noise_std_pa": {"value": 2.0, "source": "bench test"}},
    }
    sensors = parse_sensors(data)
    assert set(sensors.provenance) == {"imu.gyro.rate_hz", "barometer.noise_std_pa"}
    gyro = sensors.imu.gyro.model_copy(update={"rate_hz": None})
    copy = sensors.model_copy(update={"imu": sensors.imu.model_copy(update={"gyro": gyro})})
    assert dict(copy.provenance) == {"barometer.noise_std_pa": "bench test"}
    assert copy.barometer.noise_std_pa == 2.0


def test_cross_field_validators_run_on_copies():
    """Model validators see the updated values (an env and a training config)."""
    env = load_env_config("attitude_tracking")
    assert env.model_copy(update={"randomization": "train"}).randomization == "train"
    with pytest.raises(ValidationError, match="randomization"):
        env.model_copy(update={"randomization": "no_such_set"})
    train = TrainConfig.model_validate({"algorithm": "ppo", "total_steps": 10})
    with pytest.raises(ValidationError, match="algorithm"):
        train.model_copy(update={"algorithm": "dqn"})
    steady = SteadyWindConfig(speed_m_s=3.0, direction_from_deg=90.0)
    assert WindConfig().model_copy(update={"steady": steady}) == WindConfig(steady=steady)
