"""Learning-curve figure from metrics.csv files (tvc_gym.training.curves)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from tvc_gym.training.callbacks import CSV_COLUMNS
from tvc_gym.training.curves import PANELS, load_curve, main


def _run(tmp_path, name, rows):
    run = tmp_path / name
    run.mkdir()
    with (run / "metrics.csv").open("w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=CSV_COLUMNS)
        writer.writeheader()
        for steps, wall, ret, fail, rms in rows:
            writer.writerow({"timesteps": steps, "wall_s": wall, "steps_per_s": 1.0,
                             "train_return_mean": "", "train_length_mean": "",
                             "eval_return_mean": ret, "eval_failure_rate": fail,
                             "eval_rms_attitude_error_deg": rms, "best": 0})  # fmt: skip
    return run


def test_curves_read_and_plot(tmp_path):
    # rows out of order (a resumed run appends): sorted by timesteps
    a = _run(tmp_path, "a", [(2000, 20.0, 50.0, 0.5, 9.0), (1000, 10.0, 10.0, 1.0, 20.0)])
    b = _run(tmp_path, "b", [(1000, 12.0, 30.0, 0.25, 12.0)])
    curve = load_curve(a)
    assert curve["timesteps"].tolist() == [1000, 2000]
    assert curve["wall_s"].tolist() == [10.0, 20.0]
    assert np.array_equal(curve["eval_failure_rate"], [1.0, 0.5])
    assert set(curve) == {"timesteps", "wall_s", *(k for k, _ in PANELS)}
    png = tmp_path / "img" / "curves.png"
    assert main([str(a), str(b), "--out", str(png), "--title", "t"]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_curves_errors(tmp_path, capsys):
    assert main([str(tmp_path / "missing"), "--out", str(tmp_path / "x.png")]) == 2
    assert "metrics.csv" in capsys.readouterr().err
    empty = _run(tmp_path, "empty", [])
    with pytest.raises(ValueError, match="no evaluation rows"):
        load_curve(empty)
