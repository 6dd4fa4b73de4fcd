"""Print the trim envelopes, trim tables and modes tables of the presets (docs/analysis.md).

Usage:
    python -m tvc_gym.analysis.report [--vehicle tvc_av --vehicle tvc_av_estimated]
        [--altitude 100] [--airspeeds 14 18 20]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from tvc_gym.analysis.envelope import trim_envelope
from tvc_gym.analysis.linearize import linearize
from tvc_gym.analysis.modes import modes_table
from tvc_gym.analysis.trim import trim_hover, trim_level
from tvc_gym.vehicle import load_vehicle


def vehicle_report(name: str, altitude_m: float, airspeeds_m_s) -> str:
    """Markdown: envelope, trim table, rigid-body modes at ``airspeeds_m_s`` and in hover."""
    vehicle = load_vehicle(name)
    env = trim_envelope(vehicle, altitude_m)
    lines = [f"## {name}", "", env.summary(), "", env.table(), ""]
    worst = max(t.residual_norm for t in env.trims if t.converged)
    lines += [f"Largest trim residual in the table: {worst:.1e}.", ""]
    for v in airspeeds_m_s:
        trim = trim_level(vehicle, v, altitude_m)
        if not trim.converged:
            lines += [f"No level trim at {v:g} m/s ({trim.message}).", ""]
            continue
        lin = linearize(vehicle, trim, include_actuators=False)
        alpha = math.degrees(trim.alpha_rad)
        title = (
            f"Modes at {v:g} m/s, {altitude_m:g} m (alpha {alpha:.2f} deg; rigid body, servos and "
            f"spool ideal; step check {lin.step_error:.0e}):"
        )
        lines += [modes_table(lin, title=title), ""]
    hover = trim_hover(vehicle, altitude_m)
    lines += [f"Hover: {hover.message}; p_dot = {hover.residual[3]:.4g} rad/s^2.", ""]
    params = vehicle.batch(1)
    params["residual_torque_arm_m"] = 0.0
    hover0 = trim_hover(vehicle, altitude_m, params=params)
    lin = linearize(vehicle, hover0, include_actuators=False)
    lines += [
        modes_table(
            lin,
            title=f"Hover modes with residual_torque_arm_m = 0 ({hover0.message}; "
            f"throttle {hover0.throttle:.4f}):",
        ),  # fmt: skip
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> None:
    """Print the report for the chosen vehicles."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicle", action="append", help="preset or path (repeatable)")
    parser.add_argument("--altitude", type=float, default=100.0, help="[m]")
    parser.add_argument("--airspeeds", type=float, nargs="+", default=[14.0, 18.0, 20.0])
    args = parser.parse_args(argv)
    names = args.vehicle or ["tvc_av", "tvc_av_estimated"]
    np.set_printoptions(precision=4)
    for name in names:
        print(vehicle_report(name, args.altitude, args.airspeeds))


if __name__ == "__main__":
    main()
