"""Randomization: distributions against scipy.stats, applied parameters, sensors and wind."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from tvc_gym.config.packing import pack_sensors
from tvc_gym.config.randomization import INTENSITIES, TURBULENCE_MODELS, RandomizationConfig
from tvc_gym.envs.engine import uniform_rows
from tvc_gym.envs.sampling import ParameterSampler
from tvc_gym.envs.vector import TvcVectorEnv
from tvc_gym.evaluation.suite import wind_overrides
from tvc_gym.physics.actuators import servo_discretization
from tvc_gym.physics.rng import seed_streams
from tvc_gym.physics.sensing.suite import SensorSuite
from tvc_gym.vehicle import load_vehicle

K = 20000


@pytest.fixture(scope="module")
def nominal():
    return load_vehicle("tvc_av").params


def uniforms(k: int, width: int) -> np.ndarray:
    out = np.zeros((k, width))
    uniform_rows(seed_streams(list(range(k)), "test-randomization"), out)
    return out


def test_distributions_match_scipy(nominal):
    """Kolmogorov-Smirnov against scipy.stats (an independent implementation of each law).

    The draws are seeded, so the test is deterministic; D < 1.63 / sqrt(K) is the 1 % critical
    value: a wrong transform (scale, bounds, inverse CDF) gives D of order 0.1.
    """
    config = RandomizationConfig.model_validate({"parameters": {
        "mass_kg": {"distribution": "uniform", "low": 0.9, "high": 1.1},
        "spool_up_time_constant_s": {"distribution": "log_uniform", "low": 0.5, "high": 2.0},
        "thrust_misalignment_pitch_rad": {"distribution": "normal", "mode": "offset",
                                          "mean": 0.001, "std": 0.005},
        "thrust_scale": {"distribution": "truncated_normal", "mode": "absolute", "mean": 1.0,
                         "std": 0.1, "low": 0.9, "high": 1.15},
    }})  # fmt: skip
    sampler = ParameterSampler(config, nominal)
    values = sampler.values(uniforms(K, sampler.size))
    p = nominal[0]
    m, tau = p["mass_kg"], p["spool_up_time_constant_s"]
    laws = {
        "mass_kg": stats.uniform(0.9 * m, 0.2 * m),
        "spool_up_time_constant_s": stats.loguniform(0.5 * tau, 2.0 * tau),
        "thrust_misalignment_pitch_rad": stats.norm(0.001 + p["thrust_misalignment_rad"][0],
                                                    0.005),
        "thrust_scale": stats.truncnorm(-1.0, 1.5, loc=1.0, scale=0.1),
    }  # fmt: skip
    critical = 1.63 / math.sqrt(K)
    for j, name in enumerate(sampler.names):
        result = stats.kstest(values[:, j], laws[name].cdf)
        assert result.statistic < critical, (name, result.statistic)
    assert values[:, sampler.names.index("thrust_scale")].min() >= 0.9


@pytest.fixture(scope="module")
def trained():
    """4000 vehicles reset once with the train set (true source: fast)."""
    envs = TvcVectorEnv(
        4000, "hover", overrides={"randomization": "train", "observation": {"source": "sensors"}}
    )
    envs.reset(seed=0)
    return envs


def test_paper_inertia_spread(trained):
    """Ixx, Iyy, Izz: the paper's Table 3 std (0.04, 0.0545, 0.025) truncated at 1.5 sigma.

    Reference: the std of a normal truncated at +-1.5 sigma, scipy.stats.truncnorm; tolerance
    4 standard errors of a sample std (sigma / sqrt(2 K)).
    """
    engine = trained.engine
    inertia = engine.sim.params["inertia_kg_m2"]
    for k, (name, paper_std, nominal) in enumerate(
        (("xx", 0.04, 0.345), ("yy", 0.0545, 0.746), ("zz", 0.025, 0.876))
    ):
        col = engine.sampler.names.index(f"inertia_{name}_kg_m2")
        values = engine.record_parameters[:, col]
        assert np.array_equal(inertia[:, k, k], values)  # what is reported is what flies
        expect = stats.truncnorm(-1.5, 1.5).std() * paper_std
        error = 4.0 * expect / math.sqrt(2 * values.size)
        assert abs(values.std() - expect) < error, (name, values.std(), expect)
        assert abs(values.mean() - nominal) < 4.0 * expect / math.sqrt(values.size)
    assert np.allclose(engine.sim.params["inertia_inv_kg_m2"] @ inertia, np.eye(3), atol=1e-12)


def test_servo_dynamics_follow_the_parameters(trained):
    engine = trained.engine
    params = engine.sim.params
    assert np.array_equal(
        engine.sim.kernel_arrays().coeffs, servo_discretization(params, engine.sim.dt_s)
    )
    # Both servo forms keep the mean delay 2 zeta / wn = tau.
    tau = params["servo_time_constant_s"]
    ratio = 2.0 * params["servo_damping_ratio"] / params["servo_natural_frequency_rad_s"]
    assert np.allclose(ratio, tau, rtol=1e-12)
    arm = params["pivot_station_m"][:, 0] - params["cg_station_m"][:, 0]
    col = engine.sampler.names.index("pivot_arm_m")
    assert np.allclose(arm, engine.record_parameters[:, col], rtol=0, atol=1e-15)


def test_sensor_noise_and_wind_are_randomized_per_vehicle(trained):
    engine = trained.engine
    suite = engine.source.suite
    reference = SensorSuite(pack_sensors(engine.config.sensors), 1, engine.control_dt_s)
    reference.reset([0])
    nominal, p0 = reference.describe(0), reference.params[0]
    for i in (0, 1, 2):
        described = suite.describe(i)
        scale = engine.record_noise_scale[i]
        assert described["noise_scale"] == scale
        for key in ("gyro_white_noise_std_rad_s", "accel_white_noise_std_m_s2"):
            assert described[key] == pytest.approx(nominal[key] * scale, rel=1e-12)
        p, p0 = (
            suite.params[i],
            SensorSuite(pack_sensors(engine.config.sensors), 1, engine.control_dt_s).params[0],
        )
        for key in ("mag_white_std_ut", "baro_white_std_pa", "pitot_white_std_pa"):
            assert p[key] == pytest.approx(p0[key] * scale, rel=1e-12)
        assert p["imu_gm_sigma"][0] == p0["imu_gm_sigma"][0]  # only white noise is scaled
    scales = engine.record_noise_scale
    assert 1 / 1.5 <= scales.min() and scales.max() <= 1.5
    chosen = engine.record_wind
    models = {TURBULENCE_MODELS[int(m)] for m in chosen[:, 0]}
    assert models == {"none", "dryden"} and {INTENSITIES[int(v)] for v in chosen[:, 1]} == {"light"}
    for i in (0, 1, 2):
        described = engine.wind.describe(i)
        assert described["turbulence"]["model"] == TURBULENCE_MODELS[int(chosen[i, 0])]
        speed = math.hypot(*described["steady_ned_m_s"][:2])
        assert speed == pytest.approx(chosen[i, 2], rel=1e-12)
    assert np.all((chosen[:, 2] >= 0.0) & (chosen[:, 2] <= 2.0))


KNOT_M_S = 0.514444


@pytest.mark.parametrize("set_name", ["train", "eval"])
def test_an_explicit_wind_wins_over_the_sets_draw(set_name):
    # Regression (issue 27 row 6): with randomization train/eval an explicit wind.turbulence was
    # silently replaced by the set's draw (asked severe, got none or light), and so was the
    # benchmark's "wind: moderate" shorthand (moderate Dryden + 4 m/s steady) under eval.
    severe = {"model": "dryden", "intensity": "severe"}
    envs = TvcVectorEnv(16, "attitude_tracking", overrides={
        "randomization": set_name, "wind": {"turbulence": severe}})  # fmt: skip
    envs.reset(seed=3)
    for i in range(16):
        described = envs.engine.wind.describe(i)["turbulence"]
        assert described["model"] == "dryden", described
        assert described["w20_m_s"] == pytest.approx(45.0 * KNOT_M_S, rel=1e-3)  # severe: 45 kt
    assert np.all(envs.engine.record_wind[:, 0] == -1.0)  # recorded: the env's own turbulence
    speeds = envs.engine.record_wind[:, 2]
    assert np.all(speeds >= 0.0) and np.unique(speeds).size == 16  # steady wind still drawn
    record = envs.engine.episode_record(0)
    assert record["wind"]["turbulence_model"] == -1
    envs.reset(options={"replay": [record], "reset_mask": np.arange(16) == 0})
    replayed = envs.engine.wind.describe(0)["turbulence"]  # replays alike
    assert replayed["w20_m_s"] == pytest.approx(45.0 * KNOT_M_S, rel=1e-3)
    shorthand = {"randomization": "eval", "wind": wind_overrides("moderate")}
    bench = TvcVectorEnv(8, "attitude_tracking", overrides=shorthand)
    bench.reset(seed=2000)
    for i in range(8):
        described = bench.engine.wind.describe(i)
        assert described["turbulence"]["model"] == "dryden"
        assert described["turbulence"]["w20_m_s"] == pytest.approx(30.0 * KNOT_M_S, rel=1e-3)
        assert math.hypot(*described["steady_ned_m_s"][:2]) == pytest.approx(4.0, rel=1e-12)
    # Without an explicit wind the set's draw applies, as before.
    drawn = TvcVectorEnv(16, "attitude_tracking", overrides={"randomization": set_name})
    drawn.reset(seed=3)
    assert {TURBULENCE_MODELS[int(m)] for m in drawn.engine.record_wind[:, 0]} == {"none", "dryden"}
