"""Benchmark figures (matplotlib, Agg backend: no display needed).

- ``plot_step_responses``: per scenario, the first episodes' achieved attitude offsets
  ``r + e`` on each counted axis, every agent overlaid on the same episode, the reference dashed;
- ``plot_metric_bars``: per scenario, one panel per metric, a bar per agent with its bootstrap
  interval as the error bar.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tvc_gym.evaluation.metrics import METRICS  # noqa: E402
from tvc_gym.evaluation.rollouts import EpisodeBatch  # noqa: E402

__all__ = ["BAR_KEYS", "plot_metric_bars", "plot_step_responses"]

BAR_KEYS = (
    "failure_rate",
    "rms_attitude_error_deg",
    "cvar_attitude_error_deg",
    "settling_time_s",
    "control_effort",
    "actuator_rate_per_s",
)
"""Metrics drawn as bars."""

AXIS_NAMES = ("roll", "pitch", "yaw")


def save_figure(fig, path: str | Path, dpi: int = 110) -> Path:
    """Lay out, write (creating the folder) and close ``fig``; returns the path written."""
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def plot_step_responses(
    batches: Mapping[str, EpisodeBatch], path: str | Path, episodes: int = 4
) -> Path:
    """Achieved vs reference attitude offsets [deg] of the first ``episodes`` episodes.

    Args:
        batches: Agent name -> the agent's batch of one scenario (same episodes).
        path: Output PNG.
        episodes: Episodes (rows of the figure).
    """
    first = next(iter(batches.values()))
    axes_idx = np.flatnonzero(first.axes)
    rows = max(1, min(episodes, first.num_episodes))
    fig, grid = plt.subplots(
        rows, axes_idx.size, figsize=(4.2 * axes_idx.size, 2.3 * rows), squeeze=False,
        sharex=True,
    )  # fmt: skip
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for r in range(rows):
        for c, axis in enumerate(axes_idx):
            ax = grid[r, c]
            ref = np.degrees(first.reference_rad[:, r, axis])
            ax.plot(first.time_s, ref, "k--", lw=1.0, label="reference")
            for j, (name, batch) in enumerate(batches.items()):
                y = np.degrees(batch.achieved_rad[:, r, axis])
                label = name + (" (failed)" if batch.failed[r] else "")
                ax.plot(batch.time_s, y, color=colors[j % len(colors)], lw=1.2, label=label)
            if r == 0:
                ax.set_title(f"{AXIS_NAMES[axis]} offset [deg]")
            if c == 0:
                ax.set_ylabel(f"episode {r} (seed {int(first.seeds[r])})", fontsize=8)
            ax.grid(alpha=0.3)
            if r == 0 and c == axes_idx.size - 1:
                ax.legend(fontsize=7, loc="best")
    for ax in grid[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"{first.scenario}: achieved attitude offset r + e vs reference", fontsize=10)
    return save_figure(fig, path)


def plot_metric_bars(
    rows: Sequence[Mapping[str, Any]], scenario: str, path: str | Path,
    keys: Sequence[str] = BAR_KEYS, confidence: float = 0.95,
) -> Path:  # fmt: skip
    """Bars per agent for one scenario, one panel per metric, bootstrap intervals as error bars."""
    chosen = [r for r in rows if r["scenario"] == scenario]
    names = [str(r["agent"]) for r in chosen]
    info = {m.key: m for m in METRICS}
    fig, grid = plt.subplots(1, len(keys), figsize=(2.6 * len(keys), 3.0), squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    x = np.arange(len(names))
    for ax, key in zip(grid[0], keys, strict=True):
        values = np.array([np.nan if r.get(key) is None else r[key] for r in chosen], float)
        low = np.array([_ci(r, key, 0) for r in chosen])
        high = np.array([_ci(r, key, 1) for r in chosen])
        err = np.vstack([np.clip(values - low, 0, None), np.clip(high - values, 0, None)])
        ax.bar(x, np.nan_to_num(values), yerr=np.nan_to_num(err), capsize=3,
               color=[colors[i % len(colors)] for i in range(len(names))])  # fmt: skip
        unit = info[key].unit
        ax.set_title(f"{info[key].header}" + ("" if unit == "-" else f" [{unit}]"), fontsize=9)
        ax.set_xticks(x, names, rotation=30, fontsize=8)
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(f"{scenario}: mean and {100 * confidence:.0f}% bootstrap interval", fontsize=10)
    return save_figure(fig, path)


def _ci(row: Mapping[str, Any], key: str, side: int) -> float:
    ci = row.get(f"{key}_ci") or [None, None]
    value = ci[side]
    return np.nan if value is None else float(value)
