"""Linear MPC: the closed-form LQR limit, constraints in closed loop, windup, determinism."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import osqp
import pytest

import tvc_gym  # noqa: F401  (registers the env ids)
from tvc_gym.agents.base import ControlContext
from tvc_gym.agents.gains import load_gain_file
from tvc_gym.agents.limits import throttle_of_fraction, thrust_fraction
from tvc_gym.agents.lqr import LQR_FILE, LQRConfig, LQRController
from tvc_gym.agents.mpc import MPC_FILE, MPCConfig, MPCController
from tvc_gym.agents.mpc_design import condense, unconstrained_gain
from tvc_gym.envs.config import default_fields, load_env_config
from tvc_gym.envs.layout import TVC_ACTION_NAMES, ObservationLayout
from tvc_gym.evaluation.suite import load_suite

ENV_ID = "TvcGym/AttitudeTracking-v0"


def _context(vehicle: str = "tvc_av", task: str = "attitude_tracking") -> ControlContext:
    cfg = load_env_config(task, {"vehicle": vehicle})
    layout = ObservationLayout.build(default_fields(cfg), cfg.observation.source, TVC_ACTION_NAMES)
    return ControlContext.from_config(cfg, layout)


@pytest.fixture(scope="module")
def lqr() -> LQRController:
    return LQRController(_context())


def test_unconstrained_mpc_is_the_lqr_gain(lqr):
    """Closed-form check: with the DARE solution as terminal cost, no move blocking and no active
    constraint, dynamic programming makes the MPC's first move the LQR's ``-K x`` for any
    horizon. At every design point the condensed QP's gain ``first rows of H^-1 Gx`` (horizon 80,
    320 variables) equals the design's K to 1e-9 relative (round-off; measured ~1e-12)."""
    for design in lqr.designs:
        qp = condense(design, (1,) * 80)
        kx, _ = unconstrained_gain(qp)
        scale = np.abs(design.K).max()
        np.testing.assert_allclose(kx, design.K, rtol=0, atol=1e-9 * scale)


def test_osqp_solution_of_the_unconstrained_qp_is_the_lqr_move(lqr):
    """The same through OSQP: the controller's QP (slack rows and all) with its input and state
    bounds opened gives ``v_0 = -K x_0`` for random deviations, to 1e-5 relative to |K x|
    (OSQP at eps 1e-9; the slack rows are inactive at zero slack)."""
    cfg = MPCConfig(weights=lqr.config.weights, horizon_steps=40, blocks=(1,) * 40)
    mpc = MPCController(lqr.context, config=cfg)
    point = mpc.qps[3]
    design = point.qp.design
    rng = np.random.default_rng(0)
    rows = point.A.shape[0]
    for _ in range(3):
        x0 = rng.normal(size=design.K.shape[1]) * 0.02
        q = np.concatenate([point.qp.grad_x @ x0, point.q_slack])
        lo, up = np.full(rows, -1e30), np.full(rows, 1e30)
        lo[-point.ns :] = 0.0
        solver = osqp.OSQP()
        solver.setup(point.P, q, point.A, lo, up, eps_abs=1e-9, eps_rel=1e-9, max_iter=200000,
                     verbose=False, polishing=True)  # fmt: skip
        result = solver.solve(raise_error=True)
        expected = -design.K @ x0
        np.testing.assert_allclose(result.x[: point.m], expected, rtol=0,
                                   atol=1e-5 * np.abs(expected).max())  # fmt: skip


def test_mpc_flies_the_lqr_weights():
    """The MPC is compared with the LQR of the same weights: every weight, prefilter and limit
    setting of ``configs/agents/mpc.yaml`` equals the LQR's tuned entry."""
    lqr_gains = load_gain_file(LQR_FILE)["gains"]
    mpc_gains = load_gain_file(MPC_FILE)["gains"]
    shared = set(LQRConfig.model_fields)
    for task, table in lqr_gains.items():
        for vehicle, entry in table.items():
            mpc = MPCConfig.model_validate(mpc_gains[task][vehicle])
            assert mpc.model_dump(include=shared) == LQRConfig.model_validate(entry).model_dump()


def test_mpc_config_validation():
    with pytest.raises(ValueError, match="sum to horizon_steps"):
        MPCConfig(horizon_steps=40, blocks=(1, 2, 3))
    with pytest.raises(ValueError, match="even"):
        MPCConfig(cone_faces=7)
    with pytest.raises(ValueError):
        MPCConfig(unknown=1)


def _fly(env, controller, steps: int, seed: int):
    """Actions, applied commands and the step's previous commands, time first."""
    obs, info = env.reset(seed=seed)
    controller.reset(env.num_envs, info)
    actions, commands, previous, obs_log = [], [], [], []
    terminated = np.zeros(env.num_envs, dtype=bool)
    for _ in range(steps):
        previous.append(controller.d.copy())
        action = controller.act(obs, info)
        actions.append(action)
        commands.append(controller.command.copy())
        obs, _, term, _, info = env.step(action)
        terminated |= term
        obs_log.append(obs)
    return (np.array(actions), np.array(commands), np.array(previous), np.array(obs_log),
            terminated)  # fmt: skip


def _check_constraints(mpc: MPCController, commands: np.ndarray, previous: np.ndarray) -> None:
    """Every applied command within the servo ranges, the gimbal cone, the canard range, the
    throttle range and floor, and the per-step servo rate (1e-9 rad: the final clip is exact;
    the rate bound holds to OSQP's tolerance, 1e-4 rad = 0.006 deg)."""
    lim = mpc.limits
    low, high, rate_step = mpc._box_low, mpc._box_high, mpc._rate_step
    tol = 1e-9
    assert np.all(commands >= low - tol) and np.all(commands <= high + tol)
    gimbal = np.hypot(commands[..., 0], commands[..., 1])
    assert np.all(gimbal <= lim.cone_rad + tol)
    assert np.all(np.abs(commands[..., 2]) <= lim.roll_rad + tol)
    servo = mpc._servo
    rate = np.abs(commands[..., servo] - previous)
    assert np.all(rate <= rate_step[servo] + 1e-4)
    trim_throttle = np.array([d.u0[3] for d in mpc.designs])
    floor = throttle_of_fraction(
        mpc.config.min_thrust_ratio * thrust_fraction(trim_throttle.min(), lim.expo), lim.expo
    )
    assert np.all(commands[..., 3] >= floor - 1e-9)


def test_constraints_hold_in_closed_loop_in_turbulence():
    """eval_moderate of the default suite (eval-set vehicles, moderate Dryden turbulence, steady
    wind), 4 episodes x 3 s: no constraint violated, no failed solve, no termination."""
    scenario = load_suite("configs/benchmark/default.yaml").scenarios[1]
    env = gym.make_vec(ENV_ID, num_envs=4, overrides=scenario.env_overrides())
    mpc = MPCController.from_env(env)
    _, commands, previous, _, terminated = _fly(env, mpc, 300, scenario.seed)
    env.close()
    _check_constraints(mpc, commands, previous)
    stats = mpc.solver_statistics()
    assert stats["failed_solves"] == 0 and stats["solves"] == 1200
    assert not terminated.any()


def test_step_beyond_the_gimbal_limit_without_windup():
    """A -14 deg pitch step (seed 7, row 1) asks for more than the 15 deg cone leaves beside the
    9.6 deg trim: the gimbal command rides the cone polygon (apothem 15 cos(pi/16) = 14.71 deg)
    for tens of steps. Without windup the response neither overshoots (< 5 %; the LQR's
    back-calculated integrators overshoot 11 % here) nor keeps an offset (< 0.5 deg after 5 s),
    and the constraints hold throughout."""
    overrides = {
        "task": {
            "kind": "attitude_tracking",
            "reference": {
                "kinds": {"step": 1.0},
                "amplitude_deg": [0.0, 15.0, 0.0],
                "start_s": [1.0, 1.0],
            },
        }
    }
    env = gym.make_vec(ENV_ID, num_envs=2, overrides=overrides)
    mpc = MPCController.from_env(env)
    _, commands, previous, obs, terminated = _fly(env, mpc, 600, 7)
    env.close()
    _check_constraints(mpc, commands, previous)
    layout = mpc.context.layout
    ref = obs[:, 1, layout["reference_rad"]][:, 1]
    y = ref + obs[:, 1, layout["attitude_error_rad"]][:, 1]
    amplitude = ref[-1]
    assert math.degrees(amplitude) < -12.0
    apothem = mpc.limits.cone_rad * math.cos(math.pi / mpc.config.cone_faces)
    gimbal = np.hypot(commands[:, 1, 0], commands[:, 1, 1])
    assert np.sum(gimbal >= apothem - 1e-4) >= 10
    overshoot = np.max(y / amplitude) - 1.0
    assert overshoot < 0.05
    assert abs(math.degrees(y[-1] - amplitude)) < 0.5
    assert not terminated.any()


def test_same_seed_same_results_and_rows_are_independent():
    """Two runs with the same seed give bit-identical actions; row 0 of a 3-row batch flies
    exactly as a 1-row batch with the same seed (one OSQP object per row and point, a fixed
    adaptive-rho interval: nothing depends on the clock or on other rows)."""
    env = gym.make_vec(ENV_ID, num_envs=3)
    mpc = MPCController.from_env(env)
    first = _fly(env, mpc, 150, 11)[0]
    second = _fly(env, mpc, 150, 11)[0]
    env.close()
    np.testing.assert_array_equal(first, second)
    single_env = gym.make_vec(ENV_ID, num_envs=1)
    single = _fly(single_env, MPCController.from_env(single_env), 150, 11)[0]
    single_env.close()
    np.testing.assert_array_equal(single[:, 0], first[:, 0])


def test_evaluate_reports_the_solver_statistics(tmp_path):
    """Smoke test of ``scripts/evaluate.py --agents mpc``: the JSON row carries the solve counts
    and the per-vehicle solve-time median and P99 (timings are not asserted: shared machine)."""
    import json

    from tests.scripts._scripts import load_script

    out = tmp_path / "mpc.json"
    main = load_script("evaluate").main
    assert main(["--agents", "mpc", "--episodes", "2", "--json", str(out), "--quiet"]) == 0
    (row,) = json.loads(out.read_text())["results"]
    solver = row["solver"]
    assert row["failure_rate"] == 0.0
    assert solver["solves"] == 2 * 1000 and solver["failed_solves"] == 0
    assert 0.0 < solver["solve_time_ms_median"] <= solver["solve_time_ms_p99"]
    assert 0.0 < solver["solve_cpu_ms_median"] <= solver["solve_cpu_ms_p99"]
