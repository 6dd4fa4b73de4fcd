"""SensorSuite mechanics: sample-and-hold, latency, seeding, batching, partial reset, describe,
configuration errors, and the no-JIT path."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from tests.physics.sensing.test_sensors import (
    DT,
    IDEAL,
    NOSE_UP,
    ideal_suite,
    make_state,
    measure,
    random_quaternions,
)
from tvc_gym.config.packing import pack_sensors
from tvc_gym.config.sensors import (
    AccelConfig,
    BarometerConfig,
    ConfigError,
    GyroConfig,
    ImuConfig,
    PitotConfig,
    SensorsConfig,
    parse_sensors,
)
from tvc_gym.physics.atmosphere import G0
from tvc_gym.physics.sensing.params import spec_from_dict
from tvc_gym.physics.sensing.suite import PARALLEL_MIN_VEHICLES, SensorSuite

# --- timing: hold, latency ------------------------------------------------------------------


def test_zero_order_hold_and_latency():
    """A 25 Hz gyro at a 100 Hz control rate with 2 samples of latency: the reading at step k is
    the true rate at step 4 floor(k / 4) - 8 (the first sample before that), exactly."""
    gyro = IDEAL.imu.gyro.model_copy(update={"rate_hz": 25.0, "latency_samples": 2})
    config = IDEAL.model_copy(update={"imu": ImuConfig(gyro=gyro, accel=IDEAL.imu.accel)})
    suite = ideal_suite(1, config)
    truth = np.sin(0.1 * np.arange(40))
    for k in range(40):
        out = measure(suite, make_state(1, omega=(truth[k], 0.0, 0.0)))
        source = max(4 * (k // 4) - 8, 0)
        assert out.gyro_rad_s[0, 0] == truth[source]
        assert out.new_sample[0, 0] == (k % 4 == 0)
        assert out.new_sample[0, 1]  # the accelerometer samples every step


@pytest.mark.parametrize("rate", [30.0, 200.0, 99.0])
def test_incompatible_rate_is_an_error(rate):
    config = SensorsConfig(barometer=BarometerConfig(rate_hz=rate))
    with pytest.raises(ValueError, match=r"barometer\.rate_hz: not compatible with the control"):
        SensorSuite(pack_sensors(config), 1, DT)


# --- determinism and batching --------------------------------------------------------------


def varied_run(seeds, configs, steps=30, ids=None):
    """Readings of a batch over time-varying states (vehicle ``ids[i]``'s own inputs)."""
    n = len(seeds)
    suite = SensorSuite(None, n, DT)
    suite.reset(seeds, None if configs is None else [pack_sensors(c) for c in configs])
    k = (np.arange(n) if ids is None else np.asarray(ids))[:, None]
    rows = []
    for step in range(steps):
        t = step * DT
        x = make_state(n, random_quaternions(1, 7)[0], omega=0.3 * np.sin(t + k + np.arange(3)),
                       altitude=100.0 + k[:, 0], u=10.0 + k[:, 0])  # fmt: skip
        force = np.tile([G0, 0.1, 0.0], (n, 1)) + 0.01 * k
        r = suite.measure(t, x, force, 0.1 * np.cos(t + k + np.arange(3)), np.zeros((n, 3)))
        rows.append(np.hstack([np.column_stack(r[1:-1]), r.new_sample]))
    return np.array(rows)


def test_batch_equals_single_runs_bit_for_bit():
    """Vehicles with different seeds and configurations (latency, rates, noise): a batch, and a
    batch large enough for the parallel kernel, reproduce the single runs exactly."""
    slow = SensorsConfig(barometer=BarometerConfig(rate_hz=25.0, latency_samples=3),
                         imu=ImuConfig(gyro=GyroConfig(latency_samples=1)))  # fmt: skip
    noisy = SensorsConfig(pitot=PitotConfig(noise_std_pa=5.0, turn_on_bias_std_pa=2.0))
    configs = [SensorsConfig(), slow, noisy]
    seeds = [3, 4, 5]
    batch = varied_run(seeds, configs)
    for i in range(3):
        single = varied_run([seeds[i]], [configs[i]], ids=[i])[:, 0]
        np.testing.assert_array_equal(batch[:, i], single)
    n = PARALLEL_MIN_VEHICLES + 2
    big = varied_run(list(range(n)), [configs[i % 3] for i in range(n)], steps=5)
    for i in (0, 1, n - 1):
        single = varied_run([i], [configs[i % 3]], steps=5, ids=[i])[:, 0]
        np.testing.assert_array_equal(big[:, i], single)


def test_same_seed_same_samples_and_seeds_differ():
    a = varied_run([8, 9], None)
    np.testing.assert_array_equal(a, varied_run([8, 9], None))
    assert not np.array_equal(a[:, 0], a[:, 1])


def test_partial_reset_leaves_the_others_running():
    n = 3
    suite = SensorSuite(None, n, DT)
    reference = SensorSuite(None, n, DT)
    suite.reset([1, 2, 3])
    reference.reset([1, 2, 3])
    x = make_state(n, NOSE_UP, omega=(0.1, 0.2, 0.3))
    for _ in range(5):
        measure(suite, x)
        measure(reference, x)
    slow = SensorsConfig(imu=ImuConfig(accel=AccelConfig(latency_samples=4)))
    suite.reset([42], specs=[pack_sensors(slow)], indices=[1])  # grows the delay lines
    fresh = SensorSuite(pack_sensors(slow), 1, DT)
    fresh.reset([42])
    for _ in range(8):
        a, b, c = measure(suite, x), measure(reference, x), measure(fresh, x[:1])
        for field in ("gyro_rad_s", "accel_m_s2", "mag", "static_pressure_pa"):
            got, ref, new = getattr(a, field), getattr(b, field), getattr(c, field)
            np.testing.assert_array_equal(got[[0, 2]], ref[[0, 2]])
            np.testing.assert_array_equal(got[1], new[0])


def test_default_reset_restores_the_record_after_other_configurations():
    """A reset without specs or noise scale gives the constructor's record (byte for byte) and
    the same samples as a fresh suite, after the row ran a scaled and a different config."""
    suite = SensorSuite(None, 2, DT)
    default = suite.params.copy()
    slow = SensorsConfig(imu=ImuConfig(accel=AccelConfig(latency_samples=4)))
    suite.reset([5, 6], specs=[pack_sensors(slow)] * 2, noise_scale=[3.0, 0.5])
    assert not np.array_equal(suite.params.view(np.uint8), default.view(np.uint8))
    suite.reset([7], indices=[1])
    assert suite.params[1].tobytes() == default[1].tobytes()
    assert suite.params[0].tobytes() != default[0].tobytes()  # the other row keeps its own
    fresh = SensorSuite(None, 1, DT)
    fresh.reset([7])
    x = make_state(2, NOSE_UP, omega=(0.1, 0.2, 0.3))
    for _ in range(6):
        got, want = measure(suite, x), measure(fresh, x[:1])
        np.testing.assert_array_equal(got.gyro_rad_s[1], want.gyro_rad_s[0])
        np.testing.assert_array_equal(got.static_pressure_pa[1], want.static_pressure_pa[0])


def test_describe_is_json_and_replays():
    suite = SensorSuite(None, 2, DT)
    suite.reset([21, 22])
    info = suite.describe(1)
    json.dumps(info)
    assert info["seed"] == 22 and info["sample_period_s"]["gyro"] == DT
    replay = SensorSuite(spec_from_dict(info["spec"]), 1, DT)
    replay.reset([info["seed"]])
    x = make_state(2, NOSE_UP)
    np.testing.assert_array_equal(
        measure(suite, x).gyro_rad_s[1], measure(replay, x[:1]).gyro_rad_s[0]
    )
    with pytest.raises(IndexError):
        suite.describe(2)


def test_bad_use_is_reported():
    suite = SensorSuite(None, 2, DT)
    with pytest.raises(RuntimeError, match="reset"):
        measure(suite, make_state(2))
    with pytest.raises(ValueError, match="seeds"):
        suite.reset([1])
    suite.reset([1, 2])
    with pytest.raises(ValueError, match=r"state must have shape \(2, 33\)"):
        measure(suite, make_state(3))
    with pytest.raises(ValueError, match="num_vehicles"):
        SensorSuite(None, 0, DT)
    for bad, rule in (([2], r"in \[0, 2\)"), ([-1], r"in \[0, 2\)"), ([0, 2], r"in \[0, 2\)"),
                      ([1, 1], "distinct"), ([0.5], "integers"), ([[0]], "integers")):  # fmt: skip
        with pytest.raises(ValueError, match=rule):
            suite.reset([3] * len(bad), indices=bad)


def test_config_validation_and_provenance():
    with pytest.raises(ConfigError) as err:
        parse_sensors({"imu": {"gyro": {"noise_density_deg_s_rthz": -1.0, "bogus": 1}},
                       "pitot": {"min_airspeed_m_s": "3"}}, origin="x.yaml")  # fmt: skip
    text = str(err.value)
    assert "imu.gyro.noise_density_deg_s_rthz: out of range, allowed [0, 10], got -1.0" in text
    assert "imu.gyro.bogus: unknown key" in text and "pitot.min_airspeed_m_s" in text
    config = parse_sensors({"barometer": {"noise_std_pa": {"value": 2.0, "source": "MS5611"}}})
    assert config.barometer.noise_std_pa == 2.0
    assert config.provenance == {"barometer.noise_std_pa": "MS5611"}
    assert parse_sensors(None) == SensorsConfig()


NOJIT_SCRIPT = """
import numpy as np
from tvc_gym.physics import state as sx
from tvc_gym.physics.sensing.suite import SensorSuite
from tvc_gym.physics.sensing.estimator import AttitudeEstimator
from tvc_gym.config.sensors import SensorsConfig, BarometerConfig
from tvc_gym.config.packing import pack_sensors
suite = SensorSuite(pack_sensors(SensorsConfig(barometer=BarometerConfig(rate_hz=50.0))), 2, 0.01)
suite.reset([1, 2])
est = AttitudeEstimator(None, 2)
est.reset()
x = np.zeros((2, sx.NX)); x[:, sx.Q0] = 1.0; x[:, sx.POS_D] = -50.0; x[:, sx.VEL_U] = 12.0
rows = []
for k in range(20):
    x[:, sx.OMEGA_BODY] = 0.1 * np.sin(0.3 * k + np.arange(3))
    r = suite.measure(0.01 * k, x, np.tile([0.0, 0.0, -9.80665], (2, 1)), np.zeros((2, 3)),
                      np.zeros((2, 3)))
    e = est.update(r, 0.01)
    rows.append(np.hstack([np.column_stack(r[1:-1]), e.q_body_to_ned, e.gyro_bias_rad_s]))
np.save({path!r}, np.array(rows))
"""


def test_runs_without_jit_and_agrees(tmp_path):
    """NUMBA_DISABLE_JIT=1 runs the same sensor and estimator kernels as Python (rounding)."""
    results = []
    for disable in ("0", "1"):
        path = tmp_path / f"out_{disable}.npy"
        env = dict(os.environ, NUMBA_DISABLE_JIT=disable)
        script = NOJIT_SCRIPT.format(path=str(path))
        subprocess.run([sys.executable, "-c", script], env=env, check=True)
        results.append(np.load(path))
    np.testing.assert_allclose(results[1], results[0], rtol=1e-12, atol=1e-12)
