"""SB3 callbacks of ``scripts/train.py``: evaluation (best model kept), checkpoints, progress, CSV.

- ``EvaluationCallback`` every ``every_steps`` env steps flies the current deterministic policy on
  fixed eval seeds with the benchmark runner (``tvc_gym.evaluation.rollouts.run_agent``, the same
  episodes each time), behind a frozen copy of the training ``VecNormalize`` statistics; it keeps
  the best model in ``best/`` (``best_by="failure_rate"``: the lowest failure rate, ties broken by
  the higher mean return; ``"return"``: the highest mean return) and appends a row to
  ``metrics.csv``; with ``record_every`` it also writes the evaluation episodes to a rerun file.
- ``CheckpointCallback`` saves ``checkpoints/step_<n>/`` (model, normalization, replay buffer,
  ``state.json``) and keeps the latest ``keep``.
- ``ProgressCallback`` draws a one-line progress bar on stderr (steps, steps/s, ETA, last eval).
"""

from __future__ import annotations

import csv
import json
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from tvc_gym.config.reading import file_sha256
from tvc_gym.evaluation.metrics import episode_metrics
from tvc_gym.evaluation.rollouts import run_agent
from tvc_gym.evaluation.suite import MetricSettings

__all__ = [
    "CSV_COLUMNS",
    "CheckpointCallback",
    "EvaluationCallback",
    "ProgressCallback",
    "TimingCallback",
    "is_better",
    "observation_metadata",
    "intact_checkpoint",
    "save_model_dir",
    "truncate_metrics",
    "verify_checkpoint",
]

CSV_COLUMNS = (
    "timesteps", "wall_s", "steps_per_s", "train_return_mean", "train_length_mean",
    "eval_return_mean", "eval_failure_rate", "eval_rms_attitude_error_deg", "best",
)  # fmt: skip
"""Columns of ``metrics.csv`` (one row per evaluation)."""


def observation_metadata(env: Any) -> dict[str, Any] | None:
    """``{"source", "fields"}`` of a tvc-gym env's observation (None for other envs).

    Recorded in ``model.json`` so that ``tvc_gym.agents.policy.load_policy`` can feed a model the
    fields it was trained on from an env that observes more (the benchmark's default layout).
    """
    inner = getattr(env, "unwrapped", env)
    layout, config = getattr(inner, "observation_layout", None), getattr(inner, "config", None)
    if layout is None or config is None:
        return None
    return {"source": config.observation.source, "fields": list(layout.names)}


def save_model_dir(
    directory: Path, model: Any, algorithm: str, env_id: str,
    observation: dict[str, Any] | None = None, **extra: Any,
) -> None:  # fmt: skip
    """Save ``model.zip``, ``vecnormalize.pkl`` and ``model.json`` into ``directory``.

    ``observation`` (``observation_metadata`` of the training env) goes into ``model.json``.
    """
    directory.mkdir(parents=True, exist_ok=True)
    model.save(directory / "model.zip")
    venv = model.get_env()
    normalized = venv is not None and hasattr(venv, "obs_rms")
    normalization: dict[str, Any] = {"file": None, "observations": False}
    if normalized:
        venv.save(str(directory / "vecnormalize.pkl"))
        normalization = {
            "file": "vecnormalize.pkl",
            "observations": bool(getattr(venv, "norm_obs", False)),
            "sha256": file_sha256(directory / "vecnormalize.pkl"),  # checked by load_policy
        }
    meta = {
        "algorithm": algorithm, "library": "stable-baselines3", "env": env_id,
        "timesteps": int(model.num_timesteps),
        "observation_shape": list(model.observation_space.shape),
        "normalization": normalization,
        **extra,
    }  # fmt: skip
    if observation is not None:
        meta["observation"] = observation
    (directory / "model.json").write_text(json.dumps(meta, indent=2) + "\n")


def is_better(
    failure_rate: float, mean_return: float, best_failure_rate: float, best_return: float,
    best_by: str = "failure_rate",
) -> bool:  # fmt: skip
    """Whether an evaluation beats the best so far.

    ``"failure_rate"``: a lower failure rate wins, an equal one (to 1e-9) needs a higher mean
    return; ``"return"``: a higher mean return wins, whatever the failures. A best with an
    infinite failure rate (none yet, or a run resumed from before ``best_by`` existed) is beaten
    by any evaluation with a higher return or a finite failure rate.
    """
    if best_by == "return":
        return mean_return > best_return
    if failure_rate < best_failure_rate - 1e-9:
        return True
    return abs(failure_rate - best_failure_rate) <= 1e-9 and mean_return > best_return


class _FrozenNormalizedPolicy:
    """The training model behind a snapshot of the observation normalization (evaluation)."""

    def __init__(self, model: Any, normalizer: Any | None, integrator: Any | None = None,
                 privileged: Any | None = None) -> None:  # fmt: skip
        self.model = model
        self.normalizer = normalizer
        self.integrator = integrator
        self.privileged = privileged

    def reset(self, num_envs: int, info: Any = None) -> None:
        """Zero the integrals (if augmented); otherwise stateless."""
        if self.integrator is not None:
            self.integrator.reset(num_envs)

    def act(self, observation: np.ndarray, info: Any = None) -> np.ndarray:
        """Deterministic actions for raw observations."""
        from tvc_gym.training.augment import policy_inputs

        obs = policy_inputs(observation, self.integrator, self.privileged, self.normalizer)
        action, _ = self.model.predict(obs, deterministic=True)
        return np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)


class EvaluationCallback(BaseCallback):
    """Periodic evaluation on fixed seeds (module docstring).

    Args:
        eval_env: The evaluation vector env (gymnasium, ``episodes`` rows).
        run_dir: The run directory (``best/``, ``metrics.csv``, ``recordings/``).
        every_steps: Env steps between evaluations (all rows counted).
        seed: Row 0's seed.
        algorithm: Recorded in ``best/model.json``.
        env_id: Recorded in ``best/model.json``.
        record_every: Write a rerun file every n-th evaluation (0: never).
        record_episodes: Episodes per rerun file.
        best_return: Mean return of the best model so far (resume).
        evaluations: Evaluations done so far (resume).
        start_wall_s: Wall-clock of earlier sessions (resume).
        best_by: ``"failure_rate"`` (fewest failures, then return) or ``"return"``.
        best_failure_rate: Failure rate of the best model so far (resume).
        augment: The recipe's ``IntegralSpec`` (``tvc_gym.training.augment``) or None; recorded
            in ``model.json`` and applied to the evaluation's observations.
        privileged: The training env's ``PrivilegedSpec`` (``tvc_gym.training.privileged``) or
            None; recorded in ``model.json`` (``critic``); the actor is flown alone.
    """

    def __init__(
        self, eval_env: Any, run_dir: Path, every_steps: int, seed: int, algorithm: str,
        env_id: str, record_every: int = 0, record_episodes: int = 1,
        best_return: float = -np.inf, evaluations: int = 0, start_wall_s: float = 0.0,
        best_by: str = "failure_rate", best_failure_rate: float = np.inf,
        augment: Any | None = None, privileged: Any | None = None,
    ) -> None:  # fmt: skip
        if best_by not in ("failure_rate", "return"):
            raise ValueError(f"best_by must be 'failure_rate' or 'return', got {best_by!r}")
        super().__init__()
        self.eval_env = eval_env
        self.run_dir = Path(run_dir)
        self.every_steps = int(every_steps)
        self.seed = int(seed)
        self.algorithm = algorithm
        self.env_id = env_id
        self.observation = observation_metadata(eval_env)
        self.augment = augment
        self.privileged = privileged
        self.meta_extra: dict[str, Any] = {}
        if augment is not None:
            self.meta_extra["augment"] = augment.to_json()
        if privileged is not None:
            self.meta_extra["critic"] = privileged.to_json()
        self.record_every = int(record_every)
        self.record_episodes = int(record_episodes)
        self.best_return = float(best_return)
        self.best_by = best_by
        self.best_failure_rate = float(best_failure_rate)
        self.evaluations = int(evaluations)
        self.last: dict[str, float] = {}
        self._next = 0
        self._start = time.perf_counter() - start_wall_s
        self._start_steps = 0

    def _on_training_start(self) -> None:
        steps = self.num_timesteps
        self._start_steps = steps
        self._tick = time.perf_counter()
        if self.every_steps > 0:
            self._next = (steps // self.every_steps + 1) * self.every_steps

    def _on_step(self) -> bool:
        if self.every_steps > 0 and self.num_timesteps >= self._next:
            while self._next <= self.num_timesteps:
                self._next += self.every_steps
            self.evaluate()
        return True

    def evaluate(self) -> dict[str, float]:
        """Run the evaluation now; returns the row written to ``metrics.csv``."""
        started = time.perf_counter()
        try:
            return self._evaluate()
        finally:
            self.seconds = getattr(self, "seconds", 0.0) + time.perf_counter() - started

    def _evaluate(self) -> dict[str, float]:
        venv = self.model.get_env()
        stats = _Stats(venv) if hasattr(venv, "obs_rms") else None
        integrator = None
        if self.augment is not None:
            from tvc_gym.training.augment import Integrator

            layout = getattr(self.eval_env, "unwrapped", self.eval_env).observation_layout
            integrator = Integrator.for_layout(self.augment, layout)
        agent = _FrozenNormalizedPolicy(self.model, stats, integrator, self.privileged)
        hook = None
        self.evaluations += 1
        if self.record_every and self.evaluations % self.record_every == 0:
            from tvc_gym.evaluation.recording import EpisodeRecorder

            hook = EpisodeRecorder(self.eval_env, self.algorithm)
        batch = run_agent(self.eval_env, agent, seed=self.seed, agent_name=self.algorithm,
                          scenario="eval", on_step=hook)  # fmt: skip
        metrics = episode_metrics(batch, MetricSettings())
        mean_return = float(np.mean(metrics["episode_return"]))
        failure_rate = float(np.mean(metrics["failed"]))
        best = is_better(failure_rate, mean_return, self.best_failure_rate, self.best_return,
                         self.best_by)  # fmt: skip
        if best:
            self.best_return = mean_return
            self.best_failure_rate = failure_rate
            save_model_dir(
                self.run_dir / "best", self.model, self.algorithm, self.env_id,
                self.observation, eval_return_mean=mean_return, eval_failure_rate=failure_rate,
                **self.meta_extra,
            )  # fmt: skip
        if hook is not None:
            from tvc_gym.evaluation.recording import save_recordings

            path = self.run_dir / "recordings" / f"eval_{self.num_timesteps:010d}.rrd"
            save_recordings(path, {self.algorithm: hook.rollout()}, self.record_episodes)
        buffer = getattr(self.model, "ep_info_buffer", None) or []
        wall = time.perf_counter() - self._start
        now = time.perf_counter()
        rate = (self.num_timesteps - self._start_steps) / max(now - self._tick, 1e-9)
        row = {
            "timesteps": int(self.num_timesteps),
            "wall_s": round(wall, 2),
            "steps_per_s": round(rate, 1),
            "train_return_mean": _mean([e["r"] for e in buffer]),
            "train_length_mean": _mean([e["l"] for e in buffer]),
            "eval_return_mean": round(mean_return, 4),
            "eval_failure_rate": round(failure_rate, 4),
            "eval_rms_attitude_error_deg": round(
                float(np.mean(metrics["rms_attitude_error_deg"])), 4
            ),
            "best": int(best),
        }
        self._append(row)
        self.last = row
        for key in ("eval_return_mean", "eval_failure_rate", "eval_rms_attitude_error_deg"):
            self.logger.record(f"eval/{key.removeprefix('eval_')}", row[key])
        return row

    def _append(self, row: dict[str, Any]) -> None:
        path = self.run_dir / "metrics.csv"
        new = not path.is_file()
        with path.open("a", newline="") as stream:
            writer = csv.DictWriter(stream, fieldnames=CSV_COLUMNS)
            if new:
                writer.writeheader()
            writer.writerow(row)


class TimingCallback(BaseCallback):
    """Where a run's wall-clock goes: rollouts (env + policy inference) and the learner.

    ``split()`` gives seconds in rollouts, in the env's ``step_wait``
    (``tvc_gym.training.sb3_vecenv.Sb3VecEnv`` counts it), policy inference and the rest of the
    rollout loop (the difference), evaluations, and the learner (everything between rollouts less
    the evaluations).
    """

    def __init__(self, evaluation: EvaluationCallback | None = None) -> None:
        super().__init__()
        self.evaluation = evaluation
        self.rollout_s = 0.0
        self.between_s = 0.0
        self._mark = 0.0
        self._env_start = 0.0
        self._eval_start = 0.0
        self._base = None

    def _sb3_env(self) -> Any:
        venv = self.model.get_env()
        while venv is not None and not hasattr(venv, "step_seconds"):
            venv = getattr(venv, "venv", None)
        return venv

    def _on_training_start(self) -> None:
        self._base = self._sb3_env()
        self._env_start = self._base.step_seconds if self._base is not None else 0.0
        self._eval_start = getattr(self.evaluation, "seconds", 0.0)
        self._mark = time.perf_counter()

    def _on_rollout_start(self) -> None:
        now = time.perf_counter()
        self.between_s += now - self._mark
        self._mark = now

    def _on_rollout_end(self) -> None:
        now = time.perf_counter()
        self.rollout_s += now - self._mark
        self._mark = now

    def _on_training_end(self) -> None:
        self.between_s += time.perf_counter() - self._mark

    def _on_step(self) -> bool:
        return True

    def split(self) -> dict[str, float]:
        """Seconds: rollout (env, inference and loop), evaluation, learner."""
        env = (self._base.step_seconds - self._env_start) if self._base is not None else 0.0
        evaluation = getattr(self.evaluation, "seconds", 0.0) - self._eval_start
        return {
            "rollout_s": round(self.rollout_s - evaluation, 2),
            "env_step_s": round(env, 2),
            "policy_and_loop_s": round(self.rollout_s - evaluation - env, 2),
            "evaluation_s": round(evaluation, 2),
            "learner_s": round(self.between_s, 2),
        }


class _Stats:
    """A read-only snapshot of ``VecNormalize``'s observation statistics (no venv, no updates)."""

    def __init__(self, venv: Any) -> None:
        self.norm_obs = bool(getattr(venv, "norm_obs", False))
        if self.norm_obs:
            self.mean = venv.obs_rms.mean.copy()
            self.scale = np.sqrt(venv.obs_rms.var + venv.epsilon)
            self.clip = venv.clip_obs

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        """``VecNormalize.normalize_obs`` with the frozen statistics."""
        return np.clip((obs - self.mean) / self.scale, -self.clip, self.clip).astype(np.float32)


def _mean(values: list[float]) -> float | str:
    return round(float(np.mean(values)), 4) if values else ""


class CheckpointCallback(BaseCallback):
    """Checkpoints every ``every_steps`` (module docstring); ``save(tag)`` saves on demand."""

    def __init__(self, run_dir: Path, every_steps: int, keep: int, replay_buffer: bool,
                 state: Any) -> None:  # fmt: skip
        super().__init__()
        self.root = Path(run_dir) / "checkpoints"
        self.every_steps = int(every_steps)
        self.keep = int(keep)
        self.replay_buffer = bool(replay_buffer)
        self.state = state  # callable -> dict of counters to store (best return, evaluations)
        self._next = 0

    def _on_training_start(self) -> None:
        if self.every_steps > 0:
            self._next = (self.num_timesteps // self.every_steps + 1) * self.every_steps

    def _on_step(self) -> bool:
        if self.every_steps > 0 and self.num_timesteps >= self._next:
            self._next += self.every_steps
            self.save()
        return True

    def save(self, reason: str = "periodic") -> Path:
        """Write ``checkpoints/step_<n>`` now and prune old ones; returns the folder."""
        directory = self.root / f"step_{self.model.num_timesteps:012d}"
        tmp = directory.with_name(directory.name + ".tmp")
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
        self.model.save(tmp / "model.zip")
        venv = self.model.get_env()
        if hasattr(venv, "obs_rms"):
            venv.save(str(tmp / "vecnormalize.pkl"))
        if self.replay_buffer and hasattr(self.model, "save_replay_buffer"):
            self.model.save_replay_buffer(tmp / "replay_buffer.pkl")
        state = {"timesteps": int(self.model.num_timesteps), "reason": reason, **self.state()}
        # state.json last, with a checksum of every file: verify_checkpoint reads them back
        state["files"] = {f.name: file_sha256(f) for f in sorted(tmp.iterdir())}
        (tmp / "state.json").write_text(json.dumps(state, indent=2) + "\n")
        shutil.rmtree(directory, ignore_errors=True)
        tmp.rename(directory)  # a checkpoint folder is complete or absent
        done = sorted(p for p in self.root.glob("step_*") if not p.name.endswith(".tmp"))
        for old in done[: -self.keep]:
            shutil.rmtree(old, ignore_errors=True)
        return directory


def verify_checkpoint(directory: Path) -> str | None:
    """What is wrong with a checkpoint folder (None: intact).

    ``state.json`` must be a JSON object with ``timesteps``; every file it lists must be there
    with its SHA-256 (checkpoints older than the checksums: ``model.zip`` must pass its CRCs).
    """
    import zipfile

    try:
        state = json.loads((directory / "state.json").read_text())
    except (OSError, ValueError) as exc:
        return f"state.json unreadable ({exc})"
    if not isinstance(state, dict) or not isinstance(state.get("timesteps"), int):
        return "state.json has no timesteps"
    files = state.get("files")
    if isinstance(files, dict):
        for name, digest in files.items():
            path = directory / name
            if not path.is_file():
                return f"{name} missing"
            if file_sha256(path) != digest:
                return f"{name} damaged (SHA-256 differs from state.json)"
        return None
    try:
        with zipfile.ZipFile(directory / "model.zip") as archive:
            bad = archive.testzip()
    except (OSError, zipfile.BadZipFile, EOFError) as exc:
        return f"model.zip damaged ({exc})"
    return None if bad is None else f"model.zip damaged ({bad} fails its CRC)"


def intact_checkpoint(run_dir: Path, warn: Any = None) -> Path | None:
    """The newest checkpoint that passes ``verify_checkpoint``; each newer bad one is named.

    Args:
        run_dir: The run directory.
        warn: Called with one line per skipped checkpoint (default: print to stderr).

    Raises:
        FileNotFoundError: If checkpoints exist but none is intact (each one named).
    """
    warn = warn or (lambda text: print(text, file=sys.stderr))
    root = Path(run_dir) / "checkpoints"
    found = sorted((p for p in root.glob("step_*") if not p.name.endswith(".tmp")), reverse=True)
    bad = []
    for directory in found:
        problem = verify_checkpoint(directory)
        if problem is None:
            return directory
        bad.append(f"{directory}: {problem}")
        warn(f"warning: skipping damaged checkpoint {directory}: {problem}")
    if bad:
        raise FileNotFoundError("no intact checkpoint: " + "; ".join(bad))
    return None


def truncate_metrics(run_dir: Path, timesteps: int) -> int:
    """Drop the ``metrics.csv`` rows after ``timesteps`` (a resume redoes them); rows dropped.

    Rewritten through a temporary file, so an interruption leaves the old or the new file.
    """
    path = Path(run_dir) / "metrics.csv"
    if not path.is_file():
        return 0
    with path.open(newline="") as stream:
        rows = list(csv.DictReader(stream))
    kept = [row for row in rows if int(float(row.get("timesteps") or 0)) <= timesteps]
    if len(kept) == len(rows):
        return 0
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=CSV_COLUMNS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(kept)
    tmp.replace(path)
    return len(rows) - len(kept)


class ProgressCallback(BaseCallback):
    """One-line progress bar on stderr, redrawn at most every ``interval_s`` seconds."""

    def __init__(self, total_steps: int, evaluation: EvaluationCallback | None = None,
                 interval_s: float = 1.0, stream: Any = None) -> None:  # fmt: skip
        super().__init__()
        self.total = int(total_steps)
        self.evaluation = evaluation
        self.interval_s = interval_s
        self.stream = sys.stderr if stream is None else stream
        self._last = 0.0

    def _on_training_start(self) -> None:
        self._t0 = time.perf_counter()
        self._s0 = self.num_timesteps

    def _on_step(self) -> bool:
        now = time.perf_counter()
        if now - self._last >= self.interval_s:
            self._last = now
            self.draw(now)
        return True

    def _on_training_end(self) -> None:
        self.draw(time.perf_counter())
        self.stream.write("\n")
        self.stream.flush()

    def draw(self, now: float) -> None:
        """Redraw the bar."""
        done = min(self.num_timesteps, self.total)
        rate = (self.num_timesteps - self._s0) / max(now - self._t0, 1e-9)
        eta = (self.total - done) / rate if rate > 0 else float("inf")
        width = 30
        filled = int(width * done / max(self.total, 1))
        bar = "#" * filled + "-" * (width - filled)
        text = f"\r[{bar}] {done}/{self.total} {rate:,.0f} steps/s ETA {_clock(eta)}"
        if self.evaluation is not None and self.evaluation.last:
            last = self.evaluation.last
            text += (f" | eval return {last['eval_return_mean']:.1f}"
                     f" fail {last['eval_failure_rate']:.2f}"
                     f" rms {last['eval_rms_attitude_error_deg']:.1f} deg")  # fmt: skip
        self.stream.write(text)
        self.stream.flush()


def _clock(seconds: float) -> str:
    if not np.isfinite(seconds):
        return "--:--"
    minutes, secs = divmod(int(seconds), 60)
    return f"{minutes:02d}:{secs:02d}"
