"""Vehicle configuration schema: YAML 1.2 numbers, provenance, one error listing all problems."""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from tvc_gym.config import vehicle as schema
from tvc_gym.config.vehicle import (
    ConfigError,
    ServoConfig,
    VehicleConfig,
    load_yaml,
    parse_vehicle,
)
from tvc_gym.data import vehicles_dir

PRESETS = ("tvc_av", "tvc_av_estimated")
STANDARD_GRAVITY = 9.80665
DOCS = Path(__file__).resolve().parents[2] / "docs" / "vehicle.md"


@pytest.fixture
def raw() -> dict:
    """The shipped tvc_av preset as parsed YAML (wrappers intact), a private copy."""
    return copy.deepcopy(load_yaml(vehicles_dir() / "tvc_av.yaml"))


def problems_of(data: dict) -> tuple[str, ...]:
    with pytest.raises(ConfigError) as info:
        parse_vehicle(data)
    return info.value.problems


def only_problem(data: dict) -> str:
    problems = problems_of(data)
    assert len(problems) == 1, problems
    return problems[0]


# --- YAML reading ----------------------------------------------------------------------------


def test_yaml_12_numbers(tmp_path):
    path = tmp_path / "n.yaml"
    path.write_text(
        "a: 1e5\nb: -2.5e-3\nc: .5\nd: 010\ne: 3\nf: +1.5E+2\ng: 0x1f\n"
        "h: yes\ni: true\nj: 2024-01-01\nk: '1e5'\nl: 1_000\n"
    )
    data = load_yaml(path)
    assert data["a"] == 1e5 and isinstance(data["a"], float)
    assert data["b"] == -2.5e-3 and data["c"] == 0.5 and data["f"] == 150.0
    assert data["d"] == 10 and isinstance(data["d"], int)  # YAML 1.1 would read octal 8
    assert data["e"] == 3 and isinstance(data["e"], int)
    assert data["g"] == 31
    assert data["h"] == "yes" and data["i"] is True  # only true/false are booleans
    assert data["j"] == "2024-01-01"  # no implicit dates
    assert data["k"] == "1e5"  # quoted stays text (and is then rejected where a number is due)
    assert data["l"] == "1_000"  # YAML 1.2 has no digit separators
    # The plain PyYAML SafeLoader is what this guards against:
    assert yaml.safe_load("a: 1e5")["a"] == "1e5"


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_every_python_float_repr_reads_back(tmp_path_factory, value):
    path = tmp_path_factory.getbasetemp() / "float.yaml"
    path.write_text(f"x: {value!r}\n")
    parsed = load_yaml(path)["x"]
    assert isinstance(parsed, float) and parsed == value


def test_exponent_number_reaches_the_model(tmp_path, raw):
    raw["propulsion"]["rotor_inertia_kg_m2"] = "__X__"
    text = re.sub(r"'?__X__'?", "6e-5", yaml.safe_dump(raw, sort_keys=False))
    assert "rotor_inertia_kg_m2: 6e-5" in text
    path = tmp_path / "v.yaml"
    path.write_text(text)
    config = VehicleConfig.from_yaml(path)
    assert config.propulsion.rotor_inertia_kg_m2 == 6e-5


def test_duplicate_key_is_an_error(tmp_path):
    path = tmp_path / "d.yaml"
    path.write_text("a:\n  b: 1\n  b: 2\n")
    with pytest.raises(ConfigError, match=r"line 3: duplicate key 'b' \(first at line 2\)"):
        load_yaml(path)


def test_syntax_error_names_the_file(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("a: [1, 2\n")
    with pytest.raises(ConfigError, match="invalid YAML"):
        load_yaml(path)


# --- provenance ------------------------------------------------------------------------------


def test_provenance_is_recorded_by_dotted_key(raw):
    raw["mass"]["mass_kg"] = {"value": 3.1, "source": "scale, 2026-05-01"}
    raw["actuators"]["canards"] = [copy.deepcopy(raw["actuators"]["canards"]) for _ in range(4)]
    raw["actuators"]["canards"][2]["delay_s"] = {"value": 0.004, "source": "bench"}
    raw["tvc"]["limit_deg"] = 12.0  # plain: no provenance entry
    config = parse_vehicle(raw)
    assert config.mass.mass_kg == 3.1
    assert config.provenance["mass.mass_kg"] == "scale, 2026-05-01"
    assert config.provenance["actuators.canards[2].delay_s"] == "bench"
    assert config.provenance["mass.cg_station_m"].startswith("est.")
    assert config.provenance["geometry.body_length_m"].startswith("paper Table 1")
    assert "tvc.limit_deg" not in config.provenance
    with pytest.raises(TypeError):
        config.provenance["x"] = "y"  # read-only


def test_malformed_wrappers(raw):
    raw["mass"]["mass_kg"] = {"value": 2.8}
    raw["geometry"]["body_diameter_m"] = {"value": 0.1, "source": ""}
    raw["tvc"]["limit_deg"] = {"value": 15, "source": "x", "note": "y"}
    problems = problems_of(raw)
    assert any(p.startswith("mass.mass_kg: a provenance wrapper needs exactly") for p in problems)
    assert any(p.startswith("geometry.body_diameter_m.source: empty source") for p in problems)
    assert any(p.startswith("tvc.limit_deg: a provenance wrapper") for p in problems)


def test_every_number_of_the_presets_has_a_source():
    def walk(node, key, wrapped, found):
        if isinstance(node, dict):
            if set(node) == {"value", "source"}:
                assert isinstance(node["source"], str) and node["source"].strip(), key
                walk(node["value"], key, True, found)
                return
            for name, child in node.items():
                walk(child, f"{key}.{name}" if key else name, wrapped, found)
        elif isinstance(node, list):
            for i, child in enumerate(node):
                walk(child, f"{key}[{i}]", wrapped, found)
        elif isinstance(node, (int, float)) and not isinstance(node, bool):
            found.append(key)
            assert wrapped, f"{key} = {node!r} has no source"

    for name in PRESETS:
        found: list[str] = []
        walk(load_yaml(vehicles_dir() / f"{name}.yaml"), "", False, found)
        assert len(found) > 60, (name, len(found))  # the walk really saw the numbers


# --- values and ranges -----------------------------------------------------------------------


def test_presets_parse_with_paper_values():
    paper = VehicleConfig.from_yaml(vehicles_dir() / "tvc_av.yaml")
    estimated = VehicleConfig.from_yaml(vehicles_dir() / "tvc_av_estimated.yaml")
    g = paper.geometry
    assert (g.body_length_m, g.body_diameter_m, g.nose_length_m) == (1.2, 0.1, 0.3)  # Table 1
    assert (g.canard.root_chord_m, g.canard.tip_chord_m, g.canard.semi_span_m) == (0.12, 0.06, 0.12)
    assert g.canard.thickness_ratio == 0.06 and g.canard.airfoil == "NACA 0006"
    inertia = paper.mass.inertia_kg_m2
    assert (inertia.ixx, inertia.iyy, inertia.izz) == (0.345, 0.746, 0.876)  # Table 3
    assert paper.propulsion.thrust_max_n == pytest.approx(5.8 * STANDARD_GRAVITY, abs=0.01)
    assert paper.propulsion.battery.cells == 6  # Table 8
    assert estimated.mass.inertia_kg_m2.ixx < paper.mass.inertia_kg_m2.ixx / 100
    for config in (paper, estimated):
        weight = config.mass.mass_kg * STANDARD_GRAVITY
        assert config.propulsion.thrust_max_n / weight > 1.5  # hover with margin
        assert 51.0 / weight > 1.0  # also on the continuous rating (Table 8: 5.2 kgf)
        assert config.tvc.pivot_station_m[0] - config.mass.cg_station_m[0] == pytest.approx(0.45)
    # The two presets differ only in name, description, inertia and table file.
    a, b = paper.model_dump(), estimated.model_dump()
    for key in ("name", "description", "aerodynamics"):
        a.pop(key), b.pop(key)
    a["mass"].pop("inertia_kg_m2"), b["mass"].pop("inertia_kg_m2")
    assert a == b


def test_degrees_become_radians_once(raw):
    config = parse_vehicle(raw)
    pitch = config.actuators.gimbal_pitch
    assert pitch.min_rad == pytest.approx(math.radians(-15.0))
    assert pitch.max_rad == pytest.approx(math.radians(15.0))
    assert pitch.rate_limit_rad_s == pytest.approx(10.472, abs=1e-3)  # 0.1 s / 60 deg
    assert pitch.quantization_rad == pytest.approx(math.radians(0.09))
    assert config.tvc.limit_rad == pytest.approx(math.radians(15.0))
    assert config.geometry.canard.leading_edge_sweep_rad == pytest.approx(math.atan(0.5), 1e-4)
    assert config.tvc.misalignment_rad == (0.0, 0.0)


def test_unknown_key_names_the_dotted_path(raw):
    raw["geometry"]["canard"]["span_m"] = 0.1
    line = only_problem(raw)
    assert line.startswith("geometry.canard.span_m: unknown key, allowed keys count, root_chord_m")
    assert line.endswith("got 0.1")


def test_unknown_key_in_a_list_element(raw):
    servo = raw["actuators"]["canards"]
    raw["actuators"]["canards"] = [copy.deepcopy(servo) for _ in range(4)]
    raw["actuators"]["canards"][3]["gain"] = 2
    assert only_problem(raw).startswith("actuators.canards[3].gain: unknown key")
    raw["actuators"]["canards"] = copy.deepcopy(servo)
    raw["actuators"]["canards"]["gain"] = 2
    assert only_problem(raw).startswith("actuators.canards.gain: unknown key")
    raw["actuators"]["canards"].pop("gain")
    raw["top_level_typo"] = 1
    assert only_problem(raw).startswith("top_level_typo: unknown key, allowed keys name,")


def test_negative_mass(raw):
    raw["mass"]["mass_kg"] = -2.0
    assert only_problem(raw) == "mass.mass_kg: out of range, allowed (0, 100], got -2.0"


def test_non_positive_definite_inertia(raw):
    raw["mass"]["inertia_kg_m2"]["ixy"] = 0.7  # |ixy| > sqrt(ixx iyy) = 0.507
    line = only_problem(raw)
    assert line.startswith("mass.inertia_kg_m2: tensor not positive definite")
    assert "allowed principal moments > 0" in line


def test_triangle_inequality(raw):
    raw["mass"]["inertia_kg_m2"].update(ixx=0.1, iyy=0.2, izz=0.5)  # 0.1 + 0.2 < 0.5
    line = only_problem(raw)
    assert line.startswith("mass.inertia_kg_m2: not a physical tensor")
    assert "ixx + iyy >= izz" in line and line.endswith("got (0.1, 0.2, 0.5)")
    raw["mass"]["inertia_kg_m2"].update(ixx=0.1, iyy=0.4, izz=0.5)  # equality: a flat plate
    parse_vehicle(raw)


def test_gimbal_limit_out_of_range(raw):
    raw["tvc"]["limit_deg"] = 45
    assert only_problem(raw) == "tvc.limit_deg: out of range, allowed (0, 30], got 45"
    raw["tvc"]["limit_deg"] = 0
    assert only_problem(raw) == "tvc.limit_deg: out of range, allowed (0, 30], got 0"


def test_servo_min_not_below_max(raw):
    raw["actuators"]["gimbal_yaw"] = copy.deepcopy(raw["actuators"]["gimbal_yaw"])
    raw["actuators"]["gimbal_yaw"].update(min_deg=10.0, max_deg=5.0)
    assert only_problem(raw) == (
        "actuators.gimbal_yaw.min_deg: min not below max, allowed < max_deg = 5, got 10.0"
    )
    raw["actuators"]["gimbal_yaw"].update(min_deg=2.0, max_deg=5.0)
    assert only_problem(raw).startswith("actuators.gimbal_yaw.min_deg: neutral (0) outside")


def test_servo_order_needs_its_parameters():
    base = {"rate_limit_deg_s": 600, "min_deg": -10, "max_deg": 10}
    with pytest.raises(ValueError):
        ServoConfig(order=2, time_constant_s=0.05, **base)
    loop = ServoConfig(order=2, natural_frequency_rad_s=40.0, damping_ratio=0.8, **base)
    assert loop.lag_time_constant_s == pytest.approx(2 * 0.8 / 40.0)
    lag = ServoConfig(order=1, time_constant_s=0.05, **base)
    assert lag.loop_damping_ratio == 0.7
    assert lag.loop_natural_frequency_rad_s == pytest.approx(28.0)
    assert (
        ServoConfig(
            order=1, time_constant_s=0.05, **{**base, "rate_limit_deg_s": None}
        ).rate_limit_rad_s
        == math.inf
    )


@pytest.mark.parametrize(
    ("section", "key", "value", "allowed"),
    [
        ("geometry", "nose_shape", "parabolic", "one of 'ogive', 'cone', 'ellipsoid'"),
        ("tvc", "order", "roll_pitch", "one of 'pitch_yaw', 'yaw_pitch'"),
        ("tvc", "limit_shape", "square", "one of 'box', 'cone'"),
        ("propulsion", "rotor_direction", 0, "one of -1, 1"),
    ],
)
def test_bad_enum_values(raw, section, key, value, allowed):
    raw[section][key] = value
    assert only_problem(raw) == (
        f"{section}.{key}: not an allowed value, allowed {allowed}, got {value!r}"
    )


def test_numbers_are_strict(raw):
    raw["mass"]["mass_kg"] = "2.8"
    raw["propulsion"]["thrust_expo"] = True
    raw["propulsion"]["battery"]["enabled"] = "no"
    raw["tvc"]["limit_deg"] = float("nan")
    problems = set(problems_of(raw))
    assert problems == {
        "mass.mass_kg: not a number, allowed (0, 100], got '2.8'",
        "propulsion.thrust_expo: not a number, allowed [0, 1], got True",
        "propulsion.battery.enabled: not a boolean, allowed true or false, got 'no'",
        "tvc.limit_deg: not a finite number, allowed (0, 30], got nan",
    }


def test_missing_key_and_vector_element(raw):
    del raw["propulsion"]["thrust_max_n"]
    raw["tvc"]["misalignment_deg"] = [0.0, 7.0]
    raw["mass"]["cg_station_m"] = [0.6, 0.0]
    problems = set(problems_of(raw))
    assert (
        "propulsion.thrust_max_n: required key missing, allowed (0, 1000], got nothing" in problems
    )
    assert "tvc.misalignment_deg[1]: out of range, allowed [-5, 5], got 7.0" in problems
    assert "mass.cg_station_m[2]: missing list element, allowed [-10, 10], got nothing" in problems


def test_placement_checks(raw):
    raw["mass"]["cg_station_m"] = [1.1, 0.0, 0.0]  # CG aft of the pivot at 1.05
    assert only_problem(raw) == (
        "tvc.pivot_station_m[0]: pivot not aft of the CG in the body, allowed "
        "(mass.cg_station_m[0] = 1.1, 1.2], got 1.05"
    )
    raw["mass"]["cg_station_m"] = [1.3, 0.0, 0.08]
    problems = problems_of(raw)
    assert (
        "mass.cg_station_m[0]: CG outside the body, allowed (0, geometry.body_length_m = 1.2), "
        "got 1.3" in problems
    )
    assert (
        "mass.cg_station_m[2]: outside the body radius, allowed [-0.05, 0.05], got 0.08" in problems
    )
    raw["mass"]["cg_station_m"] = [0.6, 0.0, 0.0]
    raw["geometry"]["canard"]["leading_edge_station_m"] = 1.15
    assert only_problem(raw).startswith("geometry.canard.leading_edge_station_m: canard root runs")


def test_one_error_lists_every_problem(raw, tmp_path):
    raw["mass"]["mass_kg"] = 0
    raw["tvc"]["limit_deg"] = 31
    raw["propulsion"]["spool_up_time_constant_s"] = -0.1
    raw["geometry"]["colour"] = "red"
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError) as info:
        VehicleConfig.from_yaml(path)
    message = str(info.value)
    assert isinstance(info.value, ValueError)
    assert message.startswith(f"{path}: invalid configuration (4 problems):")
    for key in (
        "mass.mass_kg",
        "tvc.limit_deg",
        "propulsion.spool_up_time_constant_s",
        "geometry.colour",
    ):
        assert re.search(rf"^  {re.escape(key)}: .*, allowed .*, got ", message, re.MULTILINE), key


def test_root_must_be_a_mapping():
    with pytest.raises(ConfigError, match=r"\(root\): not a mapping"):
        parse_vehicle([1, 2])


def test_models_are_frozen(raw):
    config = parse_vehicle(raw)
    with pytest.raises(ValueError):
        config.mass.mass_kg = 1.0  # pydantic raises ValidationError (a ValueError)


def test_docs_describe_every_field():
    text = DOCS.read_text()
    models = [getattr(schema, name) for name in schema.__all__ if name.endswith("Config")]
    for model in models:
        for field in model.model_fields:
            documented = re.search(rf"`(?:[\w.]+\.)?{field}`", text)
            assert documented, f"docs/vehicle.md does not describe {model.__name__}.{field}"
