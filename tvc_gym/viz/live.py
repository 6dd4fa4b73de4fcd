"""Live streaming of a running simulator to a rerun viewer (backs ``render_mode="human"``).

Rows are buffered in a ``tvc_gym.viz.rollout.RolloutRecorder`` and sent in columns
(``tvc_gym.viz.rerun.log_rollout`` with ``start``) every ``flush_every`` records, so streaming
costs what logging a whole rollout costs per step, plus one send per ``flush_every`` steps.

Example:
    >>> live = LiveRerun("pid")                 # spawns a viewer (headless: .rrd file), or url=
    >>> sim.reset(...); live.record(sim)        # after reset and after every step
    >>> live.end_episode()                      # the next episode continues the timelines
"""

from __future__ import annotations

import os
import sys
import tempfile
import warnings
from typing import Any

import rerun as rr

from tvc_gym.viz.blueprint import default_blueprint
from tvc_gym.viz.rerun import agent_prefix, log_rollout, new_recording
from tvc_gym.viz.rollout import RolloutRecorder


def has_display() -> bool:
    """Whether a viewer window can open: not on Linux without ``DISPLAY``/``WAYLAND_DISPLAY``."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class LiveRerun:
    """Stream a running simulator to a viewer in chunks (backs an env's ``render_mode="human"``).

    Rows are buffered in a ``RolloutRecorder`` and sent with ``send_columns`` every
    ``flush_every`` records. Consecutive episodes continue the ``time`` and ``step`` timelines.

    Args:
        name: Agent name (entity prefix ``agents/<name>``).
        recording: Target stream; default: a new one, connected to ``url`` or spawned, or, on
            a machine without a display (``has_display``), saved to a temporary ``.rrd`` file
            (``saved_path``, with a warning naming it) so that nothing raises headless.
        url: Viewer URL when ``recording`` is None (None: spawn a viewer).
        flush_every: Records between sends.
        application_id: rerun application id of a new recording.
        **kwargs: Passed to ``log_rollout`` (``thrust_scale_m_per_n``, ``wind_scale_s``).
    """

    def __init__(
        self,
        name: str = "live",
        *,
        recording: rr.RecordingStream | None = None,
        url: str | None = None,
        flush_every: int = 10,
        application_id: str = "tvc_gym",
        **kwargs: Any,
    ) -> None:
        self.prefix = agent_prefix(name)
        self.saved_path: str | None = None
        if recording is None:
            recording = new_recording(application_id, None)
            bp = default_blueprint([self.prefix], panels=None)
            if url is not None:
                recording.connect_grpc(url, default_blueprint=bp)
            elif has_display():
                recording.spawn(default_blueprint=bp)
            else:
                fd, self.saved_path = tempfile.mkstemp(prefix="tvc_gym_live_", suffix=".rrd")
                os.close(fd)
                recording.save(self.saved_path, default_blueprint=bp)
                warnings.warn(
                    f"no display for a rerun viewer: streaming to {self.saved_path} instead "
                    "(open it with `rerun FILE`, or set TVC_GYM_RERUN_URL to a running viewer)",
                    stacklevel=2,
                )
        self.recording = recording
        self.flush_every = max(1, int(flush_every))
        self._kwargs = kwargs
        self._recorder: RolloutRecorder | None = None
        self._sent = 0
        self._static_sent = False
        self._time_offset_s = 0.0
        self._step_offset = 0

    def record(self, sim, **kwargs: Any) -> None:
        """Record the simulator's current row (``RolloutRecorder.record`` arguments)."""
        if self._recorder is None:
            self._recorder = RolloutRecorder.for_simulator(sim, capacity=256)
        self._recorder.record(sim, **kwargs)
        if len(self._recorder) - self._sent >= self.flush_every:
            self.flush()

    def flush(self) -> None:
        """Send the rows not yet sent."""
        if self._recorder is None or len(self._recorder) == self._sent:
            return
        rollout = self._recorder.rollout()
        log_rollout(
            rollout, recording=self.recording, entity_prefix=self.prefix, start=self._sent,
            log_static=not self._static_sent, time_offset_s=self._time_offset_s,
            step_offset=self._step_offset, **self._kwargs,
        )  # fmt: skip
        self._static_sent = True
        self._sent = len(self._recorder)

    def end_episode(self) -> None:
        """Flush and start a new episode after the current one on the timelines."""
        if self._recorder is None or len(self._recorder) == 0:
            return
        self.flush()
        rollout = self._recorder.rollout()
        dt = rollout.control_dt_s if rollout.num_steps > 1 else 0.0
        self._time_offset_s += float(rollout.time_s[-1]) + dt
        self._step_offset += rollout.num_steps
        self._recorder = None
        self._sent = 0

    def close(self) -> None:
        """Flush and disconnect."""
        self.flush()
        self.recording.flush()
        self.recording.disconnect()
