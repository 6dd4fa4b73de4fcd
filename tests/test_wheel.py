"""The built wheel is the product: one top-level name, its data inside, working from outside.

Builds the wheel from a fresh copy of the checkout's sources (``pip wheel . --no-deps
--no-build-isolation`` in that copy: setuptools' ``build/`` folder keeps files deleted since the
last build, so a build in the checkout itself could ship stale modules), installs it into a
temporary target (``pip install --no-deps --target``), checks its contents, then, from a
temporary folder that is not the checkout and with ``PYTHONPATH`` = that target only (the
dependencies come from the running environment), makes and steps both ids and runs the
installed ``tvc-evaluate`` console script. Cost: the installed copy compiles its numba kernels
cold (no cache ships in the wheel), a few minutes on a 2-core machine; it is one subprocess so
the compilation is paid once. Marked ``slow``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(wheel path, install target) of a fresh build of the checkout."""
    tmp = tmp_path_factory.mktemp("wheel")
    source, dist, site = tmp / "source", tmp / "dist", tmp / "site"
    skip = shutil.ignore_patterns(".*", "build", "dist", "*.egg-info", "__pycache__", "results",
                                  "runs", "models")  # fmt: skip
    shutil.copytree(ROOT, source, ignore=skip)
    build = [sys.executable, "-m", "pip", "wheel", ".", "--no-deps", "--no-build-isolation",
             "--quiet", "-w", str(dist)]  # fmt: skip
    subprocess.run(build, cwd=source, check=True, timeout=600)
    (wheel,) = dist.glob("tvc_gym-*.whl")
    install = [sys.executable, "-m", "pip", "install", "--no-deps", "--quiet", "--target",
               str(site), str(wheel)]  # fmt: skip
    subprocess.run(install, cwd=tmp, check=True, timeout=600)
    return wheel, site


def test_wheel_contents(installed):
    """Only ``tvc_gym`` at the top level (and the .pth that registers the gymnasium ids in any
    process, executing ``tvc_gym/autoregister.py``'s text); presets, aero tables, gain YAMLs and
    configs inside."""
    wheel, _ = installed
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
        (record,) = [n for n in names if n.endswith(".dist-info/RECORD")]
        files = [line.split(",")[0] for line in archive.read(record).decode().splitlines()]
        top_level = [n for n in names if n.endswith(".dist-info/top_level.txt")]
        if top_level:
            assert archive.read(top_level[0]).decode().split() == ["tvc_gym"]
        pth = archive.read("tvc_gym-gymnasium.pth").decode()
    tops = {f.split("/")[0] for f in files if f and ".dist-info/" not in f}
    assert tops == {"tvc_gym", "tvc_gym-gymnasium.pth"}, tops
    hook = (ROOT / "tvc_gym" / "autoregister.py").read_text(encoding="utf-8")
    assert pth == f"import sys; exec({hook!r})\n"
    inside = set(files)
    # One module object per file: the controllers only under tvc_gym.agents.
    for source in sorted((ROOT / "agents").glob("*.py")):
        assert f"tvc_gym/agents/{source.name}" in inside
    for preset in ("tvc_av", "tvc_av_estimated"):
        assert f"tvc_gym/data/vehicles/{preset}.yaml" in inside
        assert f"tvc_gym/data/vehicles/{preset}_aero.yaml" in inside
    for config in sorted((ROOT / "configs").glob("*/*.yaml")):
        assert f"tvc_gym/configs/{config.relative_to(ROOT / 'configs').as_posix()}" in inside
    assert "tvc_gym/configs/agents/pid.yaml" in inside
    assert "tvc_gym/configs/agents/lqr.yaml" in inside
    assert "tvc_gym/py.typed" in inside


_OUTSIDE = """
import json, runpy, sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import tvc_gym
import tvc_gym.agents.cli

site = Path(sys.argv[1]).resolve()
for module in (tvc_gym, tvc_gym.agents.cli):
    assert Path(module.__file__).resolve().is_relative_to(site), module.__file__
for env_id in ("TvcGym/AttitudeTracking-v0", "TvcGym/Hover-v0"):
    env = gym.make(env_id)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
    assert np.all(np.isfinite(obs)) and np.isfinite(reward), env_id
    env.close()
script = site / "bin" / "tvc-evaluate"
sys.argv = [str(script), "--env", "TvcGym/AttitudeTracking-v0", "--agents", "pid", "lqr",
            "--episodes", "2", "--json", "out.json", "--quiet"]
try:
    runpy.run_path(str(script), run_name="__main__")
except SystemExit as exc:
    assert exc.code in (0, None), exc.code
print("outside ok")
"""


def test_installed_wheel_runs_outside_the_checkout(installed, tmp_path):
    """``import tvc_gym``, both ids step, ``tvc-evaluate`` writes its JSON: from a foreign cwd."""
    _, site = installed
    assert (site / "bin" / "tvc-evaluate").is_file()
    for name in ("tvc-train", "tvc-simulate", "tvc-sysid", "tvc-export"):
        assert (site / "bin" / name).is_file(), name
    work = tmp_path / "work"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "NUMBA_CACHE_DIR")}
    env["PYTHONPATH"] = str(site)
    run = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(_OUTSIDE), str(site)],
        cwd=work, env=env, capture_output=True, text=True, timeout=1500,
    )  # fmt: skip
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert "outside ok" in run.stdout
    doc = json.loads((work / "out.json").read_text())
    assert doc["agents"] == ["pid", "lqr"]
    assert [r["agent"] for r in doc["results"]] == ["pid", "lqr"]
    assert all(r["episodes"] == 2 for r in doc["results"])
