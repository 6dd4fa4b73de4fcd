"""Sensor models: true values, ISA/CAS reference points, noise levels, timing, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tvc_gym.config.packing import pack_sensors
from tvc_gym.config.sensors import (
    AccelConfig,
    BarometerConfig,
    GyroConfig,
    ImuConfig,
    MagnetometerConfig,
    PitotConfig,
    SensorsConfig,
)
from tvc_gym.physics import state as sx
from tvc_gym.physics.atmosphere import (
    A0,
    G0,
    P0,
    calibrated_airspeed,
    impact_pressure,
    pressure_altitude_scalar,
    standard_atmosphere,
)
from tvc_gym.physics.frames import ned_to_body, rotate_ned_to_body
from tvc_gym.physics.sensing.suite import SensorSuite

DT = 0.01
NOSE_UP = (math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0)  # pitch +90 deg
IDEAL = SensorsConfig.ideal()


def make_state(n, q=(1.0, 0.0, 0.0, 0.0), omega=(0.0, 0.0, 0.0), altitude=100.0, u=0.0):
    x = np.zeros((n, sx.NX))
    x[:, sx.Q_BODY_TO_NED] = q
    x[:, sx.OMEGA_BODY] = omega
    x[:, sx.POS_D] = -np.asarray(altitude, dtype=float)
    x[:, sx.VEL_U] = u
    return x


def at_rest_force(q):
    """Specific force of a vehicle at rest: -g along NED down, in body axes."""
    return ned_to_body(q, np.broadcast_to([0.0, 0.0, -G0], (np.shape(q)[0], 3)))


def measure(suite, x, force=None, alpha=None, wind=None, time_s=0.0):
    n = x.shape[0]
    zeros = np.zeros((n, 3))
    force = at_rest_force(x[:, sx.Q_BODY_TO_NED]) if force is None else force
    return suite.measure(
        time_s, x, force, zeros if alpha is None else alpha, zeros if wind is None else wind
    )


def ideal_suite(n=1, config=IDEAL, dt=DT):
    suite = SensorSuite(pack_sensors(config), n, dt)
    suite.reset(list(range(n)))
    return suite


def random_quaternions(n, seed):
    return Rotation.random(n, random_state=seed).as_quat(scalar_first=True)


# --- at rest: specific force, true values --------------------------------------------------


@pytest.mark.parametrize(
    ("q", "axis"),
    [
        ((1.0, 0.0, 0.0, 0.0), np.array([0.0, 0.0, -1.0])),  # level: up is body -z
        (NOSE_UP, np.array([1.0, 0.0, 0.0])),  # hover, nose up: up is body +x
        ((0.0, 1.0, 0.0, 0.0), np.array([0.0, 0.0, 1.0])),  # inverted (roll 180): body +z
    ],
)
def test_accelerometer_reads_one_g_up_at_rest(q, axis):
    """+1 g of specific force along the body axis that points up, with and without noise.

    Ideal: equal to g0 times that axis to rounding (1e-12). Default noise: the mean of 200 samples
    is within 0.11 m/s^2 of it on each of 5 vehicles: 5 sigma of the per-axis turn-on error
    (2 mg bias = 0.0196 m/s^2, with 0.1 % scale or 0.05 deg misalignment of 1 g, 0.0098 / 0.0086
    m/s^2: sigma 0.022 m/s^2; the white noise averages to 1e-4).
    """
    ideal = measure(ideal_suite(), make_state(1, q))
    np.testing.assert_allclose(ideal.accel_m_s2[0], G0 * axis, atol=1e-12)
    suite = SensorSuite(None, 5, DT)
    suite.reset([11, 12, 13, 14, 15])
    x = make_state(5, q)
    gyro, accel = suite.record_imu(200, x, at_rest_force(x[:, sx.Q_BODY_TO_NED]),
                                   np.zeros((5, 3)), np.zeros((5, 3)))  # fmt: skip
    np.testing.assert_allclose(accel.mean(axis=0), np.tile(G0 * axis, (5, 1)), atol=0.11)
    assert np.all(np.abs(gyro.mean(axis=0)) < math.radians(0.5))  # 5 x the 0.1 deg/s turn-on


def test_zero_noise_gives_true_values_exactly():
    """Ideal sensors: gyro, accelerometer, magnetometer and static pressure bit-exact.

    Pressure altitude inverts the US76 pressure to 1e-6 m; IAS = CAS = the CAS formula of the
    impact pressure at the probe (bit-exact with the same atmosphere functions).
    """
    n = 16
    rng = np.random.default_rng(3)
    q = random_quaternions(n, 4)
    omega = rng.normal(0.0, 2.0, (n, 3))
    altitude = rng.uniform(-100.0, 3000.0, n)
    x = make_state(n, q, omega, altitude, u=rng.uniform(5.0, 60.0, n))
    force = rng.normal(0.0, 10.0, (n, 3))
    readings = measure(ideal_suite(n), x, force=force)
    np.testing.assert_array_equal(readings.gyro_rad_s, omega)
    np.testing.assert_array_equal(readings.accel_m_s2, force)
    field = np.array(IDEAL.magnetometer.field_ned_ut)
    # The true field in body axes, C^T B with the state's own quaternion (frames' kernel), and
    # SciPy as the independent reference (to rounding).
    true_mag = np.array([rotate_ned_to_body(*row, *field) for row in q])
    np.testing.assert_array_equal(readings.mag, true_mag)
    scipy_mag = Rotation.from_quat(q, scalar_first=True).inv().apply(field)
    np.testing.assert_allclose(readings.mag, scipy_mag, rtol=0.0, atol=1e-12)
    air = standard_atmosphere(altitude)
    np.testing.assert_array_equal(readings.static_pressure_pa, air.pressure_pa)
    np.testing.assert_allclose(readings.baro_altitude_m, altitude, rtol=0.0, atol=1e-6)
    cas = calibrated_airspeed(
        impact_pressure(air.pressure_pa, x[:, sx.VEL_U] / air.speed_of_sound_m_s)
    )
    np.testing.assert_array_equal(readings.calibrated_airspeed_m_s, cas)
    np.testing.assert_array_equal(readings.indicated_airspeed_m_s, cas)
    assert readings.new_sample.all() and readings.mag_ut is readings.mag


def test_lever_arm_adds_tangential_and_centripetal_terms():
    """f_imu = f_cg + alpha x r + omega x (omega x r), checked against numpy cross products.

    Closed form first: spinning at 2 rad/s about z with r = 0.5 m along x gives -2 m/s^2 along x.
    """
    r = (0.5, 0.0, 0.0)
    config = IDEAL.model_copy(update={"imu": ImuConfig(lever_arm_m=r, gyro=IDEAL.imu.gyro,
                                                       accel=IDEAL.imu.accel)})  # fmt: skip
    suite = ideal_suite(1, config)
    spin = measure(suite, make_state(1, omega=(0.0, 0.0, 2.0)), force=np.zeros((1, 3)))
    np.testing.assert_allclose(spin.accel_m_s2[0], [-2.0, 0.0, 0.0], atol=1e-15)
    rng = np.random.default_rng(9)
    r = rng.normal(0.0, 0.3, 3)
    config = IDEAL.model_copy(update={"imu": ImuConfig(lever_arm_m=tuple(r), gyro=IDEAL.imu.gyro,
                                                       accel=IDEAL.imu.accel)})  # fmt: skip
    n = 8
    suite = ideal_suite(n, config)
    omega, alpha, force = (rng.normal(0.0, 3.0, (n, 3)) for _ in range(3))
    out = measure(suite, make_state(n, omega=omega), force=force, alpha=alpha)
    expected = force + np.cross(alpha, r) + np.cross(omega, np.cross(omega, r))
    np.testing.assert_allclose(out.accel_m_s2, expected, rtol=1e-13, atol=1e-13)


def test_magnetometer_hard_and_soft_iron():
    """m = S C^T B + h with a configured field (intensity, inclination, declination)."""
    soft = ((1.05, 0.02, -0.01), (0.02, 0.97, 0.03), (-0.01, 0.03, 1.01))
    mag = MagnetometerConfig(field_intensity_ut=48.0, field_inclination_deg=-35.0,
                             field_declination_deg=12.0, noise_density_ut_rthz=0.0,
                             hard_iron_ut=(3.0, -2.0, 5.0), soft_iron=soft)  # fmt: skip
    inc, dec = math.radians(-35.0), math.radians(12.0)
    field = 48.0 * np.array([math.cos(inc) * math.cos(dec), math.cos(inc) * math.sin(dec),
                             math.sin(inc)])  # fmt: skip
    np.testing.assert_allclose(mag.field_ned_ut, field, rtol=1e-15)
    q = random_quaternions(6, 2)
    out = measure(ideal_suite(6, IDEAL.model_copy(update={"magnetometer": mag})), make_state(6, q))
    expected = ned_to_body(q, np.tile(field, (6, 1))) @ np.array(soft).T + [3.0, -2.0, 5.0]
    np.testing.assert_allclose(out.mag, expected, rtol=1e-13, atol=1e-12)


# --- barometer and pitot against ISA and the CAS formula ----------------------------------


@pytest.mark.parametrize(
    ("altitude_m", "pressure_pa"),
    [(0.0, 101_325.0), (1000.0, 89_876.28), (5000.0, 54_048.26), (11_000.0, 22_699.94),
     (20_000.0, 5_529.29)],
)  # fmt: skip
def test_barometer_matches_isa_reference_points(altitude_m, pressure_pa):
    """FIDELITY 1.4 (geometric altitude): the ideal reading is the table pressure within 1e-5 (the
    table's three-package tolerance), and the pressure altitude of the table pressure is the
    altitude within what 1e-5 of pressure means in height, 1e-5 p / (rho g) = 1e-5 R T / g:
    0.085 m at sea level, 0.063 m at 20 km (0.1 m used)."""
    out = measure(ideal_suite(), make_state(1, altitude=altitude_m))
    assert out.static_pressure_pa[0] == pytest.approx(pressure_pa, rel=1e-5)
    assert pressure_altitude_scalar(pressure_pa) == pytest.approx(altitude_m, abs=0.1)
    assert out.baro_altitude_m[0] == pytest.approx(altitude_m, abs=1e-6)


def test_pressure_altitude_inverts_the_atmosphere_everywhere():
    """Round trip through every US76 layer, -5 km to 86 km: within 1e-6 m (relative 1e-11)."""
    altitude = np.linspace(-4990.0, 85_990.0, 2001)
    pressure = standard_atmosphere(altitude).pressure_pa
    back = np.array([pressure_altitude_scalar(p) for p in pressure])
    np.testing.assert_allclose(back, altitude, rtol=1e-11, atol=1e-6)


def test_barometer_lag_follows_first_order_step():
    """A 10 m climb in one step: the pressure relaxes as p1 + (p0 - p1) a^k, a = exp(-dt / tau)."""
    tau = 0.1
    config = IDEAL.model_copy(update={"barometer": BarometerConfig(
        noise_std_pa=0.0, bias_random_walk_pa_rts=0.0, time_constant_s=tau)})  # fmt: skip
    suite = ideal_suite(1, config)
    p0 = measure(suite, make_state(1, altitude=100.0)).static_pressure_pa[0]
    p1 = float(standard_atmosphere(110.0).pressure_pa)
    alpha = math.exp(-DT / tau)
    for k in range(1, 30):
        reading = measure(suite, make_state(1, altitude=110.0)).static_pressure_pa[0]
        assert reading == pytest.approx(p1 + (p0 - p1) * alpha**k, abs=1e-8)


@pytest.mark.parametrize(("altitude_m", "tas_m_s"), [(0.0, 25.0), (5000.0, 30.0), (1000.0, 80.0)])
def test_pitot_matches_the_cas_formula(altitude_m, tas_m_s):
    """CAS = a0 sqrt(5 ((qc/p0 + 1)^(2/7) - 1)), qc = p ((1 + 0.2 M^2)^3.5 - 1), written out here
    from the FIDELITY 1.4 table values (p, a): agreement 1e-6 (the table's rounding). At sea
    level CAS = TAS (to 1e-12), and at low Mach CAS is the equivalent airspeed within 0.2%."""
    table = {0.0: (101_325.0, 340.2940, 1.225), 1000.0: (89_876.28, 336.4346, 1.111660),
             5000.0: (54_048.26, 320.5454, 0.736429)}  # fmt: skip
    p, a, rho = table[altitude_m]
    qc = p * ((1.0 + 0.2 * (tas_m_s / a) ** 2) ** 3.5 - 1.0)
    cas = A0 * math.sqrt(5.0 * ((qc / P0 + 1.0) ** (2.0 / 7.0) - 1.0))
    out = measure(ideal_suite(), make_state(1, altitude=altitude_m, u=tas_m_s))
    assert out.impact_pressure_pa[0] == pytest.approx(qc, rel=1e-6)
    assert out.calibrated_airspeed_m_s[0] == pytest.approx(cas, rel=1e-6)
    assert out.indicated_airspeed_m_s[0] == out.calibrated_airspeed_m_s[0]
    if altitude_m == 0.0:
        assert out.calibrated_airspeed_m_s[0] == pytest.approx(tas_m_s, rel=1e-12)
    assert out.calibrated_airspeed_m_s[0] == pytest.approx(tas_m_s * math.sqrt(rho / 1.225),
                                                           rel=2e-3)  # fmt: skip


def test_pitot_minimum_speed_reverse_flow_wind_and_position_error():
    """Below the minimum IAS both airspeeds read 0; reverse flow reads 0; the probe senses the
    air-relative speed (a head wind adds); an installation error e scales qc by (1 + e) in IAS
    only (CAS removes it)."""
    config = IDEAL.model_copy(update={"pitot": PitotConfig(noise_std_pa=0.0, min_airspeed_m_s=3.0,
                                                           position_error_ratio=0.04)})  # fmt: skip
    suite = ideal_suite(4, config)
    x = make_state(4, u=np.array([2.9, -10.0, 20.0, 20.0]))
    wind = np.zeros((4, 3))
    wind[3, 0] = -5.0  # 5 m/s head wind on vehicle 3 (flying north, level)
    out = measure(suite, x, wind=wind)
    assert out.indicated_airspeed_m_s[0] == 0.0 and out.calibrated_airspeed_m_s[0] == 0.0
    assert out.indicated_airspeed_m_s[1] == 0.0 and out.impact_pressure_pa[1] == 0.0
    air = standard_atmosphere(100.0)
    qc = impact_pressure(air.pressure_pa, 20.0 / air.speed_of_sound_m_s)
    assert out.impact_pressure_pa[2] == pytest.approx(1.04 * qc, rel=1e-14)
    assert out.calibrated_airspeed_m_s[2] == pytest.approx(calibrated_airspeed(qc), rel=1e-14)
    assert out.indicated_airspeed_m_s[2] == pytest.approx(calibrated_airspeed(1.04 * qc), rel=1e-14)
    qc_wind = impact_pressure(air.pressure_pa, 25.0 / air.speed_of_sound_m_s)
    assert out.calibrated_airspeed_m_s[3] == pytest.approx(calibrated_airspeed(qc_wind), rel=1e-14)


def test_ideal_sensors_against_the_simulator_in_hover():
    """Through Simulator outputs in a nose-up hover: accel = thrust / m = +g0 along body x (1e-3,
    as the simulator's own test), gyro = the state's omega exactly, CAS = the simulator's CAS."""
    from tvc_gym.physics.propulsion import throttle_for_thrust
    from tvc_gym.physics.simulator import Simulator
    from tvc_gym.vehicle import load_vehicle

    vehicle = load_vehicle("tvc_av")
    params = vehicle.batch(1)
    params["residual_torque_arm_m"] = 0.0
    sim = Simulator(vehicle, 1, params=params)
    p = params[0]
    throttle = throttle_for_thrust(p["mass_kg"] * G0 / p["thrust_scale"], p["thrust_max_n"],
                                   p["thrust_expo"])  # fmt: skip
    sim.reset(position_ned=(0.0, 0.0, 0.0), q_body_to_ned=NOSE_UP, throttle=throttle)
    suite = ideal_suite(1, dt=sim.control_dt_s)
    for _ in range(5):
        sim.step(sim.hold_commands())
        flight = sim.outputs()
        out = suite.measure(sim.time_s, sim.state, flight.specific_force_body_m_s2,
                            flight.angular_accel_body_rad_s2, sim.wind_ned_m_s)  # fmt: skip
        np.testing.assert_allclose(out.accel_m_s2[0], [G0, 0.0, 0.0], atol=1e-3)
        np.testing.assert_array_equal(out.gyro_rad_s[0], sim.state[0, sx.OMEGA_BODY])
        assert out.calibrated_airspeed_m_s[0] == 0.0  # at rest in still air: qc = 0


# --- noise, turn-on draws, saturation, quantization ---------------------------------------


def test_white_noise_levels_match_densities():
    """Per-sample std = density / sqrt(T_s) (gyro, accel, mag) or the configured std (baro,
    pitot), over 20 000 samples x 3 axes: within 3% (5 sigma of a std estimate is 2.5%)."""
    gyro = GyroConfig(bias_instability_deg_h=0.0, turn_on_bias_std_deg_s=0.0,
                      scale_factor_std=0.0, misalignment_std_deg=0.0)  # fmt: skip
    accel = AccelConfig(bias_instability_m_s2=0.0, turn_on_bias_std_m_s2=0.0,
                        scale_factor_std=0.0, misalignment_std_deg=0.0)  # fmt: skip
    config = SensorsConfig(imu=ImuConfig(gyro=gyro, accel=accel),
                           barometer=BarometerConfig(bias_random_walk_pa_rts=0.0,
                                                     time_constant_s=0.0))  # fmt: skip
    suite = SensorSuite(pack_sensors(config), 1, DT)
    suite.reset([5])
    x = make_state(1, u=30.0)
    rows = [measure(suite, x) for _ in range(20_000)]
    gyro_std = np.std([r.gyro_rad_s[0] for r in rows], axis=0)
    accel_std = np.std([r.accel_m_s2[0] for r in rows], axis=0)
    mag_std = np.std([r.mag[0] for r in rows], axis=0)
    np.testing.assert_allclose(gyro_std, gyro.noise_density_rad_s_rthz / math.sqrt(DT), rtol=0.03)
    np.testing.assert_allclose(accel_std, accel.noise_density_m_s2_rthz / math.sqrt(DT), rtol=0.03)
    mag_density = config.magnetometer.noise_density_ut_rthz
    np.testing.assert_allclose(mag_std, mag_density / math.sqrt(DT), rtol=0.03)
    assert np.std([r.static_pressure_pa[0] for r in rows]) == pytest.approx(1.2, rel=0.03)
    assert np.std([r.impact_pressure_pa[0] for r in rows]) == pytest.approx(1.0, rel=0.03)


def test_turn_on_errors_have_the_configured_spread():
    """Across 3000 vehicles: gyro/accel turn-on biases, scale factors and misalignments have the
    configured standard deviations (within 5%: 5 sigma at 9000 draws is 3.7%) and zero mean."""
    n = 3000
    suite = SensorSuite(None, n, DT)
    suite.reset(list(range(n)))
    info = [suite.describe(i) for i in range(n)]
    gyro, accel = SensorsConfig().imu.gyro, SensorsConfig().imu.accel  # the default spec's
    bias = np.array([d["gyro_turn_on_bias_rad_s"] for d in info])
    assert bias.std() == pytest.approx(gyro.turn_on_bias_std_rad_s, rel=0.05)
    assert abs(bias.mean()) < 5 * gyro.turn_on_bias_std_rad_s / math.sqrt(bias.size)
    abias = np.array([d["accel_turn_on_bias_m_s2"] for d in info])
    assert abias.std() == pytest.approx(accel.turn_on_bias_std_m_s2, rel=0.05)
    matrix = np.array([d["accel_scale_misalignment_matrix"] for d in info])
    diagonal = np.diagonal(matrix, axis1=1, axis2=2) - 1.0
    off = matrix[:, ~np.eye(3, dtype=bool)]
    assert diagonal.std() == pytest.approx(accel.scale_factor_std, rel=0.05)
    assert off.std() == pytest.approx(accel.misalignment_std_rad, rel=0.05)


def test_saturation_and_quantization():
    gyro = GyroConfig(noise_density_deg_s_rthz=0.0, bias_instability_deg_h=0.0,
                      turn_on_bias_std_deg_s=0.0, scale_factor_std=0.0, misalignment_std_deg=0.0,
                      range_deg_s=100.0, quantization_deg_s=0.5)  # fmt: skip
    config = IDEAL.model_copy(update={"imu": ImuConfig(gyro=gyro, accel=IDEAL.imu.accel)})
    suite = ideal_suite(1, config)
    omega = np.radians([[250.0, -0.74, 0.26]])
    out = measure(suite, make_state(1, omega=omega[0]))
    np.testing.assert_allclose(np.degrees(out.gyro_rad_s[0]), [100.0, -0.5, 0.5], atol=1e-12)
