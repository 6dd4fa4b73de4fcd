"""Measured (Welch) against analytic power spectral densities, as matplotlib figures.

The figures are built on ``matplotlib.figure.Figure`` with the Agg canvas (no pyplot, no GUI
backend, no global state), so this works headless and inside tests.

Example:
    >>> fig = turbulence_psd_figure("dryden", altitude_m=30.0, airspeed_m_s=20.0,
    ...                             intensity="moderate", duration_s=2000.0, dt_s=0.01, seed=1)
    >>> fig.savefig("dryden_psd.png", dpi=120)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from scipy.signal import welch

from tvc_gym.physics.wind.field import generate_turbulence
from tvc_gym.physics.wind.mil import scale_lengths_and_intensities
from tvc_gym.physics.wind.params import (
    DEFAULT_AIRSPEED_MIN_M_S,
    DEFAULT_WINGSPAN_M,
    filter_lengths,
)
from tvc_gym.physics.wind.spectra import temporal_spectra

__all__ = ["plot_psd", "turbulence_psd_figure"]

COMPONENTS = ("u", "v", "w", "p", "q", "r")
UNITS = ("m/s",) * 3 + ("rad/s",) * 3


def plot_psd(
    samples: np.ndarray,
    dt_s: float,
    analytic: Callable[[np.ndarray], np.ndarray] | None = None,
    *,
    labels: Sequence[str] = COMPONENTS,
    units: Sequence[str] = UNITS,
    nperseg: int | None = None,
    title: str | None = None,
    columns: int = 3,
) -> Figure:
    """One log-log panel per column of ``samples``: Welch PSD and, if given, the analytic one.

    Args:
        samples: (T, K) signals sampled every ``dt_s``.
        dt_s: sample interval [s].
        analytic: ``f_hz (F,) -> (F, K)`` one-sided PSDs per Hz, drawn over the Welch estimate.
        labels: panel titles, per column.
        units: signal units, per column.
        nperseg: Welch segment length (default: T // 64, at least 256).
        title: figure title.
        columns: panels per row.

    Returns:
        The figure (call ``savefig``).
    """
    x = np.asarray(samples, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    count = x.shape[1]
    nper = nperseg or max(256, x.shape[0] // 64)
    f, pxx = welch(x, fs=1.0 / dt_s, nperseg=min(nper, x.shape[0]), axis=0)
    f, pxx = f[1:], pxx[1:]
    reference = analytic(f) if analytic is not None else None
    rows = -(-count // columns)
    fig = Figure(figsize=(4.0 * min(count, columns), 3.0 * rows), layout="constrained")
    FigureCanvasAgg(fig)
    for k in range(count):
        ax = fig.add_subplot(rows, min(count, columns), k + 1)
        ax.loglog(f, pxx[:, k], lw=0.8, label="Welch")
        if reference is not None:
            ax.loglog(f, reference[:, k], "k--", lw=1.0, label="analytic")
        ax.set_title(labels[k] if k < len(labels) else f"x{k}")
        ax.set_xlabel("frequency [Hz]")
        unit = units[k] if k < len(units) else ""
        ax.set_ylabel(f"PSD [({unit})$^2$/Hz]")
        ax.grid(True, which="both", alpha=0.3)
        if k == 0:
            ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


def turbulence_psd_figure(
    model: str,
    altitude_m: float,
    airspeed_m_s: float,
    intensity: str | float,
    duration_s: float,
    dt_s: float,
    seed: int = 0,
    *,
    spec: str = "MIL-F-8785C",
    wingspan_m: float = DEFAULT_WINGSPAN_M,
    nperseg: int | None = None,
) -> Figure:
    """Generate a turbulence record and plot its six PSDs against the analytic spectra.

    The reference is the analytic spectrum of the sampled process (aliased at ``dt_s``; for the
    discrete model, that of its recursions), for a height and airspeed as ``generate_turbulence``.
    """
    record = generate_turbulence(
        model, altitude_m, airspeed_m_s, duration_s, dt_s, intensity, seed, spec,
        wingspan_m=wingspan_m,
    )  # fmt: skip
    scales = scale_lengths_and_intensities(altitude_m, intensity, spec=spec)
    sigma = (float(scales.sigma_u_m_s), float(scales.sigma_v_m_s), float(scales.sigma_w_m_s))
    spec_l = (float(scales.length_u_m), float(scales.length_v_m), float(scales.length_w_m))
    lengths = filter_lengths(spec, spec_l)
    speed = max(airspeed_m_s, DEFAULT_AIRSPEED_MIN_M_S)  # the frozen-field clamp

    def analytic(f: np.ndarray) -> np.ndarray:
        return temporal_spectra(model, f, speed, sigma, lengths, wingspan_m, dt_s, aliased=True)

    samples = np.column_stack([record.velocity_m_s, record.rates_rad_s])
    title = f"{model} ({spec}), h = {altitude_m:g} m, V = {airspeed_m_s:g} m/s, {intensity}"
    return plot_psd(samples, dt_s, analytic, nperseg=nperseg, title=title)
