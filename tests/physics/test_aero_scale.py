"""Aerodynamic coefficient scales (``params.aero_scale``, the ``aero_*_scale`` randomization).

The force and moment are linear in every coefficient, and each coefficient belongs to exactly
one group, so for each group g: F(s_g = 2) - F(1) = F(1) - F(s_g = 0) (linear), and the parts
F(1) - F(s_g = 0) sum to F(1) over the groups (a partition: nothing is scaled twice or left out).
The axial group moves only the x force. Checked at a state with incidence in both planes, all
three rates and all three canard deflections, to rounding (1e-12 relative).
"""

from __future__ import annotations

import numpy as np
import pytest

from tvc_gym.config.randomization import RandomizationConfig
from tvc_gym.envs.sampling import ParameterSampler
from tvc_gym.physics import aero
from tvc_gym.physics.params import AERO_SCALE_AXIAL, AERO_SCALE_NAMES
from tvc_gym.vehicle import load_vehicle

ARGS = (14.0, 2.5, 6.0, 0.4, -0.3, 0.2, 1.15, 340.0, 0.05, -0.04, 0.03)


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("tvc_av")


def _force(vehicle, scale=None) -> np.ndarray:
    p = vehicle.params.copy()
    if scale is not None:
        p["aero_scale"] = scale
    t = vehicle.aero
    return np.array(aero.aero_force_moment(*ARGS, t.alpha_rad, t.mach, t.coefficients, p[0]))


def test_scales_are_linear_and_partition_the_coefficients(vehicle):
    nominal = _force(vehicle)
    assert np.all(np.abs(nominal) > 1e-6)  # every component exercised
    assert np.all(vehicle.params["aero_scale"] == 1.0)
    parts = []
    for g in range(len(AERO_SCALE_NAMES)):
        scale = np.ones(len(AERO_SCALE_NAMES))
        scale[g] = 0.0
        without = _force(vehicle, scale)
        scale[g] = 2.0
        doubled = _force(vehicle, scale)
        np.testing.assert_allclose(doubled - nominal, nominal - without, rtol=1e-12, atol=1e-12)
        parts.append(nominal - without)
    np.testing.assert_allclose(np.sum(parts, axis=0), nominal, rtol=1e-12, atol=1e-12)
    axial = parts[AERO_SCALE_AXIAL]
    assert axial[0] == pytest.approx(nominal[0], rel=1e-12) and np.all(axial[1:] == 0.0)


def test_aero_scales_are_randomizable_parameters(vehicle):
    names = [f"aero_{name}_scale" for name in AERO_SCALE_NAMES]
    config = RandomizationConfig.model_validate(
        {"parameters": {n: {"distribution": "uniform", "low": 0.8, "high": 1.2} for n in names}}
    )
    sampler = ParameterSampler(config, vehicle.params)
    values = sampler.draw(np.random.default_rng(0).uniform(size=(64, sampler.num_draws)))[0]
    params = vehicle.batch(64)
    sampler.apply(params, values)
    for k, name in enumerate(names):
        column = values[:, sampler.names.index(name)]
        assert 0.8 <= column.min() and column.max() <= 1.2
        np.testing.assert_array_equal(params["aero_scale"][:, k], column)
