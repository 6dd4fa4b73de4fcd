"""load_policy refuses a model folder that would fly wrong: missing or damaged files are named.

Regression (issue 27 rows 1 and 9): without ``vecnormalize.pkl`` a shipped model flew raw
observations (0 -> 100 % failures) with exit 0 and no warning; a damaged ``model.json`` gave a
traceback (exit 1) or a message without the file. The folders are temporary copies of a shipped
model; the shipped files are only read.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import gymnasium as gym
import pytest

import tvc_gym  # noqa: F401  (registers the ids)
from tvc_gym.agents.policy import load_policy
from tvc_gym.config.reading import file_sha256
from tvc_gym.evaluation.cli import main

SHIPPED = Path(__file__).parents[2] / "models" / "ppo_attitude_track"


@pytest.fixture
def folder(tmp_path):
    out = tmp_path / "model"
    shutil.copytree(SHIPPED, out)
    return out


@pytest.fixture(scope="module")
def env():
    envs = gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=2)
    yield envs
    envs.close()


def _evaluate(folder):
    import tvc_gym.agents.registry  # noqa: F401  (the NAME=model.zip loader)

    return main(["--agents", f"x={folder / 'model.zip'}", "--episodes", "1", "--quiet"])


def _meta(folder, **changes):
    data = json.loads((folder / "model.json").read_text())
    data.update(changes)
    (folder / "model.json").write_text(json.dumps(data))


def test_shipped_model_folder_loads(folder, env):
    policy = load_policy(folder / "model.zip", env)
    assert policy.normalizer is not None and policy.normalizer.norm_obs


def test_missing_statistics_are_an_error_naming_the_file(folder, env, capsys):
    (folder / "vecnormalize.pkl").unlink()
    with pytest.raises(FileNotFoundError, match="vecnormalize.pkl not found.*normalization.file"):
        load_policy(folder / "model.zip", env)
    assert _evaluate(folder) == 2
    assert f"{folder / 'vecnormalize.pkl'} not found" in capsys.readouterr().err


def test_a_model_json_without_the_record_still_needs_the_statistics(folder, env):
    data = json.loads((folder / "model.json").read_text())
    del data["normalization"]  # the form of models/ppo_attitude/model.json
    (folder / "model.json").write_text(json.dumps(data))
    assert load_policy(folder / "model.zip", env).normalizer is not None
    (folder / "vecnormalize.pkl").unlink()
    with pytest.raises(FileNotFoundError, match='"normalization": {"file": null}'):
        load_policy(folder / "model.zip", env)
    _meta(folder, normalization={"file": None, "observations": False})
    assert load_policy(folder / "model.zip", env).normalizer is None  # said so: raw observations


def test_checksum_is_checked(folder, env):
    good = file_sha256(folder / "vecnormalize.pkl")
    record = {"file": "vecnormalize.pkl", "observations": True}
    _meta(folder, normalization={**record, "sha256": good})
    assert load_policy(folder / "model.zip", env).normalizer is not None
    _meta(folder, normalization={**record, "sha256": "0" * 64})
    with pytest.raises(ValueError, match="vecnormalize.pkl: damaged normalization statistics, SHA"):
        load_policy(folder / "model.zip", env)


def test_truncated_statistics_are_named(folder, env):
    stats = folder / "vecnormalize.pkl"
    stats.write_bytes(stats.read_bytes()[:100])
    with pytest.raises(ValueError, match="vecnormalize.pkl: damaged normalization statistics"):
        load_policy(folder / "model.zip", env)


@pytest.mark.parametrize("cut", [100, 20000, -200])
def test_truncated_or_corrupt_zip_is_named(folder, env, cut, capsys):
    model = folder / "model.zip"
    data = bytearray(model.read_bytes())
    if cut > 0:
        data = data[:cut]
    else:  # keep the central directory, flip bytes inside the first member
        for i in range(2000, 6000, 7):
            data[i] ^= 0x55
    model.write_bytes(bytes(data))
    with pytest.raises(ValueError, match=f"{model}: damaged model file"):
        load_policy(model, env)
    assert _evaluate(folder) == 2
    assert f"{model}: damaged model file" in capsys.readouterr().err


@pytest.mark.parametrize("text", ['{"algorithm": "ppo", ', "[1, 2]", '{"observation": 3}'])
def test_corrupt_model_json_is_named(folder, env, text, capsys):
    (folder / "model.json").write_text(text)
    with pytest.raises(ValueError, match=f"{folder / 'model.json'}"):
        load_policy(folder / "model.zip", env)
    assert _evaluate(folder) == 2
    assert str(folder / "model.json") in capsys.readouterr().err
