"""Recordings written by tvc_gym.viz.rerun, read back with rerun's own tooling.

Reading uses ``rerun.chunk.RrdReader`` (rerun-sdk's Python API) and the ``rerun rrd verify`` CLI
that ships with rerun-sdk. Stored floats are float32, so values are compared with rtol 1e-6 plus
an absolute 1e-5 (float32 spacing at 50 m is 4e-6 m).
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.viz._rrd import read_rrd
from tvc_gym.physics import frames
from tvc_gym.physics import state as sx
from tvc_gym.physics.simulator import Simulator
from tvc_gym.vehicle import load_vehicle
from tvc_gym.viz.blueprint import PANELS
from tvc_gym.viz.geometry import VehicleGeometry
from tvc_gym.viz.rollout import RolloutRecorder, simulate_rollout

rr = pytest.importorskip("rerun")
from tvc_gym.viz.live import LiveRerun  # noqa: E402
from tvc_gym.viz.rerun import (  # noqa: E402
    agent_prefix,
    blueprint_for,
    log_rollout,
    panels_for,
    save_rollouts,
)

STEPS = 40
ENDED_AT = 21  # vehicle 1 of the batch ends after 21 rows
TOL = {"rtol": 1e-6, "atol": 1e-5}


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("tvc_av")


@pytest.fixture(scope="module")
def rollouts(vehicle):
    """'pid': N = 2 (one episode ends early), reference, estimate, reward terms; 'lqr': N = 1."""
    sim = Simulator(vehicle, num_vehicles=2)
    q0 = frames.quaternion_from_euler([0.0, math.radians(80.0), 0.0])
    sim.reset(position_ned=(0.0, 0.0, -50.0), q_body_to_ned=q0, throttle=0.55)
    sim.wind_ned_m_s[:] = (1.0, -3.0, 0.5)
    recorder = RolloutRecorder.for_simulator(sim, capacity=4, metadata={"seed": 7})
    commands = sim.hold_commands()
    commands[:, sx.SERVO_GIMBAL_PITCH] = (0.05, -0.05)
    commands[:, sx.SERVO_CANARD0] = 0.1
    recorder.record(sim, reference_q_body_to_ned=np.tile(q0, (2, 1)))
    for k in range(1, STEPS):
        sim.step(commands)
        estimate = sim.state[:, sx.Q_BODY_TO_NED] + 0.01
        terms = {"attitude": -np.full(2, 0.01 * k), "effort": np.full(2, -0.5)}
        recorder.record(
            sim, reference_q_body_to_ned=np.tile(q0, (2, 1)),
            estimated_q_body_to_ned=estimate, reward_terms=terms,
        )  # fmt: skip
        if k == ENDED_AT - 1:
            recorder.end(np.array([False, True]))
    pid = recorder.rollout()
    single = Simulator(vehicle, num_vehicles=1)
    single.reset(position_ned=(5.0, 0.0, -40.0), velocity_body=(12.0, 0.0, 0.0), throttle=0.5)
    lqr = simulate_rollout(single, steps=STEPS - 1)
    return {"pid": pid, "lqr": lqr}


@pytest.fixture(scope="module")
def recording(rollouts, tmp_path_factory):
    path = tmp_path_factory.mktemp("rrd") / "rollouts.rrd"
    assert save_rollouts(path, rollouts) == path
    temporal, static, blueprints = read_rrd(path)
    return path, temporal, static, blueprints


def test_cli_verifies_the_file(recording):
    path = recording[0]
    cli = Path(sys.executable).with_name("rerun")
    if not cli.exists():
        pytest.skip("rerun CLI not installed next to the interpreter")
    result = subprocess.run([str(cli), "rrd", "verify", str(path)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_expected_entities_per_agent(recording, rollouts):
    _, temporal, static, blueprints = recording
    assert len(blueprints) == 1  # the default blueprint is embedded
    assert "/" in static and "ViewCoordinates:xyz" in static["/"]
    for name, rollout in rollouts.items():
        p = "/" + agent_prefix(name)
        for i in range(rollout.num_vehicles):
            for entity in (f"vehicle_{i}", *(f"vehicle_{i}/canard_{j}" for j in range(4)),
                           f"vehicle_{i}/thrust", f"wind_{i}",
                           "series/attitude_deg", "series/rates_deg_s", "series/gimbal_deg",
                           "series/gimbal_command_deg", "series/canard_deg",
                           "series/canard_command_deg", "series/throttle", "series/thrust_n",
                           "series/alpha_beta_deg", "series/airspeed_m_s",
                           "series/altitude_m"):  # fmt: skip
                path = (
                    f"{p}/{entity}"
                    if not entity.startswith("series")
                    else (f"{p}/{entity}/vehicle_{i}")
                )
                assert path in temporal, path
            assert "Mesh3D:vertex_positions" in static[f"{p}/vehicle_{i}/body"]
            assert "LineStrips3D:strips" in static[f"{p}/trajectory_{i}"]
    pid = "/" + agent_prefix("pid")
    for i in range(2):
        for entity in ("series/attitude_reference_deg", "series/attitude_estimated_deg",
                       "series/reward/attitude", "series/reward/effort"):  # fmt: skip
            assert f"{pid}/{entity}/vehicle_{i}" in temporal
        assert f"{pid}/reference_{i}" in temporal
        assert f"{pid}/reference_{i}/outline" in static
    lqr = "/" + agent_prefix("lqr")
    assert not any(e.startswith(f"{lqr}/series/reward") for e in temporal)
    assert f"{lqr}/reference_0" not in temporal


def test_series_styles(recording):
    """Legends carry the agent's name in overlays; reward terms get distinct colours."""
    _, _, static, _ = recording
    attitude = static["/agents/pid/series/attitude_deg/vehicle_0"]
    assert attitude["SeriesLines:names"] == ["pid[0] roll", "pid[0] pitch", "pid[0] yaw"]
    colors = [
        static[f"/agents/pid/series/reward/{term}/vehicle_0"]["SeriesLines:colors"]
        for term in ("attitude", "effort")
    ]
    assert colors[0] != colors[1]


def test_time_ranges_follow_episode_lengths(recording, rollouts):
    _, temporal, _, _ = recording
    for name, rollout in rollouts.items():
        p = "/" + agent_prefix(name)
        for i in range(rollout.num_vehicles):
            n = int(rollout.lengths[i])
            expected_ns = np.round(rollout.time_s[:n] * 1e9).astype(np.int64)
            for entity in (f"{p}/vehicle_{i}", f"{p}/series/attitude_deg/vehicle_{i}"):
                rows = temporal[entity]
                np.testing.assert_array_equal(rows["step"], np.arange(n))
                np.testing.assert_allclose(rows["time"], expected_ns, atol=1)  # 1 ns rounding
    assert rollouts["pid"].lengths.tolist() == [STEPS, ENDED_AT]
    assert temporal["/agents/pid/vehicle_1"]["time"].max() == round(
        rollouts["pid"].time_s[ENDED_AT - 1] * 1e9
    )


def test_pose_and_series_values(recording, rollouts):
    _, temporal, _, _ = recording
    r = rollouts["pid"]
    pose = temporal["/agents/pid/vehicle_0"]
    np.testing.assert_allclose(pose["Transform3D:translation"][:, 0], r.position_ned[:, 0], **TOL)
    q = r.q_body_to_ned[:, 0]
    xyzw = np.column_stack([q[:, 1], q[:, 2], q[:, 3], q[:, 0]])
    np.testing.assert_allclose(pose["Transform3D:quaternion"][:, 0], xyzw, **TOL)
    attitude = temporal["/agents/pid/series/attitude_deg/vehicle_0"]["Scalars:scalars"]
    np.testing.assert_allclose(attitude, np.degrees(r.euler_rad[:, 0]), rtol=1e-6, atol=1e-4)
    effort = temporal["/agents/pid/series/reward/effort/vehicle_1"]["Scalars:scalars"]
    assert effort.shape == (ENDED_AT, 1)
    assert np.isnan(effort[0, 0]) and np.all(effort[1:, 0] == -0.5)  # row 0: no step yet


def test_thrust_arrow_from_gimbal_geometry(recording, rollouts):
    """Arrow = thrust * scale along u = [cos t cos e, -sin e, sin t cos e] (pitch ring outer,
    tvc.py), its tip at the pivot, 0.45 m aft of the CG on the axis."""
    _, temporal, _, _ = recording
    r = rollouts["pid"]
    arrows = temporal["/agents/pid/vehicle_0/thrust"]
    t, e = r.gimbal_rad[:, 0, 0], r.gimbal_rad[:, 0, 1]
    u = np.column_stack([np.cos(t) * np.cos(e), -np.sin(e), np.sin(t) * np.cos(e)])
    expected = u * (r.thrust_n[:, 0, None] * 0.01)
    vectors, origins = arrows["Arrows3D:vectors"][:, 0], arrows["Arrows3D:origins"][:, 0]
    np.testing.assert_allclose(vectors, expected, **TOL)
    np.testing.assert_allclose(origins + vectors, np.tile([-0.45, 0.0, 0.0], (STEPS, 1)), **TOL)
    assert np.all(vectors[5:, 2] > 0.0)  # +0.05 rad pitch gimbal (past the servo delay): +z_b


def test_wind_arrow_ends_at_the_cg(recording, rollouts):
    _, temporal, _, _ = recording
    r = rollouts["pid"]
    wind = temporal["/agents/pid/wind_0"]
    np.testing.assert_allclose(wind["Arrows3D:vectors"][:, 0], r.wind_ned_m_s[:, 0] * 0.1, **TOL)
    tips = wind["Arrows3D:origins"][:, 0] + wind["Arrows3D:vectors"][:, 0]
    np.testing.assert_allclose(tips, r.position_ned[:, 0], **TOL)


def test_canard_hinge_rotation(recording, rollouts):
    """Canard 0 (top, r = -z_b) deflects by delta about -r = +z_b: quaternion (0, 0, sin, cos)."""
    _, temporal, _, _ = recording
    delta = rollouts["pid"].canard_rad[:, 0, 0]
    q = temporal["/agents/pid/vehicle_0/canard_0"]["Transform3D:quaternion"][:, 0]
    expected = np.column_stack([0 * delta, 0 * delta, np.sin(delta / 2), np.cos(delta / 2)])
    np.testing.assert_allclose(q, expected, **TOL)
    assert delta[-1] > 0.05  # the 0.1 rad command got through the servo


def test_blueprint_panels_follow_the_data(rollouts):
    import rerun.blueprint as rrb

    assert isinstance(blueprint_for(rollouts), rrb.Blueprint)
    assert len(panels_for(rollouts)) == len(PANELS)  # 'pid' has rewards and an estimate
    lone = panels_for({"lqr": rollouts["lqr"]})
    assert "Reward terms" not in lone
    assert "True vs estimated attitude [deg]" not in lone
    assert "Attitude vs reference [deg]" in lone
    assert len(lone) == len(PANELS) - 2


def test_agent_prefix_sanitizes_names():
    assert agent_prefix("ppo seed/3") == "agents/ppo_seed_3"
    with pytest.raises(ValueError, match="collide"):
        from tvc_gym.viz.rerun import log_all

        log_all({"a b": None, "a/b": None}, None)


def test_live_stream_continues_timelines(vehicle, tmp_path):
    path = tmp_path / "live.rrd"
    recording = rr.RecordingStream("tvc_gym_test_live", recording_id="live-test")
    recording.save(path)
    live = LiveRerun("live", recording=recording, flush_every=10)
    sim = Simulator(vehicle, num_vehicles=1)
    for steps in (25, 5):
        sim.reset(velocity_body=(15.0, 0.0, 0.0), throttle=0.6)
        live.record(sim)
        for _ in range(steps - 1):
            sim.step(sim.hold_commands())
            live.record(sim)
        live.end_episode()
    live.close()
    temporal, static, _ = read_rrd(path)
    rows = temporal["/agents/live/vehicle_0"]
    np.testing.assert_array_equal(rows["step"], np.arange(30))
    dt_ns = round(sim.control_dt_s * 1e9)
    np.testing.assert_allclose(np.diff(rows["time"]), dt_ns, atol=2)  # across the episode boundary
    assert "Mesh3D:vertex_positions" in static["/agents/live/vehicle_0/body"]


def test_log_rollout_subset_and_start(rollouts, tmp_path):
    path = tmp_path / "part.rrd"
    recording = rr.RecordingStream("tvc_gym_test_part", recording_id="part-test")
    recording.save(path)
    log_rollout(rollouts["pid"], recording=recording, entity_prefix="agents/x", vehicles=[1],
                start=5, log_static=False)  # fmt: skip
    recording.flush()
    recording.disconnect()
    temporal, static, _ = read_rrd(path)
    assert "/agents/x/vehicle_0" not in temporal
    np.testing.assert_array_equal(temporal["/agents/x/vehicle_1"]["step"], np.arange(5, ENDED_AT))
    assert "/agents/x/vehicle_1/body" not in static


def test_geometry_from_rollout_is_the_vehicles(rollouts, vehicle):
    assert rollouts["pid"].geometry == VehicleGeometry.from_vehicle(vehicle)
