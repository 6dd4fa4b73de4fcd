"""tvc-simulate (``tvc_gym.analysis.simulate``) end to end on a short run: figures, CSV, both
integrators."""

import numpy as np
import pytest

from tvc_gym.analysis import simulate as simulate_module


@pytest.fixture(scope="module")
def simulate():
    return simulate_module


def _read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, j] for j, name in enumerate(header)}


def test_still_air_and_dryden_run(simulate, tmp_path, capsys):
    rc = simulate.main(["--out", str(tmp_path), "--duration", "1.5", "--doublet-start", "0.2"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "trimmed" in text and "short period" in text and "Dryden" in text
    for name in ("fig34_doublet", "fig35_cas", "fig36_altitude_load", "fig37_wind",
                 "fig38_alpha_wind", "fig39_cas_wind", "fig40_q_wind"):  # fmt: skip
        png = tmp_path / f"tvc_av_{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    calm = _read_csv(tmp_path / "tvc_av_doublet.csv")
    windy = _read_csv(tmp_path / "tvc_av_doublet_dryden.csv")
    assert calm["time_s"].size == 151 and windy["time_s"].size == 151  # 1.5 s at 100 Hz, + t=0
    for series in (calm, windy):
        assert all(np.all(np.isfinite(v)) for v in series.values())
    # Still air: the run starts exactly at the trim (alpha 57.095 deg at 18 m/s, docs/analysis.md)
    # and holds it until the doublet starts at 0.2 s.
    before = calm["time_s"] < 0.2
    assert calm["alpha_deg"][0] == pytest.approx(57.095, abs=1e-3)
    np.testing.assert_allclose(calm["alpha_deg"][before], calm["alpha_deg"][0], atol=1e-9)
    np.testing.assert_allclose(calm["wind_north_m_s"], 0.0)
    assert np.ptp(calm["gimbal_pitch_cmd_deg"]) == pytest.approx(2.0)  # +-1 deg doublet
    assert np.max(np.abs(calm["alpha_linear_deg"] - calm["alpha_deg"])) < 0.05  # deg
    # Dryden: turbulence present in all three components, and it moves alpha off the trim.
    for axis in ("north", "east", "down"):
        assert np.std(windy[f"wind_{axis}_m_s"]) > 0.01
    assert np.max(np.abs(windy["alpha_deg"][before] - calm["alpha_deg"][before])) > 0.01


def test_paper_integrator(simulate, tmp_path):
    args = ["--out", str(tmp_path), "--duration", "1.0", "--doublet-start", "0.2"]
    args += ["--paper-integrator", "--no-dryden", "--vehicle", "tvc_av_estimated"]
    rc = simulate.main(args)
    assert rc == 0
    calm = _read_csv(tmp_path / "tvc_av_estimated_paper_doublet.csv")
    assert calm["time_s"].size == 101
    assert np.diff(calm["time_s"]) == pytest.approx(0.01)
    assert calm["alpha_deg"][0] == pytest.approx(46.104, abs=1e-3)  # docs/analysis.md
    assert not (tmp_path / "tvc_av_estimated_paper_fig37_wind.png").exists()


def test_no_trim_exits_nonzero(simulate, tmp_path):
    assert simulate.main(["--out", str(tmp_path), "--airspeed", "30", "--no-dryden"]) == 1
