"""Analytic spectra (used by the figures and docs) and the PSD figure helper."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from tvc_gym.physics.wind.spectra import spatial_spectra, temporal_spectra, yeager_spectra
from tvc_gym.viz.psd import turbulence_psd_figure

SIG = (2.0, 1.5, 1.0)
LEN = (150.0, 150.0, 30.0)


@pytest.mark.parametrize("model", ["dryden", "von_karman"])
def test_linear_spectra_integrate_to_sigma_squared(model):
    """Both the Dryden and the exact von Karman spectra are normalized to sigma^2 (the von Karman
    constant 1.339 makes integral_0^inf (1 + (1.339 x)^2)^(-5/6) dx = pi / 2, FIDELITY 2.6)."""
    for c in range(3):
        value, _ = quad(lambda om, c=c: spatial_spectra(model, np.array([om]), SIG, LEN, 2.0)[0, c],
                        0, np.inf, limit=400)  # fmt: skip
        assert value == pytest.approx(SIG[c] ** 2, rel=1e-4)


def test_temporal_spectra_follow_from_the_frozen_field():
    """S(f) = 2 pi Phi(2 pi f / V) / V, and the same variance."""
    f = np.logspace(-3, 2, 50)
    s = temporal_spectra("dryden", f, 25.0, SIG, LEN, 2.0)
    phi = spatial_spectra("dryden", 2 * math.pi * f / 25.0, SIG, LEN, 2.0)
    np.testing.assert_allclose(s, 2 * math.pi / 25.0 * phi)
    value, _ = quad(lambda x: temporal_spectra("dryden", np.array([x]), 25.0, SIG, LEN, 2.0)[0, 3],
                    0, np.inf, limit=400)  # fmt: skip
    b = 2.0  # sigma_p^2 = sigma_w^2 0.8 pi^2 (pi L_w / (4 b))^(1/3) / (8 b L_w)
    assert value == pytest.approx(
        0.8 * math.pi**2 * (math.pi * 30 / (4 * b)) ** (1 / 3) / (8 * b * 30)
    )


def test_aliased_spectrum_keeps_the_variance_below_nyquist():
    dt = 0.05
    f = np.linspace(0, 0.5 / dt, 20001)
    folded = temporal_spectra("dryden", f, 25.0, SIG, LEN, 2.0, dt, aliased=True, images=400)
    np.testing.assert_allclose(np.trapezoid(folded[:, :3], f, axis=0), np.square(SIG), rtol=2e-3)


def test_yeager_spectra_integrate_to_the_euler_variance():
    """x_k = (1 - r) x + sigma sqrt(2 r) eta has variance sigma^2 / (1 - r / 2)."""
    dt, speed = 0.01, 20.0
    f = np.linspace(0, 0.5 / dt, 200001)
    s = yeager_spectra(f, speed, SIG, LEN, 10.0, dt)
    ratio_u = dt * speed / LEN[0]
    assert np.trapezoid(s[:, 0], f) == pytest.approx(SIG[0] ** 2 / (1 - ratio_u / 2), rel=1e-4)


def test_psd_figure_has_the_six_components():
    fig = turbulence_psd_figure("von_karman", 20.0, 15.0, "light", 200.0, 0.02, seed=1,
                                nperseg=1024)  # fmt: skip
    axes = fig.get_axes()
    assert [ax.get_title() for ax in axes] == ["u", "v", "w", "p", "q", "r"]
    assert all(len(ax.get_lines()) == 2 for ax in axes)  # Welch and analytic
