"""Agent registry of the engine: factories by name, errors that name the agent, no agents import."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from tvc_gym.evaluation.registry import (
    AgentError,
    AgentSpec,
    ZeroAgent,
    agent_names,
    parse_agent,
    register_agent,
    resolve_agents,
)


class _Env:
    """The one attribute the built-in factories read."""

    class single_action_space:  # noqa: N801
        shape = (4,)


def _factory(env):
    return ZeroAgent(env.single_action_space.shape[0])


def test_register_and_resolve():
    register_agent("test_registry_zero", _factory, "a zero agent for this test")
    register_agent("test_registry_zero", _factory)  # the same factory again: nothing happens
    assert agent_names()["test_registry_zero"] == "a zero agent for this test"
    (spec,) = resolve_agents(["test_registry_zero"])
    controller = spec.build(_Env())
    assert controller.act(np.zeros((3, 7))).shape == (3, 4)
    assert list(agent_names())[:2] == ["zero", "random"]
    # Specs and parsed names mix; labels stay distinct.
    mixed = resolve_agents(["zero", AgentSpec("mine", _factory)])
    assert [a.name for a in mixed] == ["zero", "mine"]
    with pytest.raises(AgentError, match="duplicate agent labels: zero"):
        resolve_agents(["zero", AgentSpec("zero", _factory)])


def test_register_rejects_bad_input():
    with pytest.raises(ValueError, match="agent name '1abc'"):
        register_agent("1abc", _factory)
    with pytest.raises(ValueError, match="factory must be callable"):
        register_agent("test_registry_bad", "not callable")
    with pytest.raises(ValueError, match="'zero' is already registered"):
        register_agent("zero", _factory)


def test_build_error_names_the_agent():
    def needs_missing_module(env):
        import tvc_gym_no_such_module  # noqa: F401

    spec = AgentSpec("broken", needs_missing_module)
    with pytest.raises(AgentError, match="agent 'broken' cannot be built.*tvc_gym_no_such_module"):
        spec.build(_Env())


def test_model_spec_label_checks(tmp_path):
    model = tmp_path / "model.zip"
    model.write_bytes(b"")
    with pytest.raises(AgentError, match="registered agent name"):
        parse_agent(f"zero={model}")
    with pytest.raises(AgentError, match="agent label '9x'"):
        parse_agent(f"9x={model}")


def test_engine_never_imports_agents():
    """Importing the engine and its CLI loads no ``tvc_gym.agents`` module, and without the
    agents' registration ``pid`` is an unknown name (the engine knows only what is registered)."""
    code = (
        "import sys\n"
        "import tvc_gym.evaluation, tvc_gym.evaluation.cli, tvc_gym.evaluation.scenarios\n"
        "from tvc_gym.evaluation import AgentError, resolve_agents\n"
        "assert not [m for m in sys.modules if m.startswith('tvc_gym.agents')]\n"
        "try:\n"
        "    resolve_agents(['pid'])\n"
        "except AgentError as exc:\n"
        "    assert 'unknown agent' in str(exc)\n"
        "else:\n"
        "    raise SystemExit('pid resolved without tvc_gym.agents.registry')\n"
        "import tvc_gym.agents.registry\n"
        "assert [a.name for a in resolve_agents(['pid', 'lqr'])] == ['pid', 'lqr']\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
