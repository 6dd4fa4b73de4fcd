"""The tools behind ``python -m tvc_gym.sysid`` (the parser and ``main`` are in ``__main__``).

Each tool takes the parsed arguments and the command line (recorded in written presets), prints
a summary (or JSON with ``--json``) and raises ``LogError``/``ValueError``/``ConfigError`` for bad
input, which ``main`` turns into a message and exit status 2.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from tvc_gym.config.vehicle import VehicleConfig
from tvc_gym.sysid import examples, fit, pendulum, preset, wind_tunnel
from tvc_gym.sysid.logs import read_log, write_log
from tvc_gym.sysid.signals import IOData, lowpass_zero_phase, resample_uniform, sample_period_s

PROG = "python -m tvc_gym.sysid"


def _io_log(args, path, input_column, output_column, scale_input=1.0, scale_output=1.0):
    cols = read_log(path, [args.time_column, input_column, output_column], min_rows=8)
    t, u, y = cols[args.time_column], cols[input_column] * scale_input, cols[output_column]
    y = y * scale_output
    if args.resample:
        t, u, y = resample_uniform(t, u, y)
    h = sample_period_s(t, name=str(path))
    if args.filter_hz is not None:
        y = lowpass_zero_phase(y, h, args.filter_hz)
    return IOData(t, u, y)


def _split(args, data, load):
    """Estimation and validation data: a validation file, a split of the log, or none."""
    if args.validation is not None:
        return data, load(args.validation)
    if args.split is not None:
        return fit.split_estimation_validation(*data, fraction=args.split)
    return data, None


def _base_config(base) -> VehicleConfig:
    return VehicleConfig.from_yaml(preset.resolve_base(base))


def _emit(args, summary: dict, lines: list[str]) -> None:
    if args.json:
        print(json.dumps(summary, indent=2, default=float))
    else:
        print("\n".join(lines))


def _pct(value) -> str:
    return "-" if value is None else f"{value:.2f} %"


def servo(args, command: str) -> None:
    """First/second-order or ARX model of a servo log; optionally into a preset."""
    to_rad = math.radians(1.0) if args.units == "deg" else 1.0

    def load(path):
        return _io_log(args, path, args.input_column, args.output_column, to_rad, to_rad)

    data, validation = _split(args, load(args.log), load)
    common = dict(validation=validation)
    if args.model == "arx":
        if args.preset_out:
            raise ValueError("--preset-out needs a first- or second-order model (--model)")
        result = fit.fit_arx(
            *data, args.na, args.nb, args.nk, fit_offset=not args.no_offset, **common
        )
        summary = {
            "model": "arx",
            "a": result.a.tolist(),
            "b": result.b.tolist(),
            "offset_rad": result.offset,
            "stable": result.stable,
            "fit_percent": result.fit_percent,
            "prediction_fit_percent": result.prediction_fit_percent,
            "validation_fit_percent": result.validation_fit_percent,
        }
        lines = [
            f"ARX({args.na}, {args.nb}, {args.nk}) at {result.sample_period_s:g} s",
            f"  A = {np.array2string(result.a, precision=6)}",
            f"  B = {np.array2string(result.b, precision=6)}",
            f"  stable: {result.stable}",
            f"  fit (simulation) {_pct(result.fit_percent)}, one-step prediction "
            f"{_pct(result.prediction_fit_percent)}, validation "
            f"{_pct(result.validation_fit_percent)}",
        ]
        _emit(args, summary, lines)
        return
    options = dict(
        delay_s=args.delay_s, max_delay_s=args.max_delay_s, fit_offset=not args.no_offset, **common
    )
    if args.model == "first":
        result = fit.fit_first_order(*data, **options)
        dynamics = {"time_constant_s": result.time_constant_s}
        text = f"  time constant {result.time_constant_s * 1e3:.2f} ms"
    else:
        result = fit.fit_second_order(*data, **options)
        dynamics = {
            "natural_frequency_rad_s": result.natural_frequency_rad_s,
            "damping_ratio": result.damping_ratio,
        }
        text = (
            f"  natural frequency {result.natural_frequency_rad_s:.3f} rad/s, damping ratio "
            f"{result.damping_ratio:.3f}"
        )
    summary = {
        "model": args.model,
        "gain": result.gain,
        **dynamics,
        "delay_s": result.delay_s,
        "offset_deg": math.degrees(result.offset),
        "fit_percent": result.fit_percent,
        "validation_fit_percent": result.validation_fit_percent,
    }
    lines = [
        f"{args.model}-order model of {args.log}",
        f"  gain {result.gain:.4f}",
        text,
        f"  delay {result.delay_s * 1e3:.2f} ms",
        f"  offset {math.degrees(result.offset):.4f} deg",
        f"  fit {_pct(result.fit_percent)}, validation {_pct(result.validation_fit_percent)}",
    ]
    if args.preset_out:
        fields = preset.servo_updates(
            result,
            data_name=Path(args.log).name,
            command=command,
            delay_step_s=args.delay_step_s,
            bias_rad=result.offset if args.bias else None,
        )
        path = preset.write_preset(
            args.base, args.preset_out, servos={args.servo: fields}, command=command
        )
        lines.append(f"wrote {path} (actuators.{args.servo})")
        summary["preset"] = str(path)
    _emit(args, summary, lines)


def _density(args, default=None):
    if args.pressure_pa is not None or args.temperature_k is not None:
        if args.pressure_pa is None or args.temperature_k is None:
            raise ValueError("give both --pressure-pa and --temperature-k (kelvin)")
        return float(wind_tunnel.air_density(args.pressure_pa, args.temperature_k))
    if args.altitude_m is not None:
        return float(wind_tunnel.isa_density(args.altitude_m))
    return default


def thrust(args, command: str) -> None:
    """EDF static map and spool lag from a throttle/thrust log."""
    low, high = args.throttle_range

    def load(path):
        data = _io_log(args, path, args.throttle_column, args.thrust_column)
        return IOData(data.time_s, (data.u - low) / (high - low), data.y)

    if not high > low:
        raise ValueError(f"--throttle-range needs MIN < MAX, got {low} {high}")
    data, validation = _split(args, load(args.log), load)
    density = _density(args)
    result = fit.fit_thrust_model(
        *data,
        symmetric=args.symmetric,
        delay_s=args.delay_s,
        max_delay_s=args.max_delay_s,
        fit_offset=not args.no_offset,
        density_kg_m3=density,
        validation=validation,
    )
    summary = {
        key: getattr(result, key)
        for key in (
            "thrust_max_n",
            "thrust_expo",
            "spool_up_time_constant_s",
            "spool_down_time_constant_s",
            "delay_s",
            "offset_n",
            "fit_percent",
            "validation_fit_percent",
            "density_kg_m3",
        )
    }
    lines = [
        f"EDF model of {args.log}",
        f"  T_max {result.thrust_max_n:.3f} N (test density "
        f"{'not given' if density is None else f'{density:.4f} kg/m^3'}), expo "
        f"{result.thrust_expo:.4f}",
        f"  spool up {result.spool_up_time_constant_s * 1e3:.1f} ms, down "
        f"{result.spool_down_time_constant_s * 1e3:.1f} ms, delay {result.delay_s * 1e3:.1f} ms",
        f"  offset {result.offset_n:.3f} N",
        f"  fit {_pct(result.fit_percent)}, validation {_pct(result.validation_fit_percent)}",
    ]
    if args.preset_out:
        rho_ref = _base_config(args.base).propulsion.density_ref_kg_m3
        updates = preset.thrust_updates(
            result, data_name=Path(args.log).name, density_ref_kg_m3=rho_ref, command=command
        )
        path = preset.write_preset(args.base, args.preset_out, updates=updates, command=command)
        lines.append(f"wrote {path} (propulsion)")
        summary["preset"] = str(path)
    _emit(args, summary, lines)


def _per_row(cols, name, default, flag):
    if name in cols:
        return cols[name]
    if default is None:
        raise ValueError(f"give {flag} or a {name!r} column")
    return default


def pendulum_tool(args, command: str) -> None:
    """Inertia from swing timings or angle traces (eq. 23), mean and std."""
    rows, name = [], ""
    if args.timings is not None:
        cols = read_log(
            args.timings,
            ["oscillations", "total_time_s", "damping_time_s"],
            optional=["mass_kg", "length_m"],
            min_rows=1,
        )
        mass = _per_row(cols, "mass_kg", args.mass_kg, "--mass-kg")
        length = _per_row(cols, "length_m", args.length_m, "--length-m")
        values = np.atleast_1d(
            pendulum.inertia_from_timings(
                mass,
                length,
                cols["oscillations"],
                cols["total_time_s"],
                cols["damping_time_s"],
                args.g,
            )
        )
        periods = cols["total_time_s"] / cols["oscillations"]
        rows = [
            (f"test {i + 1}", periods[i], cols["damping_time_s"][i], v)
            for i, v in enumerate(values)
        ]
        name = Path(args.timings).name
    else:
        if args.mass_kg is None or args.length_m is None:
            raise ValueError("traces need --mass-kg and --length-m")
        to_rad = math.radians(1.0) if args.units == "deg" else 1.0
        for trace in args.trace:
            cols = read_log(trace, [args.time_column, args.angle_column], min_rows=32)
            inertia, osc = pendulum.inertia_from_trace(
                args.mass_kg,
                args.length_m,
                cols[args.time_column],
                cols[args.angle_column] * to_rad,
                args.g,
                amplitude_correction=args.amplitude_correction,
            )
            rows.append((Path(trace).name, osc.period_s, osc.damping_time_s, inertia))
        name = ", ".join(Path(t).name for t in args.trace)
    values = np.array([r[3] for r in rows])
    summary = pendulum.summarize_tests(values, ddof=1 if values.size > 1 else 0)
    lines = ["test  period_s  damping_time_s  inertia_kg_m2"]
    lines += [
        f"{label}  {period:.4f}  {tf:.3f}  {inertia:.5f}" for label, period, tf, inertia in rows
    ]
    lines.append(
        f"mean {summary.mean_kg_m2:.5f} kg m^2, sample std {summary.std_kg_m2:.5f} "
        f"({summary.count} tests)"
    )
    result = {
        "tests": [
            {"test": r[0], "period_s": r[1], "damping_time_s": r[2], "inertia_kg_m2": r[3]}
            for r in rows
        ],
        "mean_kg_m2": summary.mean_kg_m2,
        "std_kg_m2": summary.std_kg_m2,
    }
    if args.preset_out:
        if args.axis is None:
            raise ValueError("--preset-out needs --axis (ixx, iyy or izz)")
        mass_text = args.mass_kg if args.mass_kg is not None else "per test (log)"
        length_text = args.length_m if args.length_m is not None else "per test (log)"
        updates = preset.inertia_updates(
            args.axis,
            summary,
            data_name=name,
            mass_kg=mass_text,
            length_m=length_text,
            command=command,
        )
        path = preset.write_preset(args.base, args.preset_out, updates=updates, command=command)
        lines.append(f"wrote {path} (mass.inertia_kg_m2.{args.axis})")
        result["preset"] = str(path)
    _emit(args, result, lines)


def wind_tunnel_tool(args, command: str) -> None:
    """CL and CD from force-cell samples (eqs. 27-29), per tilt angle."""
    del command
    cols = read_log(
        args.log,
        ["tilt_deg", "normal_n", "axial_n"],
        optional=["airspeed_m_s", "pressure_pa", "temperature_k"],
        min_rows=1,
    )
    airspeed = _per_row(cols, "airspeed_m_s", args.airspeed_m_s, "--airspeed-m-s")
    if "pressure_pa" in cols and "temperature_k" in cols:
        density = wind_tunnel.air_density(cols["pressure_pa"], cols["temperature_k"])
    else:
        density = _density(args, default=float(wind_tunnel.isa_density(0.0)))
    if args.diameter_m is not None:
        area = wind_tunnel.reference_area(args.diameter_m)
    else:
        area = args.reference_area_m2
    tilt = np.radians(cols["tilt_deg"])
    red = wind_tunnel.reduce_wind_tunnel(
        cols["normal_n"], cols["axial_n"], tilt, airspeed, density, area
    )
    if args.output:
        write_log(
            args.output,
            {
                "tilt_deg": cols["tilt_deg"],
                "lift_n": red.lift_n,
                "drag_n": red.drag_n,
                "cl": red.cl,
                "cd": red.cd,
                "cn": red.cn,
                "ca": red.ca,
                "dynamic_pressure_pa": red.dynamic_pressure_pa,
            },
            [f"reduced by {PROG} wind-tunnel from {args.log} (eqs. 27-29), S = {area:.6g} m^2"],
        )
    tilts, means, stds, counts = wind_tunnel.summarize_by_tilt(tilt, red.cl, red.cd)
    lines = [f"S = {area:.6g} m^2", "tilt_deg  samples  CL  CL_std  CD  CD_std"]
    table = []
    for k in range(tilts.size):
        lines.append(
            f"{math.degrees(tilts[k]):8.3f}  {counts[k]:7d}  {means[0, k]:.4f}  "
            f"{stds[0, k]:.4f}  {means[1, k]:.4f}  {stds[1, k]:.4f}"
        )
        table.append(
            {
                "tilt_deg": math.degrees(tilts[k]),
                "samples": int(counts[k]),
                "cl": means[0, k],
                "cl_std": stds[0, k],
                "cd": means[1, k],
                "cd_std": stds[1, k],
            }
        )
    if args.output:
        lines.append(f"wrote {args.output}")
    _emit(args, {"reference_area_m2": area, "by_tilt": table}, lines)


def example(args, command: str) -> None:
    """Write the SYNTHETIC example logs."""
    del command
    paths = examples.write_example_logs(args.directory, seed=args.seed)
    lines = [f"wrote SYNTHETIC example logs to {args.directory}:"]
    lines += [f"  {path}" for path in paths.values()]
    _emit(args, {name: str(path) for name, path in paths.items()}, lines)
