"""US Standard Atmosphere 1976 against FIDELITY 1.3/1.4 tables and ambiance; pitot airspeeds."""

import ambiance
import numpy as np
import pytest

from tvc_gym.physics import atmosphere as atm

# FIDELITY 1.4, geometric altitude input: Z, T, p, rho, a, mu.
GEOMETRIC_TABLE = [
    (0.0, 288.1500, 101_325.000, 1.225000, 340.2940, 1.789380e-5),
    (1_000.0, 281.6510, 89_876.28, 1.111660, 336.4346, 1.757850e-5),
    (5_000.0, 255.6755, 54_048.26, 0.736429, 320.5454, 1.628248e-5),
    (11_000.0, 216.7735, 22_699.94, 0.364801, 295.1536, 1.422292e-5),
    (20_000.0, 216.6500, 5_529.29, 0.088910, 295.0695, 1.421613e-5),
]
# FIDELITY 1.4, geopotential altitude input: H, T, p, rho, a, nu (kinematic viscosity).
GEOPOTENTIAL_TABLE = [
    (0.0, 288.15, 101_325.000, 1.225000, 340.2940, 1.460719e-5),
    (1_000.0, 281.65, 89_874.563, 1.111643, 336.4340, 1.581305e-5),
    (5_000.0, 255.65, 54_019.888, 0.736116, 320.5294, 2.211769e-5),
    (11_000.0, 216.65, 22_632.040, 0.363918, 295.0695, 3.906414e-5),
    (20_000.0, 216.65, 5_474.868, 0.088035, 295.0695, 1.614836e-4),
]
# FIDELITY 1.3 (US76, fluids): layer base H [m], T_b [K], p_b [Pa], rho_b [kg/m^3], plus the top.
LAYER_TABLE = [
    (0.0, 288.15, 101_325.0, 1.224999),
    (11_000.0, 216.65, 22_632.064, 0.3639178),
    (20_000.0, 216.65, 5_474.8887, 0.08803480),
    (32_000.0, 228.65, 868.01869, 0.01322500),
    (47_000.0, 270.65, 110.90631, 1.427533e-3),
    (51_000.0, 270.65, 66.938873, 8.616049e-4),
    (71_000.0, 214.65, 3.9564204, 6.421099e-5),
    (84_852.0, 186.946, 0.37338359, 6.957879e-6),
]

# Three packages agree to <= 5 ppm on these rows (FIDELITY 1.4): 1e-5 relative, 1e-4 K.
REL_TABLE = 1e-5
ABS_T_K = 1e-4


@pytest.mark.parametrize(("z", "t", "p", "rho", "a", "mu"), GEOMETRIC_TABLE)
def test_geometric_reference_table(z, t, p, rho, a, mu):
    out = atm.standard_atmosphere(z)
    assert out.temperature_k == pytest.approx(t, abs=ABS_T_K)
    assert out.pressure_pa == pytest.approx(p, rel=REL_TABLE)
    assert out.density_kg_m3 == pytest.approx(rho, rel=REL_TABLE)
    assert out.speed_of_sound_m_s == pytest.approx(a, rel=REL_TABLE)
    assert out.dynamic_viscosity_pa_s == pytest.approx(mu, rel=1e-6)  # 7 printed digits


@pytest.mark.parametrize(("h", "t", "p", "rho", "a", "nu"), GEOPOTENTIAL_TABLE)
def test_geopotential_reference_table(h, t, p, rho, a, nu):
    out = atm.standard_atmosphere(h, geopotential=True)
    assert out.temperature_k == pytest.approx(t, abs=ABS_T_K)
    assert out.pressure_pa == pytest.approx(p, rel=REL_TABLE)
    assert out.density_kg_m3 == pytest.approx(rho, rel=REL_TABLE)
    assert out.speed_of_sound_m_s == pytest.approx(a, rel=REL_TABLE)
    assert out.dynamic_viscosity_pa_s / out.density_kg_m3 == pytest.approx(nu, rel=REL_TABLE)


@pytest.mark.parametrize(("h", "t", "p", "rho"), LAYER_TABLE)
def test_layer_bases_match_us76(h, t, p, rho):
    """Base values derived from the layer formula equal the published ones to their 8 digits.

    Half a unit in the 8th digit is up to 4.5e-8 relative (110.90631), hence rel=5e-8.
    """
    out = atm.standard_atmosphere(h, geopotential=True)
    assert out.temperature_k == pytest.approx(t, abs=5e-4)  # 186.946 is printed to 1 mK
    assert out.pressure_pa == pytest.approx(p, rel=5e-8)
    assert out.density_kg_m3 == pytest.approx(rho, rel=1e-6)


def test_matches_ambiance_over_its_whole_range():
    """ambiance (ICAO 1993), geometric input, -5000 m (our floor) .. 81020 m, 100 k points.

    Observed: T identical (5.7e-14 K), mu identical (same T, same Sutherland constants), a 3.5e-7
    relative (ICAO R = 287.05287 vs US76 287.05307: the square root halves the 7e-7). p and rho
    differ by up to 1.1e-6 below 11 km, 3.8e-6 / 4.7e-6 / 6.8e-6 in the 11-20 / 20-32 / 32-47 km
    layers and 9.1e-6 in 51-71 km: ambiance restarts each layer from a rounded ICAO base pressure
    (e.g. 66.9384 Pa vs US76 66.938873, -7.1e-6) and uses its R in the exponent g0/(R L), which adds
    7e-7 ln(p_b/p) (up to 2e-6 in a layer). So 1e-5 holds for p and rho over the whole range, and
    the tighter bounds below are the ones these causes explain.
    """
    z = np.linspace(-5_000.0, 81_020.0, 100_001)
    ref = ambiance.Atmosphere(z)
    ours = atm.standard_atmosphere(z)
    np.testing.assert_allclose(ours.temperature_k, ref.temperature, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours.pressure_pa, ref.pressure, rtol=1e-5)
    np.testing.assert_allclose(ours.density_kg_m3, ref.density, rtol=1e-5)
    np.testing.assert_allclose(ours.speed_of_sound_m_s, ref.speed_of_sound, rtol=5e-7)
    np.testing.assert_allclose(ours.dynamic_viscosity_pa_s, ref.dynamic_viscosity, rtol=1e-12)
    # Below 11 km the base pressure is exact (101325 Pa); only the exponent (<= 1.1e-6) remains.
    low = z < 11_000.0
    np.testing.assert_allclose(ours.pressure_pa[low], ref.pressure[low], rtol=1.5e-6)
    np.testing.assert_allclose(atm.geopotential_from_geometric(z), ref.H, rtol=0, atol=1e-9)
    np.testing.assert_allclose(atm.gravity_at_altitude(z), ref.grav_accel, rtol=1e-14)


def test_altitude_conversions_and_gravity():
    # FIDELITY 1.2 values, printed to 1 mm and 1e-5 m/s^2.
    assert atm.geopotential_from_geometric(11_000.0) == pytest.approx(10_980.998, abs=1e-3)
    assert atm.geometric_from_geopotential(11_000.0) == pytest.approx(11_019.068, abs=1e-3)
    g = atm.gravity_at_altitude(np.array([0.0, 1_000.0, 5_000.0, 11_000.0]))
    np.testing.assert_allclose(g, [atm.G0, 9.80357, 9.79124, 9.77280], atol=5e-6)
    z = np.linspace(-5_000.0, 86_000.0, 1001)
    back = atm.geometric_from_geopotential(atm.geopotential_from_geometric(z))
    np.testing.assert_allclose(back, z, atol=1e-9)


@pytest.mark.parametrize("base", atm.LAYER_BASE_M[1:])
def test_continuous_at_layer_boundaries(base):
    """Just below and at each base: p, rho, T, a continuous to rounding (bases are derived)."""
    below = atm.atmosphere_scalar(np.nextafter(base, -np.inf), True)
    at = atm.atmosphere_scalar(base, True)
    np.testing.assert_allclose(below, at, rtol=1e-13)


def test_constants_are_consistent():
    assert atm.R_AIR == pytest.approx(287.05307, abs=1e-5)
    assert atm.A0 == pytest.approx(340.294108, abs=1e-6)
    assert atm.MU0 == pytest.approx(1.789380e-5, rel=1e-6)
    assert atm.RHO0 == pytest.approx(1.225, rel=1e-6)
    assert atm.G0 * atm.M0 / atm.R_STAR == pytest.approx(0.0341632, rel=1e-6)
    assert atm.G0 / (atm.R_AIR * 0.0065) == pytest.approx(5.255876, rel=1e-6)


def test_shapes_and_scalar_output():
    out = atm.standard_atmosphere(1_000.0)
    assert isinstance(out.pressure_pa, float)
    grid = atm.standard_atmosphere(np.zeros((2, 3)))
    assert all(f.shape == (2, 3) for f in grid)
    assert atm.standard_atmosphere([]).pressure_pa.shape == (0,)


def test_wrapper_equals_kernel_bit_for_bit():
    z = np.linspace(-5_000.0, 86_000.0, 37)
    out = atm.standard_atmosphere(z)
    for i, zi in enumerate(z):
        assert atm.atmosphere_scalar(zi, False) == tuple(f[i] for f in out)


@pytest.mark.parametrize(
    ("alt", "geopotential"),
    [(-5_001.0, False), (86_001.0, False), (84_853.0, True), (-5_004.0, True), (np.nan, False)],
)
def test_out_of_range_raises(alt, geopotential):
    with pytest.raises(ValueError, match=r"altitude_m must be"):
        atm.standard_atmosphere([0.0, alt], geopotential=geopotential)


def test_range_edges_accepted():
    out = atm.standard_atmosphere([atm.ALTITUDE_MIN_M, atm.ALTITUDE_MAX_M])
    assert np.all(np.isfinite(out.pressure_pa))


def test_kernel_clamps_instead_of_raising():
    assert atm.atmosphere_scalar(1e6, False) == atm.atmosphere_scalar(atm.ALTITUDE_MAX_M, False)
    assert atm.atmosphere_scalar(-1e5, False) == atm.atmosphere_scalar(atm.ALTITUDE_MIN_M, False)
    assert atm.atmosphere_scalar(1e6, True) == atm.atmosphere_scalar(atm.GEOPOTENTIAL_MAX_M, True)
    assert np.all(np.isnan(atm.atmosphere_scalar(np.nan, False)))


# -- Pitot and airspeeds. ------------------------------------------------------------------------


def test_cas_equals_tas_at_sea_level():
    tas = np.array([0.0, 5.0, 20.0, 50.0, 150.0, 300.0])
    qc = atm.impact_pressure(atm.P0, tas / atm.A0)
    # CAS is defined at sea-level conditions, so the round trip is exact up to a few roundings.
    np.testing.assert_allclose(atm.calibrated_airspeed(qc), tas, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(atm.equivalent_airspeed(tas, atm.RHO0), tas, rtol=1e-15)
    assert atm.calibrated_airspeed_scalar(atm.impact_pressure_scalar(atm.P0, 1.0)) == (
        pytest.approx(atm.A0, rel=1e-14)
    )


@pytest.mark.parametrize("altitude_m", [1_000.0, 5_000.0, 11_000.0])
def test_cas_below_tas_at_altitude_consistent_with_eas(altitude_m):
    """EAS < CAS < TAS aloft, and CAS/EAS - 1 = (M^2 - Mc^2)/8 + O(M^4).

    Expanding qc = 1/2 rho V^2 (1 + M^2/4 + M^4/40 + ...) for both the flight condition and the
    sea-level definition of CAS gives that ratio; the remainder is bounded by 0.02 M^4.
    """
    air = atm.standard_atmosphere(altitude_m)
    tas = np.array([10.0, 30.0, 60.0, 100.0])
    mach = tas / air.speed_of_sound_m_s
    cas = atm.calibrated_airspeed(atm.impact_pressure(air.pressure_pa, mach))
    eas = atm.equivalent_airspeed(tas, air.density_kg_m3)
    assert np.all(eas < cas) and np.all(cas < tas)
    mach_cas = cas / atm.A0
    residual = cas / eas - 1.0 - (mach**2 - mach_cas**2) / 8.0
    assert np.all(np.abs(residual) <= 0.02 * mach**4)


def test_impact_pressure_low_mach_limit():
    """qc -> 1/2 rho V^2 (1 + M^2/4 + M^4/40) at low Mach (remainder ~ M^6 / 1600)."""
    air = atm.standard_atmosphere(2_000.0)
    for v in (1.0, 20.0, 50.0):
        m = v / air.speed_of_sound_m_s
        q = 0.5 * air.density_kg_m3 * v * v
        expected = q * (1.0 + m * m / 4.0 + m**4 / 40.0)
        assert atm.impact_pressure_scalar(air.pressure_pa, m) == pytest.approx(expected, rel=1e-7)


def test_negative_impact_pressure_gives_negative_cas():
    cas = atm.calibrated_airspeed(np.array([-50.0, 0.0, 50.0]))
    assert cas[0] < 0.0 and cas[1] == 0.0 and cas[2] > 0.0
    assert cas[0] == pytest.approx(-cas[2], rel=1e-3)  # odd to first order in qc


def test_airspeed_bad_input_raises():
    with pytest.raises(ValueError, match="mach must be finite"):
        atm.impact_pressure(atm.P0, np.nan)
    with pytest.raises(ValueError):
        atm.equivalent_airspeed([1.0, 2.0], [1.0, 1.0, 1.0])
