"""Gyro noise processes: Allan deviation (ARW, bias-instability floor), random walk, Gauss-Markov.

The overlapping Allan deviation used here is written out (IEEE Std 952-1997 annex C, eq. C.5 on
the integrated angle) and cross-checked against ``allantools``.
"""

from __future__ import annotations

import math

import allantools
import numpy as np
import pytest

from tvc_gym.config.packing import pack_sensors
from tvc_gym.config.sensors import GyroConfig, ImuConfig, SensorsConfig
from tvc_gym.physics import state as sx
from tvc_gym.physics.sensing.params import (
    FLICKER_ADEV_FLOOR,
    GM_ADEV_PEAK,
    GM_ADEV_PEAK_TAU,
    gauss_markov_allan_variance,
)
from tvc_gym.physics.sensing.suite import SensorSuite

DT = 0.01


def overlapping_avar(rate: np.ndarray, dt: float, m: int) -> float:
    """Overlapping Allan variance of a rate record at tau = m dt, from the integrated angle."""
    angle = np.concatenate([[0.0], np.cumsum(rate)]) * dt
    d = angle[2 * m :] - 2.0 * angle[m:-m] + angle[: -2 * m]
    return float(np.mean(d * d) / (2.0 * (m * dt) ** 2))


def static_gyro_record(config: SensorsConfig, seeds, steps: int) -> np.ndarray:
    """(steps, N * 3) gyro record at rest through ``SensorSuite.record_imu`` (the real path)."""
    n = len(seeds)
    suite = SensorSuite(pack_sensors(config), n, DT)
    suite.reset(seeds)
    x = np.zeros((n, sx.NX))
    x[:, sx.Q0] = 1.0
    force = np.tile([0.0, 0.0, -9.80665], (n, 1))
    gyro, _ = suite.record_imu(steps, x, force, np.zeros((n, 3)), np.zeros((n, 3)))
    return gyro.reshape(steps, 3 * n)


def mean_adev(record: np.ndarray, m: int) -> float:
    """Allan deviation averaged (as variance) over the columns (independent axes/vehicles)."""
    return math.sqrt(
        np.mean([overlapping_avar(record[:, j], DT, m) for j in range(record.shape[1])])
    )


def test_overlapping_adev_matches_allantools():
    rng = np.random.default_rng(0)
    rate = rng.normal(size=20_000) + np.cumsum(rng.normal(size=20_000)) * 1e-3
    for m in (1, 10, 100, 1000):
        (_, ), (adev, ), _, _ = allantools.oadev(rate, rate=1.0 / DT, data_type="freq",
                                                 taus=[m * DT])  # fmt: skip
        assert math.sqrt(overlapping_avar(rate, DT, m)) == pytest.approx(adev, rel=1e-9)


def test_gauss_markov_constants():
    """The GM Allan deviation peaks at tau = 1.8926 T_c with 0.61736 sigma (checked on a fine
    grid); the flicker floor per unit IEEE-952 coefficient is sqrt(2 ln 2 / pi) = 0.66428."""
    x = np.linspace(0.5, 5.0, 200_001)
    adev = np.sqrt(gauss_markov_allan_variance(x, 1.0, 1.0))
    assert x[np.argmax(adev)] == pytest.approx(GM_ADEV_PEAK_TAU, abs=1e-4)
    assert adev.max() == pytest.approx(GM_ADEV_PEAK, rel=1e-9)
    assert GM_ADEV_PEAK == pytest.approx(0.617364, abs=1e-6)
    assert FLICKER_ADEV_FLOOR == pytest.approx(0.664282, abs=1e-6)
    small = np.array([1e-4, 5e-3, 9.9e-3, 1.01e-2])  # the series and the exact form agree
    np.testing.assert_allclose(
        gauss_markov_allan_variance(small, 1.0, 1.0),
        2 / 3 * small - 0.5 * small**2 + 7 / 30 * small**3,
        rtol=1e-6,
    )


def test_angle_random_walk_at_one_second():
    """Default gyro (VN-100 figures) at rest, 300 s x 3 axes x 4 vehicles: ADEV(1 s) equals the
    configured ARW 0.0035 deg/s/sqrt(Hz) within 10% (expected: +0.6% from the bias processes,
    statistical 1 sigma about 1%)."""
    config = SensorsConfig()
    record = static_gyro_record(config, [1, 2, 3, 4], 30_000)
    arw = config.imu.gyro.noise_density_rad_s_rthz
    assert mean_adev(record, 100) == pytest.approx(arw, rel=0.10)


def test_bias_instability_floor():
    """Default noise with a 5 s correlation time (so the bump sits at 9.5 s and 2000 s records
    resolve it): with the white part N^2 / tau removed, the ADEV at 1.89 T_c equals the
    configured 10 deg/h floor within 10%, and the whole curve follows white + Gauss-Markov
    (closed form) within 10% from 0.1 s to 40 s (1 sigma about 2-4%)."""
    gyro = GyroConfig(bias_correlation_time_s=5.0)
    config = SensorsConfig(imu=ImuConfig(gyro=gyro))
    record = static_gyro_record(config, [10, 11, 12, 13], 200_000)
    n2 = gyro.noise_density_rad_s_rthz**2
    sigma = gyro.bias_instability_rad_s / GM_ADEV_PEAK
    peak_m = round(GM_ADEV_PEAK_TAU * 5.0 / DT)
    measured = mean_adev(record, peak_m) ** 2 - n2 / (peak_m * DT)
    assert math.sqrt(measured) == pytest.approx(gyro.bias_instability_rad_s, rel=0.10)
    for m in (10, 100, 300, 1000, 4000):
        tau = m * DT
        expected = math.sqrt(n2 / tau + gauss_markov_allan_variance(tau, sigma, 5.0))
        assert mean_adev(record, m) == pytest.approx(expected, rel=0.10)


def test_random_walk_and_gauss_markov_ensembles():
    """Across 2000 vehicles: the rate random walk has variance K^2 t after t (within 10%, 5 sigma
    at 2000 draws is 16% on a variance, so 6000 axis draws are pooled); the Gauss-Markov bias is
    stationary (variance sigma^2 at every step) with correlation exp(-dt / T_c) (within 0.03)."""
    n = 2000
    walk = GyroConfig(noise_density_deg_s_rthz=0.0, bias_instability_deg_h=0.0,
                      bias_random_walk_deg_s_rts=0.01, turn_on_bias_std_deg_s=0.0)  # fmt: skip
    record = static_gyro_record(SensorsConfig(imu=ImuConfig(gyro=walk)), range(n), 100)
    k_rad = walk.bias_random_walk_rad_s_rts
    assert record[-1].var() == pytest.approx(k_rad**2 * 100 * DT, rel=0.10)
    markov = GyroConfig(noise_density_deg_s_rthz=0.0, bias_correlation_time_s=0.5,
                        turn_on_bias_std_deg_s=0.0)  # fmt: skip
    record = static_gyro_record(SensorsConfig(imu=ImuConfig(gyro=markov)), range(n), 60)
    sigma = markov.bias_instability_rad_s / GM_ADEV_PEAK
    assert record[0].var() == pytest.approx(sigma**2, rel=0.10)
    assert record[-1].var() == pytest.approx(sigma**2, rel=0.10)
    corr = np.corrcoef(record[0], record[50])[0, 1]
    assert corr == pytest.approx(math.exp(-50 * DT / 0.5), abs=0.03)
