"""Reference signals (closed forms), their sampling, the attitude error, the hover kick."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tvc_gym.envs import tasks as tk
from tvc_gym.envs.single import TvcEnv
from tvc_gym.physics import state as sx
from tvc_gym.physics.rng import seed_streams

TRUE = {"observation": {"source": "true"}}


def row(kind: int, amplitude=0.1, start=1.0, unit=0.5) -> np.ndarray:
    r = np.zeros(tk.NR)
    r[tk.R_KIND], r[tk.R_AMPLITUDE], r[tk.R_START], r[tk.R_UNIT] = kind, amplitude, start, unit
    return r


@pytest.mark.parametrize(
    ("kind", "expect"),
    [
        (tk.K_STEP, [(0.99, 0), (1.0, 1), (9.0, 1)]),
        (tk.K_DOUBLET, [(0.99, 0), (1.0, 1), (1.49, 1), (1.5, -1), (1.99, -1), (2.0, 0)]),
        # 3-2-1-1: +A for 3T, -A for 2T, +A for T, -A for T (T = 0.5 s from t0 = 1 s).
        (tk.K_3211, [(1.0, 1), (2.49, 1), (2.5, -1), (3.49, -1), (3.5, 1), (3.99, 1),
                     (4.0, -1), (4.49, -1), (4.5, 0), (0.5, 0)]),
        (tk.K_HOLD, [(0.0, 0), (2.0, 0)]),
    ],
)  # fmt: skip
def test_pulse_references_match_their_definition(kind, expect):
    r = row(kind)
    for t, sign in expect:
        assert tk.reference_value(r, t) == sign * 0.1, (t, sign)


def test_smooth_reference_starts_at_zero_and_stays_within_amplitude():
    states = seed_streams([3], "test-reference")
    settings = tk.sampling_settings(TvcEnv("attitude_tracking", overrides=TRUE).config.task)
    r = np.zeros(tk.NR)
    tk.sample_reference_axis(states, 0, settings, 0, r)
    r[tk.R_KIND] = tk.K_SMOOTH
    amplitude = abs(r[tk.R_AMPLITUDE])
    assert amplitude > 0.0
    assert sum(r[tk.R_SMOOTH_A : tk.R_SMOOTH_A + tk.SMOOTH_COMPONENTS]) == pytest.approx(
        0.5 * r[tk.R_AMPLITUDE], rel=1e-12
    )
    values = np.array([tk.reference_value(r, t) for t in np.linspace(0.0, 60.0, 6001)])
    assert values[0] == 0.0
    assert np.abs(values).max() <= amplitude + 1e-15
    freqs = r[tk.R_SMOOTH_F : tk.R_SMOOTH_F + tk.SMOOTH_COMPONENTS]
    assert np.all((freqs >= tk.SMOOTH_MIN_FREQUENCY_HZ) & (freqs <= 0.5))


def test_kind_frequencies_follow_the_weights():
    """Binomial check: 4 sigma of n p (1 - p) for each kind over 3 axes x 4000 episodes."""
    env = TvcEnv(
        "attitude_tracking",
        overrides={**TRUE, "task": {"reference": {"kinds": {"step": 1, "doublet": 2, "3211": 1}}}},
    )
    engine = env.engine
    arrays = engine.kernel_arrays()
    k = 4000
    reference = np.zeros((k, 3, tk.NR))
    tk.sample_episode(
        np.arange(k), seed_streams(list(range(k)), "a"), seed_streams(list(range(k)), "b"),
        arrays["sampling"], arrays["starts"], arrays["start_commands"],
        np.zeros((k, sx.NX)), np.zeros((k, sx.NU)),
        reference, np.zeros((k, tk.NT)),
    )  # fmt: skip
    kinds = reference[:, :, tk.R_KIND].ravel()
    n = kinds.size
    for kind, p in ((tk.K_STEP, 0.25), (tk.K_DOUBLET, 0.5), (tk.K_3211, 0.25), (tk.K_SMOOTH, 0)):
        count = np.sum(kinds == kind)
        assert abs(count - n * p) <= 4.0 * math.sqrt(n * p * (1 - p)) + 1e-9, (kind, count)
    amplitude = np.radians(engine.config.task.reference.amplitude_deg)
    assert np.all(np.abs(reference[:, :, tk.R_AMPLITUDE]) <= amplitude)


def test_attitude_error_and_reference_observations_match_scipy():
    """attitude_error_rad = rotvec(R_ref^-1 R) with R_ref = R_base R_zyx(offsets), by SciPy."""
    env = TvcEnv("attitude_tracking", overrides=TRUE)
    layout = env.observation_layout
    _, info = env.reset(seed=11)
    base = info["episode_record"]["task"][tk.T_Q_BASE : tk.T_Q_BASE + 4]
    reference = info["episode_record"]["reference"]
    rng = np.random.default_rng(0)
    for _ in range(150):
        obs, _, terminated, _, info = env.step(rng.uniform(-0.2, 0.2, 4))
        t = info["time_s"]
        offsets = [tk.reference_value(reference[axis], t) for axis in range(3)]
        assert np.allclose(obs[layout["reference_rad"]], offsets, atol=1e-7)  # float32
        r_ref = Rotation.from_quat(base, scalar_first=True) * Rotation.from_euler(
            "ZYX", offsets[::-1]
        )
        r = Rotation.from_quat(info["state"][sx.Q_BODY_TO_NED], scalar_first=True)
        expect = (r_ref.inv() * r).as_rotvec()
        assert np.allclose(obs[layout["attitude_error_rad"]], expect, atol=2e-7)
        if terminated:
            break


def test_hover_kick_adds_the_drawn_rate_at_its_time():
    # Open-loop (zero actions) the vehicle drifts past the attitude limit before the kick: the
    # limits are widened so that the episode runs through it (a step after the end is refused).
    loose = {**TRUE, "termination": {"max_attitude_error_deg": 180.0, "max_rate_deg_s": 5000.0}}
    kicked = TvcEnv("hover", overrides=loose)
    calm = TvcEnv("hover", overrides={**loose, "task": {"disturbance": {"rate_deg_s": 0.0}}})
    _, info = kicked.reset(seed=4)
    calm.reset(seed=4)
    task = info["episode_record"]["task"]
    kick = task[tk.T_KICK_RATE : tk.T_KICK_RATE + 3]
    assert np.linalg.norm(kick) == pytest.approx(math.radians(30.0), rel=1e-12)
    step_of_kick = math.ceil(task[tk.T_KICK_TIME] / kicked.control_dt_s)
    for k in range(1, step_of_kick + 1):
        a = np.zeros(4)
        s1 = kicked.step(a)[4]["state"]
        s2 = calm.step(a)[4]["state"]
        if k < step_of_kick:
            assert np.array_equal(s1, s2)
    assert np.allclose(s1[sx.OMEGA_BODY] - s2[sx.OMEGA_BODY], kick, rtol=0, atol=1e-15)
