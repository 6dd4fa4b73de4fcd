"""MIL-F-8785C / MIL-HDBK-1797 scale lengths and intensities, log shear and 1-cosine gust.

Reference values: FIDELITY section 2.3 (table computed from MIL-F-8785C Figs. 10-11), 2.7 and 2.8
(test vectors), 2.10 (published bugs, used as negative tests).
"""

from __future__ import annotations

import numpy as np
import pytest

from tvc_gym.physics.wind.mil import (
    FT_M,
    W20_M_S,
    one_minus_cosine_gust,
    scale_lengths_and_intensities,
    wind_shear_speed,
)

# FIDELITY 2.3, moderate (W20 = 30 kt): h [ft], L_u = L_v [ft], L_w [ft], sigma_u = sigma_v,
# sigma_w [ft/s]. Printed to 4-5 significant digits: compared to 2e-4 relative.
MODERATE_TABLE = np.array(
    [
        [10.0, 75.64, 10.0, 9.939, 5.063],
        [50.0, 310.79, 50.0, 9.310, 5.063],
        [100.0, 505.17, 100.0, 8.688, 5.063],
        [200.0, 725.79, 200.0, 7.781, 5.063],
        [500.0, 944.66, 500.0, 6.260, 5.063],
        [1000.0, 1000.0, 1000.0, 5.063, 5.063],
    ]
)


def scales_ft(h_ft, intensity="moderate", spec="MIL-F-8785C", **kwargs):
    s = scale_lengths_and_intensities(np.asarray(h_ft) * FT_M, intensity, spec=spec, **kwargs)
    return np.array(s) / FT_M  # sigma_u, sigma_v, sigma_w [ft/s], L_u, L_v, L_w [ft]


def test_named_intensities_are_15_30_45_knots():
    for name, knots, ladac in (
        ("light", 15, 7.716),
        ("moderate", 30, 15.432),
        ("severe", 45, 23.148),
    ):
        assert W20_M_S[name] == pytest.approx(knots * 1852.0 / 3600.0, rel=1e-15)
        assert W20_M_S[name] == pytest.approx(ladac, abs=2.5e-3)  # LADAC: 0.5144 m/s per kt


def test_low_altitude_table_mil_f_8785c():
    su, sv, sw, lu, lv, lw = scales_ft(MODERATE_TABLE[:, 0])
    np.testing.assert_allclose(lu, MODERATE_TABLE[:, 1], rtol=2e-4)
    np.testing.assert_allclose(lv, MODERATE_TABLE[:, 1], rtol=2e-4)
    np.testing.assert_allclose(lw, MODERATE_TABLE[:, 2], rtol=2e-4)
    np.testing.assert_allclose(su, MODERATE_TABLE[:, 3], rtol=2e-4)
    np.testing.assert_allclose(sv, MODERATE_TABLE[:, 3], rtol=2e-4)
    np.testing.assert_allclose(sw, MODERATE_TABLE[:, 4], rtol=2e-4)
    # SI brackets of the table at 10 ft: L_u 23.05 m, sigma_u 3.030 m/s, sigma_w 1.543 m/s.
    s = scale_lengths_and_intensities(10 * FT_M, "moderate")
    assert float(s.length_u_m) == pytest.approx(23.05, abs=0.005)
    assert float(s.sigma_u_m_s) == pytest.approx(3.030, abs=5e-4)
    assert float(s.sigma_w_m_s) == pytest.approx(1.543, abs=5e-4)


def test_sigma_scales_linearly_with_w20_and_is_clipped_below_10_ft():
    moderate = scales_ft([30.0, 400.0])
    np.testing.assert_allclose(scales_ft([30.0, 400.0], "light")[:3], 0.5 * moderate[:3])
    np.testing.assert_allclose(scales_ft([30.0, 400.0], "severe")[:3], 1.5 * moderate[:3])
    np.testing.assert_allclose(scales_ft([30.0, 400.0], 2 * W20_M_S["moderate"])[:3],
                               2 * moderate[:3])  # fmt: skip
    np.testing.assert_allclose(scales_ft([0.0, 3.0]), scales_ft([10.0, 10.0]))


def test_mil_hdbk_1797_lengths_are_half_for_v_and_w():
    h = np.array([10.0, 100.0, 1000.0, 5000.0])
    a = scales_ft(h, spec="MIL-F-8785C")
    b = scales_ft(h, spec="MIL-HDBK-1797")
    np.testing.assert_allclose(b[:3], a[:3])  # same intensities
    np.testing.assert_allclose(b[3], a[3])  # L_u = h / (0.177 + 0.000823 h)^1.2, 1750 ft high
    np.testing.assert_allclose(b[4], a[4] / 2)  # L_u = 2 L_v
    np.testing.assert_allclose(b[5], a[5] / 2)  # L_w = h / 2 (low), 875 ft (high)
    np.testing.assert_allclose(b[5, :2], h[:2] / 2)


def test_high_altitude_and_blend_follow_jsbsim():
    # 5000 ft, moderate (POE 1e-3, row 4): linear between 3750 ft (10.6) and 7500 ft (10.1).
    s = scales_ft(5000.0)
    np.testing.assert_allclose(s[:3], 10.6 - 0.5 * 1250 / 3750, rtol=1e-12)
    np.testing.assert_allclose(s[3:], 1750.0)
    # 1500 ft: L = 1000 + 0.5 * 750 ft; sigma = 0.1 W20 + 0.5 (POE(1500) - 0.1 W20), with
    # POE(1500) = 8.6 + (9.6 - 8.6) * 1000/1250 = 9.4 ft/s (JSBSim FGWinds::Turbulence).
    sigma_low = 0.1 * W20_M_S["moderate"] / FT_M
    s = scales_ft(1500.0)
    np.testing.assert_allclose(s[3:], 1375.0)
    np.testing.assert_allclose(s[:3], sigma_low + 0.5 * (9.4 - sigma_low), rtol=1e-12)
    # Continuous at both ends of the blend; severe uses POE 1e-5 (row 6), light 1e-2 (row 3).
    np.testing.assert_allclose(scales_ft(1000.0 + 1e-6), scales_ft(1000.0), rtol=1e-6)
    np.testing.assert_allclose(scales_ft(2000.0 - 1e-6), scales_ft(2000.0), rtol=1e-6)
    assert scales_ft(25000.0, "severe")[0] == pytest.approx(20.0)
    assert scales_ft(25000.0, "light")[0] == pytest.approx(2.7)
    assert scales_ft(25000.0, 10.0, severity_index=7)[0] == pytest.approx(31.0)


def test_published_scale_length_and_intensity_bugs_are_not_reproduced():
    """FIDELITY 2.10: L_v = h / c^0.2 (Advanced-Drone-Controller) and sigma_u = sigma_w / c^1.2
    (Hopwood) with c = 0.177 + 0.000823 h; the correct exponents are 1.2 and 0.4."""
    h = MODERATE_TABLE[1:5, 0]
    c = 0.177 + 0.000823 * h
    su, _, sw, _, lv, _ = scales_ft(h)
    assert np.all(np.abs(lv / (h / c**0.2) - 1.0) > 0.3)  # 35 % to 300 % apart
    assert np.all(np.abs(su / (sw / c**1.2) - 1.0) > 0.3)
    np.testing.assert_allclose(lv, h / c**1.2)
    np.testing.assert_allclose(su, sw / c**0.4)


@pytest.mark.parametrize(
    ("phase", "expected"),
    [
        ("C", [6.3056, 10.0000, 11.0116, 13.2894, 15.7176, 17.9954]),  # z0 = 0.15 ft
        ("other", [2.1496, 10.0000, 12.1496, 16.9897, 22.1496, 26.9897]),  # z0 = 2.0 ft
    ],
)
def test_log_wind_shear_test_vector(phase, expected):
    """FIDELITY 2.8, W20 = 10 m/s; printed to 4 decimals."""
    h = np.array([1.0, 6.096, 10.0, 30.48, 100.0, 304.8])
    np.testing.assert_allclose(wind_shear_speed(h, 10.0, phase), expected, atol=6e-5)


def test_log_wind_shear_is_held_outside_3_to_1000_ft():
    inside = wind_shear_speed([3 * FT_M, 1000 * FT_M], 10.0, "C")
    outside = wind_shear_speed([0.0, 0.5, 400.0, 3000.0], 10.0, "C")
    np.testing.assert_allclose(outside, [inside[0], inside[0], inside[1], inside[1]])
    assert inside[0] == pytest.approx(10.0 * np.log(3 / 0.15) / np.log(20 / 0.15))


def test_one_minus_cosine_gust_test_vector():
    """FIDELITY 2.7: V_m = 3.5 m/s, d_m = 120 m."""
    x = np.array([-1.0, 0.0, 30.0, 60.0, 90.0, 120.0, 200.0])
    expected = [0.0, 0.0, 0.512563, 1.75, 2.987437, 3.5, 3.5]
    np.testing.assert_allclose(one_minus_cosine_gust(x, 3.5, 120.0), expected, atol=1e-6)
