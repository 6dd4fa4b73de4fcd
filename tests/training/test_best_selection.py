"""Best-model selection of the training evaluation: fewest failures first, then mean return."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tvc_gym.config.reading import ConfigError
from tvc_gym.training import callbacks
from tvc_gym.training.callbacks import EvaluationCallback, is_better
from tvc_gym.training.config import parse_train_config

INF = math.inf


@pytest.mark.parametrize(
    ("failure", "ret", "best_failure", "best_ret", "best_by", "expected"),
    [
        (0.0, 700.0, 0.0625, 900.0, "failure_rate", True),  # fewer failures beat a higher return
        (0.0625, 950.0, 0.0, 700.0, "failure_rate", False),  # more failures lose to any return
        (0.0, 800.0, 0.0, 700.0, "failure_rate", True),  # tie on failures: the higher return
        (0.0, 700.0, 0.0, 700.0, "failure_rate", False),  # an equal evaluation is not better
        (1.0, -50.0, INF, -INF, "failure_rate", True),  # the first evaluation is the best
        (0.0625, 950.0, 0.0, 700.0, "return", True),  # "return": failures ignored
        (0.0, 700.0, 0.0625, 900.0, "return", False),
    ],
)
def test_is_better(failure, ret, best_failure, best_ret, best_by, expected):
    assert is_better(failure, ret, best_failure, best_ret, best_by) is expected


class _Logger:
    def record(self, key, value):
        pass


class _Model:
    logger = _Logger()
    num_timesteps = 0

    def get_env(self):
        return None  # no VecNormalize statistics


@pytest.mark.parametrize(
    ("best_by", "saved"),
    [("failure_rate", [1, 2, 4]), ("return", [1, 3])],
)
def test_evaluation_keeps_the_selected_model(tmp_path, monkeypatch, best_by, saved):
    """Scripted evaluations (failed episodes, returns): best/ is written at the selected ones."""
    script = [
        ([1, 1, 0, 0], 500.0),  # 1: first, best under both rules
        ([1, 0, 0, 0], 400.0),  # 2: fewer failures, lower return
        ([1, 1, 0, 0], 900.0),  # 3: more failures, highest return
        ([1, 0, 0, 0], 450.0),  # 4: same failures as 2, higher return
        ([1, 0, 0, 0], 420.0),  # 5: same failures, lower return
    ]
    calls = iter(script)
    state = {}

    def fake_metrics(batch, settings):
        failed, ret = next(calls)
        return {
            "failed": np.asarray(failed, dtype=float),
            "episode_return": np.full(4, ret),
            "rms_attitude_error_deg": np.ones(4),
        }

    written = []
    monkeypatch.setattr(callbacks, "run_agent", lambda *a, **k: None)
    monkeypatch.setattr(callbacks, "episode_metrics", fake_metrics)
    monkeypatch.setattr(callbacks, "save_model_dir",
                        lambda *a, **k: written.append(state["k"]))  # fmt: skip
    evaluation = EvaluationCallback(None, tmp_path, 1000, 0, "ppo", "env", best_by=best_by)
    evaluation.model = _Model()
    evaluation._on_training_start()
    rows = []
    for k in range(1, len(script) + 1):
        state["k"] = k
        evaluation.num_timesteps = 1000 * k
        rows.append(evaluation.evaluate())
    assert written == saved
    assert [r["best"] for r in rows] == [int(k in saved) for k in range(1, 6)]
    best = saved[-1] - 1
    assert evaluation.best_return == script[best][1]
    assert evaluation.best_failure_rate == np.mean(script[best][0])


def test_best_by_is_validated():
    recipe = {"algorithm": "ppo", "total_steps": 10, "evaluation": {"best_by": "rms"}}
    with pytest.raises(ConfigError, match="evaluation.best_by: not an allowed value"):
        parse_train_config(recipe)
    recipe["evaluation"] = {}
    assert parse_train_config(recipe).evaluation.best_by == "failure_rate"
