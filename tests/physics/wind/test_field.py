"""WindField: components, frames, batching, resets, and the simulator's air-relative inputs."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tvc_gym.config.packing import pack_wind
from tvc_gym.config.wind import parse_wind
from tvc_gym.physics import model
from tvc_gym.physics import state as sx
from tvc_gym.physics.frames import body_to_ned, quaternion_from_euler
from tvc_gym.physics.simulator import Simulator
from tvc_gym.physics.wind.field import PARALLEL_MIN_VEHICLES, WindField, generate_turbulence
from tvc_gym.physics.wind.mil import one_minus_cosine_gust, wind_shear_speed
from tvc_gym.vehicle import load_vehicle

DT = 0.01


def make_state(n=1, altitude=50.0, velocity_body=(15.0, 0.0, 0.0), euler=(0.0, 0.0, 0.0)):
    x = np.zeros((n, sx.NX))
    x[:, sx.POS_D] = -np.broadcast_to(altitude, (n,))
    x[:, sx.VELOCITY_BODY] = velocity_body
    x[:, sx.Q_BODY_TO_NED] = quaternion_from_euler(np.broadcast_to(euler, (n, 3)))
    return x


def run(field, states, steps):
    """Advance ``steps`` times at fixed states; (steps, N, 3) wind and rates."""
    n = field.num_vehicles
    wind, rates = np.zeros((steps, n, 3)), np.zeros((steps, n, 3))
    for k in range(steps):
        field.advance(states, wind[k], rates[k])
    return wind, rates


def test_still_air_and_steady_wind_directions():
    calm = WindField(None, 2, DT)
    wind, rates = run(calm, make_state(2), 3)
    assert not wind.any() and not rates.any()
    # "From" the east (90 deg) blows toward -E; the NED form is taken as it is.
    east = parse_wind({"steady": {"speed_m_s": 5.0, "direction_from_deg": 90.0, "down_m_s": -1.0}})
    wind, _ = run(WindField(pack_wind(east), 1, DT), make_state(), 2)
    np.testing.assert_allclose(wind[:, 0], [[0.0, -5.0, -1.0]] * 2, atol=1e-12)
    ned = parse_wind({"steady": {"ned_m_s": [1.0, 2.0, 3.0]}})
    wind, _ = run(WindField(pack_wind(ned), 1, DT), make_state(), 1)
    np.testing.assert_array_equal(wind[0, 0], [1.0, 2.0, 3.0])


def test_log_shear_at_the_height_above_ground():
    config = parse_wind(
        {"ground_altitude_m": 100.0, "shear": {"w20_m_s": 10.0, "direction_from_deg": 0.0,
                                               "flight_phase": "C"}}
    )  # fmt: skip
    heights = np.array([1.0, 10.0, 30.48, 250.0])
    field = WindField(pack_wind(config), 4, DT)
    wind, _ = run(field, make_state(4, altitude=100.0 + heights), 1)
    expected = wind_shear_speed(heights, 10.0, "C")
    np.testing.assert_allclose(wind[0, :, 0], -expected, rtol=1e-12)  # from the north: toward -N
    np.testing.assert_allclose(wind[0, :, 1:], 0.0, atol=1e-12)
    assert field.describe(2)["current"]["altitude_agl_m"] == pytest.approx(30.48)


def test_one_minus_cosine_gust_is_distance_based_in_body_axes():
    """A body-axis gust starting at 0.305 s, vehicle at 12 m/s yawed 90 deg (body x = east):
    at t_k the gust is 1-cos(x) with x = 12 (t_k - 0.305) (FIDELITY 2.7 profile)."""
    gust = {"start_s": 0.305, "amplitude_m_s": [2.0, 0.0, -1.0], "length_m": [30.0, 10.0, 15.0]}
    config = parse_wind({"gusts": [gust, {**gust, "frame": "ned", "start_s": 1.0}]})
    field = WindField(pack_wind(config), 1, DT)
    euler = (0.0, 0.0, math.pi / 2)
    wind, _ = run(field, make_state(velocity_body=(12.0, 0.0, 0.0), euler=euler), 400)
    t = np.arange(400) * DT
    x_body = 12.0 * np.clip(t - 0.305, 0, None)
    x_ned = 12.0 * np.clip(t - 1.0, 0, None)
    body = np.column_stack([one_minus_cosine_gust(x_body, 2.0, 30.0), 0 * t,
                            one_minus_cosine_gust(x_body, -1.0, 15.0)])  # fmt: skip
    ned = np.column_stack([one_minus_cosine_gust(x_ned, 2.0, 30.0), 0 * t,
                           one_minus_cosine_gust(x_ned, -1.0, 15.0)])  # fmt: skip
    q = quaternion_from_euler(euler)
    np.testing.assert_allclose(wind[:, 0], body_to_ned(q, body) + ned, atol=1e-9)
    assert wind[-1, 0] == pytest.approx([-0.0 + 2.0, 2.0, -1.0 - 1.0], abs=1e-9)


def test_turbulence_in_the_field_is_generate_turbulence_rotated_to_ned():
    """Same kernels and stream: at a constant height and airspeed the field's turbulence equals
    ``generate_turbulence`` with u_g along the mean wind (here from 300 deg) and w_g down."""
    config = parse_wind(
        {"turbulence": {"model": "von_karman", "intensity": "severe", "wingspan_m": 2.0,
                        "direction_from_deg": 300.0}}
    )  # fmt: skip
    field = WindField(pack_wind(config), 1, DT)
    field.reset([42])
    wind, rates = run(field, make_state(altitude=60.0, velocity_body=(0.0, 18.0, 0.0)), 500)
    ref = generate_turbulence("von_karman", 60.0, 18.0, 5.0, DT, "severe", 42, wingspan_m=2.0)
    psi = math.radians(300.0) + math.pi  # toward
    c, s = math.cos(psi), math.sin(psi)
    u, v, w = ref.velocity_m_s.T
    np.testing.assert_allclose(wind[:, 0], np.column_stack([c * u - s * v, s * u + c * v, w]),
                               atol=1e-12)  # fmt: skip
    np.testing.assert_allclose(rates[:, 0], ref.rates_rad_s, atol=1e-14)


def test_frozen_field_clock_uses_the_airspeed_relative_to_the_mean_wind():
    config = parse_wind({"steady": {"ned_m_s": [6.0, 0.0, 0.0]},
                         "turbulence": {"model": "dryden", "airspeed_min_m_s": 2.5}})  # fmt: skip
    field = WindField(pack_wind(config), 2, DT)
    states = make_state(2, velocity_body=np.array([[6.0, 0, 0], [6.0, 8.0, 0]]))
    run(field, states, 1)
    assert field.describe(0)["current"]["airspeed_m_s"] == 2.5  # drifting with the wind: clamped
    assert field.describe(1)["current"]["airspeed_m_s"] == pytest.approx(8.0)


def mixed_configs(n):
    """Per-vehicle configurations: every model, intensity form, shear, gusts, rates on/off."""
    models = ["dryden", "von_karman", "dryden_discrete", "none"]
    configs = []
    for i in range(n):
        data = {
            "steady": {"speed_m_s": float(i % 7), "direction_from_deg": float(37 * i % 360)},
            "turbulence": {"model": models[i % 4], "intensity": ["light", 12.0, "severe"][i % 3],
                           "rates": i % 5 != 0, "spec": ["MIL-F-8785C", "MIL-HDBK-1797"][i % 2]},
        }  # fmt: skip
        if i % 3 == 0:
            data["shear"] = {"w20_m_s": 4.0 + i % 4, "direction_from_deg": 10.0 * i % 360}
        if i % 2 == 0:
            data["gusts"] = [
                {
                    "start_s": 0.05 * (i % 9),
                    "amplitude_m_s": [1.0, -0.5, 0.3],
                    "length_m": [5.0, 8.0, 3.0],
                    "frame": ["body", "ned"][i % 4 // 2],
                }
            ]
        configs.append(parse_wind(data))
    return configs


@pytest.mark.filterwarnings("ignore:WindField.advance:RuntimeWarning")  # discrete guard
@pytest.mark.parametrize("n", [5, PARALLEL_MIN_VEHICLES + 6])
def test_batch_equals_single_runs_bit_for_bit(n):
    configs = mixed_configs(n)
    seeds = [1000 + 3 * i for i in range(n)]
    k = np.arange(n)
    velocity = np.column_stack([3.0 + k % 11, np.sin(k), 0.5 * np.cos(k)])
    euler = np.column_stack([0.1 * k, 0.2 + 0 * k, 0.05 * k])
    states = make_state(n, altitude=5.0 + 40 * k, velocity_body=velocity, euler=euler)
    batch = WindField(None, n, DT)
    batch.reset(seeds, [pack_wind(c) for c in configs])
    wind, rates = run(batch, states, 60)
    for i in (0, 1, 2, 3, n - 1):
        single = WindField(pack_wind(configs[i]), 1, DT)
        single.reset([seeds[i]])
        w1, r1 = run(single, states[i : i + 1], 60)
        np.testing.assert_array_equal(wind[:, i], w1[:, 0])
        np.testing.assert_array_equal(rates[:, i], r1[:, 0])
    assert np.all(np.isfinite(wind)) and np.abs(rates).max() > 0


def test_reset_of_some_vehicles_leaves_the_others_running():
    config = parse_wind({"turbulence": {"model": "dryden", "intensity": "moderate"}})
    states = make_state(3)
    a = WindField(pack_wind(config), 3, DT)
    b = WindField(pack_wind(config), 3, DT)
    run(a, states, 20)
    run(b, states, 20)
    b.reset([77], indices=[1])
    wa, _ = run(a, states, 10)
    wb, _ = run(b, states, 10)
    np.testing.assert_array_equal(wa[:, [0, 2]], wb[:, [0, 2]])
    fresh = WindField(pack_wind(config), 1, DT)
    fresh.reset([77])
    wf, _ = run(fresh, states[:1], 10)
    np.testing.assert_array_equal(wb[:, 1], wf[:, 0])
    np.testing.assert_allclose(b.time_s, [0.3, 0.1, 0.3])


def test_describe_is_plain_and_reports_the_resolved_values():
    config = parse_wind(
        {"steady": {"speed_m_s": 3.0, "direction_from_deg": 45.0},
         "shear": {"w20_m_s": 6.0, "direction_from_deg": 200.0},
         "gusts": [{"amplitude_m_s": [1, 2, 3], "length_m": [4, 5, 6]}],
         "turbulence": {"model": "dryden", "spec": "MIL-HDBK-1797", "intensity": "moderate"}}
    )  # fmt: skip
    field = WindField(pack_wind(config), 1, DT)
    field.reset([9])
    assert field.describe(0)["current"] is None
    run(field, make_state(altitude=30.48), 1)
    info = field.describe(0)
    json.dumps(info)  # plain types only
    assert info["seed"] == 9
    assert info["turbulence"]["direction_from_deg"] == pytest.approx(45.0)  # from the steady wind
    assert info["shear"]["direction_from_deg"] == pytest.approx(200.0)
    assert info["turbulence"]["w20_m_s"] == pytest.approx(30 * 1852 / 3600)
    assert info["turbulence"]["severity_index"] == 4
    # MIL-HDBK-1797 lengths at 100 ft: L_u = 505.17 ft, L_v = L_u / 2, L_w = 50 ft.
    lengths = np.array(info["current"]["scale_length_m"]) / 0.3048
    np.testing.assert_allclose(lengths, [505.17, 252.585, 50.0], rtol=2e-4)
    assert info["gusts"][0]["frame"] == "body"


# --- the simulator's air-relative inputs -------------------------------------------------------


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("tvc_av")


def forces(vehicle, x, wind_ned, gust_rates):
    p = vehicle.params[0]
    held = np.zeros(model.NH)
    wind, gust = np.asarray(wind_ned, float), np.asarray(gust_rates, float)
    model.set_held_from_state(x, held, p, wind, gust, 0.0, 0.0, 0.0)
    aero = vehicle.aero
    return np.array(
        model.forces_and_moments(x, held, p, aero.alpha_rad, aero.mach, aero.coefficients)
    )


def test_wind_equal_to_the_ground_velocity_removes_the_aerodynamics(vehicle):
    """v_air = v - wind: a vehicle drifting with the air mass feels what it feels at rest."""
    x = make_state(euler=(0.3, 0.5, 1.2), velocity_body=(11.0, -3.0, 4.0))[0]
    x[sx.ROTOR_SPEED] = 0.7 * vehicle.params[0]["rotor_speed_max_rad_s"]
    drifting = forces(vehicle, x, body_to_ned(x[sx.Q_BODY_TO_NED], x[sx.VELOCITY_BODY]), (0, 0, 0))
    rest = x.copy()
    rest[sx.VELOCITY_BODY] = 0.0
    np.testing.assert_allclose(drifting, forces(vehicle, rest, (0, 0, 0), (0, 0, 0)), atol=1e-12)
    moving = forces(vehicle, x, (0, 0, 0), (0, 0, 0))
    assert np.abs(moving[:6] - drifting[:6]).max() > 0.1  # the aerodynamics do depend on v


def test_gust_rate_acts_as_the_opposite_body_rate(vehicle):
    """omega_air = omega - omega_gust: gust rates g at omega = 0 give the aerodynamic moment of
    body rates -g (and rate damping makes it nonzero)."""
    x = make_state(velocity_body=(18.0, 1.0, 2.0))[0]
    g = np.array([0.7, -0.4, 0.3])
    gusted = forces(vehicle, x, (0, 0, 0), g)
    spun = x.copy()
    spun[sx.OMEGA_BODY] = -g
    np.testing.assert_allclose(gusted, forces(vehicle, spun, (0, 0, 0), (0, 0, 0)), atol=1e-12)
    assert np.abs(gusted[3:6] - forces(vehicle, x, (0, 0, 0), (0, 0, 0))[3:6]).max() > 1e-4


def simulator_pair(vehicle, n, config, seeds):
    field = WindField(pack_wind(config), n, 0.01)
    field.reset(seeds)
    sim = Simulator(vehicle, n, wind=field)
    k = np.arange(n)
    sim.reset(position_ned=np.column_stack([0 * k, 0 * k, -40.0 - 5 * k]),
              velocity_body=np.column_stack([12.0 + k, 0 * k, 1.0 + 0 * k]),
              q_body_to_ned=(0.9659258, 0.0, 0.258819, 0.0), throttle=0.6)  # fmt: skip
    return sim


def test_simulator_with_turbulence_batch_equals_singles(vehicle):
    config = parse_wind({"steady": {"speed_m_s": 4.0, "direction_from_deg": 250.0},
                         "turbulence": {"model": "dryden", "intensity": "moderate"}})  # fmt: skip
    batch = simulator_pair(vehicle, 3, config, [5, 6, 7])
    for _ in range(100):
        batch.step(batch.hold_commands())
    assert not batch.diverged.any()
    assert np.abs(batch.gust_rates_body_rad_s).max() > 0
    for i in (0, 2):
        single = simulator_pair(vehicle, 1, config, [5 + i])
        single.reset(position_ned=(0, 0, -40.0 - 5 * i), velocity_body=(12.0 + i, 0, 1.0),
                     q_body_to_ned=(0.9659258, 0.0, 0.258819, 0.0), throttle=0.6)  # fmt: skip
        for _ in range(100):
            single.step(single.hold_commands())
        np.testing.assert_array_equal(single.state[0], batch.state[i])
        np.testing.assert_array_equal(single.wind_ned_m_s[0], batch.wind_ned_m_s[i])


def test_simulator_hover_in_turbulence_stays_finite(vehicle):
    config = parse_wind({"turbulence": {"model": "von_karman", "intensity": "severe"}})
    sim = simulator_pair(vehicle, 1, config, [3])
    nose_up = (math.cos(math.pi / 4), 0, math.sin(math.pi / 4), 0)
    sim.reset(position_ned=(0, 0, -2.0), q_body_to_ned=nose_up, throttle=0.0)
    for _ in range(50):
        sim.step(sim.hold_commands())
    assert np.all(np.isfinite(sim.state)) and np.all(np.isfinite(sim.wind_ned_m_s))


def test_simulator_rejects_bad_commands_before_the_wind_advances(vehicle):
    config = parse_wind({"turbulence": {"model": "dryden"}})
    sim = simulator_pair(vehicle, 2, config, [1, 2])
    sim.step(sim.hold_commands())
    before = sim.wind.time_s
    bad = sim.hold_commands()
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        sim.step(bad)
    np.testing.assert_array_equal(sim.wind.time_s, before)


def test_simulator_checks_the_wind_field_matches(vehicle):
    with pytest.raises(ValueError, match="control_dt_s"):
        Simulator(vehicle, 1, wind=WindField(None, 1, 0.02))
    with pytest.raises(ValueError, match="vehicles"):
        Simulator(vehicle, 2, wind=WindField(None, 1, 0.01))
