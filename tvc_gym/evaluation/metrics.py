"""Benchmark metrics: per-episode values, then means with bootstrap confidence intervals.

Per episode (``episode_metrics``; e = the counted components of the true attitude error, |e| its
norm, a the actions in [-1, 1], dt the control step, T_ep the steps flown):

- ``failed``: 1 if the episode terminated (crash, limit) before the time limit;
- ``rms_attitude_error_deg``: ``sqrt(mean_k |e_k|^2)`` over the rows flown (reset included);
- ``max_attitude_error_deg``: ``max_k |e_k|``;
- ``iae_deg_s``: ``sum_k |e_k| dt``; ``itae_deg_s2``: ``sum_k t_k |e_k| dt``;
- ``control_effort``: ``mean_k mean_j a_kj^2`` (action units, as the env's effort term);
- ``actuator_rate_per_s``: ``mean_k mean_j |a_kj - a_k-1,j| / dt`` (a_-1 = 0, as the env's
  ``previous_action``); ``action_total_variation``: ``mean_j sum_k |a_kj - a_k-1,j|``;
- ``saturation_fraction``: fraction of steps with some ``|a_kj| >= saturation_threshold``;
- ``episode_return``: the sum of the env's rewards.

Step-response metrics, for every counted axis whose reference is a ``step`` of amplitude
``|A| >= min_step_deg`` in an episode that did not fail (classical definitions, e.g. Ogata,
*Modern Control Engineering*, 5th ed., sec. 5-3), on the achieved offset ``y = r + e`` with ``y0``
its value just before the step at ``t0`` and ``s = (y - y0) / (A - y0)`` (axes with
``|A - y0| < |A| / 2``, already more than halfway at the step, are left out):

- ``rise_time_s``: from s = 0.1 to s = 0.9 (NaN if 0.9 is never reached);
- ``overshoot_pct``: ``100 max(0, max s - 1)``;
- ``settling_time_s``: from t0 to the last time ``|y - A|`` exceeds the band
  ``max(settling_band |A - y0|, settling_floor_deg)``, plus one step (NaN if still outside at the
  end);
- ``steady_state_error_deg``: ``mean |y - A|`` over the last ``steady_window_s``.

An episode's step metric is the mean over its step axes (NaN without one). Scenario values
(``aggregate``) are means over the episodes where the metric is defined, with percentile
bootstrap intervals (Efron & Tibshirani, *An Introduction to the Bootstrap*, 1993, ch. 13) from
``bootstrap_samples`` resamples of the episodes, and ``cvar_attitude_error_deg``, the CVaR at
level alpha of the per-episode RMS error: the mean of the worst ``ceil((1 - alpha) n)`` episodes
(Rockafellar & Uryasev, 2000), with its own bootstrap interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tvc_gym.envs import tasks as tk
from tvc_gym.evaluation.rollouts import EpisodeBatch
from tvc_gym.evaluation.suite import MetricSettings

__all__ = ["METRICS", "MetricInfo", "aggregate", "cvar", "episode_metrics"]


@dataclass(frozen=True)
class MetricInfo:
    """A reported metric: key, table header, unit."""

    key: str
    header: str
    unit: str


METRICS: tuple[MetricInfo, ...] = (
    MetricInfo("failure_rate", "fail", "-"),
    MetricInfo("rms_attitude_error_deg", "RMS err", "deg"),
    MetricInfo("cvar_attitude_error_deg", "CVaR err", "deg"),
    MetricInfo("max_attitude_error_deg", "max err", "deg"),
    MetricInfo("iae_deg_s", "IAE", "deg s"),
    MetricInfo("itae_deg_s2", "ITAE", "deg s^2"),
    MetricInfo("rise_time_s", "rise", "s"),
    MetricInfo("overshoot_pct", "overshoot", "%"),
    MetricInfo("settling_time_s", "settle", "s"),
    MetricInfo("steady_state_error_deg", "ss err", "deg"),
    MetricInfo("control_effort", "effort", "-"),
    MetricInfo("actuator_rate_per_s", "rate", "1/s"),
    MetricInfo("action_total_variation", "TV", "-"),
    MetricInfo("saturation_fraction", "sat", "-"),
    MetricInfo("episode_return", "return", "-"),
)
"""Reported metrics, in table order."""

STEP_KEYS = ("rise_time_s", "overshoot_pct", "settling_time_s", "steady_state_error_deg")


def _step_metrics(
    y: np.ndarray, target: float, k0: int, dt: float, settings: MetricSettings
) -> tuple[float, float, float, float]:
    """Rise, overshoot, settling, steady-state error of one step response (module docstring).

    Args:
        y: (L,) achieved offset [rad] over the rows flown.
        target: Step amplitude A [rad].
        k0: First row at or after the step time (>= 1).
        dt: Control step [s].
        settings: Bands and windows.
    """
    y0 = y[k0 - 1]
    span = target - y0
    after = y[k0:]
    if after.size == 0 or abs(span) < 0.5 * abs(target):
        # Already more than halfway there when the step came (a preceding error): the normalized
        # response s would divide by a small span; no step metrics for this axis.
        return (math.nan,) * 4
    s = (after - y0) / span
    t = np.arange(after.size) * dt
    reached_10 = np.flatnonzero(s >= 0.1)
    reached_90 = np.flatnonzero(s >= 0.9)
    rise = t[reached_90[0]] - t[reached_10[0]] if reached_90.size else math.nan
    overshoot = 100.0 * max(0.0, float(np.max(s)) - 1.0)
    band = max(settings.settling_band * abs(span), settings.settling_floor_rad)
    outside = np.flatnonzero(np.abs(after - target) > band)
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == after.size - 1:
        settling = math.nan
    else:
        settling = t[outside[-1]] + dt
    window = max(1, round(settings.steady_window_s / dt))
    steady = math.degrees(float(np.mean(np.abs(after[-window:] - target))))
    return rise, overshoot, settling, steady


def episode_metrics(batch: EpisodeBatch, settings: MetricSettings) -> dict[str, np.ndarray]:
    """(N,) per-episode values of every metric except the CVaR (module docstring)."""
    n = batch.num_episodes
    dt = batch.control_dt_s
    out = {key: np.full(n, np.nan) for key in (m.key for m in METRICS)}
    out.pop("cvar_attitude_error_deg")
    out["failed"] = out.pop("failure_rate")
    axes = batch.axes
    achieved = batch.achieved_rad
    for i in range(n):
        length = int(batch.lengths[i])
        e = batch.error_rad[: length + 1, i][:, axes]
        norm = np.degrees(np.sqrt(np.sum(e * e, axis=1)))
        t = batch.time_s[: length + 1]
        a = batch.actions[:length, i]
        da = np.abs(np.diff(a, axis=0, prepend=np.zeros((1, a.shape[1]))))
        out["failed"][i] = float(batch.failed[i])
        out["rms_attitude_error_deg"][i] = math.sqrt(float(np.mean(norm**2)))
        out["max_attitude_error_deg"][i] = float(np.max(norm))
        out["iae_deg_s"][i] = float(np.sum(norm[1:]) * dt)
        out["itae_deg_s2"][i] = float(np.sum(t[1:] * norm[1:]) * dt)
        out["control_effort"][i] = float(np.mean(a * a))
        out["actuator_rate_per_s"][i] = float(np.mean(da) / dt)
        out["action_total_variation"][i] = float(np.mean(np.sum(da, axis=0)))
        out["saturation_fraction"][i] = float(
            np.mean(np.any(np.abs(a) >= settings.saturation_threshold, axis=1))
        )
        out["episode_return"][i] = float(np.sum(batch.rewards[:length, i]))
        if batch.failed[i]:
            continue
        steps = []
        for axis in np.flatnonzero(axes):
            row = batch.reference_rows[i, axis]
            amplitude = float(row[tk.R_AMPLITUDE])
            if int(row[tk.R_KIND]) != tk.K_STEP:
                continue
            if abs(amplitude) < settings.min_step_rad:
                continue
            k0 = max(1, math.ceil(float(row[tk.R_START]) / dt - 1e-9))
            if k0 >= length:
                continue
            y = achieved[: length + 1, i, axis]
            steps.append(_step_metrics(y, amplitude, k0, dt, settings))
        if steps:
            values = np.array(steps)
            for j, key in enumerate(STEP_KEYS):
                column = values[:, j]
                finite = column[np.isfinite(column)]
                out[key][i] = float(np.mean(finite)) if finite.size else math.nan
    return out


def cvar(values: np.ndarray, alpha: float) -> float:
    """Mean of the worst (largest) ``ceil((1 - alpha) n)`` values (NaN for none)."""
    x = np.sort(np.asarray(values, dtype=np.float64)[np.isfinite(values)])
    if x.size == 0:
        return math.nan
    m = max(1, math.ceil((1.0 - alpha) * x.size - 1e-9))
    return float(np.mean(x[-m:]))


def _bootstrap(
    values: np.ndarray, statistic: str, settings: MetricSettings
) -> tuple[float, float, float, int]:
    """(estimate, low, high, count) of the mean or the CVaR of the finite values."""
    x = np.asarray(values, dtype=np.float64)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return math.nan, math.nan, math.nan, 0
    if statistic == "mean":
        estimate = float(np.mean(x))
    else:
        estimate = cvar(x, settings.cvar_alpha)
    if settings.bootstrap_samples == 0 or x.size == 1:
        return estimate, estimate, estimate, int(x.size)
    # One fixed generator per call: the same resamples for every agent (paired comparisons) and
    # the same JSON for the same command.
    rng = np.random.default_rng(settings.bootstrap_seed)
    samples = x[rng.integers(0, x.size, size=(settings.bootstrap_samples, x.size))]
    if statistic == "mean":
        stats = samples.mean(axis=1)
    else:
        m = max(1, math.ceil((1.0 - settings.cvar_alpha) * x.size - 1e-9))
        stats = np.sort(samples, axis=1)[:, -m:].mean(axis=1)
    tail = 50.0 * (1.0 - settings.confidence)
    low, high = np.percentile(stats, [tail, 100.0 - tail])
    return estimate, float(low), float(high), int(x.size)


def aggregate(per_episode: dict[str, np.ndarray], settings: MetricSettings) -> dict[str, object]:
    """Scenario row: ``{key: mean, key_ci: [low, high], key_n: count}`` for every metric."""
    row: dict[str, object] = {}
    for info in METRICS:
        if info.key == "cvar_attitude_error_deg":
            values, statistic = per_episode["rms_attitude_error_deg"], "cvar"
        elif info.key == "failure_rate":
            values, statistic = per_episode["failed"], "mean"
        else:
            values, statistic = per_episode[info.key], "mean"
        estimate, low, high, count = _bootstrap(values, statistic, settings)
        row[info.key] = _json_float(estimate)
        row[f"{info.key}_ci"] = [_json_float(low), _json_float(high)]
        if info.key in STEP_KEYS:
            row[f"{info.key}_n"] = count
    return row


def _json_float(value: float) -> float | None:
    """A finite float rounded to 6 significant digits, or None (JSON has no NaN)."""
    if value is None or not math.isfinite(value):
        return None
    return float(f"{value:.6g}")
