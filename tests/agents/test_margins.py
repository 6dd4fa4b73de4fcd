"""Stability margins: loop breaking against a closed form, and the design's margins."""

from __future__ import annotations

import numpy as np
import pytest

from tvc_gym.agents.base import ControlContext
from tvc_gym.agents.lqr import LQRController
from tvc_gym.agents.margins import LinearLoop, lqr_loops, margins_of, pid_loops
from tvc_gym.agents.pid import PIDController
from tvc_gym.envs.config import default_fields, load_env_config
from tvc_gym.envs.layout import TVC_ACTION_NAMES, ObservationLayout


def test_margins_of_a_delayed_integrator_match_the_closed_form():
    """Plant ``x+ = x + T d``, ``d+ = u`` (an integrator behind a one-sample delay), ``u = -K x``:
    ``L(z) = K T / (z (z - 1))``. On the unit circle ``|L| = K T / (2 sin(w T / 2))`` and
    ``angle L = -pi/2 - 1.5 w T``, so ``w_c = (2 / T) asin(K T / 2)``, ``PM = pi/2 - 1.5 w_c T``,
    the phase crossover is ``pi / (3 T)`` with ``GM = 1 / (K T)``, and the delay margin is
    ``PM / w_c``. Tolerances: the margins come from a 4000-point frequency grid (0.1 %)."""
    t, k = 0.01, 10.0
    loop = LinearLoop(
        Ap=np.array([[1.0, t], [0.0, 0.0]]), Bp=np.array([[0.0], [1.0]]),
        Cp=np.array([[1.0, 0.0]]), Ac=np.zeros((1, 1)), Bc=np.zeros((1, 1)),
        Cc=np.zeros((1, 1)), Dc=np.array([[-k]]), channels=(0,), dt_s=t,
    )  # fmt: skip
    (m,) = margins_of(loop)
    wc = 2.0 / t * np.arcsin(k * t / 2.0)
    pm = np.pi / 2 - 1.5 * wc * t
    assert m.crossover_rad_s == pytest.approx(wc, rel=1e-3)
    assert m.phase_margin_deg == pytest.approx(np.degrees(pm), abs=0.1)
    assert m.gain_margin_db == pytest.approx(20 * np.log10(1.0 / (k * t)), abs=0.05)
    assert m.delay_margin_s == pytest.approx(pm / wc, rel=2e-3)
    # The closed loop is z^2 - z + K T = 0 (and the dummy controller state at 0).
    eig = np.sort(np.abs(np.linalg.eigvals(loop.closed())))
    expected = np.sort(np.abs(np.append(np.roots([1.0, -1.0, k * t]), 0.0)))
    np.testing.assert_allclose(eig, expected, atol=1e-12)


@pytest.fixture(scope="module")
def controllers():
    cfg = load_env_config("attitude_tracking")
    layout = ObservationLayout.build(default_fields(cfg), cfg.observation.source, TVC_ACTION_NAMES)
    ctx = ControlContext.from_config(cfg, layout)
    return LQRController(ctx), PIDController(ctx)


def test_design_margins_at_the_operating_point(controllers):
    """The shipped (tuned) gains at 17 m/s, tvc_av: every TVC loop keeps at least 6 dB of gain
    margin (either way: the pitch loop of the open-loop unstable airframe is conditionally
    stable), 30 deg of phase margin (either way: with the other loops closed, the loop broken at
    the throttle is open-loop unstable and its Nyquist curve passes -1 on the lead side) and
    40 ms (four control steps) of delay margin; the canard and throttle loops 100 ms. Classical
    requirements (MIL-F-9490D: 6 dB, 45 deg) are met by the LQR's TVC loops; the PID's tuned
    cascade trades phase margin (30-45 deg) for tracking."""
    lqr, pid = controllers
    design = next(d for d in lqr.designs if abs(d.point.trim.airspeed_m_s - 17.0) < 1e-6)
    for loop, name in ((lqr_loops(design), "LQR"), (pid_loops(design, pid.gains, False), "PID")):
        for m in margins_of(loop):
            assert abs(m.gain_margin_db) >= 6.0, (name, m)
            assert abs(m.phase_margin_deg) >= 30.0, (name, m)
            floor = 0.04 if m.channel.startswith("gimbal") else 0.1
            assert m.delay_margin_s >= floor, (name, m)
