"""Benchmark engine: seeded scenario suites, identical episodes for every agent, metrics, reports.

``docs/benchmark.md`` documents the suite files, the metrics and their definitions, and the
outputs. Modules: ``suite`` (configuration), ``runner`` (episodes), ``metrics`` (per episode and
bootstrap aggregates), ``report`` (markdown, JSON, CSV), ``plots`` (matplotlib), ``recording``
(rerun), ``agents`` (agent specs), ``run`` (the whole suite).
"""

from tvc_gym.evaluation.engine import BenchmarkResult, run_suite
from tvc_gym.evaluation.registry import AgentError, AgentSpec, resolve_agents
from tvc_gym.evaluation.suite import SuiteConfig, flag_suite, load_suite

__all__ = [
    "AgentError",
    "AgentSpec",
    "BenchmarkResult",
    "SuiteConfig",
    "flag_suite",
    "load_suite",
    "resolve_agents",
    "run_suite",
]
