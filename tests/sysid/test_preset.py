"""Writing identified values into presets: provenance, anchors, canards, validation, tables."""

import math
from pathlib import Path

import pytest
import yaml

from tvc_gym.config.vehicle import ConfigError
from tvc_gym.sysid.fit import FirstOrderResult, SecondOrderResult
from tvc_gym.sysid.pendulum import summarize_tests
from tvc_gym.sysid.preset import (
    Identified,
    inertia_updates,
    servo_updates,
    write_preset,
)
from tvc_gym.vehicle import load_vehicle

FIRST = FirstOrderResult(0.98, 0.037, 0.0071, 0.001, 96.0, 95.0, 0.01)
SECOND = SecondOrderResult(1.0, 40.0, 0.8, 0.0029, 0.0, 97.0, None, 0.01)


@pytest.fixture(scope="module")
def base():
    return load_vehicle("tvc_av")


def test_servo_fit_replaces_one_gimbal_axis_only(tmp_path, base):
    # tvc_av writes gimbal_yaw as a YAML alias of gimbal_pitch: the copy must not share them.
    fields = servo_updates(FIRST, data_name="bench.csv", command="python -m tvc_gym.sysid servo x")
    path = write_preset("tvc_av", tmp_path / "mine.yaml", servos={"gimbal_pitch": fields})
    vehicle = load_vehicle(path)
    pitch, yaw = vehicle.config.actuators.gimbal_pitch, vehicle.config.actuators.gimbal_yaw
    assert pitch.time_constant_s == 0.037
    assert pitch.delay_s == pytest.approx(0.008)  # 7.1 ms -> 4 whole 2 ms steps
    assert pitch.natural_frequency_rad_s is None  # removed: derived with the same mean delay
    assert pitch.loop_natural_frequency_rad_s == pytest.approx(2 * 0.7 / 0.037)
    assert yaw == base.config.actuators.gimbal_yaw
    source = vehicle.provenance["actuators.gimbal_pitch.time_constant_s"]
    assert source.startswith("identified (tvc_gym.sysid fit_first_order)")
    assert "bench.csv" in source and "command: python -m tvc_gym.sysid servo x" in source
    assert "7.10 ms rounded to 4 x 2 ms" in vehicle.provenance["actuators.gimbal_pitch.delay_s"]
    # Everything not identified keeps the base's value and source.
    assert vehicle.provenance["mass.mass_kg"] == base.provenance["mass.mass_kg"]
    assert vehicle.config.propulsion == base.config.propulsion
    assert (tmp_path / "mine_aero.yaml").is_file()
    assert vehicle.name == "mine"


def test_second_order_on_one_canard_splits_the_canard_mapping(tmp_path, base):
    fields = servo_updates(SECOND, data_name="canard.csv", bias_rad=math.radians(0.5))
    path = write_preset("tvc_av", tmp_path / "c.yaml", servos={"canard_2": fields})
    canards = load_vehicle(path).config.actuators.canards
    assert isinstance(canards, tuple) and len(canards) == 4
    assert canards[2].order == 2 and canards[2].natural_frequency_rad_s == 40.0
    assert canards[2].time_constant_s is None and canards[2].bias_deg == pytest.approx(0.5)
    assert canards[2].delay_s == pytest.approx(0.002)
    assert canards[0] == canards[1] == canards[3] == base.config.actuators.canards


def test_chaining_tools_into_one_preset(tmp_path):
    path = tmp_path / "v.yaml"
    write_preset("tvc_av", path, servos={"gimbal": servo_updates(FIRST, data_name="a")})
    summary = summarize_tests([0.61, 0.62, 0.63])
    updates = inertia_updates("iyy", summary, data_name="swings.csv", mass_kg=2.8, length_m=0.4)
    write_preset(path, path, updates=updates, command="cmd")
    vehicle = load_vehicle(path)
    assert vehicle.config.mass.inertia_kg_m2.iyy == pytest.approx(0.62)
    assert vehicle.config.actuators.gimbal_yaw.time_constant_s == 0.037  # kept from step one
    assert "mean of 3 test(s)" in vehicle.provenance["mass.inertia_kg_m2.iyy"]
    assert path.read_text().startswith("# Vehicle preset written by tvc_gym.sysid.preset")


def test_invalid_result_raises_and_writes_nothing(tmp_path):
    bad = {"propulsion.spool_up_time_constant_s": Identified(7.0, "identified (test)")}
    with pytest.raises(ConfigError, match="spool_up_time_constant_s"):
        write_preset("tvc_av", tmp_path / "bad.yaml", updates=bad)
    assert not any(tmp_path.iterdir())
    with pytest.raises(ValueError, match="not found"):
        write_preset("tvc_av", tmp_path / "x.yaml", updates={"mass.nothing.ixx": None})
    with pytest.raises(ValueError, match="unknown servo"):
        write_preset("tvc_av", tmp_path / "x.yaml", servos={"rudder": {}})
    with pytest.raises(ValueError, match="unknown base preset"):
        write_preset("no_such_preset", tmp_path / "x.yaml")


def test_absolute_table_reference(tmp_path):
    path = write_preset("tvc_av", tmp_path / "abs.yaml", aero_table="absolute")
    table = yaml.safe_load(path.read_text())["aerodynamics"]["table_file"]
    assert table.endswith("tvc_av_aero.yaml") and Path(table).is_absolute()
    assert not (tmp_path / "abs_aero.yaml").exists()
    load_vehicle(path)
