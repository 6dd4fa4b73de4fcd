"""Policy export (issue 24): ONNX and C against ``load_policy``, flown by evaluate, bad input."""

from __future__ import annotations

import json
import shutil
import subprocess

import gymnasium as gym
import numpy as np
import pytest
import yaml

import tvc_gym  # noqa: F401  (registers the ids)
from tests.scripts._scripts import load_script
from tvc_gym.agents.cli import evaluate, train
from tvc_gym.agents.export import C_HEADER, SPEC_FILE, extract_policy, spec_path_of
from tvc_gym.agents.exported import CPolicy, OnnxPolicy, compile_c_policy, load_exported
from tvc_gym.agents.policy import load_policy

ATTITUDE = "models/ppo_attitude_track/model.zip"
HOVER = "models/ppo_hover_track/model.zip"
TOL = 1e-5  # issue 24: ONNX vs load_policy and C vs ONNX, max |action difference|

export_main = load_script("export").main


def _export(model, out):
    onnx_path, c_dir = out / "policy.onnx", out / "c"
    assert export_main([str(model), "--onnx", str(onnx_path), "--c", str(c_dir)]) == 0
    return onnx_path, c_dir


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = {}
    for name, model in (("attitude", ATTITUDE), ("hover", HOVER)):
        out[name] = _export(model, tmp_path_factory.mktemp(name))
    return out


def _fly_all(model, onnx_path, c_dir, env_id, overrides, num_envs, steps, seed):
    """Roll ``load_policy`` in ``env_id`` and feed the same observations to ONNX and C.

    Returns the max |difference| zip-ONNX, C-ONNX, the largest state difference and the count.
    """
    env = gym.make_vec(env_id, num_envs=num_envs, overrides=overrides)
    reference = load_policy(model, env)
    onnx_policy, c_policy = load_exported(onnx_path, env), load_exported(c_dir, env)
    assert isinstance(onnx_policy, OnnxPolicy) and isinstance(c_policy, CPolicy)
    obs, info = env.reset(seed=seed)
    for policy in (reference, onnx_policy, c_policy):
        policy.reset(num_envs, info)
    zip_onnx = c_onnx = state = 0.0
    for _ in range(steps):
        action = reference.act(obs, info)
        a_onnx, a_c = onnx_policy.act(obs, info), c_policy.act(obs, info)
        zip_onnx = max(zip_onnx, float(np.abs(action - a_onnx).max()))
        c_onnx = max(c_onnx, float(np.abs(a_c - a_onnx).max()))
        if reference.integrator is not None:
            value = reference.integrator.value
            state = max(state, float(np.abs(onnx_policy.state - value).max()))
            state = max(state, float(np.abs(c_policy.state - value).max()))
        obs, _, _, _, info = env.step(action)
    env.close()
    return zip_onnx, c_onnx, state, num_envs * steps


@pytest.mark.parametrize(
    ("name", "model", "env_id"),
    [("attitude", ATTITUDE, "TvcGym/AttitudeTracking-v0"), ("hover", HOVER, "TvcGym/Hover-v0")],
)
def test_onnx_and_c_match_load_policy_on_eval_rollouts(exported, name, model, env_id):
    onnx_path, c_dir = exported[name]
    zip_onnx, c_onnx, state, count = _fly_all(
        model, onnx_path, c_dir, env_id, {"randomization": "eval"}, 16, 640, seed=11
    )
    assert count >= 10_000
    assert zip_onnx <= TOL and c_onnx <= TOL
    assert state == 0.0  # the integral: the same float64 arithmetic as augment.Integrator


def test_onnx_graph_io_and_spec(exported):
    import onnx

    onnx_path, c_dir = exported["attitude"]
    proto = onnx.load(onnx_path)
    assert [i.name for i in proto.graph.input] == ["obs", "state"]
    assert [o.name for o in proto.graph.output] == ["action", "new_state"]
    assert proto.opset_import[0].version >= 14
    spec = json.loads(spec_path_of(onnx_path).read_text())
    assert spec == json.loads((c_dir / SPEC_FILE).read_text())
    env = gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=1)
    layout = env.unwrapped.observation_layout
    obs = spec["observation"]
    assert obs["size"] == layout.size == 19 and obs["source"] == "estimated"
    assert not obs["needs_privileged_state"]
    assert [(f["name"], tuple(f["slice"])) for f in obs["fields"]] == [
        (n, (s.start, s.stop)) for n, s in layout.slices.items()
    ]
    q = next(f for f in obs["fields"] if f["name"] == "q_body_to_ned")
    assert "scalar first" in q["frame"] and "NED" in q["frame"]
    assert spec["state"]["size"] == 3 and spec["state"]["fields"] == ["attitude_error_rad"]
    assert spec["control_rate_hz"] == pytest.approx(1.0 / env.unwrapped.control_dt_s)
    assert spec["action"]["names"] == ["gimbal_pitch", "gimbal_yaw", "roll", "throttle"]
    assert {"gyro", "accelerometer", "magnetometer", "barometer", "pitot"} <= set(spec["sensors"])
    header = (c_dir / C_HEADER).read_text()
    assert "#define TVC_POLICY_OBS_SIZE 19" in header
    assert "#define TVC_POLICY_STATE_SIZE 3" in header
    for f in obs["fields"]:  # the header's field offsets are the spec's (and the env's) slices
        name = f"TVC_OBS_{f['name'].upper()}"
        assert f"#define {name} {f['slice'][0]} " in header
        assert f"#define {name}_SIZE {f['size']}\n" in header


def test_c_export_is_c99_with_math_h_only_and_a_c_main_reproduces_it(exported, tmp_path):
    """The source includes nothing but math.h and its header; a C program calling it
    (reset, then steps) gives the ctypes agent's actions to the last bit."""
    _, c_dir = exported["attitude"]
    source = (c_dir / "tvc_policy.c").read_text()
    includes = [line for line in source.splitlines() if line.startswith("#include")]
    assert includes == ["#include <math.h>", f'#include "{C_HEADER}"']
    assert "malloc" not in source
    compile_c_policy(c_dir, tmp_path)  # -std=c99 -pedantic -Wall -Wextra -Werror
    rng = np.random.default_rng(0)
    obs = rng.uniform(-0.5, 0.5, size=(5, 19)).astype(np.float32)
    main = tmp_path / "main.c"
    rows = ",\n".join("{" + ", ".join(f"{v!r}f" for v in map(float, row)) + "}" for row in obs)
    main.write_text(
        f'#include <stdio.h>\n#include "{C_HEADER}"\n'
        f"static const float OBS[5][TVC_POLICY_OBS_SIZE] = {{{rows}}};\n"
        "int main(void) { tvc_policy_state s; float a[TVC_POLICY_ACTION_SIZE]; int k, i;\n"
        "  tvc_policy_reset(&s);\n  for (k = 0; k < 5; ++k) { tvc_policy(&s, OBS[k], a);\n"
        '    for (i = 0; i < TVC_POLICY_ACTION_SIZE; ++i) printf("%.9g ", a[i]); }\n'
        "  return 0; }\n"
    )
    exe = tmp_path / "main"
    cc = shutil.which("cc") or shutil.which("gcc")
    subprocess.run(
        [cc, "-std=c99", "-O2", "-I", str(c_dir), str(main), str(c_dir / "tvc_policy.c"),
         "-o", str(exe), "-lm"], check=True,
    )  # fmt: skip
    printed = np.array(subprocess.run([str(exe)], capture_output=True, text=True, check=True)
                       .stdout.split(), dtype=np.float32).reshape(5, -1)  # fmt: skip
    policy = CPolicy(c_dir)
    policy.reset(1)
    expected = np.concatenate([policy.act(row[None, :]) for row in obs])
    np.testing.assert_array_equal(printed, expected.astype(np.float32))


def test_evaluate_flies_the_exports_like_the_zip_on_the_default_suite(exported, tmp_path):
    onnx_path, c_dir = exported["attitude"]
    doc = tmp_path / "r.json"
    args = ["--suite", "configs/benchmark/default.yaml", "--agents", f"zip={ATTITUDE}",
            f"onnx={onnx_path}", f"c={c_dir}", "--json", str(doc), "--quiet"]  # fmt: skip
    assert evaluate(args) == 0
    rows = {(r["agent"], r["scenario"]): r for r in json.loads(doc.read_text())["results"]}
    scenarios = {s for _, s in rows}
    assert scenarios == {"nominal", "eval_moderate"}
    for scenario in scenarios:
        base = rows[("zip", scenario)]
        for agent in ("onnx", "c"):
            row = rows[(agent, scenario)]
            assert row["failure_rate"] == base["failure_rate"]
            assert row["failure_reasons"] == base["failure_reasons"]
            assert abs(row["rms_attitude_error_deg"] - base["rms_attitude_error_deg"]) <= 1e-3


SAC_TRUE_SUBSET = {
    "algorithm": "sac", "total_steps": 256, "seed": 2,
    "env": {"id": "TvcGym/AttitudeTracking-v0", "num_envs": 2, "overrides": {
        "observation": {"source": "true", "fields": [
            "attitude_error_rad", "omega_body_rad_s", "q_body_to_ned", "reference_rad",
            "airspeed_error_m_s", "altitude_error_m"]}}},
    "policy": {"net_arch": [16, 16], "activation": "relu"},
    "hyperparameters": {"learning_starts": 64, "batch_size": 32},
    "evaluation": {"every_steps": 128, "episodes": 1, "seed": 9},
    "checkpoints": {"every_steps": 0},
}  # fmt: skip

PPO_PRIVILEGED_GATED = {
    "algorithm": "ppo", "total_steps": 1024, "seed": 1,
    "env": {"id": "TvcGym/AttitudeTracking-v0", "num_envs": 8,
            "overrides": {"randomization": "eval",
                          "sensors": {"imu": {"gyro": {"rate_hz": 50.0, "latency_samples": 1}}}}},
    "policy": {"net_arch": [16], "critic": "privileged"},
    "augment": {"integral_fields": ["attitude_error_rad"], "integral_clip": 0.2,
                "integral_gate": 0.05},
    "hyperparameters": {"n_steps": 64, "batch_size": 256, "n_epochs": 1},
    "evaluation": {"every_steps": 512, "episodes": 2, "seed": 9},
    "checkpoints": {"every_steps": 0},
}  # fmt: skip


def _model_dir(tmp_path, recipe):
    run = tmp_path / "run"
    path = tmp_path / "recipe.yaml"
    path.write_text(yaml.safe_dump(recipe))
    assert train(["--config", str(path), "--out", str(run), "--no-progress"]) == 0
    return run / "best" / "model.zip"


def test_sac_on_a_field_subset_of_the_true_source_exports(tmp_path):
    model = _model_dir(tmp_path, SAC_TRUE_SUBSET)
    onnx_path, c_dir = _export(model, tmp_path / "out")
    spec = json.loads(spec_path_of(onnx_path).read_text())
    obs = spec["observation"]
    assert obs["source"] == "true" and obs["needs_privileged_state"]
    env = gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=1, overrides={
        "observation": {"source": "true"}})  # fmt: skip
    assert obs["size"] == env.unwrapped.observation_layout.size > 15  # the env's whole layout
    used = {f["name"] for f in obs["fields"] if f["used_by_policy"]}
    assert used == set(SAC_TRUE_SUBSET["env"]["overrides"]["observation"]["fields"])
    assert spec["state"]["size"] == 0 and spec["algorithm"] == "sac"
    zip_onnx, c_onnx, _, _ = _fly_all(
        model, onnx_path, c_dir, "TvcGym/AttitudeTracking-v0",
        {"observation": {"source": "true"}, "randomization": "eval"}, 4, 200, seed=3,
    )  # fmt: skip
    assert zip_onnx <= TOL and c_onnx <= TOL


def test_privileged_critic_and_gated_integral_export(tmp_path):
    model = _model_dir(tmp_path, PPO_PRIVILEGED_GATED)
    graph = extract_policy(model)
    assert graph.integral_gate == 0.05 and graph.state_size == 3
    onnx_path, c_dir = _export(model, tmp_path / "out")
    gyro = json.loads(spec_path_of(onnx_path).read_text())["sensors"]["gyro"]
    assert gyro == {"rate_hz": 50.0, "latency_samples": 1, "latency_s": 0.02}  # the recipe's
    zip_onnx, c_onnx, state, _ = _fly_all(
        model, onnx_path, c_dir, "TvcGym/AttitudeTracking-v0", {"randomization": "eval"}, 8,
        300, seed=4,
    )  # fmt: skip
    assert zip_onnx <= TOL and c_onnx <= TOL and state == 0.0


def _copy_model(src, dst, *names):
    dst.mkdir()
    for name in names:
        shutil.copy(f"{src}/{name}", dst / name)
    return dst / "model.zip"


def test_bad_input_is_an_error_naming_the_file(tmp_path, capsys):
    def run(model):
        out = tmp_path / "o.onnx"
        code = export_main([str(model), "--onnx", str(out)])
        assert not out.exists()  # nothing half-written
        return code, capsys.readouterr().err

    not_a_model = tmp_path / "junk" / "model.zip"
    not_a_model.parent.mkdir()
    not_a_model.write_text("not a zip")
    code, err = run(not_a_model)
    assert code == 2 and str(not_a_model) in err and "not a stable-baselines3 model" in err

    folder = "models/ppo_attitude_track"
    no_stats = _copy_model(folder, tmp_path / "nostats", "model.zip", "model.json")
    code, err = run(no_stats)
    assert code == 2 and str(no_stats.with_name("vecnormalize.pkl")) in err and "missing" in err

    unknown = _copy_model(folder, tmp_path / "a2c", "model.zip", "vecnormalize.pkl", "model.json")
    meta = json.loads(unknown.with_name("model.json").read_text())
    unknown.with_name("model.json").write_text(json.dumps({**meta, "algorithm": "a2c"}))
    code, err = run(unknown)
    assert code == 2 and str(unknown.with_name("model.json")) in err and "'a2c'" in err

    code, err = run(tmp_path / "missing.zip")
    assert code == 2 and "missing.zip" in err and "not found" in err


def test_evaluate_rejects_what_is_not_an_export(tmp_path, capsys):
    empty = tmp_path / "empty_dir"
    empty.mkdir()
    junk = tmp_path / "junk.onnx"
    junk.write_bytes(b"not onnx")
    for path in (empty, junk):
        assert evaluate(["--agents", f"x={path}", "--episodes", "1", "--quiet"]) == 2
        assert str(path) in capsys.readouterr().err
