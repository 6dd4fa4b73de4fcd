"""Run a benchmark suite: every agent on every scenario's identical episodes, then the outputs.

>>> from tvc_gym.evaluation import AgentSpec, load_suite, run_suite
>>> from tvc_gym.agents.pid import PIDController
>>> suite = load_suite("configs/benchmark/default.yaml")
>>> result = run_suite(suite, [AgentSpec("pid", PIDController.from_env)])
>>> print(result.table())

Agents are factories, ``env -> controller`` (``AgentSpec``); names such as ``"pid"`` resolve
through ``tvc_gym.evaluation.registry`` once the package that owns them registered them
(``import tvc_gym.agents.registry``). The engine itself never imports a controller package.

One vector env per scenario (``episodes`` rows) serves every agent: ``run_agent`` resets it with
the scenario's seed before each agent, which restarts every row's episode stream, so the agents
face the same episodes (``tvc_gym.evaluation.rollouts``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tvc_gym.evaluation.metrics import aggregate, episode_metrics
from tvc_gym.evaluation.registry import AgentSpec
from tvc_gym.evaluation.report import markdown_table, to_json, write_csv, write_json
from tvc_gym.evaluation.rollouts import EpisodeBatch, make_scenario_env, run_agent
from tvc_gym.evaluation.suite import SuiteConfig

__all__ = ["BenchmarkResult", "run_suite"]


@dataclass
class BenchmarkResult:
    """Rows (one per agent and scenario), the recorded batches and the rollouts to save."""

    suite: SuiteConfig
    agents: list[str]
    rows: list[dict[str, Any]] = field(default_factory=list)
    batches: dict[str, dict[str, EpisodeBatch]] = field(default_factory=dict)  # scenario, agent
    rollouts: dict[str, Any] = field(default_factory=dict)  # agent -> Rollout
    wall_s: dict[str, float] = field(default_factory=dict)  # agent -> seconds (not in JSON)

    def table(self) -> str:
        """Markdown table of the rows."""
        return markdown_table(self.rows)

    def document(self) -> dict[str, Any]:
        """The JSON document (``tvc_gym.evaluation.report``)."""
        return to_json(self.rows, self.suite, self.agents)

    def write(
        self, json_path: str | Path | None = None, csv_path: str | Path | None = None,
        plots_dir: str | Path | None = None, rerun_path: str | Path | None = None,
    ) -> list[Path]:  # fmt: skip
        """Write the requested outputs; returns the written paths."""
        written = []
        if json_path is not None:
            written.append(write_json(json_path, self.document()))
        if csv_path is not None:
            written.append(write_csv(csv_path, self.rows))
        if plots_dir is not None:
            from tvc_gym.evaluation.plots import plot_metric_bars, plot_step_responses

            plots = Path(plots_dir)
            confidence = self.suite.metrics.confidence
            for scenario, batches in self.batches.items():
                if self.suite.step_plot_episodes:
                    written.append(plot_step_responses(
                        batches, plots / f"step_{scenario}.png", self.suite.step_plot_episodes
                    ))  # fmt: skip
                written.append(plot_metric_bars(
                    self.rows, scenario, plots / f"metrics_{scenario}.png", confidence=confidence
                ))  # fmt: skip
        if rerun_path is not None and self.rollouts:
            from tvc_gym.evaluation.recording import save_recordings

            written.append(save_recordings(rerun_path, self.rollouts, self.suite.record_episodes))
        return written


def run_suite(
    suite: SuiteConfig,
    agents: Sequence[AgentSpec],
    *,
    record: bool = False,
    log: Callable[[str], None] | None = None,
) -> BenchmarkResult:
    """Evaluate ``agents`` on every scenario of ``suite``.

    Args:
        suite: The suite.
        agents: Agent specs, each a label and an ``env -> controller`` factory
            (``AgentSpec``; ``resolve_agents`` parses names and ``NAME=model.zip``).
        record: Record the first scenario's episodes for rerun (``BenchmarkResult.rollouts``).
        log: Progress messages (e.g. ``print`` to stderr); None: silent.

    Raises:
        AgentError: If an agent cannot be built (missing module, incompatible model).
        ValueError: If the suite's env id is not registered.
    """
    result = BenchmarkResult(suite=suite, agents=[a.name for a in agents])
    for index, scenario in enumerate(suite.scenarios):
        env = make_scenario_env(suite.env, scenario.episodes, scenario.env_overrides(),
                                suite.env_config)  # fmt: skip
        result.batches[scenario.name] = {}
        try:
            # Build every controller before flying any: a missing module fails fast.
            controllers = {spec.name: spec.build(env) for spec in agents}
            for spec in agents:
                controller = controllers[spec.name]
                hook = None
                if record and index == 0:
                    from tvc_gym.evaluation.recording import EpisodeRecorder

                    hook = EpisodeRecorder(env, spec.name)
                start = time.perf_counter()
                batch = run_agent(env, controller, seed=scenario.seed, agent_name=spec.name,
                                  scenario=scenario.name, on_step=hook)  # fmt: skip
                elapsed = time.perf_counter() - start
                result.wall_s[spec.name] = result.wall_s.get(spec.name, 0.0) + elapsed
                if hook is not None:
                    result.rollouts[spec.name] = hook.rollout()
                result.batches[scenario.name][spec.name] = batch
                per_episode = episode_metrics(batch, suite.metrics)
                row: dict[str, Any] = {
                    "agent": spec.name,
                    "scenario": scenario.name,
                    "episodes": batch.num_episodes,
                }
                row.update(aggregate(per_episode, suite.metrics))
                reasons: dict[str, int] = {}
                for reason in batch.reasons[batch.failed]:
                    reasons[str(reason)] = reasons.get(str(reason), 0) + 1
                row["failure_reasons"] = dict(sorted(reasons.items()))
                statistics = getattr(controller, "solver_statistics", None)
                if callable(statistics):  # optimizing controllers (mpc): solves, failures, times
                    row["solver"] = statistics()
                result.rows.append(row)
                if log is not None:
                    log(f"{scenario.name}: {spec.name} done in {elapsed:.1f} s "
                        f"({batch.num_episodes} episodes)")  # fmt: skip
        finally:
            env.close()
    return result
