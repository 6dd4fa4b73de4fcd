"""Open-loop demo: a TVC pitch doublet of the default vehicle from a powered hover.

The vehicle starts nose up in a powered hover (thrust = weight, rotor spooled up, servos at rest),
then the pitch gimbal is deflected +d then -d and returned to neutral: the signals of the paper's
open-loop verification manoeuvre (Figs. 34-36), without a controller. Trimmed forward-flight
doublets come with the trim tools. Prints a summary and writes PNG plots and a CSV time series
under ``--out``.

Usage:
    python scripts/demo.py [--vehicle tvc_av] [--out results] [--duration 4] [--doublet-deg 1]
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tvc_gym.physics import state as sx  # noqa: E402
from tvc_gym.physics.atmosphere import G0  # noqa: E402
from tvc_gym.physics.propulsion import throttle_for_thrust  # noqa: E402
from tvc_gym.physics.simulator import Simulator  # noqa: E402
from tvc_gym.vehicle import load_vehicle  # noqa: E402

SIGNALS = (
    ("time_s", "s"),
    ("gimbal_pitch_deg", "deg"),
    ("alpha_deg", "deg"),
    ("pitch_rate_deg_s", "deg/s"),
    ("pitch_deg", "deg"),
    ("calibrated_airspeed_m_s", "m/s"),
    ("altitude_m", "m"),
    ("load_factor", "-"),
    ("thrust_n", "N"),
)


def doublet(t: float, start_s: float, width_s: float, amplitude: float) -> float:
    """+amplitude for ``width_s`` from ``start_s``, then -amplitude for ``width_s``, else 0."""
    if start_s <= t < start_s + width_s:
        return amplitude
    if start_s + width_s <= t < start_s + 2.0 * width_s:
        return -amplitude
    return 0.0


def run(vehicle_name: str, duration_s: float, doublet_deg: float) -> dict[str, np.ndarray]:
    """Simulate the manoeuvre and return the time series named in ``SIGNALS``."""
    vehicle = load_vehicle(vehicle_name)
    sim = Simulator(vehicle, num_vehicles=1)
    p = sim.params[0]
    throttle = throttle_for_thrust(
        p["mass_kg"] * G0 / p["thrust_scale"], p["thrust_max_n"], p["thrust_expo"]
    )
    sim.reset(
        position_ned=(0.0, 0.0, -100.0),
        q_body_to_ned=(math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0),  # nose up
        throttle=throttle,
    )
    commands = sim.hold_commands()
    steps = int(round(duration_s / sim.control_dt_s))
    rows = []
    for k in range(steps + 1):
        out = sim.outputs()
        x = sim.state[0]
        rows.append(
            (
                sim.time_s,
                math.degrees(out.gimbal_rad[0, 0]),
                math.degrees(out.alpha_rad[0]),
                math.degrees(x[sx.OMEGA_Q]),
                math.degrees(out.euler_rad[0, 1]),
                out.calibrated_airspeed_m_s[0],
                out.altitude_m[0],
                out.load_factor[0],
                out.thrust_n[0],
            )
        )
        if k == steps:
            break
        gimbal_deg = doublet(sim.time_s, 1.0, 0.3, doublet_deg)
        commands[0, sx.SERVO_GIMBAL_PITCH] = math.radians(gimbal_deg)
        sim.step(commands)
        if sim.diverged[0]:
            raise RuntimeError(f"simulation diverged at t = {sim.time_s:.2f} s")
    data = np.asarray(rows)
    return {name: data[:, j] for j, (name, _) in enumerate(SIGNALS)}


def plot(series: dict[str, np.ndarray], out_dir: Path, vehicle_name: str) -> list[Path]:
    """Write the doublet figures (deflection/AoA/rate/attitude; CAS; altitude/load factor)."""
    t = series["time_s"]
    groups = {
        "doublet_attitude.png": ("gimbal_pitch_deg", "alpha_deg", "pitch_rate_deg_s", "pitch_deg"),
        "doublet_airspeed.png": ("calibrated_airspeed_m_s", "thrust_n"),
        "doublet_altitude_load.png": ("altitude_m", "load_factor"),
    }
    units = dict(SIGNALS)
    paths = []
    for filename, names in groups.items():
        fig, axes = plt.subplots(len(names), 1, sharex=True, figsize=(7, 1.9 * len(names) + 0.6))
        for ax, name in zip(np.atleast_1d(axes), names, strict=True):
            ax.plot(t, series[name], lw=1.4)
            label = name.rsplit("_", 1)[0] if units[name] != "-" else name
            ax.set_ylabel(f"{label}\n[{units[name]}]")
            ax.grid(alpha=0.3)
        np.atleast_1d(axes)[-1].set_xlabel("time [s]")
        fig.suptitle(f"{vehicle_name}: open-loop TVC pitch doublet from hover")
        fig.tight_layout()
        path = out_dir / filename
        fig.savefig(path, dpi=120)
        plt.close(fig)
        paths.append(path)
    return paths


def main() -> None:
    """Run the demo, print the summary, write plots and CSV."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicle", default="tvc_av")
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--duration", type=float, default=4.0, help="simulated time [s]")
    parser.add_argument("--doublet-deg", type=float, default=1.0, help="gimbal amplitude [deg]")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    series = run(args.vehicle, args.duration, args.doublet_deg)
    wall = time.perf_counter() - t0
    csv_path = args.out / "doublet.csv"
    header = ",".join(name for name, _ in SIGNALS)
    np.savetxt(csv_path, np.column_stack(list(series.values())), delimiter=",", header=header)
    paths = plot(series, args.out, args.vehicle)
    print(f"tvc-gym open-loop demo: {args.vehicle}, +-{args.doublet_deg} deg TVC pitch doublet")
    print(f"  simulated {series['time_s'][-1]:.2f} s in {wall:.2f} s wall (incl. compilation)")
    for name, unit in SIGNALS[1:]:
        v = series[name]
        print(f"  {name:<26} min {v.min():9.3f}  max {v.max():9.3f}  final {v[-1]:9.3f} {unit}")
    print("  wrote " + ", ".join(str(p) for p in [csv_path, *paths]))


if __name__ == "__main__":
    main()
