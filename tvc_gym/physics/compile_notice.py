"""One line on stderr when this process starts compiling the project's numba kernels.

numba compiles a kernel on its first call when its cache misses (a new install or virtual
environment, a fresh clone, an edited kernel source): minutes of silence on a small machine. A
listener on numba's ``numba:compile`` event (which fires only for a real compilation, not for a
cache load) prints, once per process, at the first compilation of a ``tvc_gym`` kernel::

    tvc-gym: compiling numba kernels (tvc_gym.envs.engine_step first); the first run after an
    install or a kernel edit takes about 2-5 min on 2 cores, later runs load them from the cache
    in <where>

Set ``TVC_GYM_COMPILE_NOTICE=0`` to silence it.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import TextIO

from numba.core import config, event

__all__ = ["NOTICE_ENV", "CompileNotice", "cache_location", "install"]

NOTICE_ENV = "TVC_GYM_COMPILE_NOTICE"
"""Environment variable: ``0`` silences the notice."""


def cache_location() -> str:
    """Where numba keeps the kernels' cache (``NUMBA_CACHE_DIR``, else beside the sources)."""
    if config.CACHE_DIR:
        return str(config.CACHE_DIR)
    return str(Path(__file__).resolve().parents[1] / "**" / "__pycache__")


class CompileNotice(event.Listener):
    """Writes the notice to ``stream`` at the first compilation of a kernel of ``prefix``."""

    def __init__(self, stream: TextIO | None = None, prefix: str = "tvc_gym.") -> None:
        self.stream = stream
        self.prefix = prefix
        self.shown = False

    def on_start(self, ev: event.Event) -> None:
        """Print once, for the first compile event of a kernel whose module has ``prefix``."""
        if self.shown:
            return
        dispatcher = (ev.data or {}).get("dispatcher")
        module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
        if not module.startswith(self.prefix):
            return
        self.shown = True
        stream = self.stream if self.stream is not None else sys.stderr
        stream.write(
            f"tvc-gym: compiling numba kernels ({module} first); the first run after an install "
            "or a kernel edit takes about 2-5 min on 2 cores, later runs load them from the "
            f"cache in {cache_location()}\n"
        )
        stream.flush()

    def on_end(self, ev: event.Event) -> None:
        """Nothing at the end of a compilation."""


_INSTALLED: list[CompileNotice] = []


def install() -> CompileNotice | None:
    """Register the notice once per process (None when ``TVC_GYM_COMPILE_NOTICE=0``)."""
    if os.environ.get(NOTICE_ENV, "1") == "0":
        return None
    if not _INSTALLED:
        listener = CompileNotice()
        event.register("numba:compile", listener)
        _INSTALLED.append(listener)
    return _INSTALLED[0]
