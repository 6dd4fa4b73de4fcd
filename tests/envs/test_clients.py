"""Third-party clients on both envs: gymnasium's wrappers and checker, video, SB3's recorder.

Each test is a row of issue 28's table (what a user of that client did and what broke); the
numbers they check come from the env itself (rewards summed here, frames drawn by the renderer),
never from the wrapper under test.
"""

from __future__ import annotations

import os
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import tvc_gym  # noqa: F401 (registers the ids)

SHORT = {"termination": {"episode_s": 0.3}}  # 30-step episodes: many ends in a short test
HOVER = "TvcGym/Hover-v0"


GYMNASIUM = tuple(int(part) for part in gym.__version__.split(".")[:2])


def has_vector_record_video() -> bool:
    return hasattr(gym.wrappers.vector, "RecordVideo")  # gymnasium >= 1.2


def test_record_episode_statistics_on_the_single_env():
    """Row 1 (single): the wrapper's episode return and length are the env's summed rewards."""
    env = gym.wrappers.RecordEpisodeStatistics(gym.make(HOVER, overrides=SHORT))
    _, info = env.reset(seed=0)
    assert "episode_record" in info and "episode" not in info
    total, steps = 0.0, 0
    while True:
        _, reward, terminated, truncated, info = env.step(np.zeros(4, np.float32))
        total += reward
        steps += 1
        if terminated or truncated:
            break
    assert info["episode"]["l"] == steps == 30
    assert info["episode"]["r"] == pytest.approx(total, rel=1e-6)  # the wrapper sums in float32


@pytest.mark.parametrize("mode", list(AutoresetMode))
def test_record_episode_statistics_on_the_vector_env(mode):
    """Row 1 (vector): gymnasium's vector RecordEpisodeStatistics in every autoreset mode
    reports each ended sub-env's return and length, equal to its rewards summed here."""
    if mode is AutoresetMode.SAME_STEP and GYMNASIUM < (1, 4):
        pytest.skip("gymnasium < 1.4: vector RecordEpisodeStatistics counts as NEXT_STEP")
    n = 3
    envs = gym.make_vec(HOVER, num_envs=n, overrides=SHORT, autoreset_mode=mode)
    envs = gym.wrappers.vector.RecordEpisodeStatistics(envs)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    returns, lengths = np.zeros(n), np.zeros(n, dtype=np.int64)
    fresh = np.zeros(n, dtype=np.bool_)  # NEXT_STEP: this step is a reset step of the sub-env
    seen = 0
    for _ in range(100):
        _, rewards, terminated, truncated, infos = envs.step(rng.uniform(-1, 1, (n, 4)))
        returns += np.where(fresh, 0.0, rewards)
        lengths += ~fresh
        done = terminated | truncated
        if done.any():
            assert np.array_equal(infos["_episode"], done)
            np.testing.assert_allclose(infos["episode"]["r"][done], returns[done], rtol=1e-6)
            assert np.array_equal(infos["episode"]["l"][done], lengths[done])
            seen += int(done.sum())
            returns[done], lengths[done] = 0.0, 0
        if mode is AutoresetMode.DISABLED and done.any():
            envs.reset(options={"reset_mask": done})
        fresh = done if mode is AutoresetMode.NEXT_STEP else np.zeros(n, dtype=np.bool_)
    assert seen >= 6


@pytest.mark.parametrize(
    "wrap",
    [
        lambda e: gym.wrappers.vector.NormalizeObservation(e),
        lambda e: gym.wrappers.vector.TransformObservation(e, lambda o: 2.0 * o),
        lambda e: gym.wrappers.vector.FlattenObservation(e),
        lambda e: gym.wrappers.vector.DtypeObservation(e, np.float64),
    ],
    ids=["Normalize", "Transform", "Flatten", "Dtype"],
)
def test_vector_observation_wrappers_accept_next_step(wrap):
    """Row 2: the vector observation wrappers take the NEXT_STEP env and transform its rows."""
    raw = gym.make_vec(HOVER, num_envs=2, overrides=SHORT, autoreset_mode=AutoresetMode.NEXT_STEP)
    envs = wrap(raw)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == raw.observation_space.shape
    for _ in range(40):  # across an episode end and its reset step
        obs, *_ = envs.step(np.zeros((2, 4), np.float32))
        assert np.all(np.isfinite(obs))
    envs.close()


def test_vector_frames_are_the_single_env_frames():
    """Row 4: ``render()`` of an rgb_array vector env is one frame per row, each the frame the
    single env with the same seed draws (the same renderer); no frame is drawn until asked."""
    envs = gym.make_vec(HOVER, num_envs=2, render_mode="rgb_array")
    assert envs.metadata["render_modes"] == ["rgb_array"]
    envs.reset(seed=3)
    assert envs.unwrapped._renderer is None  # nothing drawn (or imported) before render()
    single = gym.make(HOVER, render_mode="rgb_array")
    single.reset(seed=4)  # row 1 of the vector env
    for _ in range(20):
        envs.step(np.full((2, 4), 0.3, np.float32))
        single.step(np.full(4, 0.3, np.float32))
    frames = envs.render()
    assert isinstance(frames, tuple) and len(frames) == 2
    assert frames[0].shape == (480, 640, 3) and frames[0].dtype == np.uint8
    assert np.array_equal(frames[1], single.render())
    assert not np.array_equal(frames[0], frames[1])  # different seeds, different starts
    with pytest.raises(ValueError, match="render_mode must be None or 'rgb_array'"):
        gym.make_vec(HOVER, num_envs=2, render_mode="human")


def _video_frames(path) -> int:
    import imageio.v3 as iio

    return sum(1 for _ in iio.imiter(path))


@pytest.mark.skipif(not has_vector_record_video(), reason="gymnasium < 1.2: no vector RecordVideo")
def test_gymnasium_vector_record_video_writes_a_video(tmp_path):
    """Row 4: gymnasium's vector RecordVideo writes an mp4 of the vector run."""
    pytest.importorskip("moviepy", reason="RecordVideo needs moviepy (the dev extra has it)")
    envs = gym.make_vec(
        HOVER, num_envs=2, render_mode="rgb_array", overrides=SHORT,
        autoreset_mode=AutoresetMode.NEXT_STEP,
    )  # fmt: skip
    envs = gym.wrappers.vector.RecordVideo(
        envs, str(tmp_path / "videos"), step_trigger=lambda step: step == 0, video_length=12
    )
    envs.reset(seed=0)
    for _ in range(15):
        envs.step(np.zeros((2, 4), np.float32))
    envs.close()
    videos = sorted((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1
    assert _video_frames(videos[0]) >= 12


def test_sb3_vec_video_recorder_through_the_adapter(tmp_path):
    """Row 4: SB3's VecVideoRecorder records the adapter's tiled frames to an mp4."""
    pytest.importorskip("moviepy", reason="VecVideoRecorder needs moviepy (the dev extra has it)")
    from stable_baselines3.common.vec_env import VecVideoRecorder

    from tvc_gym.training.sb3_vecenv import Sb3VecEnv

    venv = Sb3VecEnv(gym.make_vec(HOVER, num_envs=2, render_mode="rgb_array"))
    assert venv.render_mode == "rgb_array"
    recorder = VecVideoRecorder(
        venv, str(tmp_path), record_video_trigger=lambda step: step == 0, video_length=10
    )
    recorder.reset()
    images = venv.get_images()
    assert len(images) == 2 and images[0].shape == (480, 640, 3)
    for _ in range(12):
        recorder.step(np.zeros((2, 4), np.float32))
    recorder.close()
    videos = sorted(tmp_path.glob("*.mp4"))
    assert len(videos) == 1
    assert _video_frames(videos[0]) >= 10


def test_check_env_with_defaults_passes_headless(monkeypatch, tmp_path):
    """Row 5: gymnasium's check_env with its defaults (every declared render mode, "human"
    included) passes on a machine without a display: "human" streams to a temporary .rrd file
    with a warning instead of spawning a viewer, and close() does not raise."""
    from gymnasium.utils.env_checker import check_env

    for name in ("DISPLAY", "WAYLAND_DISPLAY", "TVC_GYM_RERUN_URL"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)  # re-read TMPDIR
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(gym.make(HOVER).unwrapped)
    messages = [str(w.message) for w in caught]
    assert messages and all(m.startswith("no display for a rerun viewer") for m in messages)
    saved = list(tmp_path.glob("tvc_gym_live_*.rrd"))
    assert saved and all(os.path.getsize(p) > 0 for p in saved)


def test_a_fresh_process_makes_the_ids_without_importing_tvc_gym(tmp_path):
    """Row 6: a worker process (Ray, a subprocess, CleanRL's script) that imports only gymnasium
    makes both ids, single and vector: the install's .pth registers them when gymnasium is
    imported (gymnasium >= 1.0 has no plugin entry points). ``TVC_GYM_NO_AUTOREGISTER=1`` turns
    that off, which shows the ids come from the hook."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "assert 'tvc_gym' not in sys.modules\n"
        "import gymnasium as gym\n"
        "env = gym.make('TvcGym/AttitudeTracking-v0')\n"
        "envs = gym.make_vec('TvcGym/Hover-v0', num_envs=2)\n"
        "print(type(env.unwrapped).__name__, type(envs).__name__)\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("TVC_GYM_NO_AUTOREGISTER",)}
    run = [sys.executable, "-c", code]
    done = subprocess.run(run, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split() == ["TvcEnv", "TvcVectorEnv"]
    env["TVC_GYM_NO_AUTOREGISTER"] = "1"
    done = subprocess.run(run, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode != 0 and "Namespace TvcGym not found" in done.stderr


def test_the_claimed_gymnasium_range_is_the_tested_one():
    """Row 7: pyproject's lowest gymnasium is the lowest that ``make test-gymnasium`` (run by
    .ci/run) tests, and RLlib's pin 1.2.2 is tested too; the newest is the main suite's."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    (bound,) = re.findall(r'"gymnasium>=([\d.]+)"', (root / "pyproject.toml").read_text())
    (line,) = re.findall(r"^GYMNASIUM_RANGE := (.+)$", (root / "Makefile").read_text(), re.M)
    tested = line.split()
    as_tuple = [tuple(int(p) for p in v.split(".")) for v in tested]
    lowest = tuple(int(p) for p in bound.split("."))
    assert min(as_tuple)[: len(lowest)] == lowest, (bound, tested)
    assert "1.2.2" in tested
    assert "make test-gymnasium" in (root / ".ci" / "run").read_text()
