"""Open-loop manoeuvres from a trim: the paper's TVC pitch doublet in still air and in Dryden wind.

Trims the vehicle in steady level flight (``tvc_gym.analysis.trim_level``), then flies

- the TVC pitch doublet of the paper's Figs. 34-36 (gimbal pitch +d for ``--doublet-width``, then
  -d, then back to trim) in still air, with the linear model (``linearize`` with servo, delay and
  spool states) alongside: deflection, angle of attack, pitch rate, pitch angle; calibrated
  airspeed; altitude and load factor;
- the same doublet in continuous Dryden turbulence (Figs. 37-40): wind components, and their effect
  on angle of attack, calibrated airspeed and pitch rate, against the still-air run.

Writes PNG figures and CSV time series under ``--out`` and prints the trim, the modes and the
linear-vs-nonlinear agreement. ``--paper-integrator`` flies the paper's Simulink set-up: fixed-step
Euler at 0.01 s (``Simulator(dt_s=0.01, substeps=1, integrator="euler")``).

Usage (``tvc-simulate``, or ``python scripts/simulate.py``)::

    tvc-simulate [--vehicle tvc_av] [--airspeed 18] [--altitude 100] [--out results]
        [--duration 5] [--doublet-deg 1] [--paper-integrator] [--no-dryden]

Exit codes: 0 done, 1 no level trim at that airspeed and altitude.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tvc_gym.analysis.linearize import linearize  # noqa: E402
from tvc_gym.analysis.modes import modes_table  # noqa: E402
from tvc_gym.analysis.openloop import (  # noqa: E402
    doublet,
    linear_response,
    simulate_from_trim,
)
from tvc_gym.analysis.trim import trim_level  # noqa: E402
from tvc_gym.physics import state as sx  # noqa: E402
from tvc_gym.vehicle import load_vehicle  # noqa: E402

LINEAR_SIGNALS = {  # CSV column: (linear model output, scale to the CSV unit)
    "alpha_linear_deg": ("alpha_rad", math.degrees(1.0)),
    "pitch_rate_linear_deg_s": ("q_rad_s", math.degrees(1.0)),
    "pitch_linear_deg": ("theta_rad", math.degrees(1.0)),
    "calibrated_airspeed_linear_m_s": ("calibrated_airspeed_m_s", 1.0),
    "altitude_linear_m": ("altitude_m", 1.0),
    "load_factor_linear": ("load_factor", 1.0),
}
LABELS = {
    "gimbal_pitch_deg": "gimbal pitch\n[deg]",
    "alpha_deg": "alpha\n[deg]",
    "pitch_rate_deg_s": "pitch rate q\n[deg/s]",
    "pitch_deg": "pitch theta\n[deg]",
    "calibrated_airspeed_m_s": "CAS\n[m/s]",
    "altitude_m": "altitude\n[m]",
    "load_factor": "load factor\n[-]",
}


def parse_args(argv: Sequence[str] | None = None, prog: str | None = None) -> argparse.Namespace:
    """Parse the command line (module docstring)."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("--vehicle", default="tvc_av", help="preset name or vehicle YAML path")
    parser.add_argument("--airspeed", type=float, default=18.0, help="trim airspeed [m/s]")
    parser.add_argument("--altitude", type=float, default=100.0, help="trim altitude [m]")
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--duration", type=float, default=5.0, help="simulated time [s]")
    parser.add_argument("--doublet-deg", type=float, default=1.0, help="gimbal amplitude [deg]")
    parser.add_argument("--doublet-start", type=float, default=1.0, help="doublet start [s]")
    parser.add_argument("--doublet-width", type=float, default=0.5, help="each half [s]")
    parser.add_argument(
        "--paper-integrator", action="store_true", help="fixed-step Euler at 0.01 s, as the paper"
    )
    parser.add_argument("--no-dryden", action="store_true", help="skip the Dryden-wind run")
    parser.add_argument("--turbulence", default="light",
                        help="Dryden intensity: light, moderate, severe (MIL-F-8785C)")  # fmt: skip
    parser.add_argument("--wind-seed", type=int, default=1, help="seed of the turbulence")
    return parser.parse_args(argv)


def integrator_kwargs(paper: bool) -> dict:
    """Simulator timing: the default (servos 2 ms, rigid-body RK4 10 ms), or Euler at 10 ms."""
    if paper:
        return {"dt_s": 0.01, "substeps": 1, "integrator": "euler"}
    return {"dt_s": 0.002, "substeps": 5, "integrator": "rk4"}


def command_schedule(args):
    """The doublet on the gimbal pitch command, as a deviation from the trim commands."""
    amplitude = math.radians(args.doublet_deg)

    def deviation(t: float) -> np.ndarray:
        d = np.zeros(sx.NU)
        d[sx.SERVO_GIMBAL_PITCH] = doublet(t, args.doublet_start, args.doublet_width, amplitude)
        return d

    return deviation


def linear_overlay(vehicle, trim, series, control_dt_s) -> dict[str, np.ndarray]:
    """The linear airframe model driven by the achieved gimbal deflection of the nonlinear run.

    The servo chain's deadband and backlash (0.2 deg each on ``tvc_av``) have no linearization:
    feeding the achieved deflection (held over each control step at the mean of its end samples)
    compares the airframes alone. Without servo states the model lacks the rotor's reaction to the
    gimbal *rate* (``-I_r w_r du/dt``), negligible for tvc_av (I_xx 0.345 kg m^2) but not for
    tvc_av_estimated (I_xx 0.0025: a gimbal step rolls it at ~3 rad/s^2 for the servo's 50 ms).
    ``tests/analysis/test_linearize.py`` checks the full chain (servo, delay and spool states,
    gimbal-rate reaction) against commands on a vehicle with an ideal servo chain.
    """
    lin = linearize(vehicle, trim, include_actuators=False, include_propulsion=True)
    achieved = np.radians(series["gimbal_pitch_deg"])
    u = np.zeros((achieved.size - 1, len(lin.input_names)))
    j = lin.input_names.index("gimbal_pitch_cmd_rad")
    u[:, j] = 0.5 * (achieved[:-1] + achieved[1:]) - trim.gimbal_rad[0]
    at_samples = np.zeros((achieved.size, len(lin.input_names)))
    at_samples[:, j] = achieved - trim.gimbal_rad[0]
    y = linear_response(lin, u, control_dt_s, sample_inputs=at_samples)
    return {
        col: y[:, lin.output_names.index(name)] * scale
        for col, (name, scale) in LINEAR_SIGNALS.items()
    }


def write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    """Write equal-length (T,) columns as CSV with a header row of their names."""
    np.savetxt(path, np.column_stack(list(columns.values())), delimiter=",",
               header=",".join(columns), comments="")  # fmt: skip


def _panel_figure(path, title, t, panels):
    """One figure, one row per panel: panel = (label, [(y, style, legend), ...])."""
    fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(7.5, 1.9 * len(panels) + 0.8))
    for ax, (label, curves) in zip(np.atleast_1d(axes), panels, strict=True):
        for y, style, legend in curves:
            ax.plot(t, y, style, lw=1.4, label=legend)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if any(legend for _, _, legend in curves):
            ax.legend(fontsize=8, loc="best")
    np.atleast_1d(axes)[-1].set_xlabel("time [s]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def still_air_figures(out: Path, stem: str, title: str, s, lin) -> list[Path]:
    """Doublet figures in still air, nonlinear run ``s`` beside the linear model ``lin``."""
    t = s["time_s"]
    nl, li = "nonlinear", "linear (achieved deflection)"
    return [
        _panel_figure(
            out / f"{stem}_fig34_doublet.png",
            title + "\nTVC deflection, AoA, q, theta",
            t,
            [
                (
                    LABELS["gimbal_pitch_deg"],
                    [
                        (s["gimbal_pitch_cmd_deg"], "k:", "command"),
                        (s["gimbal_pitch_deg"], "C0-", "achieved"),
                    ],
                ),
                (
                    LABELS["alpha_deg"],
                    [(s["alpha_deg"], "C0-", nl), (lin["alpha_linear_deg"], "C1--", li)],
                ),
                (
                    LABELS["pitch_rate_deg_s"],
                    [
                        (s["pitch_rate_deg_s"], "C0-", nl),
                        (lin["pitch_rate_linear_deg_s"], "C1--", li),
                    ],
                ),
                (
                    LABELS["pitch_deg"],
                    [(s["pitch_deg"], "C0-", nl), (lin["pitch_linear_deg"], "C1--", li)],
                ),
            ],
        ),  # fmt: skip
        _panel_figure(
            out / f"{stem}_fig35_cas.png",
            title + "\ncalibrated airspeed",
            t,
            [
                (
                    LABELS["calibrated_airspeed_m_s"],
                    [
                        (s["calibrated_airspeed_m_s"], "C0-", nl),
                        (lin["calibrated_airspeed_linear_m_s"], "C1--", li),
                    ],
                ),
            ],
        ),  # fmt: skip
        _panel_figure(
            out / f"{stem}_fig36_altitude_load.png",
            title + "\naltitude, load factor",
            t,
            [
                (
                    LABELS["altitude_m"],
                    [(s["altitude_m"], "C0-", nl), (lin["altitude_linear_m"], "C1--", li)],
                ),
                (
                    LABELS["load_factor"],
                    [(s["load_factor"], "C0-", nl), (lin["load_factor_linear"], "C1--", li)],
                ),
            ],
        ),  # fmt: skip
    ]


def dryden_wind(args, control_dt_s: float):
    """The continuous Dryden turbulence of the run (MIL-F-8785C, ``tvc_gym.physics.wind.field``)."""
    from tvc_gym.config.packing import pack_wind
    from tvc_gym.config.wind import parse_wind
    from tvc_gym.physics.wind.field import WindField

    config = parse_wind({"turbulence": {"model": "dryden", "intensity": args.turbulence}})
    return WindField(pack_wind(config), num_vehicles=1, control_dt_s=control_dt_s)


def wind_figures(out: Path, stem: str, title: str, calm, windy) -> list[Path]:
    """Wind components and their effect, the Dryden run ``windy`` against still air ``calm``."""
    t = windy["time_s"]
    w, c = "Dryden", "still air"
    return [
        _panel_figure(
            out / f"{stem}_fig37_wind.png",
            title + "\nDryden wind components (NED)",
            t,
            [
                ("north\n[m/s]", [(windy["wind_north_m_s"], "C0-", None)]),
                ("east\n[m/s]", [(windy["wind_east_m_s"], "C1-", None)]),
                ("down\n[m/s]", [(windy["wind_down_m_s"], "C2-", None)]),
            ],
        ),  # fmt: skip
        _panel_figure(
            out / f"{stem}_fig38_alpha_wind.png",
            title + "\neffect of wind on AoA",
            t,
            [
                (
                    LABELS["alpha_deg"],
                    [(calm["alpha_deg"], "k--", c), (windy["alpha_deg"], "C0-", w)],
                ),
            ],
        ),  # fmt: skip
        _panel_figure(
            out / f"{stem}_fig39_cas_wind.png",
            title + "\neffect of wind on CAS",
            t,
            [
                (
                    LABELS["calibrated_airspeed_m_s"],
                    [
                        (calm["calibrated_airspeed_m_s"], "k--", c),
                        (windy["calibrated_airspeed_m_s"], "C0-", w),
                    ],
                ),
            ],
        ),  # fmt: skip
        _panel_figure(
            out / f"{stem}_fig40_q_wind.png",
            title + "\neffect of wind on pitch rate",
            t,
            [
                (
                    LABELS["pitch_rate_deg_s"],
                    [(calm["pitch_rate_deg_s"], "k--", c), (windy["pitch_rate_deg_s"], "C0-", w)],
                ),
            ],
        ),  # fmt: skip
    ]


def agreement(s, lin, end_s: float) -> dict[str, float]:
    """Max |linear - nonlinear| deviation up to ``end_s``, relative to the nonlinear peak there."""
    keep = s["time_s"] <= end_s + 1e-9
    pairs = {"alpha": ("alpha_deg", "alpha_linear_deg"),
             "pitch rate": ("pitch_rate_deg_s", "pitch_rate_linear_deg_s"),
             "pitch": ("pitch_deg", "pitch_linear_deg"),
             "CAS": ("calibrated_airspeed_m_s", "calibrated_airspeed_linear_m_s")}  # fmt: skip
    out = {}
    for key, (a, b) in pairs.items():
        dn = (s[a] - s[a][0])[keep]
        dl = (lin[b] - lin[b][0])[keep]
        out[key] = float(np.max(np.abs(dl - dn)) / max(np.max(np.abs(dn)), 1e-12))
    return out


def main(argv: Sequence[str] | None = None, prog: str | None = "tvc-simulate") -> int:
    """Trim, fly the doublets, write figures and CSV, print the comparison; the exit code.

    Args:
        argv: Arguments (default ``sys.argv[1:]``).
        prog: Program name in usage and help.
    """
    args = parse_args(argv, prog)
    args.out.mkdir(parents=True, exist_ok=True)
    vehicle = load_vehicle(args.vehicle)
    trim = trim_level(vehicle, args.airspeed, args.altitude)
    print(
        f"{vehicle.name}: level trim at {args.airspeed:g} m/s, {args.altitude:g} m: {trim.message}"
    )
    if not trim.converged:
        print("  no level trim here; see docs/analysis.md for the envelope", file=sys.stderr)
        return 1
    print(f"  alpha {math.degrees(trim.alpha_rad):.3f} deg, throttle {trim.throttle:.4f}, thrust "
          f"{trim.thrust_n:.2f} N, gimbal {np.degrees(trim.gimbal_rad).round(4)} deg, canard roll "
          f"{math.degrees(float(np.mean(trim.canard_rad))):.3f} deg")  # fmt: skip
    print(modes_table(linearize(vehicle, trim, include_actuators=False), markdown=False))
    timing = integrator_kwargs(args.paper_integrator)
    control_dt = timing["dt_s"] * timing["substeps"]
    deviation = command_schedule(args)
    calm = simulate_from_trim(vehicle, trim, deviation, args.duration, **timing)
    lin = linear_overlay(vehicle, trim, calm, control_dt)
    stem = vehicle.name + ("_paper" if args.paper_integrator else "")
    integ = "Euler 10 ms" if args.paper_integrator else "RK4 10 ms, servos 2 ms"
    title = (f"{vehicle.name}, {args.airspeed:g} m/s, {args.altitude:g} m, "
             f"+-{args.doublet_deg:g} deg TVC doublet ({integ})")  # fmt: skip
    csv = args.out / f"{stem}_doublet.csv"
    write_csv(csv, {**calm, **lin})
    paths = [csv, *still_air_figures(args.out, stem, title, calm, lin)]
    for end in (args.doublet_start + 2.0, args.duration):
        errors = agreement(calm, lin, end)
        print(f"linear vs nonlinear up to {end:g} s, max error / peak deviation: "
              + ", ".join(f"{k} {100 * v:.1f} %" for k, v in errors.items()))  # fmt: skip
    if not args.no_dryden:
        wind = dryden_wind(args, control_dt)
        windy = simulate_from_trim(vehicle, trim, deviation, args.duration, wind=wind,
                                   wind_seed=args.wind_seed, **timing)  # fmt: skip
        csv_w = args.out / f"{stem}_doublet_dryden.csv"
        write_csv(csv_w, windy)
        paths += [csv_w, *wind_figures(args.out, stem, title + f", {args.turbulence} Dryden",
                                       calm, windy)]  # fmt: skip
        rms = np.sqrt(np.mean(np.column_stack([windy["wind_north_m_s"], windy["wind_east_m_s"],
                                                windy["wind_down_m_s"]]) ** 2, axis=0))  # fmt: skip
        print(f"Dryden ({args.turbulence}, seed {args.wind_seed}): wind RMS N/E/D "
              + " / ".join(f"{v:.2f}" for v in rms) + " m/s")  # fmt: skip
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0
