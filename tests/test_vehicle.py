"""Vehicle loading: presets, the aerodynamic table file, and packing into PARAMS_DTYPE records."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from tvc_gym.config.vehicle import ConfigError, VehicleConfig, load_yaml
from tvc_gym.data import vehicles_dir
from tvc_gym.physics import params as pp
from tvc_gym.physics.aero import CA, COEFFICIENT_NAMES, NUM_COEFFICIENTS
from tvc_gym.physics.state import SERVO_CANARD0, SERVO_GIMBAL_PITCH, SERVO_GIMBAL_YAW
from tvc_gym.vehicle import (
    DEFAULT_CANARD_MIX,
    Vehicle,
    list_presets,
    load_aero_table_file,
    load_vehicle,
    pack_params,
)

PRESETS = ("tvc_av", "tvc_av_estimated")
ALPHA_DEG = [0.0, 30.0, 60.0, 90.0]
MACH = [0.0, 0.1, 0.3]
REFERENCE = {
    "reference_area_m2": math.pi * 0.05**2,
    "reference_length_m": 0.1,
    "moment_reference_station_m": 0.6,
}


def table_document(**changes) -> dict:
    """A tiny valid table file: coefficient k holds k + alpha/1000 + mach/10 (CA(90 deg) = 0)."""
    coefficients = {}
    for k, name in enumerate(COEFFICIENT_NAMES):
        values = [[k + a / 1000.0 + m / 10.0 for m in MACH] for a in ALPHA_DEG]
        if k == CA:
            values = [[0.3 * math.cos(math.radians(a)) for _ in MACH] for a in ALPHA_DEG]
        coefficients[name] = {"source": f"test {name}", "values": values}
    document = {
        "vehicle": "test",
        "method": "synthetic test table",
        **REFERENCE,
        "alpha_deg": ALPHA_DEG,
        "mach": MACH,
        "coefficients": coefficients,
    }
    document.update(changes)
    return document


def write_table(path: Path, **changes) -> Path:
    path.write_text(yaml.safe_dump(table_document(**changes), sort_keys=False))
    return path


def preset_copy(tmp_path: Path, name: str = "tvc_av") -> Path:
    """The shipped preset, copied next to a synthetic table file of the name it expects."""
    path = Path(shutil.copy(vehicles_dir() / f"{name}.yaml", tmp_path / f"{name}.yaml"))
    table = VehicleConfig.from_yaml(path).aerodynamics.table_file
    write_table(tmp_path / table)
    return path


@pytest.fixture
def vehicle(tmp_path) -> Vehicle:
    return load_vehicle(preset_copy(tmp_path))


def require_shipped_tables(name: str) -> None:
    table = (
        vehicles_dir()
        / VehicleConfig.from_yaml(vehicles_dir() / f"{name}.yaml").aerodynamics.table_file
    )
    if not table.is_file():
        pytest.skip(f"{table.name} not generated yet (python -m tvc_gym.data.aero_build)")


# --- presets ---------------------------------------------------------------------------------


def test_list_presets():
    presets = list_presets()
    assert set(PRESETS) <= set(presets)
    assert not any(name.endswith("_aero") for name in presets)


@pytest.mark.parametrize("name", PRESETS)
def test_load_shipped_preset_by_name(name):
    require_shipped_tables(name)
    vehicle = load_vehicle(name)
    assert vehicle.name == name
    assert vehicle.params.shape == (1,) and vehicle.params.dtype == pp.PARAMS_DTYPE
    assert vehicle.aero.coefficients.shape[0] == NUM_COEFFICIENTS
    assert vehicle.aero.alpha_rad[-1] == pytest.approx(math.pi / 2)
    assert vehicle.params["reference_area_m2"][0] == vehicle.aero_reference["reference_area_m2"]
    assert any(key.startswith("aerodynamics.table.coefficients.") for key in vehicle.provenance)


def test_load_by_path_str_and_pathlike(tmp_path):
    path = preset_copy(tmp_path)
    by_path = load_vehicle(path)
    by_str = load_vehicle(str(path))
    assert by_path.name == by_str.name == "tvc_av"
    assert by_path.params.tobytes() == by_str.params.tobytes()


def test_unknown_preset_lists_the_presets():
    with pytest.raises(ValueError, match=r"unknown vehicle preset 'tvc_xx'; presets: .*tvc_av"):
        load_vehicle("tvc_xx")
    with pytest.raises(FileNotFoundError):
        load_vehicle("no/such/vehicle.yaml")


def test_missing_table_file(tmp_path):
    path = Path(shutil.copy(vehicles_dir() / "tvc_av.yaml", tmp_path / "v.yaml"))
    with pytest.raises(FileNotFoundError, match="tvc_av_aero.yaml"):
        load_vehicle(path)


def test_provenance_merges_vehicle_and_table(vehicle):
    assert vehicle.provenance["mass.inertia_kg_m2.ixx"].startswith("paper Table 3")
    assert vehicle.provenance["aerodynamics.table.coefficients.Cm"] == "test Cm"
    assert vehicle.provenance["aerodynamics.table.method"] == "synthetic test table"


# --- the aerodynamic table file ----------------------------------------------------------------


def test_table_file_layout(tmp_path):
    tables, reference, sources = load_aero_table_file(write_table(tmp_path / "t.yaml"))
    np.testing.assert_allclose(tables.alpha_rad, np.radians(ALPHA_DEG))
    np.testing.assert_array_equal(tables.mach, MACH)
    assert tables.coefficients.shape == (NUM_COEFFICIENTS, len(ALPHA_DEG), len(MACH))
    for k, name in enumerate(COEFFICIENT_NAMES):  # row order follows COEFFICIENT_NAMES
        if k != CA:
            assert tables.coefficients[k, 2, 1] == pytest.approx(k + 0.06 + 0.01), name
        assert sources[f"coefficients.{name}"] == f"test {name}"
    assert tables.coefficients[CA, -1].max() == pytest.approx(0.0, abs=1e-12)
    assert reference == {**REFERENCE, "vehicle": "test", "method": "synthetic test table"}
    assert not tables.coefficients.flags.writeable


def test_table_wrong_shape_names_coefficient_and_shape(tmp_path):
    document = table_document()
    document["coefficients"]["Cmq"]["values"] = document["coefficients"]["Cmq"]["values"][:3]
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(document))
    with pytest.raises(ConfigError) as info:
        load_aero_table_file(path)
    assert info.value.problems == (
        "coefficients.Cmq.values: wrong shape for Cmq, allowed (4, 3) = (len(alpha_deg), "
        "len(mach)), one row per alpha, got (3, 3)",
    )


def test_table_missing_and_unknown_coefficients(tmp_path):
    document = table_document()
    document["coefficients"]["CY"] = document["coefficients"].pop("Clp")
    document["extra"] = 1
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(document))
    with pytest.raises(ConfigError) as info:
        load_aero_table_file(path)
    problems = info.value.problems
    assert any(p.startswith("coefficients.CY: unknown coefficient") for p in problems)
    assert any(p.startswith("coefficients.Clp: missing or malformed") for p in problems)
    assert any(p.startswith("extra: unknown key") for p in problems)


def test_table_checked_by_validate_tables(tmp_path):
    document = table_document()
    document["coefficients"]["CA"]["values"][-1] = [0.1, 0.1, 0.1]  # CA(90 deg) != 0
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(document))
    with pytest.raises(ConfigError, match="CA must be 0 at alpha = 90 deg"):
        load_aero_table_file(path)
    with pytest.raises(ConfigError, match=r"reference_area_m2: out of range, allowed \(0, 1\]"):
        load_aero_table_file(write_table(tmp_path / "r.yaml", reference_area_m2=0.0))


# --- packing ---------------------------------------------------------------------------------


def test_params_equal_config_values(vehicle):
    config, p = vehicle.config, vehicle.params[0]
    assert p["mass_kg"] == config.mass.mass_kg == 2.8
    np.testing.assert_array_equal(p["cg_station_m"], [0.6, 0.0, 0.0])
    np.testing.assert_array_equal(p["inertia_kg_m2"], np.diag([0.345, 0.746, 0.876]))
    np.testing.assert_array_equal(p["pivot_station_m"], [1.05, 0.0, 0.0])
    assert p["reference_area_m2"] == REFERENCE["reference_area_m2"]
    assert p["reference_length_m"] == 0.1
    assert p["aero_reference_station_m"] == 0.6
    assert p["gimbal_order"] == pp.GIMBAL_ORDER_PITCH_YAW
    assert p["gimbal_limit_shape"] == pp.GIMBAL_LIMIT_CONE
    assert p["gimbal_limit_rad"] == pytest.approx(math.radians(15.0), rel=1e-15)
    np.testing.assert_array_equal(p["thrust_misalignment_rad"], [0.0, 0.0])
    assert p["thrust_max_n"] == 56.88 and p["thrust_expo"] == 0.8 and p["thrust_scale"] == 1.0
    assert p["rotor_speed_max_rad_s"] == 3950.0 and p["rotor_direction"] == 1.0
    assert (p["spool_up_time_constant_s"], p["spool_down_time_constant_s"]) == (0.10, 0.15)
    assert p["exit_area_m2"] == 0.005 and p["density_ref_kg_m3"] == 1.225
    assert p["battery_enabled"] == 0 and p["battery_cells"] == 6.0
    assert p["battery_capacity_c"] == pytest.approx(4.0 * 3600.0)
    assert p["electrical_power_max_w"] == 2250.0

    gimbal, canard = config.actuators.gimbal_pitch, config.actuators.canards
    for s in (SERVO_GIMBAL_PITCH, SERVO_GIMBAL_YAW):
        assert p["servo_min_rad"][s] == pytest.approx(math.radians(-15.0), rel=1e-15)
        assert p["servo_time_constant_s"][s] == gimbal.time_constant_s == 0.05
    for s in range(SERVO_CANARD0, SERVO_CANARD0 + 4):
        assert p["servo_max_rad"][s] == pytest.approx(math.radians(20.0), rel=1e-15)
        assert p["servo_time_constant_s"][s] == canard.time_constant_s == 0.04
    np.testing.assert_allclose(p["servo_rate_limit_rad_s"], math.radians(600.0))
    np.testing.assert_allclose(p["servo_deadband_rad"], math.radians(0.2))
    np.testing.assert_allclose(p["servo_quantization_rad"], math.radians(0.09))
    np.testing.assert_array_equal(p["servo_delay_s"], 0.01)
    np.testing.assert_array_equal(p["servo_order"], 1)
    np.testing.assert_array_equal(p["canard_mix"], DEFAULT_CANARD_MIX)


def test_every_field_is_filled(vehicle):
    for name in pp.PARAMS_DTYPE.names:
        assert np.all(np.isfinite(vehicle.params[name])), name


def test_inertia_inverse(vehicle):
    p = vehicle.params[0]
    np.testing.assert_allclose(p["inertia_inv_kg_m2"] @ p["inertia_kg_m2"], np.eye(3), atol=1e-14)


def test_full_tensor_and_custom_mixer_are_packed(tmp_path):
    data = load_yaml(preset_copy(tmp_path))
    data["mass"]["inertia_kg_m2"].update(ixy=0.01, ixz=-0.02, iyz=0.03)
    data["canard_mixer"] = [[1, 0, 0], [1, 0, 0], [1, 0, 0], [1, 0, 0]]
    path = tmp_path / "tvc_av.yaml"
    path.write_text(yaml.safe_dump(data))
    p = load_vehicle(path).params[0]
    j = p["inertia_kg_m2"]
    np.testing.assert_array_equal(j, j.T)
    assert (j[0, 1], j[0, 2], j[1, 2]) == (-0.01, 0.02, -0.03)  # J = [[ixx, -ixy, -ixz], ...]
    np.testing.assert_allclose(p["inertia_inv_kg_m2"] @ j, np.eye(3), atol=1e-14)
    np.testing.assert_array_equal(p["canard_mix"][:, 0], 1.0)
    np.testing.assert_array_equal(p["canard_mix"][:, 1:], 0.0)


def test_batch_copies_are_independent(vehicle):
    batch = vehicle.batch(3)
    assert batch.shape == (3,) and batch.dtype == pp.PARAMS_DTYPE
    batch["mass_kg"][1] = 9.0
    batch["inertia_kg_m2"][2, 0, 0] = 1.0
    assert batch["mass_kg"][0] == batch["mass_kg"][2] == 2.8
    assert vehicle.params["mass_kg"][0] == 2.8 and vehicle.params["inertia_kg_m2"][0, 0, 0] == 0.345
    assert vehicle.batch(3)["mass_kg"][1] == 2.8
    with pytest.raises(ValueError):
        vehicle.params["mass_kg"] = 1.0  # the packed record is read-only
    with pytest.raises(ValueError):
        vehicle.batch(0)


def test_pack_params_direct():
    config = VehicleConfig.from_yaml(vehicles_dir() / "tvc_av_estimated.yaml")
    record = pack_params(config, REFERENCE)
    assert record.shape == (1,)
    np.testing.assert_array_equal(record["inertia_kg_m2"][0], np.diag([0.0025, 0.289, 0.289]))


def test_packed_servos_pass_the_actuator_checks(vehicle):
    actuators = pytest.importorskip("tvc_gym.physics.actuators")
    for dt_s in (0.001, 0.002):  # delays are whole substeps at 1 kHz and at 500 Hz
        actuators.servo_discretization(vehicle.params, dt_s)
        assert np.all(actuators.servo_delay_steps(vehicle.params, dt_s) == round(0.01 / dt_s))


# --- the estimated preset's component build-up (docs/vehicle.md) -------------------------------

# (mass kg, x station m, Ixx own kg m^2, transverse own kg m^2), the table in docs/vehicle.md.
R_BODY = 0.05
BUILD_UP = {
    "nose cone shell": (0.120, 0.20, 0.120 * R_BODY**2 / 2, 0.120 * (R_BODY**2 / 4 + 0.3**2 / 18)),
    "nose ballast": (0.430, 0.24, 0.430 * 0.02**2 / 2, 0.430 * (0.02**2 / 4 + 0.04**2 / 12)),
    "canard panels": (0.048, 0.39, 0.048 * 0.103**2, 0.048 * 0.103**2 / 2),
    "canard servos": (0.080, 0.40, 0.080 * 0.025**2, 0.080 * 0.025**2 / 2),
    "battery": (0.640, 0.38, 0.640 * 0.03**2 / 2, 0.640 * (0.03**2 / 4 + 0.16**2 / 12)),
    "ESC": (0.150, 0.55, 0.0, 0.0),
    "avionics": (0.100, 0.58, 0.0, 0.0),
    "wiring": (0.080, 0.70, 0.0, 0.0),
    "airframe tube": (0.350, 0.75, 0.350 * R_BODY**2, 0.350 * (R_BODY**2 / 2 + 0.9**2 / 12)),
    "bulkheads": (0.100, 0.70, 0.0, 0.0),
    "TVC servos": (0.110, 0.98, 0.110 * 0.03**2, 0.110 * 0.03**2 / 2),
    "gimbal": (0.120, 1.05, 0.0, 0.0),
    "EDF": (0.435, 1.08, 0.435 * 0.045**2 / 2, 0.435 * (0.045**2 / 4 + 0.09**2 / 12)),
    "finish": (0.037, 0.70, 0.0, 0.0),
}


def test_estimated_preset_matches_its_build_up():
    parts = np.array(list(BUILD_UP.values()))
    mass = parts[:, 0].sum()
    x_cg = (parts[:, 0] * parts[:, 1]).sum() / mass
    ixx = parts[:, 2].sum()
    iyy = (parts[:, 3] + parts[:, 0] * (parts[:, 1] - x_cg) ** 2).sum()
    config = VehicleConfig.from_yaml(vehicles_dir() / "tvc_av_estimated.yaml")
    assert config.mass.mass_kg == pytest.approx(mass, rel=1e-3)
    assert config.mass.cg_station_m[0] == pytest.approx(x_cg, abs=1e-3)
    inertia = config.mass.inertia_kg_m2
    assert inertia.ixx == pytest.approx(ixx, rel=0.01)  # rounded to 2 significant figures
    assert inertia.iyy == inertia.izz == pytest.approx(iyy, rel=0.01)
    assert 0.345 / inertia.ixx > 100  # the paper's Table 3 Ixx, FIDELITY's implausibility flag
