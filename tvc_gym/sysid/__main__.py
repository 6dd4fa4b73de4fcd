"""Command line: ``python -m tvc_gym.sysid <tool> ...``, one subcommand per identification tool.

Tools: ``servo`` (first/second-order or ARX fit of a step log), ``thrust`` (EDF static map and
spool lag), ``pendulum`` (inertia from timings or angle traces, eq. 23), ``wind-tunnel`` (CL and CD,
eqs. 27-29) and ``example`` (write SYNTHETIC logs to try them on). Logs are CSV files with a header
row (``tvc_gym.sysid.logs``). ``servo``, ``thrust`` and ``pendulum`` can write their result into a
vehicle preset (``--preset-out``; ``--base`` may be that same file to collect several tools).
Run ``python -m tvc_gym.sysid <tool> --help`` for the options. Exit status: 0 on success, 2 for a
usage or data error (the message says what to fix).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Sequence

from tvc_gym.config.vehicle import ConfigError
from tvc_gym.sysid import cli, preset, wind_tunnel
from tvc_gym.sysid.cli import PROG
from tvc_gym.sysid.logs import LogError


def _add_io_options(parser, input_default, output_default, input_flag, output_flag):
    parser.add_argument("log", help="CSV log (header row; '#' comment lines)")
    parser.add_argument("--time-column", default="time_s", help="default: %(default)s")
    parser.add_argument(input_flag, default=input_default, help="default: %(default)s")
    parser.add_argument(output_flag, default=output_default, help="default: %(default)s")
    parser.add_argument("--validation", help="separate validation log (same columns)")
    parser.add_argument(
        "--split",
        type=float,
        help="use the log's tail as validation data: fraction for estimation, e.g. 0.5",
    )
    parser.add_argument(
        "--filter-hz",
        type=float,
        help="zero-phase low-pass the measured output at this cutoff first",
    )
    parser.add_argument(
        "--resample",
        action="store_true",
        help="put a jittery log on a uniform grid (input held, output interpolated)",
    )
    parser.add_argument("--delay-s", type=float, help="fixed delay (default: estimate it)")
    parser.add_argument("--max-delay-s", type=float, help="largest delay considered")
    parser.add_argument("--no-offset", action="store_true", help="fit no output offset")
    _add_preset_options(parser)


def _add_preset_options(parser):
    parser.add_argument("--preset-out", help="write a vehicle preset YAML with the result")
    parser.add_argument(
        "--base",
        default="tvc_av",
        help="base preset name or YAML file (may be --preset-out itself); default: %(default)s",
    )
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (one subcommand per tool)."""
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="tool", required=True, metavar="tool")

    servo = sub.add_parser("servo", help="first/second-order or ARX model of a servo step log")
    _add_io_options(servo, "command", "output", "--input-column", "--output-column")
    servo.add_argument(
        "--units",
        choices=("deg", "rad"),
        default="deg",
        help="unit of command and output columns; default: %(default)s",
    )
    servo.add_argument("--model", choices=("first", "second", "arx"), default="first")
    servo.add_argument("--na", type=int, default=2, help="ARX output lags")
    servo.add_argument("--nb", type=int, default=2, help="ARX input coefficients")
    servo.add_argument("--nk", type=int, default=1, help="ARX input delay [samples]")
    servo.add_argument(
        "--servo",
        choices=preset.SERVO_TARGETS,
        default="gimbal",
        help="which servo(s) of the preset get the result; default: %(default)s",
    )
    servo.add_argument(
        "--delay-step-s",
        type=float,
        default=preset.DEFAULT_DELAY_STEP_S,
        help="round the preset's delay to a multiple of this; default %(default)s",
    )
    servo.add_argument("--bias", action="store_true", help="also write the offset as bias_deg")
    servo.set_defaults(handler=cli.servo)

    thrust = sub.add_parser("thrust", help="EDF static map + spool lag from a throttle/thrust log")
    _add_io_options(thrust, "throttle", "thrust_n", "--throttle-column", "--thrust-column")
    thrust.add_argument(
        "--throttle-range",
        type=float,
        nargs=2,
        default=(0.0, 1.0),
        metavar=("MIN", "MAX"),
        help="map the throttle column to [0, 1], e.g. 1000 2000 for PWM us",
    )
    thrust.add_argument("--symmetric", action="store_true", help="one spool time constant")
    _add_air_options(thrust)
    thrust.set_defaults(handler=cli.thrust)

    pend = sub.add_parser("pendulum", help="moment of inertia from swing tests (eq. 23)")
    source = pend.add_mutually_exclusive_group(required=True)
    source.add_argument(
        "--timings",
        help="CSV: oscillations, total_time_s, damping_time_s "
        "[, mass_kg, length_m], one row per test",
    )
    source.add_argument("--trace", nargs="+", help="angle trace CSV(s), one test each")
    pend.add_argument("--mass-kg", type=float)
    pend.add_argument("--length-m", type=float, help="pivot to CG distance")
    pend.add_argument("--time-column", default="time_s")
    pend.add_argument("--angle-column", default="angle")
    pend.add_argument("--units", choices=("deg", "rad"), default="deg")
    pend.add_argument("--g", type=float, default=9.80665, help="gravity; default %(default)s")
    pend.add_argument(
        "--amplitude-correction",
        action="store_true",
        help="correct trace periods for the finite swing amplitude",
    )
    pend.add_argument("--axis", choices=("ixx", "iyy", "izz"), help="axis for --preset-out")
    _add_preset_options(pend)
    pend.set_defaults(handler=cli.pendulum_tool)

    tunnel = sub.add_parser("wind-tunnel", help="CL and CD from normal/axial forces (eqs. 27-29)")
    tunnel.add_argument(
        "log", help="CSV: tilt_deg, normal_n, axial_n [, airspeed_m_s, pressure_pa, temperature_k]"
    )
    tunnel.add_argument("--airspeed-m-s", type=float)
    area = tunnel.add_mutually_exclusive_group()
    area.add_argument(
        "--reference-area-m2",
        type=float,
        default=wind_tunnel.PAPER_REFERENCE_AREA_M2,
        help="default: pi (0.05 m)^2, the paper's",
    )
    area.add_argument("--diameter-m", type=float, help="reference area pi d^2 / 4")
    tunnel.add_argument("--output", help="write the reduced samples to this CSV")
    tunnel.add_argument("--json", action="store_true")
    _add_air_options(tunnel)
    tunnel.set_defaults(handler=cli.wind_tunnel_tool)

    example = sub.add_parser("example", help="write SYNTHETIC example logs")
    example.add_argument("directory")
    example.add_argument("--seed", type=int, default=0)
    example.add_argument("--json", action="store_true")
    example.set_defaults(handler=cli.example)
    return parser


def _add_air_options(parser):
    parser.add_argument("--pressure-pa", type=float, help="measured static pressure")
    parser.add_argument("--temperature-k", type=float, help="measured temperature [K]")
    parser.add_argument("--altitude-m", type=float, help="ISA density at this altitude")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 2 usage or data error)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse reports usage errors itself
        return int(exc.code or 0)
    command = f"{PROG} {shlex.join(argv)}"
    try:
        args.handler(args, command)
    except (LogError, ConfigError, ValueError, FileNotFoundError) as exc:
        print(f"{PROG} {args.tool}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
