"""Learning curves of training runs: the evaluation rows of ``metrics.csv``, one line per run.

Command line::

    python -m tvc_gym.training.curves runs/ppo_attitude_s0 runs/ppo_attitude_s1
        --out docs/img/training_ppo_attitude.png --title "PPO attitude tracking"

Three panels against env steps: the mean evaluation return, the evaluation failure rate and the
mean RMS attitude error; each run is labelled with its name and its training wall-clock (the last
row's ``wall_s``).
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tvc_gym.evaluation.plots import save_figure  # noqa: E402

__all__ = ["PANELS", "load_curve", "main", "plot_curves"]

PANELS = (
    ("eval_return_mean", "eval return"),
    ("eval_failure_rate", "eval failure rate"),
    ("eval_rms_attitude_error_deg", "eval RMS attitude error [deg]"),
)
"""``metrics.csv`` columns drawn, with their axis labels."""


def load_curve(run_dir: str | Path) -> dict[str, np.ndarray]:
    """The numeric columns of ``run_dir/metrics.csv`` (rows sorted by ``timesteps``).

    Raises:
        FileNotFoundError: If the run has no ``metrics.csv``.
        ValueError: If it has no evaluation rows.
    """
    path = Path(run_dir) / "metrics.csv"
    rows = list(csv.DictReader(path.open()))
    if not rows:
        raise ValueError(f"{path}: no evaluation rows")
    rows.sort(key=lambda r: int(r["timesteps"]))
    keys = ("timesteps", "wall_s", *(key for key, _ in PANELS))
    return {k: np.array([float(r[k]) for r in rows]) for k in keys}


def plot_curves(
    runs: Sequence[str | Path], path: str | Path, title: str = "", labels: Sequence[str] = ()
) -> Path:
    """Draw the curves of ``runs`` into ``path`` (PNG); returns the path."""
    fig, axes = plt.subplots(1, len(PANELS), figsize=(4.2 * len(PANELS), 3.4))
    for k, run in enumerate(runs):
        curve = load_curve(run)
        name = labels[k] if k < len(labels) else Path(run).name
        label = f"{name} ({curve['wall_s'][-1]:.0f} s)"
        for ax, (key, _) in zip(axes, PANELS, strict=True):
            ax.plot(curve["timesteps"] / 1e6, curve[key], marker="o", markersize=3, label=label)
    for ax, (_, text) in zip(axes, PANELS, strict=True):
        ax.set_xlabel("env steps [M]")
        ax.set_ylabel(text)
        ax.grid(alpha=0.3)
    axes[1].set_ylim(-0.03, 1.03)
    axes[0].legend(fontsize=8, title="run (wall-clock)", title_fontsize=8)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    """Command line: ``RUN_DIR... --out PNG [--title T] [--labels L...]``."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run directories (metrics.csv)")
    parser.add_argument("--out", type=Path, required=True, help="PNG to write")
    parser.add_argument("--title", default="")
    parser.add_argument("--labels", nargs="*", default=(), help="one label per run")
    args = parser.parse_args(argv)
    try:
        plot_curves(args.runs, args.out, args.title, args.labels)
    except (FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
