"""LQR baseline: discretization, Riccati solutions, closed-loop stability at every point."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

import tvc_gym  # noqa: F401  (registers the env ids)
from tvc_gym.agents.base import ControlContext
from tvc_gym.agents.lqr import LQRConfig, LQRController
from tvc_gym.agents.margins import closed_loop_eigenvalues, lqr_loops, pid_loops
from tvc_gym.agents.pid import PIDController
from tvc_gym.envs.config import default_fields, load_env_config
from tvc_gym.envs.layout import TVC_ACTION_NAMES, ObservationLayout
from tvc_gym.evaluation import AgentSpec, run_suite
from tvc_gym.evaluation.scenarios import scenario_suite


def _context(vehicle: str, task: str) -> ControlContext:
    cfg = load_env_config(task, {"vehicle": vehicle})
    layout = ObservationLayout.build(default_fields(cfg), cfg.observation.source, TVC_ACTION_NAMES)
    return ControlContext.from_config(cfg, layout)


@pytest.fixture(scope="module", params=[("tvc_av", "attitude_tracking"), ("tvc_av", "hover"),
                                        ("tvc_av_estimated", "attitude_tracking"),
                                        ("tvc_av_estimated", "hover")])  # fmt: skip
def controllers(request):
    ctx = _context(*request.param)
    return request.param, LQRController(ctx), PIDController(ctx)


def test_closed_loop_eigenvalues_inside_the_unit_circle(controllers):
    """Acceptance: at every design point of both presets and both tasks, the discrete closed loop
    (plant with servo lag, delay and spool; Kalman filter, integrators and gain; or the PID with
    its throttle loop) has every eigenvalue inside the unit circle. The margin 1 - 1e-6 excludes
    round-off on a marginal mode; the slowest modes sit near 0.9999 (the LQR's slow speed and the
    hover integrator leak, T / 20 s = 5e-4 from 1)."""
    (vehicle, task), lqr, pid = controllers
    hover = task == "hover"
    for design in lqr.designs:
        rho_lqr = np.abs(closed_loop_eigenvalues(lqr_loops(design))).max()
        rho_pid = np.abs(closed_loop_eigenvalues(pid_loops(design, pid.gains, hover))).max()
        assert rho_lqr < 1.0 - 1e-6, (vehicle, task, design.point.trim.airspeed_m_s, rho_lqr)
        assert rho_pid < 1.0 - 1e-6, (vehicle, task, design.point.trim.airspeed_m_s, rho_pid)
    if not hover:  # the envelope is covered: 8 points for tvc_av (13.1-21.6 m/s)
        assert len(lqr.designs) >= 8


def test_zoh_discretization_is_the_matrix_exponential(controllers):
    """``Ad = expm(A T)`` and ``Bd`` from the augmented exponential (Van Loan), to 1e-10."""
    _, lqr, _ = controllers
    d = lqr.designs[0]
    names = d.point.model.state_names
    si = [names.index(s) for s in d.states]
    a = d.point.model.A[np.ix_(si, si)]
    b = d.point.model.B[np.ix_(si, list(d.channels))]
    n, m = b.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = a, b
    e = expm(big * d.dt_s)
    np.testing.assert_allclose(d.Ad, e[:n, :n], atol=1e-10)
    np.testing.assert_allclose(d.Bd, e[:n, n:], atol=1e-10)


def test_lqr_gain_is_the_limit_of_the_riccati_recursion():
    """Independent of scipy's DARE solver: iterating the Riccati difference equation
    ``P <- Q + A^T P (A - B K(P))`` to convergence gives the design's gain (1e-6 relative)."""
    d = LQRController(_context("tvc_av", "attitude_tracking")).designs[3]
    a, b, q, r = d.A, d.B, d.Qd, d.Rd
    p = q.copy()
    for _ in range(100000):
        bp = b.T @ p
        p_next = q + a.T @ p @ (a - b @ np.linalg.solve(r + bp @ b, bp @ a))
        done = np.max(np.abs(p_next - p)) <= 1e-13 * np.max(np.abs(p_next))
        p = p_next
        if done:
            break
    k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    np.testing.assert_allclose(k, d.K, rtol=1e-6, atol=1e-6 * np.abs(d.K).max())


def test_kalman_filter_is_stable_and_consistent():
    """The filter's error dynamics ``(I - L C) Ad`` are stable; ``P`` is a fixed point of the
    prediction recursion ``P <- Ad (P - P C^T S^-1 C P) Ad^T + W`` and
    ``L = P C^T S^-1``, ``S = C P C^T + V`` (1e-8 relative)."""
    d = LQRController(_context("tvc_av", "attitude_tracking")).designs[4]
    n = d.n
    assert np.abs(np.linalg.eigvals((np.eye(n) - d.L @ d.C) @ d.Ad)).max() < 1.0
    s = d.C @ d.P @ d.C.T + d.V
    gain = d.P @ d.C.T @ np.linalg.inv(s)
    np.testing.assert_allclose(d.L, gain, rtol=1e-8, atol=1e-8 * np.abs(gain).max())
    step = d.Ad @ (d.P - gain @ d.C @ d.P) @ d.Ad.T + d.W
    np.testing.assert_allclose(step, d.P, rtol=1e-8, atol=1e-8 * np.abs(d.P).max())


def test_lqr_config_validation():
    with pytest.raises(ValueError, match="gimbal_deg"):
        LQRConfig.model_validate({"weights": {"gimbal_deg": -1.0}})


def test_lqr_flies_the_nominal_suites():
    """Nominal vehicle, still air, the task's reference mix: every episode completes."""
    for task, n in (("attitude_tracking", 8), ("hover", 4)):
        suite = scenario_suite(task, "nominal", n, seed=100)
        row = run_suite(suite, [AgentSpec("lqr", LQRController.from_env)]).rows[0]
        assert row["failure_rate"] == 0.0, (task, row["failure_reasons"])


def test_model_based_lqr_yaw_step_response():
    """The Bryson design (``LQRConfig()``), true-state observations: a yaw step rises in under
    1.2 s (the 3 rad/s critically damped prefilter sets it: 1.12 s from 10 to 90 %), overshoots
    under 20 % and ends within 0.5 deg (servo deadband and backlash 0.2 deg each)."""
    suite = scenario_suite("attitude_tracking", "step_yaw", 6, seed=7,
                           overrides={"observation": {"source": "true"}})  # fmt: skip
    agent = AgentSpec("lqr", lambda env: LQRController.from_env(env, config=LQRConfig()))
    row = run_suite(suite, [agent]).rows[0]
    assert row["failure_rate"] == 0.0
    assert row["rise_time_s_n"] >= 2
    assert row["rise_time_s"] < 1.2
    assert row["overshoot_pct"] < 20.0
    assert row["steady_state_error_deg"] < 0.5


def test_closed_loop_obeys_the_separation_principle(controllers):
    """The loop's eigenvalues are those of the state feedback ``A - B K`` and of the filter's
    error dynamics ``(I - L C) Ad`` (separation principle: an independent reference for both
    closed-loop constructions, 1e-7); the margins' loop matrix adds only the zero eigenvalues of
    its copy of the commands in flight."""
    _, lqr, _ = controllers
    for d in lqr.designs[:: max(1, len(lqr.designs) // 3)]:
        expected = np.concatenate(
            [np.linalg.eigvals(d.A - d.B @ d.K),
             np.linalg.eigvals((np.eye(d.n) - d.L @ d.C) @ d.Ad)]
        )  # fmt: skip
        got = np.linalg.eigvals(d.closed_loop_matrix())
        np.testing.assert_allclose(np.sort(np.abs(got)), np.sort(np.abs(expected)), atol=1e-7)
        loop = np.sort(np.abs(closed_loop_eigenvalues(lqr_loops(d))))
        extra = loop.size - expected.size
        assert extra == len(d.servo_channels)
        np.testing.assert_allclose(loop[extra:], np.sort(np.abs(expected)), atol=1e-7)
        assert np.all(loop[:extra] < 1e-6)
