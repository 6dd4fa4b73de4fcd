"""Env configuration: presets equal their YAML files; bad values name the key and the range."""

from __future__ import annotations

from pathlib import Path

import pytest

from tvc_gym.config.randomization import RANDOMIZATION_SETS, RandomizationConfig
from tvc_gym.config.reading import ConfigError
from tvc_gym.envs.config import load_env_config
from tvc_gym.envs.single import TvcEnv

CONFIGS = Path(__file__).resolve().parents[2] / "configs" / "env"


@pytest.mark.parametrize("name", ["attitude_tracking", "hover"])
def test_yaml_presets_equal_the_builtin_presets(name):
    assert load_env_config(CONFIGS / f"{name}.yaml") == load_env_config(name)


@pytest.mark.parametrize("name", ["train", "eval"])
def test_yaml_randomization_sets_equal_the_builtin_sets(name):
    from tvc_gym.config.reading import load_yaml

    parsed = RandomizationConfig.model_validate(load_yaml(CONFIGS / f"randomization_{name}.yaml"))
    assert parsed == RANDOMIZATION_SETS[name]


def test_partial_sections_merge_onto_the_task_defaults():
    config = load_env_config("hover", {"reward": {"alive": 2.0}})
    assert config.reward.alive == 2.0
    assert config.reward.attitude_axis_weights == (0.0, 1.0, 1.0)  # hover default kept
    assert config.max_episode_steps == 1000


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"reward": {"alive": -1.0}}, "reward.alive: out of range, allowed [0, 1000], got -1.0"),
        ({"reward": {"bonus": 1.0}}, "reward.bonus: unknown key"),
        ({"physics": {"substeps": 0}}, "physics.substeps: out of range, allowed [1, 100], got 0"),
        ({"observation": {"source": "gps"}}, "observation.source: not an allowed value"),
        ({"observation": {"fields": ["omega"]}}, "observation.fields: unknown field"),
        ({"action": {"mode": "thrust"}}, "action.mode: not an allowed value"),
        ({"randomization": "wild"}, "randomization: unknown randomization set"),
        ({"termination": {"min_airspeed_m_s": 70.0}}, "termination.min_airspeed_m_s: not below"),
        ({"task": {"reference": {"pulse_s": [2.0, 1.0]}}}, "task.reference.pulse_s: low above"),
        ({"task": {"operating_points": [{"airspeed_m_s": 40.0, "altitude_m": 100.0}]}},
         "task.operating_points[0]: no trim of vehicle 'tvc_av'"),
        ({"randomization": {"parameters": {"mass_kg": {"distribution": "normal", "mean": 1.0,
                                                        "std": 0.2}}}},
         "randomization.parameters.mass_kg: can give a non-positive total mass"),
        ({"randomization": {"parameters": {"wingspan_m": {"distribution": "uniform", "low": 0.9,
                                                           "high": 1.1}}}},
         "randomization.parameters.wingspan_m: unknown parameter"),
        ({"randomization": {"parameters": {"mass_kg": {"distribution": "uniform", "low": 0.9}}}},
         "randomization.parameters.mass_kg.high: required for uniform"),
        ({"randomization": {"parameters": {"inertia_zz_kg_m2": {
            "distribution": "uniform", "low": 1.0, "high": 1.5}}}},
         "can violate the triangle inequality"),
    ],
)  # fmt: skip
def test_bad_values_name_the_key(overrides, message):
    with pytest.raises(ConfigError) as err:
        TvcEnv("attitude_tracking", overrides=overrides)
    assert message in str(err.value), str(err.value)


def test_unknown_task_kind_and_preset():
    with pytest.raises(ConfigError, match="task.kind: required, allowed one of"):
        load_env_config({"task": {"kind": "loop"}})
    with pytest.raises(ValueError, match="unknown env preset 'hovr'"):
        load_env_config("hovr")


def test_field_not_available_from_source():
    with pytest.raises(ValueError, match="'gyro_rad_s' is not available from source 'true'"):
        TvcEnv("hover", overrides={"observation": {"source": "true", "fields": ["gyro_rad_s"]}})


def test_control_step_beyond_the_simulators_limit_is_a_config_error():
    # Regression (issue 27 row 12): dt_s 0.01 x 100 substeps passed validation and failed later
    # inside the Simulator; the config now rejects it with the allowed range.
    with pytest.raises(ConfigError) as err:
        load_env_config("attitude_tracking", {"physics": {"dt_s": 0.01, "substeps": 100}})
    assert err.value.problems == (
        "physics.substeps: control step too long, allowed substeps * dt_s <= 0.05 s "
        "(substeps <= 5 at this dt_s), got '100 * 0.01 s = 1 s'",
    )
    assert load_env_config("attitude_tracking", {"physics": {"dt_s": 0.01, "substeps": 5}})


OP = {"airspeed_m_s": 17.0, "altitude_m": 100.0}
GUST = {"start_s": 1.0, "amplitude_m_s": [1.0, 0.0, 0.0], "length_m": [10.0, 10.0, 10.0]}


@pytest.mark.parametrize(
    ("overrides", "problems"),
    [
        ({"task": {"operating_points": []}},
         ["task.operating_points: wrong length (0), allowed a list of 1-32, each a mapping"]),
        ({"task": {"operating_points": [OP] * 33}},
         ["task.operating_points: wrong length (33), allowed a list of 1-32, each a mapping"]),
        ({"task": {"operating_points": [{"airspeed_m_s": 17.0}]}},
         ["task.operating_points[0].altitude_m: required key missing"]),
        ({"task": {"operating_points": [OP, {**OP, "airspeed_m_s": -1.0}]}},
         ["task.operating_points[1].airspeed_m_s: out of range"]),
        ({"wind": {"gusts": [GUST] * 17}},
         ["wind.gusts: wrong length (17), allowed a list of up to 16, each a mapping"]),
        ({"wind": {"gusts": [GUST, {**GUST, "start_s": -1.0}]}},
         ["wind.gusts[1].start_s: out of range"]),
    ],
)  # fmt: skip
def test_bounded_lists_state_their_real_bounds_one_problem_each(overrides, problems):
    # Regression (issue 27 row 7): "wrong length, allowed a list of 2" for lists of 1-32 and
    # <= 16, and a bad element also reported as a false "wrong length".
    with pytest.raises(ConfigError) as err:
        load_env_config("attitude_tracking", overrides)
    assert len(err.value.problems) == len(problems), err.value.problems
    for line, start in zip(err.value.problems, problems, strict=True):
        assert line.startswith(start), line
