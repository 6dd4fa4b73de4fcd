"""scripts/evaluate.py end to end on tiny budgets; identical episodes; bad suites and agents."""

from __future__ import annotations

import importlib.util
import json
import sys

import gymnasium as gym
import numpy as np
import pytest

import tvc_gym  # noqa: F401  (registers the ids)
from tests.scripts._scripts import load_script
from tvc_gym.config.reading import ConfigError
from tvc_gym.evaluation.registry import AgentError, RandomAgent, ZeroAgent, resolve_agents
from tvc_gym.evaluation.rollouts import run_agent
from tvc_gym.evaluation.suite import load_suite

main = load_script("evaluate").main

HAS_PID = importlib.util.find_spec("tvc_gym.agents.pid") is not None
SECOND = "pid" if HAS_PID else "random"


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    """Two agents, two episodes, every output; run twice for the determinism check."""
    out = tmp_path_factory.mktemp("eval")
    args = ["--agents", "zero", SECOND, "--episodes", "2", "--seed", "5", "--quiet"]
    first = main([*args, "--json", str(out / "a.json"), "--csv", str(out / "a.csv"),
                  "--plots", str(out / "plots"), "--rerun", str(out / "a.rrd")])  # fmt: skip
    second = main([*args, "--json", str(out / "b.json")])
    assert first == 0 and second == 0
    return out


def test_outputs(outputs, capsys):
    doc = json.loads((outputs / "a.json").read_text())
    rows = doc["results"]
    assert [(r["agent"], r["scenario"]) for r in rows] == [("zero", "none_none"),
                                                         (SECOND, "none_none")]  # fmt: skip
    for row in rows:
        assert row["episodes"] == 2
        assert 0.0 <= row["failure_rate"] <= 1.0
        assert row["rms_attitude_error_deg"] > 0.0
        assert len(row["rms_attitude_error_deg_ci"]) == 2
    # Holding the trim action (zero) diverges on every seeded episode (open-loop unstable).
    assert rows[0]["failure_rate"] == 1.0
    csv_lines = (outputs / "a.csv").read_text().strip().splitlines()
    assert len(csv_lines) == 3 and csv_lines[0].startswith("agent,scenario,episodes,failure_rate")
    assert (outputs / "plots" / "step_none_none.png").stat().st_size > 10_000
    assert (outputs / "plots" / "metrics_none_none.png").stat().st_size > 10_000
    assert (outputs / "a.rrd").stat().st_size > 10_000


def test_deterministic(outputs):
    """The same command twice gives the same JSON, byte for byte."""
    assert (outputs / "a.json").read_bytes() == (outputs / "b.json").read_bytes()


def test_identical_episodes_and_true_error():
    """Agents meet the same episodes; the runner's error equals the env's own (source true).

    The runner recomputes the error with scipy's rotation vector from the true quaternion; the env
    computes it in its kernel: agreement to float32 rounding of the observation (1e-6 rad).
    """
    env = gym.make_vec(
        "TvcGym/AttitudeTracking-v0",
        num_envs=3,
        overrides={"observation": {"source": "true"}, "randomization": "train"},
    )
    layout = env.unwrapped.observation_layout
    seen = []

    def hook(step):
        if step["done"] is None or not step["done"].any():
            seen.append((step["obs"][:, layout["attitude_error_rad"]].copy(), step["k"]))

    a = run_agent(env, ZeroAgent(4), seed=11, on_step=hook)
    b = run_agent(env, RandomAgent(4, seed=1), seed=11)
    np.testing.assert_array_equal(a.reference_rad, b.reference_rad)
    np.testing.assert_array_equal(a.error_rad[0], b.error_rad[0])
    np.testing.assert_array_equal(a.reference_rows, b.reference_rows)
    for obs_error, k in seen[:200]:
        alive = k <= a.lengths
        np.testing.assert_allclose(a.error_rad[k][alive], obs_error[alive], atol=1e-6)
    env.close()


def test_bad_suite(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "env: TvcGym/AttitudeTracking-v0\n"
        "scenarios:\n"
        "  - {name: a, episode: 4, wind: gale}\n"
        "  - {name: a}\n"
    )
    with pytest.raises(ConfigError) as info:
        load_suite(bad)
    text = str(info.value)
    assert "scenarios[0].episode: unknown key" in text
    assert "scenarios[0].wind: not an allowed value" in text and "'gale'" in text
    assert main(["--agents", "zero", "--suite", str(bad)]) == 2
    assert "unknown key" in capsys.readouterr().err
    assert main(["--agents", "zero", "--suite", str(bad), "--episodes", "3"]) == 2


def test_bad_agents(tmp_path, capsys):
    with pytest.raises(AgentError, match="unknown agent 'pdi'"):
        resolve_agents(["pdi"])
    with pytest.raises(AgentError, match="not found"):
        resolve_agents([f"ppo={tmp_path / 'missing.zip'}"])
    with pytest.raises(AgentError, match="duplicate"):
        resolve_agents(["zero", "zero"])
    assert main(["--agents", "nope", "--episodes", "1"]) == 2
    assert "unknown agent" in capsys.readouterr().err


def test_missing_controller_module_is_clear(capsys, monkeypatch):
    """A controller whose module cannot be imported stops before any episode, naming it."""
    monkeypatch.setitem(
        sys.modules, "tvc_gym.agents.lqr", None
    )  # `import tvc_gym.agents.lqr` fails
    assert main(["--agents", "zero", "lqr", "--episodes", "1", "--quiet"]) == 2
    assert "tvc_gym.agents.lqr" in capsys.readouterr().err


def test_unknown_env_id_is_named(capsys):
    assert main(["--agents", "zero", "--env", "TvcGym/Nope-v0", "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert "env: env id 'TvcGym/Nope-v0' not registered" in err
    assert "TvcGym/Hover-v0" in err


def test_suite_env_id_and_overrides_are_checked_before_any_episode(tmp_path, capsys):
    # Regression (issue 27 row 9): a misspelled env id in a suite failed at run time without the
    # file; a typo in a scenario's overrides failed after earlier scenarios had run.
    bad = tmp_path / "typo.yaml"
    bad.write_text("env: TvcGym/AttitudeTrackin-v0\nscenarios:\n  - {name: a, episodes: 1}\n")
    assert main(["--agents", "zero", "--suite", str(bad), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "env: env id 'TvcGym/AttitudeTrackin-v0' not registered" in err
    bad.write_text(
        "env: TvcGym/AttitudeTracking-v0\nscenarios:\n  - {name: fine, episodes: 1}\n"
        "  - {name: b, episodes: 1, overrides: {wind: {turbulence: {intensty: severe}}}}\n"
    )
    with pytest.raises(ConfigError) as info:
        load_suite(bad)
    assert info.value.origin == str(bad)
    assert info.value.problems[0].startswith(
        "scenarios[1].overrides.wind.turbulence.intensty: unknown key"
    )
