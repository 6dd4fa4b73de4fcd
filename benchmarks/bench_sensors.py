"""Sensors + AHRS cost per control step: ``SensorSuite.measure`` then ``AttitudeEstimator.update``.

Default configurations (every noise source on), N vehicles in varied attitudes, inputs as the
env passes them (the simulator's state, specific force, angular acceleration, wind). Prints, for
N = 1 and N = 4096, the min / median over several timed runs of the time per control step for
measure, update and both, and the cost per vehicle-step. Batches of ``PARALLEL_MIN_VEHICLES``
or more use the multi-threaded kernels (as the simulator does); the last rows run N = 4096
through the serial kernels, the per-vehicle cost of one core (steadier than the threaded figures
on a shared machine, and what a fused per-vehicle kernel would pay).

Usage:
    python benchmarks/bench_sensors.py [--runs 5] [--steps 2000]

``report()`` is what ``benchmarks/speed.py`` calls.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

SIZES = (1, 4096)


def _setup(num_vehicles: int, serial: bool = False):
    from scipy.spatial.transform import Rotation

    from tvc_gym.physics import state as sx
    from tvc_gym.physics.sensing import estimator as estimator_module
    from tvc_gym.physics.sensing import suite as sensors_module

    parallel = False if serial else None  # serial: the drivers' serial loops at any N
    suite = sensors_module.SensorSuite(None, num_vehicles, 0.01, parallel=parallel)
    suite.reset(list(range(num_vehicles)))
    estimator = estimator_module.AttitudeEstimator(None, num_vehicles, parallel=parallel)
    estimator.reset()
    rot = Rotation.random(num_vehicles, random_state=0)
    state = np.zeros((num_vehicles, sx.NX))
    state[:, sx.Q_BODY_TO_NED] = rot.as_quat(scalar_first=True)
    state[:, sx.OMEGA_BODY] = 0.1
    state[:, sx.POS_D] = -100.0
    state[:, sx.VEL_U] = 12.0
    force = rot.inv().apply([0.0, 0.0, -9.80665])
    zeros = np.zeros((num_vehicles, 3))
    return suite, estimator, (state, force, zeros, zeros)


def time_steps(
    num_vehicles: int, steps: int, runs: int, serial: bool = False
) -> dict[str, list[float]]:
    """Seconds per control step of ``runs`` timed runs (after one warm-up run)."""
    suite, estimator, inputs = _setup(num_vehicles, serial)
    timings: dict[str, list[float]] = {"measure": [], "update": [], "both": []}
    for run in range(runs + 1):
        measure_s = update_s = 0.0
        for k in range(steps):
            t0 = time.perf_counter()
            readings = suite.measure(0.01 * k, *inputs)
            t1 = time.perf_counter()
            estimator.update(readings, 0.01)
            t2 = time.perf_counter()
            measure_s += t1 - t0
            update_s += t2 - t1
        if run > 0:  # run 0 compiles and warms the caches
            timings["measure"].append(measure_s / steps)
            timings["update"].append(update_s / steps)
            timings["both"].append((measure_s + update_s) / steps)
    return timings


def report(runs: int = 5, steps: int | None = None) -> None:
    """Print the cost per control step of measure + update at N = 1 and N = 4096."""
    print("sensors + AHRS per control step (SensorSuite.measure + AttitudeEstimator.update)")
    print(f"{'N':>6} {'kernels':>8} {'part':>8} {'min us':>10} {'median us':>10} "
          f"{'ns/vehicle':>11}")  # fmt: skip
    from tvc_gym.physics.jit import PARALLEL_MIN_VEHICLES

    for n, serial in [(n, False) for n in SIZES] + [(SIZES[-1], True)]:
        count = steps if steps is not None else (2000 if n == 1 else 100)
        timings = time_steps(n, count, runs, serial)
        kind = "serial" if serial or n < PARALLEL_MIN_VEHICLES else "threaded"
        for part in ("measure", "update", "both"):
            lo = min(timings[part]) * 1e6
            mid = statistics.median(timings[part]) * 1e6
            print(f"{n:>6} {kind:>8} {part:>8} {lo:>10.1f} {mid:>10.1f} {1e3 * mid / n:>11.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--steps", type=int, default=None, help="steps per run (default: auto)")
    args = parser.parse_args()
    report(args.runs, args.steps)


if __name__ == "__main__":
    main()
