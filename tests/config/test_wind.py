"""WindConfig: YAML loading, defaults, derived values and error messages."""

from __future__ import annotations

import math

import pytest

from tvc_gym.config.reading import ConfigError
from tvc_gym.config.wind import WindConfig, parse_wind

YAML = """
ground_altitude_m: 12.5
steady: {speed_m_s: {value: 4, source: "site anemometer"}, direction_from_deg: 270}
shear: {w20_m_s: 6.0, flight_phase: C}
gusts:
  - {start_s: 2.0, amplitude_m_s: [3.5, 0, 3.0], length_m: [120, 120, 80], frame: ned}
turbulence:
  model: von_karman
  spec: MIL-HDBK-1797
  intensity: 1.2e1
  scale_length_m: [100, 50, 25]
  airspeed_min_m_s: 2
"""


def test_yaml_round_trip(tmp_path):
    path = tmp_path / "wind.yaml"
    path.write_text(YAML)
    config = WindConfig.from_yaml(path)
    assert config.ground_altitude_m == 12.5
    assert config.steady.velocity_ned_m_s == pytest.approx((0.0, 4.0, 0.0), abs=1e-12)  # from W
    assert config.shear.flight_phase == "C"
    assert config.gusts[0].frame == "ned" and config.gusts[0].length_m == (120, 120, 80)
    t = config.turbulence
    assert (t.model, t.spec, t.w20_m_s, t.severity) == ("von_karman", "MIL-HDBK-1797", 12.0, 3)
    assert t.scale_length_m == (100, 50, 25)
    assert config.provenance == {"steady.speed_m_s": "site anemometer"}


def test_defaults_are_still_air():
    for config in (parse_wind(None), parse_wind({}), WindConfig()):
        assert config.turbulence.model == "none"
        assert config.steady.velocity_ned_m_s == (0.0, 0.0, 0.0)
        assert config.shear is None and config.gusts == ()
    t = parse_wind({"turbulence": {"model": "dryden", "intensity": "severe"}}).turbulence
    assert t.w20_m_s == pytest.approx(45 * 1852 / 3600) and t.severity == 6
    assert t.airspeed_min_m_s == 3.0 and t.rates and t.direction_from_rad is None
    assert parse_wind({"turbulence": {"direction_from_deg": 90}}).turbulence.direction_from_rad == (
        pytest.approx(math.pi / 2)
    )


def problems(data, prefix=""):
    with pytest.raises(ConfigError) as info:
        parse_wind(data, prefix=prefix)
    return info.value.problems


def test_errors_name_the_key_and_the_allowed_range():
    lines = problems(
        {
            "steady": {"speed_m_s": -1.0},
            "turbulence": {"model": "gale", "intensity": "extreme", "wingspan_m": 0.0,
                           "colour": "grey"},
            "gusts": [{"amplitude_m_s": [1, 2], "length_m": [1, 1, 0]}],
        },
        prefix="wind",
    )  # fmt: skip
    text = "\n".join(lines)
    assert "wind.steady.speed_m_s: out of range, allowed [0, 100], got -1.0" in text
    assert "wind.turbulence.model: not an allowed value, allowed one of 'none'" in text
    assert "wind.turbulence.intensity: not an allowed value, allowed 'light', 'moderate', " in text
    assert "wind.turbulence.wingspan_m: out of range, allowed (0, 100], got 0.0" in text
    assert "wind.turbulence.colour: unknown key" in text
    assert "wind.gusts[0].amplitude_m_s[2]: missing list element" in text
    assert "wind.gusts[0].length_m[2]: out of range, allowed (0, 100000], got 0" in text
    assert len(lines) == 7


def test_intensity_number_range_and_type():
    assert (
        "turbulence.intensity: out of range, allowed 'light'"
        in problems({"turbulence": {"intensity": 60.0}})[0]
    )
    assert "turbulence.intensity" in problems({"turbulence": {"intensity": True}})[0]
    assert (
        "turbulence.severity_index: out of range, allowed [1, 7], got 8"
        in problems({"turbulence": {"severity_index": 8}})[0]
    )


def test_steady_wind_takes_one_form_only():
    (line,) = problems({"steady": {"speed_m_s": 2.0, "ned_m_s": [1, 0, 0]}})
    assert line.startswith("steady.ned_m_s: give either ned_m_s or speed/direction/down")


def test_not_a_mapping(tmp_path):
    assert problems([1, 2], prefix="wind") == (
        "wind: not a mapping, allowed a wind mapping, got [1, 2]",
    )
    path = tmp_path / "w.yaml"
    path.write_text("turbulence: {model: dryden, model: none}\n")
    with pytest.raises(ConfigError, match="duplicate key"):
        WindConfig.from_yaml(path)
