"""Envs, env configs and vehicles survive ``pickle`` and ``copy.deepcopy``, and a copy steps the
same numbers as the original, independently of it.

Regression (issue 27 row 2): every one of them raised ``TypeError: cannot pickle 'mappingproxy'``
(and an env's compiled workspace handle does not pickle: it is rebuilt on the copy's arrays).
"""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest

import tvc_gym  # noqa: F401  (registers the ids)
from tvc_gym import load_vehicle
from tvc_gym.envs.config import load_env_config

COPIES = {"pickle": lambda obj: pickle.loads(pickle.dumps(obj)), "deepcopy": copy.deepcopy}
OVERRIDES = {"randomization": "train", "wind": {"turbulence": {"model": "dryden"}}}


@pytest.mark.parametrize("how", COPIES)
def test_config_and_vehicle_round_trip(how):
    config = load_env_config("attitude_tracking", OVERRIDES)
    again = COPIES[how](config)
    assert again == config and again.wind.turbulence.model == "dryden"
    vehicle = load_vehicle("tvc_av")
    twin = COPIES[how](vehicle)
    assert dict(twin.provenance) == dict(vehicle.provenance) and twin.provenance
    assert dict(twin.aero_reference) == dict(vehicle.aero_reference)
    assert twin.params.tobytes() == vehicle.params.tobytes()
    with pytest.raises(TypeError):
        twin.provenance["x"] = "y"  # still read-only


def _rollout(env, actions, vector):
    out = []
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append((np.asarray(obs).copy(), np.asarray(reward).copy(), np.asarray(terminated)))
    return out


@pytest.mark.parametrize("how", COPIES)
@pytest.mark.parametrize("vector", [False, True])
def test_env_copy_steps_the_same_numbers(how, vector):
    env_id = "TvcGym/AttitudeTracking-v0"
    env = (gym.make_vec(env_id, num_envs=3, overrides=OVERRIDES) if vector
           else gym.make(env_id, overrides=OVERRIDES))  # fmt: skip
    env.reset(seed=11)
    rng = np.random.default_rng(0)
    shape = env.action_space.shape
    _rollout(env, rng.uniform(-0.3, 0.3, (20, *shape)).astype(np.float32), vector)
    twin = COPIES[how](env)
    actions = rng.uniform(-0.3, 0.3, (30, *shape)).astype(np.float32)
    first = _rollout(twin, actions, vector)  # the copy first: the original must not move
    second = _rollout(env, actions, vector)
    for (o1, r1, t1), (o2, r2, t2) in zip(first, second, strict=True):
        assert o1.tobytes() == o2.tobytes() and r1.tobytes() == r2.tobytes()
        np.testing.assert_array_equal(t1, t2)
    twin.reset(seed=5)
    env.reset(seed=5)  # and resets reseed alike
    a = actions[:5]
    for (o1, _, _), (o2, _, _) in zip(_rollout(twin, a, vector), _rollout(env, a, vector),
                                      strict=True):  # fmt: skip
        assert o1.tobytes() == o2.tobytes()
    env.close()
    twin.close()
