"""Optional observation features are computed when (and only because) a column reads them.

The engine skips the Euler angles, alpha and beta unless the observation layout asks for them
(``observe.settings_vector``); asked for, they must equal an independent computation from the
true state: scipy's ZYX Euler angles of the attitude quaternion, ``alpha = atan2(w, u)`` and
``beta = asin(v / V)`` of the body velocity (still air: air-relative = ground velocity).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from scipy.spatial.transform import Rotation

import tvc_gym  # noqa: F401 (registers the ids)
from tvc_gym.physics import state as sx

FIELDS = ["euler_rad", "alpha_rad", "beta_rad", "omega_body_rad_s", "previous_action"]


def test_euler_alpha_beta_match_the_true_state_when_observed():
    env = gym.make(
        "TvcGym/AttitudeTracking-v0",
        overrides={"observation": {"source": "true", "fields": FIELDS}},
    )
    layout = env.unwrapped.observation_layout
    obs, info = env.reset(seed=3)
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(40):
        obs, _, terminated, truncated, info = env.step(rng.uniform(-0.3, 0.3, 4).astype(np.float32))
        if terminated or truncated:
            break
        x = info["state"]
        q = x[sx.Q_BODY_TO_NED]
        euler = Rotation.from_quat(q, scalar_first=True).as_euler("ZYX")[::-1]  # roll, pitch, yaw
        u, v, w = x[sx.VEL_U], x[sx.VEL_V], x[sx.VEL_W]
        speed = np.sqrt(u * u + v * v + w * w)
        # float32 observations: ~1e-7 relative; 1e-6 rad absolute covers it at these magnitudes.
        np.testing.assert_allclose(obs[layout["euler_rad"]], euler, atol=1e-6)
        np.testing.assert_allclose(obs[layout["alpha_rad"]], [np.arctan2(w, u)], atol=1e-6)
        np.testing.assert_allclose(obs[layout["beta_rad"]], [np.arcsin(v / speed)], atol=1e-6)
        checked += 1
    assert checked >= 20
