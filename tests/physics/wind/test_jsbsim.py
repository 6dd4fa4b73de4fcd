"""Discrete Dryden intensities against JSBSim's "milspec" turbulence (FIDELITY 2.5 cross-check).

JSBSim 1.3 (test-only dependency) flies its c172x with every integrator set to none, so the
aircraft hangs at 500 ft AGL and 95 ft/s while ``FGWinds`` runs Yeager's recursions (turb-type 3,
W20 = 50.63 ft/s, i.e. 30 kt). Our ``dryden_discrete`` runs at the same height, airspeed, W20,
wingspan and step.

"Within sampling error": under the hypothesis that both generate the same process, JSBSim's
sample sigma over its one record is distributed like ours over independent records of the same
length, so K = 16 of ours give its expected value and its standard deviation (sqrt(tau / (2 T))
relative: about 4 % for u, whose correlation time is 10 s, and 1 % for p, q, r). The test asks
for agreement within 4 such standard deviations.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from tvc_gym.physics.wind.field import generate_turbulence

jsbsim = pytest.importorskip("jsbsim")

FT = 0.3048
H_FT = 500.0
V_FPS = 95.0
W20_FPS = 50.63
DT = 1.0 / 60.0
SETTLE_S = 60.0  # JSBSim's recursions start at zero: drop six u correlation times
DURATION_S = 4000.0
RECORDS = 16
PROPS = (
    "atmosphere/turb-north-fps", "atmosphere/turb-east-fps", "atmosphere/turb-down-fps",
    "atmosphere/p-turb-rad_sec", "atmosphere/q-turb-rad_sec", "atmosphere/r-turb-rad_sec",
)  # fmt: skip


def run_jsbsim(seed: int = 1):
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    fdm.load_model("c172x")
    fdm.set_dt(DT)
    fdm["ic/h-agl-ft"] = H_FT
    fdm["ic/vt-fps"] = V_FPS
    fdm["ic/psi-true-deg"] = 0.0
    fdm["atmosphere/randomseed"] = seed
    fdm.run_ic()
    for name in ("rate/rotational", "rate/translational", "position/rotational",
                 "position/translational"):  # fmt: skip
        fdm["simulation/integrator/" + name] = 0  # eNone: the state stays put
    fdm["atmosphere/turb-type"] = 3  # ttMilspec
    fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = W20_FPS
    fdm["atmosphere/turbulence/milspec/severity"] = 4
    steps = int(round((SETTLE_S + DURATION_S) / DT))
    out = np.empty((steps, 6))
    airspeed = np.empty(steps)
    for k in range(steps):
        fdm.run()
        out[k] = [fdm[name] for name in PROPS]
        airspeed[k] = fdm["velocities/vt-fps"]
    keep = int(round(SETTLE_S / DT))
    scale = np.array([FT, FT, FT, 1.0, 1.0, 1.0])
    return (
        out[keep:] * scale,
        float(airspeed[keep:].mean()) * FT,
        float(fdm["metrics/bw-ft"]) * FT,
        fdm,
    )


@pytest.fixture(scope="module")
def jsbsim_record(tmp_path_factory):
    # The c172x model's output directive writes JSBout172B.csv into the working directory.
    cwd = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("jsbsim"))
    try:
        return run_jsbsim()
    finally:
        os.chdir(cwd)


def test_jsbsim_holds_the_condition(jsbsim_record):
    _, airspeed, span, fdm = jsbsim_record
    assert fdm["position/h-agl-ft"] == pytest.approx(H_FT, abs=1e-3)
    assert airspeed == pytest.approx(V_FPS * FT, rel=0.02)  # turbulence adds ~0.3 % to |v_air|
    assert span == pytest.approx(36.0 * FT)


def test_discrete_dryden_intensities_agree_with_jsbsim(jsbsim_record):
    record, airspeed, span, _ = jsbsim_record
    sigma_jsbsim = record.std(axis=0)
    ours = np.array(
        [
            np.concatenate([r.velocity_m_s, r.rates_rad_s], axis=1).std(axis=0)
            for r in (
                generate_turbulence(
                    "dryden_discrete",
                    H_FT * FT,
                    airspeed,
                    DURATION_S,
                    DT,
                    W20_FPS * FT,
                    seed,
                    wingspan_m=span,
                )  # fmt: skip
                for seed in range(RECORDS)
            )
        ]
    )
    expected = ours.mean(axis=0)
    spread = ours.std(axis=0, ddof=1) * np.sqrt(1 + 1 / RECORDS)
    z = (sigma_jsbsim - expected) / spread
    assert np.all(np.abs(z) < 4.0), (sigma_jsbsim, expected, spread)
    # And both sit on the MIL-F-8785C intensities at 500 ft (FIDELITY 2.3): sigma_u = sigma_v =
    # 6.260 ft/s, sigma_w = 5.063 ft/s (ours to its 0.8 % standard error over 16 records).
    np.testing.assert_allclose(expected[:3] / FT, [6.260, 6.260, 5.063], rtol=0.03)
