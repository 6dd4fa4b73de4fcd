"""The opt-in ``reward.attitude_exponent``: its formula, the unchanged default, the env path."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import tvc_gym  # noqa: F401  (registers the ids)
from tvc_gym.config.reading import ConfigError
from tvc_gym.envs import rewards as rw
from tvc_gym.envs.config import load_env_config


def _attitude_term(exponent: float, error_deg: tuple[float, float, float]) -> float:
    reward = load_env_config(
        "attitude_tracking", {"reward": {"attitude_exponent": exponent}}
    ).reward
    weights = rw.weights_vector(reward)
    terms = np.zeros(rw.NUM_TERMS)
    zeros3, action = np.zeros(3), np.zeros(4)
    rw.reward_terms(0, np.radians(error_deg), zeros3, 0.0, 0.0, zeros3, zeros3, action, action,
                    weights, terms)  # fmt: skip
    return float(terms[rw.RW_ATTITUDE])


def test_formula_gaussian_default_and_laplacian():
    config = load_env_config("attitude_tracking").reward
    assert config.attitude_exponent == 2.0
    w, s = config.attitude, math.radians(config.attitude_scale_deg)
    e = math.radians(math.sqrt(1.0**2 + 2.0**2 + 2.0**2))  # 3 deg
    assert _attitude_term(2.0, (1.0, 2.0, 2.0)) == pytest.approx(w * math.expm1(-((e / s) ** 2)))
    assert _attitude_term(1.0, (1.0, 2.0, 2.0)) == pytest.approx(w * math.expm1(-e / s))
    # the Laplacian pays for small errors: at 0.5 deg its cost is ~s/e times the Gaussian's
    assert _attitude_term(1.0, (0.5, 0, 0)) < 10 * _attitude_term(2.0, (0.5, 0, 0)) < 0


def test_bad_exponent_names_the_key():
    with pytest.raises(ConfigError, match="reward.attitude_exponent"):
        load_env_config("attitude_tracking", {"reward": {"attitude_exponent": 7.0}})


def test_env_default_unchanged_and_opt_in_differs():
    def rollout(overrides):
        env = gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=4, overrides=overrides)
        env.reset(seed=11)
        out = []
        for _ in range(30):
            _, reward, _, _, info = env.step(np.full((4, 4), 0.05, np.float32))
            out.append((reward.copy(), info["reward_attitude"].copy()))
        env.close()
        return out

    default = rollout({})
    explicit = rollout({"reward": {"attitude_exponent": 2.0}})
    laplace = rollout({"reward": {"attitude_exponent": 1.0}})
    for (r0, a0), (r1, a1) in zip(default, explicit, strict=True):
        assert np.array_equal(r0, r1) and np.array_equal(a0, a1)  # bit for bit
    assert not np.allclose(default[-1][1], laplace[-1][1])
    assert np.all(laplace[-1][1] < default[-1][1])  # small errors cost more when linear
