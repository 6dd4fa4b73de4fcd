"""Named scenarios: the suites they build, and bad input named."""

from __future__ import annotations

import pytest

from tvc_gym.evaluation.scenarios import SCENARIO_KINDS, scenario_overrides, scenario_suite


def test_step_scenario_suite():
    suite = scenario_suite("attitude_tracking", "step_yaw", 6, seed=7,
                           overrides={"observation": {"source": "true"}})  # fmt: skip
    assert suite.env == "TvcGym/AttitudeTracking-v0"
    (scenario,) = suite.scenarios
    assert (scenario.name, scenario.episodes, scenario.seed) == ("step_yaw", 6, 7)
    overrides = scenario.env_overrides()
    assert overrides["task"]["reference"]["amplitude_deg"] == [0.0, 0.0, 8.0]
    assert overrides["observation"] == {"source": "true"}
    # Steps under half the largest amplitude are left out; 0.5 deg settling floor.
    assert suite.metrics.min_step_deg == 4.0
    assert suite.metrics.settling_floor_deg == 0.5


def test_turbulence_forces_moderate_dryden():
    randomization = scenario_overrides("turbulence", vehicle="tvc_av")["randomization"]
    assert randomization["wind"]["turbulence_models"] == {"dryden": 1.0}
    assert randomization["wind"]["intensities"] == {"moderate": 1.0}
    suite = scenario_suite("hover", "turbulence", 2)
    assert suite.env == "TvcGym/Hover-v0"
    assert suite.metrics.settling_floor_deg == 1.0  # the engine's default off the step scenarios


def test_bad_input_is_named():
    assert "nominal" in SCENARIO_KINDS
    with pytest.raises(ValueError, match="scenario kind must be one of .* got 'gale'"):
        scenario_overrides("gale")
    with pytest.raises(ValueError, match="task must be one of .* got 'loop'"):
        scenario_suite("loop")
    with pytest.raises(ValueError, match="overrides: task set by the 'step_roll' scenario"):
        scenario_suite("attitude_tracking", "step_roll", overrides={"task": {}})
