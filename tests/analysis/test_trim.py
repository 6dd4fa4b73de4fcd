"""Trim: residuals, independent force and moment balances, bound rejection, holding in flight."""

import math

import numpy as np
import pytest

from tvc_gym.analysis.envelope import trim_envelope
from tvc_gym.analysis.trim import RESIDUAL_TOLERANCE, trim_climb, trim_hover, trim_level
from tvc_gym.physics import state as sx
from tvc_gym.physics.aero import CM, coefficients_at, lift_drag_coefficients
from tvc_gym.physics.atmosphere import G0, standard_atmosphere
from tvc_gym.physics.simulator import Simulator
from tvc_gym.vehicle import load_vehicle

ALTITUDE = 100.0


@pytest.fixture(scope="module")
def tvc_av():
    return load_vehicle("tvc_av")


@pytest.fixture(scope="module")
def estimated():
    return load_vehicle("tvc_av_estimated")


@pytest.fixture(scope="module")
def envelope(tvc_av):
    # Coarse grid with both edges inside it; bisection to 0.05 m/s.
    return trim_envelope(tvc_av, ALTITUDE, [10.0, 13.0, 15.0, 18.0, 21.0, 24.0],
                         edge_tolerance_m_s=0.05)  # fmt: skip


def test_envelope_of_tvc_av(envelope):
    # docs/analysis.md prints 13.11 .. 21.62 m/s at 100 m (0.01 m/s bisection): the coarse map
    # must find one band with the same edges to its 0.05 m/s tolerance, ended by the canard roll
    # limit at low speed and the gimbal at high speed.
    assert len(envelope.bands) == 1
    lo, hi = envelope.bands[0]
    assert lo == pytest.approx(13.11, abs=0.06)
    assert hi == pytest.approx(21.62, abs=0.06)
    low_limit, high_limit = envelope.limits[0]
    assert "canard_roll" in low_limit
    assert "gimbal" in high_limit
    assert list(envelope.converged) == [False, False, True, True, True, False]
    table = envelope.table()
    assert table.count("| trim |") == 3


def test_residual_below_tolerance_across_envelope(tvc_av, envelope):
    lo, hi = envelope.bands[0]
    for v in np.linspace(lo, hi, 6):
        t = trim_level(tvc_av, float(v), ALTITUDE)
        assert t.converged, (v, t.message)
        assert t.residual_norm < RESIDUAL_TOLERANCE
        assert t.active_constraints == ()
        assert t.residual_norm == pytest.approx(float(np.linalg.norm(t.residual)))


def test_level_trim_satisfies_wind_axis_force_and_moment_balance(tvc_av):
    """An independent formulation: lift, drag and Cm from the tables in wind axes.

    Level flight at zero bank and (near) zero sideslip: ``T cos(alpha - tau) = D`` and
    ``T sin(alpha - tau) + L = W``, with the thrust tilted by the gimbal toward +z_body (tau
    below the body axis); about the CG ``Cm qbar S d + l T sin(tau) = 0`` (pivot a distance l aft).
    The trim's sideslip and gimbal yaw are ~0.03 deg, so the lateral terms perturb these balances
    by ~1e-7 relative: tolerance 1e-5 relative.
    """
    t = trim_level(tvc_av, 18.0, ALTITUDE)
    p = t.params[0]
    atm = standard_atmosphere(ALTITUDE)
    qbar_s = 0.5 * float(atm.density_kg_m3) * 18.0**2 * float(p["reference_area_m2"])
    mach = 18.0 / float(atm.speed_of_sound_m_s)
    cl, cd = lift_drag_coefficients(tvc_av.aero, t.alpha_rad, mach)
    tau = t.gimbal_rad[0]
    weight = float(p["mass_kg"]) * G0
    drag = float(cd) * qbar_s
    lift = float(cl) * qbar_s
    assert t.thrust_n * math.cos(t.alpha_rad - tau) == pytest.approx(drag, rel=1e-5)
    assert t.thrust_n * math.sin(t.alpha_rad - tau) + lift == pytest.approx(weight, rel=1e-5)
    cm = coefficients_at(tvc_av.aero.alpha_rad, tvc_av.aero.mach, tvc_av.aero.coefficients,
                         t.alpha_rad, mach)[CM]  # fmt: skip
    arm = float(p["pivot_station_m"][0] - p["cg_station_m"][0])  # tables' reference is the CG
    aero_moment = cm * qbar_s * float(p["reference_length_m"])
    assert aero_moment == pytest.approx(-arm * t.thrust_n * math.sin(tau), rel=1e-5)


def test_bound_limited_minima_are_rejected(tvc_av):
    slow = trim_level(tvc_av, 10.0, ALTITUDE)
    fast = trim_level(tvc_av, 26.0, ALTITUDE)
    for t, limit in ((slow, "canard_roll:max"), (fast, "gimbal_pitch:max")):
        assert not t.converged
        assert limit in t.active_constraints
        assert t.residual_norm > 1e-3  # the bound leaves an acceleration: not an equilibrium
        assert "no trim" in t.message


@pytest.mark.parametrize("name", ["tvc_av", "tvc_av_estimated"])
@pytest.mark.parametrize("integrator", ["rk4", "paper"])
def test_simulator_holds_level_trim(name, integrator, tvc_av, estimated):
    """Started at the trim and stepped with its commands, the simulator stays there.

    Bound (3 s): body velocity within 1e-9 m/s, rates within 1e-9 rad/s, attitude within 1e-9,
    servo outputs exactly, altitude exactly. Observed: 1e-14 .. 3e-12 (the estimated vehicle's
    unstable modes amplify rounding by e^(1.9 * 3)). The default servo chain (quantization 0.09
    deg, deadband 0.2 deg) holds exactly because the quantized command lies inside the deadband.
    """
    vehicle = tvc_av if name == "tvc_av" else estimated
    t = trim_level(vehicle, 18.0, ALTITUDE)
    assert t.converged and t.notes == ()
    kw = {"dt_s": 0.01, "substeps": 1, "integrator": "euler"} if integrator == "paper" else {}
    sim = Simulator(vehicle, params=t.params, **kw)
    sim.reset(**t.reset_kwargs())
    # reset reproduces the trim state (up to the quaternion's renormalization: one ulp)
    np.testing.assert_allclose(sim.state[0], t.state, rtol=0.0, atol=4e-16)
    for _ in range(int(round(3.0 / sim.control_dt_s))):
        sim.step(t.commands[None])
    x = sim.state[0]
    np.testing.assert_allclose(x[sx.VELOCITY_BODY], t.state[sx.VELOCITY_BODY], atol=1e-9)
    np.testing.assert_allclose(x[sx.OMEGA_BODY], 0.0, atol=1e-9)
    np.testing.assert_allclose(x[sx.Q_BODY_TO_NED], t.state[sx.Q_BODY_TO_NED], atol=1e-9)
    np.testing.assert_array_equal(x[sx.SERVO_OUTPUT], t.state[sx.SERVO_OUTPUT])
    assert -x[sx.POS_D] == pytest.approx(ALTITUDE, abs=1e-9)
    assert math.hypot(x[sx.POS_N], x[sx.POS_E]) == pytest.approx(3.0 * 18.0, rel=1e-9)


def test_climb_trim_flies_the_flight_path_angle(tvc_av):
    gamma = math.radians(5.0)
    t = trim_climb(tvc_av, 16.0, ALTITUDE, gamma)
    assert t.converged and t.kind == "climb"
    sim = Simulator(tvc_av, params=t.params)
    sim.reset(**t.reset_kwargs())
    for _ in range(100):  # 1 s
        sim.step(t.commands[None])
    climbed = -sim.state[0, sx.POS_D] - ALTITUDE
    # Density falls by ~1e-4 over the 1.4 m climbed, so the trim drifts slowly: 1e-3 relative.
    assert climbed == pytest.approx(16.0 * math.sin(gamma), rel=1e-3)


def test_hover_roll_moment_cannot_be_balanced(tvc_av):
    """At zero airspeed nothing balances the EDF's residual torque k_Q T about the thrust axis."""
    t = trim_hover(tvc_av, ALTITUDE)
    p = t.params[0]
    assert not t.converged and "roll_moment" in t.active_constraints
    weight = float(p["mass_kg"]) * G0
    assert t.thrust_n == pytest.approx(weight, rel=1e-9)  # thrust carries the weight
    expected = -float(p["rotor_direction"] * p["residual_torque_arm_m"]) * weight
    expected /= float(p["inertia_kg_m2"][0, 0])
    assert t.residual[3] == pytest.approx(expected, rel=1e-9)  # p_dot = -s k_Q T / I_xx
    others = np.delete(t.residual, 3)
    assert np.linalg.norm(others) < RESIDUAL_TOLERANCE


def test_hover_trims_without_residual_torque(tvc_av):
    params = tvc_av.batch(1)
    params["residual_torque_arm_m"] = 0.0
    t = trim_hover(tvc_av, ALTITUDE, params=params)
    assert t.converged and t.residual_norm < RESIDUAL_TOLERANCE
    p = t.params[0]
    assert t.thrust_n == pytest.approx(float(p["mass_kg"]) * G0, rel=1e-12)
    assert t.euler_rad[1] == pytest.approx(0.5 * math.pi, abs=1e-6)  # nose up
    np.testing.assert_allclose(t.gimbal_rad, 0.0, atol=1e-9)  # no moment from the pivot arm
    sim = Simulator(tvc_av, params=t.params)
    sim.reset(**t.reset_kwargs())
    for _ in range(300):
        sim.step(t.commands[None])
    np.testing.assert_allclose(sim.state[0, sx.VELOCITY_BODY], 0.0, atol=1e-9)
    np.testing.assert_allclose(sim.state[0, sx.OMEGA_BODY], 0.0, atol=1e-9)


def test_trim_of_a_modified_vehicle(tvc_av):
    """A heavier vehicle (+10 % mass) trims at a different throttle and the simulator holds it."""
    params = tvc_av.batch(1)
    params["mass_kg"] *= 1.1
    nominal = trim_level(tvc_av, 18.0, ALTITUDE)
    heavy = trim_level(tvc_av, 18.0, ALTITUDE, params=params)
    assert heavy.converged and heavy.throttle > nominal.throttle
    assert heavy.params[0]["mass_kg"] == pytest.approx(1.1 * nominal.params[0]["mass_kg"])
    sim = Simulator(tvc_av, params=heavy.params)
    sim.reset(**heavy.reset_kwargs())
    for _ in range(100):
        sim.step(heavy.commands[None])
    np.testing.assert_allclose(sim.state[0, sx.VELOCITY_BODY], heavy.state[sx.VELOCITY_BODY],
                               atol=1e-9)  # fmt: skip


def test_input_validation(tvc_av):
    with pytest.raises(ValueError, match="airspeed_m_s"):
        trim_level(tvc_av, -1.0, ALTITUDE)
    with pytest.raises(ValueError, match="params"):
        trim_level(tvc_av, 18.0, ALTITUDE, params=np.zeros(3))
    with pytest.raises(ValueError, match="airspeeds_m_s"):
        trim_envelope(tvc_av, ALTITUDE, [20.0, 10.0])


def test_envelope_builds_on_trim_never_the_reverse():
    """One direction (no cycle, not even a function-local import): envelope imports trim."""
    import ast
    from pathlib import Path

    import tvc_gym.analysis.envelope as envelope_module
    import tvc_gym.analysis.trim as trim_module

    def imported(module) -> set[str]:
        tree = ast.parse(Path(module.__file__).read_text(encoding="utf-8"))
        names = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module:
                names.add(node.module)
            elif isinstance(node, ast.Import):
                names.update(alias.name for alias in node.names)
        return names

    assert "tvc_gym.analysis.trim" in imported(envelope_module)
    assert not any("envelope" in name for name in imported(trim_module))
