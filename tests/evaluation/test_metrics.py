"""Benchmark metrics against closed-form step responses and hand-computed statistics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tvc_gym.envs import tasks as tk
from tvc_gym.evaluation.metrics import aggregate, cvar, episode_metrics
from tvc_gym.evaluation.rollouts import EpisodeBatch
from tvc_gym.evaluation.suite import MetricSettings

DT = 0.01
STEPS = 1000


def _batch(achieved_pitch: np.ndarray, amplitude: float, start_s: float, failed=False):
    """One episode, a pitch step reference of ``amplitude`` [rad] at ``start_s``."""
    t = np.arange(STEPS + 1) * DT
    reference = np.zeros((STEPS + 1, 1, 3))
    reference[t >= start_s - 1e-12, 0, 1] = amplitude
    error = np.zeros_like(reference)
    error[:, 0, 1] = achieved_pitch - reference[:, 0, 1]
    rows = np.zeros((1, 3, tk.NR))
    rows[0, 1, tk.R_KIND] = tk.K_STEP
    rows[0, 1, tk.R_AMPLITUDE] = amplitude
    rows[0, 1, tk.R_START] = start_s
    actions = np.zeros((STEPS, 1, 4))
    actions[::2, 0, 0] = 0.5  # alternating 0.5, 0: |da| = 0.5 every step
    actions[:10, 0, 1] = 1.0  # 10 steps at the limit
    return EpisodeBatch(
        agent="a", scenario="s", control_dt_s=DT, time_s=t, error_rad=error,
        reference_rad=reference, actions=actions, rewards=np.ones((STEPS, 1)),
        lengths=np.array([STEPS]), failed=np.array([failed]), reasons=np.array([""], object),
        reference_rows=rows, axes=np.array([True, True, True]), seeds=np.array([0]),
    )  # fmt: skip


def test_first_order_step_closed_form():
    """y = A (1 - exp(-(t - t0) / tau)): rise tau ln 9, settling (5%) tau ln 20, no overshoot.

    Tolerance: one control step (the metrics read sampled data, dt = 0.01 s).
    """
    tau, amplitude, t0 = 0.3, math.radians(10.0), 1.0
    t = np.arange(STEPS + 1) * DT
    y = np.where(t >= t0 - 1e-12, amplitude * (1.0 - np.exp(-(t - t0) / tau)), 0.0)
    settings = MetricSettings(settling_floor_deg=0.0)
    m = episode_metrics(_batch(y, amplitude, t0), settings)
    assert m["rise_time_s"][0] == pytest.approx(tau * math.log(9.0), abs=DT)
    assert m["settling_time_s"][0] == pytest.approx(tau * math.log(20.0), abs=DT)
    assert m["overshoot_pct"][0] == 0.0
    # steady state: mean |A exp(-(t - t0)/tau)| over the last 1 s, ~ A e^-30: zero to 1e-9 deg.
    assert m["steady_state_error_deg"][0] == pytest.approx(0.0, abs=1e-9)
    # effort = mean a^2 = (0.5 * 0.25 + 10 / 1000) / 4; rate = mean |da| / dt = 0.5 / 4 / dt + ...
    assert m["control_effort"][0] == pytest.approx((0.5 * 0.25 + 10 / STEPS) / 4, rel=1e-12)
    expected_rate = (0.5 + 2 / STEPS) / 4 / DT  # channel 0: 0.5 each step; channel 1: two jumps
    assert m["actuator_rate_per_s"][0] == pytest.approx(expected_rate, rel=1e-12)
    assert m["saturation_fraction"][0] == pytest.approx(10 / STEPS)
    assert m["episode_return"][0] == pytest.approx(STEPS)


def test_second_order_overshoot_closed_form():
    """Underdamped 2nd order: overshoot 100 exp(-zeta pi / sqrt(1 - zeta^2)) (Ogata eq. 5-21).

    Tolerance 0.2 percentage points: the peak is sampled at dt = 0.01 s on a 1.3 s period.
    """
    zeta, wn, amplitude, t0 = 0.3, 5.0, math.radians(8.0), 2.0
    t = np.arange(STEPS + 1) * DT
    s = np.clip(t - t0, 0.0, None)
    wd = wn * math.sqrt(1 - zeta**2)
    phi = math.acos(zeta)
    unit = 1 - np.exp(-zeta * wn * s) * np.sin(wd * s + phi) / math.sqrt(1 - zeta**2)
    y = np.where(t >= t0 - 1e-12, amplitude * unit, 0.0)
    m = episode_metrics(_batch(y, amplitude, t0), MetricSettings())
    expected = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert m["overshoot_pct"][0] == pytest.approx(expected, abs=0.2)


def test_error_integrals_and_failure():
    """Constant 2 deg pitch error over a failed 10 s episode: RMS 2, IAE 2 * 10, ITAE 2 * 50.5."""
    amplitude = math.radians(10.0)
    t = np.arange(STEPS + 1) * DT
    y = np.where(t >= 1.0, amplitude, 0.0) + math.radians(2.0)
    m = episode_metrics(_batch(y, amplitude, 1.0, failed=True), MetricSettings())
    assert m["rms_attitude_error_deg"][0] == pytest.approx(2.0, rel=1e-9)
    assert m["iae_deg_s"][0] == pytest.approx(2.0 * STEPS * DT, rel=1e-9)
    # sum_k t_k * 2 dt for t_k = k dt, k = 1..1000: 2 dt^2 * 1000 * 1001 / 2
    assert m["itae_deg_s2"][0] == pytest.approx(2.0 * DT * DT * STEPS * (STEPS + 1) / 2, rel=1e-9)
    assert m["failed"][0] == 1.0
    assert math.isnan(m["rise_time_s"][0])  # no step metrics for failed episodes


def test_cvar_and_bootstrap():
    """CVaR_0.9 of 1..20 = mean of the worst 2 = 19.5; a constant sample has a zero-width CI."""
    assert cvar(np.arange(1.0, 21.0), 0.9) == 19.5
    assert cvar(np.arange(1.0, 11.0), 0.75) == 9.0  # worst ceil(2.5) = 3: (8 + 9 + 10) / 3
    per = {k: np.full(8, 3.0) for k in ("rms_attitude_error_deg", "failed")}
    for key in ("max_attitude_error_deg", "iae_deg_s", "itae_deg_s2", "rise_time_s",
                "overshoot_pct", "settling_time_s", "steady_state_error_deg", "control_effort",
                "actuator_rate_per_s", "action_total_variation", "saturation_fraction",
                "episode_return"):  # fmt: skip
        per[key] = np.arange(8.0)
    row = aggregate(per, MetricSettings())
    assert row["rms_attitude_error_deg"] == 3.0
    assert row["rms_attitude_error_deg_ci"] == [3.0, 3.0]
    assert row["iae_deg_s"] == 3.5
    low, high = row["iae_deg_s_ci"]
    # bootstrap of the mean of 0..7 (sd 2.29, se 0.81): the 95% interval is about +-1.6
    assert 1.5 < low < 3.5 < high < 5.5
