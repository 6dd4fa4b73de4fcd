"""The benchmark engine: seeded scenario suites, the same episodes for every agent, metrics.

``docs/benchmark.md`` documents the suite files, the metrics and their definitions, and the
outputs. Modules: ``suite`` (configuration), ``scenarios`` (the named scenarios of the
baselines), ``rollouts`` (episodes), ``metrics`` (per episode and bootstrap aggregates),
``report`` (markdown, JSON, CSV), ``plots`` (matplotlib), ``recording`` (rerun), ``registry``
(agent factories by name), ``engine`` (the whole suite), ``cli`` (the command line).

The engine takes controllers as factories (``AgentSpec(name, env -> controller)``) and never
imports a controller package; ``tvc_gym.agents.registry`` registers the project's names.
"""

from tvc_gym.evaluation.engine import BenchmarkResult, run_suite
from tvc_gym.evaluation.registry import (
    AgentError,
    AgentSpec,
    register_agent,
    register_model_loader,
    resolve_agents,
)
from tvc_gym.evaluation.suite import SuiteConfig, flag_suite, load_suite

__all__ = [
    "AgentError",
    "AgentSpec",
    "BenchmarkResult",
    "SuiteConfig",
    "flag_suite",
    "load_suite",
    "register_agent",
    "register_model_loader",
    "resolve_agents",
    "run_suite",
]
