"""The fused env step equals the composition of the standalone objects, bit for bit.

``engine_step.engine_step`` runs actions, wind, physics, sensors, AHRS and observation in one
compiled call. The reference here composes the public pieces one after the other, as a user of
the physics package would: ``actions.map_actions``, ``Simulator.step`` (which advances its
``WindField``), ``Simulator.outputs``, ``SensorSuite.measure``, ``AttitudeEstimator.update`` and
``observe.observe_rows``. Two engines built from the same configuration and seeds, one stepped
each way, must agree exactly: observations, rewards, termination codes, true states.
"""

from __future__ import annotations

import numpy as np
import pytest

from tvc_gym.envs import actions as act
from tvc_gym.envs import layout as lay
from tvc_gym.envs import observe as kn
from tvc_gym.envs.config import load_env_config
from tvc_gym.envs.engine import Engine
from tvc_gym.physics import state as sx


def _composed_step(e: Engine, a: np.ndarray) -> None:
    w = e.kernel_arrays()  # the engine's own arrays, by workspace field name
    bad = act.map_actions(
        a, w["mode"], w["center"], w["low"], w["high"], w["roll_range"], e.sim.params,
        w["commands"], e.clipped,
    )  # fmt: skip
    assert bad < 0
    e.sim.step(w["commands"])
    m = w["measured"]
    suite, estimator = e.source.suite, e.source.estimator
    if suite is not None:
        out = e.sim.outputs()
        r = suite.measure(
            e.sim.time_s, e.sim.state, out.specific_force_body_m_s2,
            out.angular_accel_body_rad_s2, e.sim.wind_ned_m_s,
        )  # fmt: skip
        m[:, lay.M_AIRSPEED] = r.calibrated_airspeed_m_s
        m[:, lay.M_ALTITUDE] = r.baro_altitude_m
        m[:, lay.M_ACCEL : lay.M_ACCEL + 3] = r.accel_m_s2
        m[:, lay.M_MAG : lay.M_MAG + 3] = r.mag
        if estimator is None:
            m[:, lay.M_OMEGA : lay.M_OMEGA + 3] = r.gyro_rad_s
        else:
            est = estimator.update(r, e.control_dt_s)
            m[:, lay.M_Q : lay.M_Q + 4] = est.q_body_to_ned
            m[:, lay.M_OMEGA : lay.M_OMEGA + 3] = est.omega_body_rad_s
    kn.observe_rows(
        e.rows, kn.MODE_STEP, e.sim.state, e.sim.wind_ned_m_s, m, e.clipped, w["previous"],
        e.reference, e.task, e.steps, e.sim.diverged, w["settings"], e.layout.columns, w["bounds"],
        w["features"], w["truth"], e.obs, e.terms, e.reward, e.code, e.truncated,
    )  # fmt: skip


@pytest.mark.parametrize(
    ("source", "num", "overrides"),
    [
        ("estimated", 3, {"randomization": "eval"}),  # serial kernels, turbulence, noise scale
        ("sensors", 2, {}),
        ("true", 2, {"randomization": "train"}),
        ("estimated", 260, {"randomization": "eval"}),  # threaded kernels (N >= 256)
    ],
)
def test_fused_step_equals_composed_standalone_objects(source, num, overrides):
    config = load_env_config("attitude_tracking", {"observation": {"source": source}, **overrides})
    fused, composed = Engine(config, num), Engine(config, num)
    for e in (fused, composed):
        e.seed(e.rows, list(range(10, 10 + num)))
        e.reset_rows(e.rows)
    rng = np.random.default_rng(4)
    steps = 120 if num < 100 else 40
    for _ in range(steps):
        a = rng.uniform(-0.4, 0.4, (num, 4))
        fused.step(a)
        _composed_step(composed, a)
        for name in ("obs", "reward", "terms", "code", "truncated", "_measured"):
            np.testing.assert_array_equal(getattr(fused, name), getattr(composed, name), name)
        np.testing.assert_array_equal(fused.sim.state, composed.sim.state)
        assert fused.sim.time_s == composed.sim.time_s
        done = np.flatnonzero((fused.code != 0) | fused.truncated)
        if done.size:
            fused.reset_rows(done)
            composed.reset_rows(done)
            np.testing.assert_array_equal(fused.obs, composed.obs)


def test_reset_observation_is_the_first_measurement():
    """At reset the sensors sample the start state: the gyro differs from the true rates by its
    turn-on bias and noise (nonzero, and under 5 sigma of the 0.1 deg/s default bias plus noise:
    0.01 rad/s), the AHRS quaternion is within 0.5 deg of the true attitude (aligned, one fused
    sample), and only the reset rows' sensors advance."""
    config = load_env_config("attitude_tracking", {"observation": {"source": "sensors"}})
    e = Engine(config, 3)
    e.seed(e.rows, [1, 2, 3])
    e.reset_rows(e.rows)
    error = (
        e.kernel_arrays()["measured"][:, lay.M_OMEGA : lay.M_OMEGA + 3]
        - e.sim.state[:, sx.OMEGA_BODY]
    )
    assert np.all(error != 0.0) and np.all(np.abs(error) < 0.01)
    clocks = e.source.suite.kernel_arrays().clock.copy()
    e.reset_rows(np.array([1]))
    assert np.array_equal(e.source.suite.kernel_arrays().clock[[0, 2]], clocks[[0, 2]])

    config = load_env_config("attitude_tracking", {})
    e = Engine(config, 2)
    e.seed(e.rows, [5, 6])
    e.reset_rows(e.rows)
    q_est = e.kernel_arrays()["measured"][:, lay.M_Q : lay.M_Q + 4]
    q_true = e.sim.state[:, sx.Q_BODY_TO_NED]
    angle = 2.0 * np.degrees(np.arccos(np.minimum(1.0, np.abs(np.sum(q_est * q_true, axis=1)))))
    assert np.all(angle > 0.0) and np.all(angle < 0.5)


def _own(e: Engine, name: str) -> np.ndarray:
    return e.sim.state if name == "state" else getattr(e, name)


@pytest.mark.parametrize("num", [3, 260])  # serial and threaded vehicle loops
def test_step_outputs_are_the_engine_arrays_and_switch_off(num):
    """``Engine.step(actions, outputs)`` fills the given arrays with exactly the engine's own
    outputs of that step (before any reset), the same step as without them; a later step without
    outputs leaves them alone (the workspace is pointed back at the engine's arrays)."""
    config = load_env_config("attitude_tracking", {"randomization": "eval"})
    with_out, plain = Engine(config, num), Engine(config, num)
    for e in (with_out, plain):
        e.seed(e.rows, list(range(num)))
        e.reset_rows(e.rows)
    rng = np.random.default_rng(3)
    for _ in range(5):
        a = rng.uniform(-1.0, 1.0, (num, 4))
        out = with_out.new_outputs()
        with_out.step(a, out)
        plain.step(a)
        for name, value in zip(out._fields, out, strict=True):
            np.testing.assert_array_equal(value, _own(plain, name), name)
            assert value is not _own(with_out, name)
    kept = [v.copy() for v in out]
    a = rng.uniform(-1.0, 1.0, (num, 4))
    with_out.step(a)
    plain.step(a)
    np.testing.assert_array_equal(with_out.obs, plain.obs)
    for value, before in zip(out, kept, strict=True):
        np.testing.assert_array_equal(value, before)
