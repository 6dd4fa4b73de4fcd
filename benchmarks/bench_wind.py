"""Cost of the wind per control step, through ``Simulator.step`` with a ``WindField``.

For N = 1 and N = 4096 vehicles in climbing, accelerating flight (so the airspeed and height
change every step and the exact discretization is recomputed every step, no cache hits), prints
the microseconds per batch control step without wind, with steady wind + shear + a gust (no
turbulence), and with each turbulence model, and the extra cost per vehicle step. Then the cold
(empty numba cache) and cached compile + first-call times of the wind kernels, measured in fresh
interpreters, and the sampling rate of ``generate_turbulence``.

Usage:
    python benchmarks/bench_wind.py [--quick]

``report()`` is the entry point for ``benchmarks/speed.py``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np

COMPILE = """
import time, warnings
warnings.simplefilter("ignore")
t0 = time.perf_counter()
import numpy as np
from tvc_gym.config.packing import pack_wind
from tvc_gym.config.wind import parse_wind
from tvc_gym.physics.state import NX, Q0, VEL_U
from tvc_gym.physics.wind.field import WindField, generate_turbulence
t1 = time.perf_counter()
config = parse_wind({"shear": {"w20_m_s": 5.0}, "turbulence": {"model": "dryden"},
                     "gusts": [{"amplitude_m_s": [1, 0, 0], "length_m": [10, 10, 10]}]})
for n in (1, 64):
    field = WindField(pack_wind(config), n, 0.01)
    state = np.zeros((n, NX)); state[:, Q0] = 1.0; state[:, VEL_U] = 10.0
    field.advance(state, np.zeros((n, 3)), np.zeros((n, 3)))
generate_turbulence("dryden", 30.0, 10.0, 1.0, 0.01, "light", 0)
t2 = time.perf_counter()
print(f"{t1 - t0:.3f} {t2 - t1:.3f}")
"""

CASES = (
    ("no wind", None),
    ("steady + shear + gust", {"steady": {"speed_m_s": 3.0}, "shear": {"w20_m_s": 5.0},
                               "gusts": [{"start_s": 0.2, "amplitude_m_s": [1.0, 0.5, 0.2],
                                          "length_m": [20.0, 20.0, 10.0]}]}),
    ("+ dryden", {"steady": {"speed_m_s": 3.0}, "turbulence": {"model": "dryden"}}),
    ("+ von_karman", {"steady": {"speed_m_s": 3.0}, "turbulence": {"model": "von_karman"}}),
    ("+ dryden_discrete", {"steady": {"speed_m_s": 3.0},
                           "turbulence": {"model": "dryden_discrete"}}),
)  # fmt: skip


def time_steps(
    num_vehicles: int, data: dict | None, steps: int, runs: int, serial: bool = False
) -> tuple[list[float], list[float]]:
    """Wall and CPU microseconds per batch control step over ``runs`` timed runs (after a warm-up).

    CPU time (this process, all threads) is robust to other processes taking the cores; wall
    time is what a threaded kernel costs on an idle machine. ``serial`` runs the single-threaded
    kernels of both the simulator and the wind at any N (the per-vehicle compute cost, which
    idle worker threads do not inflate).
    """
    from tvc_gym.config.packing import pack_wind
    from tvc_gym.config.wind import parse_wind
    from tvc_gym.physics.simulator import Simulator
    from tvc_gym.physics.wind.field import WindField
    from tvc_gym.vehicle import load_vehicle

    field = None
    parallel = False if serial else None  # serial: the kernels a batch below the threshold uses
    if data is not None:
        field = WindField(pack_wind(parse_wind(data)), num_vehicles, 0.01, parallel=parallel)
    sim = Simulator(load_vehicle("tvc_av"), num_vehicles, wind=field, parallel=parallel)
    wall, cpu = [], []
    for run in range(runs + 1):
        sim.reset(
            position_ned=(0.0, 0.0, -60.0),
            velocity_body=(15.0, 0.0, 0.0),
            q_body_to_ned=(0.9659258, 0.0, 0.2588190, 0.0),  # 30 deg nose up: climbs, changes V
            throttle=0.8,
        )
        if field is not None:
            field.reset(list(range(num_vehicles)))
        commands = sim.hold_commands()
        commands[:, 0] = np.linspace(-0.02, 0.02, num_vehicles)
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            sim.step(commands)
        t1, c1 = time.perf_counter(), time.process_time()
        if run > 0:
            wall.append((t1 - t0) / steps * 1e6)
            cpu.append((c1 - c0) / steps * 1e6)
    if np.any(sim.diverged):
        raise RuntimeError("benchmark trajectory diverged")
    return wall, cpu


def time_compile(cache_dir: str) -> tuple[float, float]:
    """Import time and compile + first-call time of the wind kernels in a fresh interpreter."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run(
        [sys.executable, "-c", COMPILE], env=env, capture_output=True, text=True, check=True
    )
    t_import, t_first = (float(v) for v in out.stdout.split())
    return t_import, t_first


def report(quick: bool = False, runs: int = 3) -> None:
    """Print the wind's cost per control step and its compile times."""
    warnings.simplefilter("ignore", RuntimeWarning)  # discrete Dryden coarse-step guard
    plan = (
        (1, False, 1000 if quick else 5000),
        (4096, False, 3 if quick else 30),
        (4096, True, 3 if quick else 30),
    )
    print("wind cost per control step (Simulator.step, 5 x 2 ms substeps, tvc_av, climbing)")
    print("medians; 'extra' = the case minus 'no wind', per vehicle step; 4096s: serial kernels")
    print(
        f"{'N':>6} {'case':<24} {'wall us/step':>13} {'extra':>8} {'cpu us/step':>13} {'extra':>8}"
    )
    for n, serial, steps in plan:
        base = None
        label = f"{n}{'s' if serial else ''}"
        for name, data in CASES:
            wall, cpu = time_steps(n, data, steps, runs, serial)
            wall_m, cpu_m = statistics.median(wall), statistics.median(cpu)
            base = (wall_m, cpu_m) if base is None else base
            extra_w = "" if data is None else f"{(wall_m - base[0]) / n:+.3f}"
            extra_c = "" if data is None else f"{(cpu_m - base[1]) / n:+.3f}"
            print(f"{label:>6} {name:<24} {wall_m:>13.1f} {extra_w:>8} {cpu_m:>13.1f} {extra_c:>8}")
    from tvc_gym.physics.wind.field import generate_turbulence

    for model in ("dryden", "von_karman", "dryden_discrete"):
        generate_turbulence(model, 30.0, 15.0, 1.0, 0.01, "light", 0)
        t0 = time.perf_counter()
        generate_turbulence(model, 30.0, 15.0, 1000.0 if quick else 10000.0, 0.01, "light", 0)
        rate = (1e5 if quick else 1e6) / (time.perf_counter() - t0)
        print(f"generate_turbulence {model:<16}: {rate / 1e6:.2f} M samples/s (constant V, h)")
    with tempfile.TemporaryDirectory() as cache_dir:
        cold = time_compile(cache_dir)
        cached = time_compile(cache_dir)
    print(f"wind kernels cold  : import {cold[0]:.2f} s, compile + first calls {cold[1]:.2f} s")
    print(f"wind kernels cached: import {cached[0]:.2f} s, compile + first calls {cached[1]:.2f} s")


def main() -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps (smoke test)")
    parser.add_argument("--runs", type=int, default=3, help="timed runs per case")
    args = parser.parse_args()
    report(quick=args.quick, runs=args.runs)


if __name__ == "__main__":
    main()
