"""Train an SB3 agent from a recipe into a run directory; resume it; save on Ctrl-C.

Run directory (``scripts/train.py --out DIR``)::

    config.yaml         the resolved recipe (every default written out), what --resume reads
    run.json            seed, command line, package versions, TensorBoard on/off
    metrics.csv         one row per evaluation (tvc_gym.training.callbacks.CSV_COLUMNS)
    sb3/progress.csv    SB3's own training log (losses, entropy, fps); tb/ with TensorBoard
    checkpoints/step_<n>/  model.zip, vecnormalize.pkl, replay_buffer.pkl (SAC/TD3), state.json
    best/               the best evaluated model: model.zip, vecnormalize.pkl, model.json
    final/              the model at the end of training (same files)
    summary.json        wall-clock, steps/s, last evaluation

``train(config, run_dir)`` starts a run; ``resume(run_dir)`` continues the newest intact
checkpoint up to ``total_steps`` (which may be raised): every checkpoint's ``state.json`` holds
the SHA-256 of its files, a damaged one is skipped with a warning naming it, and the
``metrics.csv`` rows after the resumed step are dropped (they are redone). A
``KeyboardInterrupt`` (Ctrl-C) or SIGTERM saves a checkpoint (``reason: interrupted`` /
``terminated``) at the current step before it propagates (exit 130 / 143).
"""

from __future__ import annotations

import contextlib
import importlib.metadata
import importlib.util
import json
import platform
import signal
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from tvc_gym.training.callbacks import (
    CheckpointCallback,
    EvaluationCallback,
    ProgressCallback,
    TimingCallback,
    intact_checkpoint,
    save_model_dir,
    truncate_metrics,
)
from tvc_gym.training.config import TrainConfig, load_train_config
from tvc_gym.training.factory import (
    integral_spec,
    load_model,
    make_model,
    make_training_env,
    make_vector_env,
    training_privileged_spec,
)

__all__ = [
    "TENSORBOARD_MESSAGE",
    "Terminated",
    "package_versions",
    "resume",
    "tensorboard_available",
    "terminate_as_interrupt",
    "train",
]

TENSORBOARD_MESSAGE = (
    "TensorBoard logging is off: the tensorboard package is not installed "
    "(`pip install tensorboard` turns it on); metrics.csv and sb3/progress.csv hold the curves"
)

PACKAGES = ("tvc-gym", "stable-baselines3", "torch", "gymnasium", "numpy", "numba", "scipy")


class Terminated(KeyboardInterrupt):
    """SIGTERM (schedulers, containers, Ray) during training: handled as Ctrl-C is."""


@contextlib.contextmanager
def terminate_as_interrupt():
    """While training, SIGTERM raises ``Terminated`` (a checkpoint is saved, as on Ctrl-C).

    Only in the main thread (signal handlers cannot be set elsewhere); the previous handler is
    restored on exit.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Terminated(f"signal {signum}")

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def tensorboard_available() -> bool:
    """Whether ``tensorboard`` can be imported (SB3's TensorBoard writer needs it)."""
    return importlib.util.find_spec("tensorboard") is not None


def package_versions() -> dict[str, str]:
    """Versions of Python and the packages a run depends on."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def resolved_config(config: TrainConfig) -> dict[str, Any]:
    """The recipe with every default written out (hyperparameters included)."""
    data = config.model_dump(mode="json")
    data["hyperparameters"] = config.params.model_dump(mode="json")
    return data


def _setup(config: TrainConfig, run_dir: Path, model: Any, log: Callable[[str], None]):
    from stable_baselines3.common.logger import configure

    formats = ["csv"]
    if tensorboard_available():
        formats.append("tensorboard")
    else:
        log(TENSORBOARD_MESSAGE)
    logger = configure(str(run_dir / "sb3"), formats)
    if "tensorboard" in formats:  # SB3 writes TB events into the same folder: move them to tb/
        logger = configure(str(run_dir / "sb3"), ["csv"])
        tb = configure(str(run_dir / "tb"), ["tensorboard"])
        logger.output_formats += tb.output_formats
    model.set_logger(logger)


def _run(
    config: TrainConfig, run_dir: Path, model: Any, state: dict[str, Any],
    log: Callable[[str], None], progress: bool, warm: bool = False,
) -> Any:  # fmt: skip
    _setup(config, run_dir, model, log)
    pretrained = None
    pretrain_started = time.perf_counter()
    cpu_started = time.process_time()
    if warm and config.pretrain.teacher is not None:
        from tvc_gym.training.pretrain import warm_start

        pretrained = warm_start(config, model, log)
    pretrain_s = time.perf_counter() - pretrain_started
    ev = config.evaluation
    eval_env = make_vector_env(config, ev.episodes, evaluation=True)
    evaluation = EvaluationCallback(
        eval_env, run_dir, ev.every_steps, ev.seed, config.algorithm, config.env.id,
        record_every=ev.record_every, record_episodes=ev.record_episodes,
        best_return=state.get("best_return", float("-inf")),
        evaluations=state.get("evaluations", 0), start_wall_s=state.get("wall_s", 0.0),
        best_by=ev.best_by, best_failure_rate=state.get("best_failure_rate", float("inf")),
        augment=integral_spec(config, eval_env), privileged=training_privileged_spec(model),
    )  # fmt: skip
    started = pretrain_started  # the wall-clock and CPU of the session include the warm start

    def counters() -> dict[str, Any]:
        return {
            "best_return": evaluation.best_return,
            "best_failure_rate": evaluation.best_failure_rate,
            "evaluations": evaluation.evaluations,
            "wall_s": state.get("wall_s", 0.0) + time.perf_counter() - started,
        }

    ck = config.checkpoints
    checkpoint = CheckpointCallback(run_dir, ck.every_steps, ck.keep, ck.replay_buffer, counters)
    timing = TimingCallback(evaluation)
    callbacks = [evaluation, checkpoint, timing]
    if pretrained is not None and config.pretrain.critic_warmup_updates > 0:
        from tvc_gym.training.pretrain import CriticWarmup

        callbacks.insert(0, CriticWarmup(config.pretrain.critic_warmup_updates))
    if config.curriculum.steps > 0:
        from tvc_gym.training.curriculum import RewardCurriculum

        cur = config.curriculum
        callbacks.insert(0, RewardCurriculum(cur.attitude_scale_start_deg, cur.steps))
    if progress:
        callbacks.append(ProgressCallback(config.total_steps, evaluation))
    remaining = config.total_steps - model.num_timesteps
    steps_before = model.num_timesteps
    try:
        if remaining > 0:
            with terminate_as_interrupt():
                model.learn(remaining, callback=callbacks, reset_num_timesteps=False,
                            progress_bar=False)  # fmt: skip
    except KeyboardInterrupt as exc:
        checkpoint.model = model
        path = checkpoint.save("terminated" if isinstance(exc, Terminated) else "interrupted")
        log(f"\n{'terminated (SIGTERM)' if isinstance(exc, Terminated) else 'interrupted'} at "
            f"{model.num_timesteps} steps: checkpoint {path} "
            f"(continue with --resume --out {run_dir})")  # fmt: skip
        eval_env.close()
        raise
    wall = time.perf_counter() - started
    if (
        ev.every_steps > 0
        and getattr(evaluation, "model", None) is not None
        and (not evaluation.last or evaluation.last["timesteps"] != model.num_timesteps)
    ):
        evaluation.evaluate()  # a final evaluation, so best/ and metrics.csv see the end
    extra = evaluation.meta_extra
    save_model_dir(
        run_dir / "final", model, config.algorithm, config.env.id, evaluation.observation, **extra
    )
    checkpoint.model = model
    checkpoint.save("final")
    if not (run_dir / "best" / "model.zip").is_file():
        save_model_dir(
            run_dir / "best",
            model,
            config.algorithm,
            config.env.id,
            evaluation.observation,
            **extra,
        )
    done = model.num_timesteps - steps_before
    summary = {
        "timesteps": int(model.num_timesteps),
        "wall_s_this_session": round(wall, 1),
        "wall_s_total": round(state.get("wall_s", 0.0) + wall, 1),
        "steps_per_s_this_session": round(done / max(wall, 1e-9), 1),
        "cpu_s_this_session": round(time.process_time() - cpu_started, 1),
        "time_split_s": {**timing.split(), "pretrain_s": round(pretrain_s, 2)},
        "pretrain": pretrained,
        "best_eval_return": evaluation.best_return,
        "best_eval_failure_rate": evaluation.best_failure_rate,
        "last_evaluation": evaluation.last,
    }
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    eval_env.close()
    return summary


def _check_teacher(config: TrainConfig) -> None:
    """Raise ``ConfigError`` (key ``pretrain.teacher``) if the teacher is not a registered agent."""
    teacher = config.pretrain.teacher
    if teacher is None:
        return
    from tvc_gym.config.reading import ConfigError, format_problem
    from tvc_gym.evaluation.registry import AgentError, agent_names, parse_agent

    try:
        parse_agent(teacher)
    except AgentError as exc:
        allowed = ", ".join(agent_names())
        problem = format_problem("pretrain.teacher", f"not a registered agent ({exc})", allowed,
                                 teacher)  # fmt: skip
        raise ConfigError([problem]) from None


def train(
    config: TrainConfig, run_dir: str | Path, *, command: str = "", progress: bool = True,
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:  # fmt: skip
    """Train ``config`` into a new run directory (module docstring); returns the summary.

    Raises:
        FileExistsError: If ``run_dir`` already holds a run (use ``resume``).
    """
    import torch

    log = log or (lambda text: print(text, file=sys.stderr))
    run_dir = Path(run_dir)
    _check_teacher(config)  # before anything is written
    if (run_dir / "config.yaml").exists():
        raise FileExistsError(
            f"{run_dir} already holds a run: continue it with --resume, or choose another --out"
        )
    torch.set_num_threads(config.torch_threads)
    venv = make_training_env(config)  # env and model first: a failure leaves no half-made folder
    try:
        model = make_model(config, venv)
        run_dir.mkdir(parents=True, exist_ok=True)
        info = {
            "seed": config.seed, "command": command, "versions": package_versions(),
            "tensorboard": tensorboard_available(), "torch_threads": config.torch_threads,
        }  # fmt: skip
        (run_dir / "run.json").write_text(json.dumps(info, indent=2) + "\n")
        # config.yaml last: it marks the folder as holding a run (--resume reads it)
        text = yaml.safe_dump(resolved_config(config), sort_keys=False)
        (run_dir / "config.yaml").write_text(text)
        return _run(config, run_dir, model, {}, log, progress, warm=True)
    finally:
        venv.close()


def resume(
    run_dir: str | Path, *, total_steps: int | None = None, progress: bool = True,
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:  # fmt: skip
    """Continue the newest checkpoint of ``run_dir`` (optionally to a new ``total_steps``).

    Raises:
        FileNotFoundError: If the run has no config or no complete checkpoint.
    """
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    log = log or (lambda text: print(text, file=sys.stderr))
    run_dir = Path(run_dir)
    overrides = {"total_steps": total_steps} if total_steps is not None else None
    config = load_train_config(run_dir / "config.yaml", overrides)
    if total_steps is not None:
        (run_dir / "config.yaml").write_text(
            yaml.safe_dump(resolved_config(config), sort_keys=False)
        )
    checkpoint = intact_checkpoint(run_dir, log)
    if checkpoint is None:
        raise FileNotFoundError(f"{run_dir} has no complete checkpoint (checkpoints/step_*)")
    state = json.loads((checkpoint / "state.json").read_text())
    log(f"resuming {run_dir} from {checkpoint.name} ({state['timesteps']} steps)")
    dropped = truncate_metrics(run_dir, int(state["timesteps"]))
    if dropped:
        log(f"metrics.csv: dropped {dropped} rows after step {state['timesteps']} (redone now)")
    torch.set_num_threads(config.torch_threads)
    fresh = make_training_env(config)
    inner = fresh.venv  # VecMonitor(Sb3VecEnv): the normalization comes from the checkpoint
    # New episodes, not a replay of the first ones: reseed by the step count.
    inner.seed(config.seed + int(state["timesteps"]))
    stats = checkpoint / "vecnormalize.pkl"
    venv = VecNormalize.load(str(stats), inner) if stats.is_file() else fresh
    venv.training = True
    model = load_model(config, str(checkpoint / "model.zip"), venv)
    model.set_env(venv, force_reset=True)  # SB3's public way: learn() resets the new env
    buffer = checkpoint / "replay_buffer.pkl"
    if buffer.is_file() and hasattr(model, "load_replay_buffer"):
        model.load_replay_buffer(buffer)
    try:
        return _run(config, run_dir, model, state, log, progress)
    finally:
        venv.close()
