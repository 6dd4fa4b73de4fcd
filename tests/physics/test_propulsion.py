"""EDF + ESC model against closed forms and FIDELITY 4.4 numbers."""

import math

import numpy as np
import pytest

from tvc_gym.physics.params import empty_params
from tvc_gym.physics.propulsion import (
    CELL_VOLTAGE_NOMINAL_V,
    LIPO_CELL_VOLTAGE_V,
    LIPO_SOC_PCT,
    advance_battery,
    advance_rotor,
    lipo_cell_voltage,
    reaction_torque,
    rotor_momentum,
    rotor_speed_target,
    static_thrust,
    static_thrust_map,
    thrust_from_rotor,
)
from tvc_gym.physics.tvc import thrust_direction, thrust_direction_rate

RHO0 = 1.225


def edf(**overrides):
    """A Mercury-EDF-like record (FIDELITY 4.4 / paper Table 8)."""
    p = empty_params(1)
    values = dict(
        thrust_max_n=51.0,
        thrust_expo=0.8,
        thrust_scale=1.0,
        rotor_speed_max_rad_s=4000.0,
        spool_up_time_constant_s=0.12,
        spool_down_time_constant_s=0.2,
        rotor_inertia_kg_m2=5e-5,
        rotor_direction=1.0,
        residual_torque_arm_m=1e-3,
        exit_area_m2=0.0,
        density_ref_kg_m3=RHO0,
        battery_enabled=0,
        battery_cells=6.0,
        battery_capacity_c=4.0 * 3600,
        battery_resistance_ohm=0.015,
        electrical_power_max_w=2250.0,
    )
    values.update(overrides)
    for key, value in values.items():
        p[key] = value
    return p[0]


def test_static_map_endpoints_and_clipping():
    for expo in (0.0, 0.65, 1.0):
        assert static_thrust(0.0, 51.0, expo) == 0.0
        assert static_thrust(1.0, 51.0, expo) == 51.0
        assert static_thrust(-0.3, 51.0, expo) == 0.0
        assert static_thrust(1.7, 51.0, expo) == 51.0


def test_static_map_expo_shape():
    u = np.linspace(0, 1, 11)
    np.testing.assert_allclose(static_thrust_map(u, 51.0, 0.0), 51.0 * u, rtol=1e-15)  # linear
    np.testing.assert_allclose(static_thrust_map(u, 51.0, 1.0), 51.0 * u**2, rtol=1e-15)  # square
    # ArduPilot MOT_THST_EXPO default 0.65: T = T_max (0.35 u + 0.65 u^2).
    np.testing.assert_allclose(
        static_thrust_map(u, 51.0, 0.65), 51.0 * (0.35 * u + 0.65 * u**2), rtol=1e-15
    )
    assert static_thrust_map(np.full((2, 3), 0.5), np.array([10.0, 20.0, 30.0]), 0.0).shape == (
        2,
        3,
    )


@pytest.mark.parametrize("throttle", [0.0, 0.2, 0.55, 1.0])
def test_steady_rotor_gives_static_thrust(throttle):
    p = edf()
    omega_target = rotor_speed_target(throttle, p, 1.0)
    omega = 0.0
    for _ in range(5000):  # 10 s at 2 ms: 50 time constants
        omega, _ = advance_rotor(omega, omega_target, 0.12, 0.2, 2e-3)
    expected = static_thrust(throttle, 51.0, 0.8)
    assert thrust_from_rotor(omega, RHO0, 0.0, p) == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_voltage_scales_rotor_speed_and_thrust_squared():
    p = edf()
    w1 = rotor_speed_target(0.7, p, 1.0)
    w2 = rotor_speed_target(0.7, p, 0.9)
    assert w2 == pytest.approx(0.9 * w1, rel=1e-15)
    ratio = thrust_from_rotor(w2, RHO0, 0.0, p) / thrust_from_rotor(w1, RHO0, 0.0, p)
    assert ratio == pytest.approx(0.81, rel=1e-14)


@pytest.mark.parametrize(("start", "target", "tau"), [(0.0, 3000.0, 0.12), (3000.0, 500.0, 0.2)])
def test_spool_step_response_is_exponential(start, target, tau):
    dt = 1e-3
    omega = start
    t = np.arange(1, 801) * dt
    samples = np.empty(t.size)
    means = np.empty(t.size)
    for k in range(t.size):
        new, means[k] = advance_rotor(omega, target, 0.12, 0.2, dt)
        means[k] *= dt
        means[k] -= new - omega  # omega_dot_mean * dt == increment
        omega = samples[k] = new
    expected = start + (target - start) * (1 - np.exp(-t / tau))
    np.testing.assert_allclose(samples, expected, rtol=1e-12, atol=1e-12 * abs(target - start))
    np.testing.assert_allclose(means, 0.0, atol=1e-9)


def test_thrust_scales_with_density_and_thrust_scale():
    p = edf()
    t0 = thrust_from_rotor(3000.0, RHO0, 0.0, p)
    assert t0 == pytest.approx(51.0 * (3000 / 4000) ** 2, rel=1e-15)
    assert thrust_from_rotor(3000.0, 0.9, 0.0, p) == pytest.approx(t0 * 0.9 / RHO0, rel=1e-15)
    assert thrust_from_rotor(3000.0, RHO0, 0.0, edf(thrust_scale=0.9)) == pytest.approx(0.9 * t0)


def test_ram_drag_momentum_theory_numbers():
    # FIDELITY 4.4: T0 = 51 N, A = 50 cm^2 -> V_e0 = 91 m/s, mdot = 0.56 kg/s, ~11 N at 20 m/s.
    area = 50e-4
    p = edf(exit_area_m2=area)
    v_e0 = math.sqrt(51.0 / (RHO0 * area))
    mdot = RHO0 * area * v_e0
    assert v_e0 == pytest.approx(91.2, abs=0.1)
    assert mdot == pytest.approx(0.56, abs=0.005)
    static = thrust_from_rotor(4000.0, RHO0, 0.0, p)
    assert static == pytest.approx(51.0, rel=1e-15)
    loss = static - thrust_from_rotor(4000.0, RHO0, 20.0, p)
    assert loss == pytest.approx(mdot * 20.0, rel=1e-12)
    assert loss == pytest.approx(11.2, abs=0.1)
    assert thrust_from_rotor(4000.0, RHO0, 200.0, p) == 0.0  # floored at zero
    assert thrust_from_rotor(4000.0, RHO0, 20.0, edf()) == static  # A = 0 disables ram drag


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_reaction_torque_sign(direction):
    p = edf(rotor_direction=direction, residual_torque_arm_m=2e-3)
    u = thrust_direction(0.1, -0.05, 0)
    m = np.array(reaction_torque(40.0, *u, p))
    # The rotor spins with sense s about u; the body is driven the opposite way: M = -s k T u.
    np.testing.assert_allclose(m, -direction * 2e-3 * 40.0 * np.array(u), rtol=1e-15)
    assert direction * np.dot(m, u) < 0


def test_rotor_momentum_and_rate_vs_finite_difference():
    p = edf(rotor_direction=-1.0)

    def path(t):
        """Rotor speed and gimbal angles along a smooth test trajectory."""
        return 3000 + 800 * math.sin(3 * t), 0.2 * math.sin(5 * t), 0.15 * math.cos(4 * t)

    def rates(t):
        return 2400 * math.cos(3 * t), math.cos(5 * t), -0.6 * math.sin(4 * t)

    def h_of(t):
        omega, gp, gy = path(t)
        return np.array(rotor_momentum(omega, 0, *thrust_direction(gp, gy, 1), 0, 0, 0, p)[:3])

    t0, dt = 0.3, 1e-6
    omega, gp, gy = path(t0)
    omega_dot, gp_rate, gy_rate = rates(t0)
    u = thrust_direction(gp, gy, 1)
    du = thrust_direction_rate(gp, gy, gp_rate, gy_rate, 1)
    out = np.array(rotor_momentum(omega, omega_dot, *u, *du, p))
    np.testing.assert_allclose(out[:3], -5e-5 * omega * np.array(u), rtol=1e-15)
    fd = (h_of(t0 + dt) - h_of(t0 - dt)) / (2 * dt)
    np.testing.assert_allclose(out[3:], fd, rtol=0, atol=1e-8)  # |h'| ~ 0.1 N m


def test_lipo_table_is_the_ardupilot_one():
    assert LIPO_SOC_PCT.shape == LIPO_CELL_VOLTAGE_V.shape == (40,)
    assert np.all(np.diff(LIPO_SOC_PCT) > 0) and np.all(np.diff(LIPO_CELL_VOLTAGE_V) > 0)
    for soc, volt in ((100, 4.173), (50, 3.742), (3.85, 3.091), (0.01, 0.01)):
        assert lipo_cell_voltage(soc) == pytest.approx(volt, rel=1e-15)
    assert lipo_cell_voltage(75.0) == pytest.approx(3.908 + (75 - 73.08) / 3.84 * 0.035, rel=1e-12)
    assert lipo_cell_voltage(150.0) == 4.173 and lipo_cell_voltage(-5.0) == 0.001


def test_battery_disabled_is_ideal():
    assert advance_battery(123.0, 40.0, edf(), 1e-3) == (123.0, 1.0)


def test_battery_voltage_falls_with_charge_and_load():
    p = edf(battery_enabled=1)
    capacity = 4.0 * 3600
    _, full_no_load = advance_battery(0.0, 0.0, p, 1e-3)
    assert full_no_load == pytest.approx(4.173 / CELL_VOLTAGE_NOMINAL_V, rel=1e-15)
    ratios = [advance_battery(f * capacity, 30.0, p, 1e-3)[1] for f in (0.0, 0.25, 0.5, 0.9)]
    assert np.all(np.diff(ratios) < 0)
    loads = [advance_battery(0.5 * capacity, t, p, 1e-3)[1] for t in (0.0, 10.0, 30.0, 51.0)]
    assert np.all(np.diff(loads) < 0)
    # Full load at 50 %: P = 2250 W, V solves V^2 - V_oc V + P R = 0 exactly; Q += (P / V) dt.
    q_new, ratio = advance_battery(0.5 * capacity, 51.0, p, 1e-2)
    v_oc = 6 * 3.742
    v = ratio * 6 * CELL_VOLTAGE_NOMINAL_V
    assert v * v - v_oc * v + 2250.0 * 0.015 == pytest.approx(0.0, abs=1e-10)
    assert v_oc - v == pytest.approx(2250.0 / v * 0.015, rel=1e-12)  # V = V_oc - I R
    assert 1.0 < v_oc - v < 2.0  # FIDELITY 4.4: 1-2 V sag at ~100 A and 10-20 mOhm (here 1.62 V)
    assert q_new - 0.5 * capacity == pytest.approx(2250.0 / v * 1e-2, rel=1e-12)
    # Half thrust draws 0.5^1.5 of full power (momentum theory P ~ T^1.5).
    q_half, ratio_half = advance_battery(0.0, 25.5, p, 1.0)
    assert q_half * ratio_half * 6 * CELL_VOLTAGE_NOMINAL_V == pytest.approx(2250 * 0.5**1.5)


@pytest.mark.parametrize("expo", [0.0, 0.3, 0.8, 1.0])
def test_throttle_for_thrust_inverts_static_map(expo):
    """throttle_for_thrust(static_thrust(u)) == u to rounding over the whole range."""
    from tvc_gym.physics.propulsion import throttle_for_thrust

    for u in np.linspace(0.0, 1.0, 41):
        thrust = static_thrust(u, 56.88, expo)
        assert throttle_for_thrust(thrust, 56.88, expo) == pytest.approx(u, abs=1e-12)
    assert throttle_for_thrust(-1.0, 56.88, expo) == 0.0
    assert throttle_for_thrust(100.0, 56.88, expo) == 1.0
