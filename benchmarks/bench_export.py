"""Latency of one policy inference, one observation: torch (``load_policy``), ONNX Runtime, C.

Exports the model (``tvc_gym.agents.export``) into a temporary folder, then times each path on
the same recorded observations (a rollout of the model with the ``eval`` randomization), one call
per observation, median and P99 in microseconds (``docs/deployment.md``):

- ``torch``: ``NormalizedPolicy.act`` (field selection, integral, VecNormalize, SB3 ``predict``);
- ``onnxruntime``: ``InferenceSession.run`` on the export (one thread);
- ``C (ctypes)``: ``tvc_policy`` through ``ctypes`` (what ``--agents NAME=DIR`` pays);
- ``C (native)``: ``tvc_policy`` timed inside a C program (``clock_gettime``), the cost on the
  flight computer's side of the call, compiled ``-O2``.

    python benchmarks/bench_export.py [--model models/ppo_attitude_track/model.zip] [--calls 5000]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import tvc_gym  # noqa: F401  (registers the env ids)
from tvc_gym.agents.export import extract_policy, observation_spec, write_c, write_onnx
from tvc_gym.agents.exported import CPolicy, OnnxPolicy
from tvc_gym.agents.policy import load_policy

_NATIVE = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "tvc_policy.h"
int main(void) {
    static float obs[%(n)d][TVC_POLICY_OBS_SIZE];
    float a[TVC_POLICY_ACTION_SIZE];
    tvc_policy_state s;
    struct timespec t0, t1;
    int k;
    FILE *f = fopen("%(obs)s", "rb");
    if (!f || fread(obs, sizeof obs, 1, f) != 1) return 1;
    fclose(f);
    tvc_policy_reset(&s);
    for (k = 0; k < %(n)d; ++k) tvc_policy(&s, obs[k], a); /* warm-up */
    tvc_policy_reset(&s);
    for (k = 0; k < %(n)d; ++k) {
        clock_gettime(CLOCK_MONOTONIC, &t0);
        tvc_policy(&s, obs[k], a);
        clock_gettime(CLOCK_MONOTONIC, &t1);
        printf("%%ld\n", (long)((t1.tv_sec - t0.tv_sec) * 1000000000L + (t1.tv_nsec - t0.tv_nsec)));
    }
    return a[0] > 2.0f; /* keep the result live */
}
"""


def _record(model: str, env_id: str, calls: int) -> np.ndarray:
    env = gym.make_vec(env_id, num_envs=1, overrides={"randomization": "eval"})
    policy = load_policy(model, env)
    obs, info = env.reset(seed=0)
    policy.reset(1, info)
    rows = []
    for _ in range(calls):
        rows.append(obs[0].copy())
        obs, _, _, _, info = env.step(policy.act(obs, info))
    env.close()
    return np.asarray(rows, dtype=np.float32)


def _per_call_us(fn, observations: np.ndarray) -> np.ndarray:
    for row in observations[:200]:
        fn(row[None, :])
    out = np.empty(len(observations))
    for k, row in enumerate(observations):
        batch = row[None, :]
        start = time.perf_counter_ns()
        fn(batch)
        out[k] = (time.perf_counter_ns() - start) / 1e3
    return out


def main() -> None:
    """Print the table (markdown)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="models/ppo_attitude_track/model.zip")
    parser.add_argument("--calls", type=int, default=5000)
    args = parser.parse_args()
    graph = extract_policy(args.model)
    env = gym.make_vec(graph.meta["env"], num_envs=1)
    spec = observation_spec(graph, env)
    observations = _record(args.model, graph.meta["env"], args.calls)
    rows: dict[str, np.ndarray] = {}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        write_onnx(graph, out / "policy.onnx", spec)
        write_c(graph, out / "c", spec)
        torch_policy = load_policy(args.model, env)
        torch_policy.reset(1)
        rows["torch (load_policy act)"] = _per_call_us(torch_policy.act, observations)
        onnx_policy = OnnxPolicy(out / "policy.onnx")
        onnx_policy.reset(1)
        rows["onnxruntime (1 thread)"] = _per_call_us(onnx_policy.act, observations)
        c_policy = CPolicy(out / "c")
        c_policy.reset(1)
        rows["C via ctypes"] = _per_call_us(c_policy.act, observations)
        observations.tofile(out / "obs.bin")
        (out / "bench.c").write_text(
            _NATIVE % {"n": len(observations), "obs": str(out / "obs.bin")}
        )
        cc = shutil.which("cc") or shutil.which("gcc")
        exe = out / "bench"
        subprocess.run(
            [cc, "-std=c99", "-O2", "-I", str(out / "c"), str(out / "bench.c"),
             str(out / "c" / "tvc_policy.c"), "-o", str(exe), "-lm"], check=True,
        )  # fmt: skip
        printed = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
        rows["C native (-O2)"] = np.array(printed.split(), dtype=float) / 1e3
    print(f"{args.model}: {len(observations)} calls, one observation each [us]")
    print("| path | median | P99 |\n|---|---|---|")
    for name, values in rows.items():
        print(f"| {name} | {np.median(values):.2f} | {np.percentile(values, 99):.2f} |")


if __name__ == "__main__":
    main()
