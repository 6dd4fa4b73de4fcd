"""scripts/train.py end to end on tiny budgets: run folder, evaluation, resume, Ctrl-C, errors."""

from __future__ import annotations

import csv
import json

import pytest
import yaml

from tests.scripts._scripts import load_script
from tvc_gym.config.reading import ConfigError, file_sha256
from tvc_gym.training import callbacks
from tvc_gym.training.config import load_train_config, parse_train_config

evaluate = load_script("evaluate").main
train = load_script("train").main

TINY = {
    "algorithm": "ppo",
    "total_steps": 2048,
    "seed": 3,
    "env": {"id": "TvcGym/AttitudeTracking-v0", "num_envs": 4},
    "policy": {"net_arch": [16]},
    "hyperparameters": {"n_steps": 128, "batch_size": 256, "n_epochs": 2},
    "evaluation": {"every_steps": 1024, "episodes": 2, "seed": 77, "record_every": 2},
    "checkpoints": {"every_steps": 1024, "keep": 2},
}


def _recipe(tmp_path, name="tiny.yaml", **changes):
    data = {**TINY, **changes}
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A 2048-step PPO run, then resumed to 3072 steps."""
    tmp = tmp_path_factory.mktemp("train")
    out = tmp / "run"
    assert train(["--config", str(_recipe(tmp)), "--out", str(out), "--no-progress"]) == 0
    first = list(csv.DictReader((out / "metrics.csv").open()))
    assert train(["--resume", "--out", str(out), "--total-steps", "3072", "--no-progress"]) == 0
    return out, first


def test_run_directory(run):
    out, first = run
    config = yaml.safe_load((out / "config.yaml").read_text())
    assert config["seed"] == 3 and config["hyperparameters"]["gae_lambda"] == 0.95  # resolved
    info = json.loads((out / "run.json").read_text())
    assert info["seed"] == 3 and "stable-baselines3" in info["versions"]
    assert [int(r["timesteps"]) for r in first] == [1024, 2048]
    for name in ("best", "final"):
        for file in ("model.zip", "vecnormalize.pkl", "model.json"):
            assert (out / name / file).is_file()
        # model.json records the statistics the model needs and their checksum (issue 27 row 1)
        record = json.loads((out / name / "model.json").read_text())["normalization"]
        assert record["file"] == "vecnormalize.pkl" and record["observations"] is True
        assert record["sha256"] == file_sha256(out / name / "vecnormalize.pkl")
    assert (out / "sb3" / "progress.csv").is_file()
    assert len(list((out / "recordings").glob("*.rrd"))) >= 1  # record_every: 2
    assert info["tensorboard"] is True  # a dependency: SB3 writes event files under tb/
    assert any(path.name.startswith("events.out.tfevents") for path in (out / "tb").rglob("*"))


def test_resume_continues(run):
    out, _ = run
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert [int(r["timesteps"]) for r in rows] == [1024, 2048, 3072]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["timesteps"] == 3072
    steps = sorted(p.name for p in (out / "checkpoints").glob("step_*"))
    assert steps[-1] == "step_000000003072" and len(steps) <= 2  # keep: 2


def test_trained_model_evaluates(run, tmp_path):
    out, _ = run
    doc = tmp_path / "r.json"
    args = ["--agents", "zero", f"tiny={out / 'best' / 'model.zip'}", "--episodes", "2",
            "--json", str(doc), "--quiet"]  # fmt: skip
    assert evaluate(args) == 0
    rows = json.loads(doc.read_text())["results"]
    assert [r["agent"] for r in rows] == ["zero", "tiny"]


def test_interrupt_leaves_checkpoint(tmp_path, monkeypatch):
    """Ctrl-C (KeyboardInterrupt) mid-run saves a loadable checkpoint; --resume finishes it."""
    calls = {"n": 0}
    original = callbacks.CheckpointCallback._on_step

    def interrupt(self):
        calls["n"] += 1
        if calls["n"] == 300:  # 300 vector steps x 4 envs = 1200 env steps
            raise KeyboardInterrupt
        return original(self)

    monkeypatch.setattr(callbacks.CheckpointCallback, "_on_step", interrupt)
    out = tmp_path / "run"
    recipe = _recipe(tmp_path, evaluation={"every_steps": 0}, checkpoints={"every_steps": 0})
    assert train(["--config", str(recipe), "--out", str(out), "--no-progress"]) == 130
    (checkpoint,) = (out / "checkpoints").glob("step_*")
    state = json.loads((checkpoint / "state.json").read_text())
    assert state["reason"] == "interrupted" and state["timesteps"] == 1200
    monkeypatch.setattr(callbacks.CheckpointCallback, "_on_step", original)
    assert train(["--resume", "--out", str(out), "--no-progress"]) == 0
    assert json.loads((out / "summary.json").read_text())["timesteps"] >= 2048


@pytest.mark.parametrize("algorithm", ["sac", "td3"])
def test_off_policy_algorithms(tmp_path, algorithm):
    params = {"learning_starts": 64, "batch_size": 32, "buffer_size": 1000}
    recipe = _recipe(tmp_path, algorithm=algorithm, total_steps=256, hyperparameters=params,
                     evaluation={"every_steps": 0}, checkpoints={"every_steps": 0})  # fmt: skip
    out = tmp_path / algorithm
    assert train(["--config", str(recipe), "--out", str(out), "--no-progress"]) == 0
    assert json.loads((out / "final" / "model.json").read_text())["algorithm"] == algorithm
    assert (out / "checkpoints").glob("step_*/replay_buffer.pkl")


FEWER_FIELDS = [
    "attitude_error_rad",
    "omega_body_rad_s",
    "q_body_to_ned",
    "reference_rad",
    "airspeed_error_m_s",
    "altitude_error_m",
]  # the defaults less previous_action


def test_model_trained_on_fewer_fields_flies_the_default_env(tmp_path):
    """``model.json`` records the observation source and fields; ``load_policy`` feeds the model
    those fields, by name, from an env that observes more: the same actions as on its own env.
    Another source, or a missing field, is a clear error."""
    import gymnasium as gym
    import numpy as np

    from tvc_gym.agents.policy import load_policy

    params = {"learning_starts": 64, "batch_size": 32, "buffer_size": 1000}
    env = {**TINY["env"], "overrides": {"observation": {"fields": FEWER_FIELDS}}}
    recipe = _recipe(tmp_path, algorithm="sac", total_steps=256, hyperparameters=params, env=env,
                     evaluation={"every_steps": 0}, checkpoints={"every_steps": 0})  # fmt: skip
    out = tmp_path / "fewer"
    assert train(["--config", str(recipe), "--out", str(out), "--no-progress"]) == 0
    model = out / "final" / "model.zip"
    record = json.loads((out / "final" / "model.json").read_text())["observation"]
    assert record == {"source": "estimated", "fields": FEWER_FIELDS}
    own = gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=3, overrides=env["overrides"])
    default = gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=3)
    (obs_own, _), (obs_default, _) = own.reset(seed=4), default.reset(seed=4)
    assert obs_default.shape[1] == obs_own.shape[1] + 4  # previous_action
    a_own = load_policy(model, own).act(obs_own)
    a_default = load_policy(model, default).act(obs_default)
    # The same inputs (the projection is exact); torch's float32 kernels may round the last bit
    # differently for differently aligned input buffers.
    assert a_own.shape == (3, 4)
    np.testing.assert_allclose(a_default, a_own, rtol=0.0, atol=1e-6)
    true = gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=1,
                        overrides={"observation": {"source": "true"}})  # fmt: skip
    with pytest.raises(ValueError, match="'estimated' observation source, the env observes"):
        load_policy(model, true)
    lacking = gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=1,
                           overrides={"observation": {"fields": FEWER_FIELDS[:-1]}})  # fmt: skip
    with pytest.raises(ValueError, match=r"lacks \['altitude_error_m'\]"):
        load_policy(model, lacking)
    doc = tmp_path / "r.json"
    assert evaluate(["--agents", f"fewer={model}", "--episodes", "2", "--json", str(doc),
                     "--quiet"]) == 0  # fmt: skip


def test_bad_recipes(tmp_path, capsys):
    with pytest.raises(ConfigError) as info:
        parse_train_config({**TINY, "algorithm": "sac", "hyperparameters": {"n_epochs": 3}})
    assert "hyperparameters.n_epochs: unknown key" in str(info.value)
    with pytest.raises(ConfigError) as info:
        parse_train_config({**TINY, "algorithm": "a2c", "total_steps": -1, "extra": 1})
    text = str(info.value)
    assert "algorithm: not an allowed value" in text and "'a2c'" in text
    assert "total_steps: out of range" in text and "extra: unknown key" in text
    bad = _recipe(tmp_path, "bad.yaml", env={"id": "TvcGym/AttitudeTracking-v0", "num_env": 4})
    with pytest.raises(ConfigError, match="env.num_env: unknown key"):
        load_train_config(bad)
    assert train(["--config", str(bad), "--out", str(tmp_path / "x")]) == 2
    assert "env.num_env: unknown key" in capsys.readouterr().err
    assert train(["--resume", "--out", str(tmp_path / "nothing")]) == 2


def test_override_typos_are_named_before_anything_is_written(tmp_path, capsys):
    # Regression (issue 27 row 3): a typo inside env.overrides / evaluation.overrides named
    # neither file nor key path, and the half-made run folder blocked the rerun.
    env = {**TINY["env"], "overrides": {"wind": {"turbulence": {"intensty": "severe"}}}}
    evaluation = {**TINY["evaluation"], "overrides": {"randomization": "evl"}}
    bad = _recipe(tmp_path, "typo.yaml", env=env, evaluation=evaluation)
    with pytest.raises(ConfigError) as info:
        load_train_config(bad)
    assert info.value.origin == str(bad)
    problems = info.value.problems
    assert problems[0].startswith("env.overrides.wind.turbulence.intensty: unknown key")
    assert problems[1].startswith("evaluation.overrides.randomization: unknown randomization set")
    assert len(problems) == 2
    out = tmp_path / "run"
    assert train(["--config", str(bad), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "env.overrides.wind.turbulence.intensty" in err
    assert not out.exists()  # nothing half-made: the fixed recipe can use the same --out
    wrong_id = _recipe(tmp_path, "id.yaml", env={**TINY["env"], "id": "TvcGym/Hovr-v0"})
    with pytest.raises(ConfigError, match="env.id: env id 'TvcGym/Hovr-v0' not registered"):
        load_train_config(wrong_id)


def _interrupted_run(tmp_path, monkeypatch, at_calls, exc=KeyboardInterrupt):
    """A run stopped by ``exc`` raised from the checkpoint callback after ``at_calls`` steps."""
    calls = {"n": 0}
    original = callbacks.CheckpointCallback._on_step

    def stop(self):
        calls["n"] += 1
        if calls["n"] == at_calls:
            raise exc()
        return original(self)

    monkeypatch.setattr(callbacks.CheckpointCallback, "_on_step", stop)
    out = tmp_path / "run"
    recipe = _recipe(tmp_path, evaluation={**TINY["evaluation"], "every_steps": 256,
                                           "record_every": 0})  # fmt: skip
    code = train(["--config", str(recipe), "--out", str(out), "--no-progress"])
    monkeypatch.setattr(callbacks.CheckpointCallback, "_on_step", original)
    return out, code


def test_damaged_checkpoint_is_skipped_and_metrics_cut_back(tmp_path, monkeypatch, capsys):
    # Regression (issue 27 row 4): a truncated checkpoint made --resume a traceback (exit 1);
    # deleting it by hand then duplicated metrics.csv rows and wall time ran backwards.
    out, code = _interrupted_run(tmp_path, monkeypatch, 400)  # 1600 env steps
    assert code == 130
    steps = sorted((out / "checkpoints").glob("step_*"))
    assert [p.name for p in steps] == ["step_000000001024", "step_000000001600"]
    state = json.loads((steps[-1] / "state.json").read_text())
    assert state["files"]["model.zip"] == file_sha256(steps[-1] / "model.zip")
    assert callbacks.verify_checkpoint(steps[-1]) is None
    zipped = steps[-1] / "model.zip"
    zipped.write_bytes(zipped.read_bytes()[:5000])  # truncated
    assert "model.zip damaged" in callbacks.verify_checkpoint(steps[-1])
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert [int(r["timesteps"]) for r in rows] == [256, 512, 768, 1024, 1280, 1536]
    capsys.readouterr()
    assert train(["--resume", "--out", str(out), "--total-steps", "1536", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert f"skipping damaged checkpoint {steps[-1]}: model.zip damaged" in err
    assert "resuming" in err and "step_000000001024" in err
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert [int(r["timesteps"]) for r in rows] == [256, 512, 768, 1024, 1280, 1536]  # no dupes
    walls = [float(r["wall_s"]) for r in rows]
    assert walls == sorted(walls)  # wall time does not run backwards
    for name in ("state.json", "vecnormalize.pkl"):  # no intact checkpoint left: named
        for step in (out / "checkpoints").glob("step_*"):
            (step / name).write_text("{")
    with pytest.raises(FileNotFoundError, match="no intact checkpoint: .*step_"):
        from tvc_gym.training.run import resume

        resume(out, progress=False, log=lambda text: None)
    assert train(["--resume", "--out", str(out), "--no-progress"]) == 2


def test_sigterm_saves_a_checkpoint_like_ctrl_c(tmp_path, monkeypatch):
    # Regression (issue 27 row 5): SIGTERM (schedulers, containers, Ray) exited 143 with nothing
    # saved since the last periodic checkpoint.
    import os
    import signal

    out, code = _interrupted_run(
        tmp_path, monkeypatch, 300, exc=lambda: os.kill(os.getpid(), signal.SIGTERM)
    )
    assert code == 143
    (checkpoint, *_) = sorted((out / "checkpoints").glob("step_*"), reverse=True)
    state = json.loads((checkpoint / "state.json").read_text())
    assert state["reason"] == "terminated" and state["timesteps"] == 1200
    assert callbacks.verify_checkpoint(checkpoint) is None
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the handler is restored
    assert train(["--resume", "--out", str(out), "--no-progress"]) == 0
