"""Calibrated airspeed against a published example: the formula and the simulator outputs."""

import numpy as np
import pytest

from tvc_gym.physics import state as sx
from tvc_gym.physics.atmosphere import (
    calibrated_airspeed,
    geometric_from_geopotential,
    impact_pressure,
    standard_atmosphere,
)
from tvc_gym.physics.simulator import Simulator
from tvc_gym.vehicle import load_vehicle

# MathWorks Aerospace Toolbox, correctairspeed documentation, first example ("three airspeeds ...
# at 1000 meters"): correctairspeed([25.7222; 10.2889; 3.0867], 336.4, 89874.6, 'TAS', 'CAS',
# 'TableLookup') returns [24.5077; 9.8024; 2.9407] m/s (TAS 50, 20 and 6 kt; 336.4 m/s and
# 89874.6 Pa are the ISA speed of sound and pressure at 1000 m geopotential).
TAS_M_S = np.array([25.7222, 10.2889, 3.0867])
CAS_M_S = np.array([24.5077, 9.8024, 2.9407])


def test_cas_formula_matches_published_example():
    # Subsonic standard formula: qc = p ((1 + 0.2 M^2)^3.5 - 1),
    # CAS = a0 sqrt(5 ((qc / p0 + 1)^(2/7) - 1)).
    # Tolerance: half the published last digit (5e-5 m/s).
    cas = calibrated_airspeed(impact_pressure(89874.6, TAS_M_S / 336.4))
    np.testing.assert_allclose(cas, CAS_M_S, atol=5e-5, rtol=0)


def test_simulator_outputs_cas_at_1000_m():
    """The same airspeeds flown at 1000 m geopotential: ``Simulator.outputs().calibrated_airspeed``.

    The simulator uses the exact US76 speed of sound (336.434 m/s) where the example rounds to
    336.4, a 1e-4 relative difference in Mach and so in CAS: tolerance 1.5e-4 relative.
    """
    altitude = float(geometric_from_geopotential(1000.0))
    atm = standard_atmosphere(altitude)
    assert float(atm.pressure_pa) == pytest.approx(89874.6, abs=0.05)
    sim = Simulator(load_vehicle("tvc_av"), num_vehicles=3)
    velocity = np.zeros((3, 3))
    velocity[:, 0] = TAS_M_S
    sim.reset(position_ned=(0.0, 0.0, -altitude), velocity_body=velocity)
    out = sim.outputs()
    np.testing.assert_allclose(out.airspeed_m_s, TAS_M_S, rtol=1e-15)
    np.testing.assert_allclose(out.calibrated_airspeed_m_s, CAS_M_S, rtol=1.5e-4)
    assert np.all(out.calibrated_airspeed_m_s < TAS_M_S)  # CAS < TAS above sea level
    assert sim.state[0, sx.POS_D] == pytest.approx(-altitude)
