"""The stderr notice when a process compiles the project's kernels (issue 21's feedback row)."""

from __future__ import annotations

import io
import os
import subprocess
import sys

import pytest
from numba.core import event

from tvc_gym.physics.compile_notice import NOTICE_ENV, CompileNotice

NOTICE = "tvc-gym: compiling numba kernels"


class _Dispatcher:
    def __init__(self, module: str) -> None:
        def py_func():
            return None

        py_func.__module__ = module
        self.py_func = py_func


def _compile_event(module: str) -> event.Event:
    return event.Event("numba:compile", event.EventStatus.START,
                       data={"dispatcher": _Dispatcher(module)})  # fmt: skip


def test_notice_is_written_once_for_the_projects_kernels_only():
    stream = io.StringIO()
    notice = CompileNotice(stream)
    notice.notify(_compile_event("somebody_else.kernels"))
    assert stream.getvalue() == ""
    notice.notify(_compile_event("tvc_gym.envs.engine_step"))
    notice.notify(_compile_event("tvc_gym.physics.model"))
    text = stream.getvalue()
    assert text.count(NOTICE) == 1 and "tvc_gym.envs.engine_step first" in text
    assert "2-5 min" in text and "cache in" in text and text.endswith("\n")


_SCRIPT = (
    "import numpy as np\n"
    "from tvc_gym.physics import rng\n"
    "states = np.zeros(1, dtype=np.uint64)\n"
    "print(rng.next_word(states, 0))\n"
)


def _run(cache_dir, **env):
    full = {**os.environ, "NUMBA_CACHE_DIR": str(cache_dir), **env}
    full.pop("NUMBA_DISABLE_JIT", None)
    return subprocess.run([sys.executable, "-c", _SCRIPT], capture_output=True, text=True,
                          env=full, timeout=600, check=True)  # fmt: skip


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="nothing compiles")
def test_a_cold_cache_prints_the_notice_a_warm_one_does_not(tmp_path):
    cold = _run(tmp_path / "cache")
    assert cold.stderr.count(NOTICE) == 1, cold.stderr
    assert str(tmp_path / "cache") in cold.stderr  # where the cache is
    warm = _run(tmp_path / "cache")
    assert NOTICE not in warm.stderr and warm.stdout == cold.stdout
    quiet = _run(tmp_path / "other", **{NOTICE_ENV: "0"})
    assert NOTICE not in quiet.stderr
