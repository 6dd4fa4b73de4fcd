"""Export a saved SB3 model to ONNX and to dependency-free C99, with its observation spec.

``tvc-export MODEL.zip --onnx OUT.onnx [--c DIR]`` (``scripts/export.py``; ``docs/deployment.md``)
reads the model folder the way ``tvc_gym.agents.policy.load_policy`` does and folds everything
between the env's raw float32 observation and the env action into one computation:

1. the model's fields picked by name from the env's layout (``model.json``'s ``observation``);
2. the observed error integral of ``model.json``'s ``augment`` (``tvc_gym.training.augment``):
   ``I_k = clip(I_k-1 + g(e_k) dt, -clip, clip)``, the state of the policy (float64, zeroed at
   the start of every episode); the product ``g(e) dt`` in float32, the sum in float64, as
   ``Integrator.advanced`` computes it;
3. the ``VecNormalize`` statistics, ``clip((x - mean) / sqrt(var + eps), -c, c)`` in float64;
4. the actor network in float32 (the privileged block of an asymmetric critic is not read by the
   actor and is left out) and its deterministic action: the Gaussian mean clipped to the action
   space (PPO), or ``tanh`` and the action space's rescaling (SAC, TD3, squashed PPO); then
   clipped to [-1, 1] like ``PolicyController.act``.

The exported policy is therefore *stateful* when the model observes an integral. The ONNX graph
has inputs ``obs`` (N, D) float32 and ``state`` (N, S) float64 and outputs ``action`` (N, A)
float32 and ``new_state`` (N, S) float64 (no ``state`` / ``new_state`` when S = 0). The C export
has ``tvc_policy_reset(&state)`` and ``tvc_policy(&state, obs, action)``, a departure from the
stateless ``tvc_policy(obs, action)`` of issue 24: a hidden static state would make the
function non-reentrant and impossible to reset at an episode (or flight) start.

One extraction (``PolicyGraph``) feeds both emitters; the tests compare each against
``load_policy`` and against each other.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "ExportError",
    "PolicyGraph",
    "extract_policy",
    "main",
    "observation_spec",
    "write_c",
    "write_onnx",
]

ONNX_OPSET = 17
"""ONNX opset of the export (SB3's guide asks for >= 14)."""

SPEC_FILE = "observation_spec.json"
"""Name of the observation spec in a C export directory (beside ``OUT.onnx``: ``OUT.spec.json``)."""

C_SOURCE, C_HEADER = "tvc_policy.c", "tvc_policy.h"

_FRAMES = {
    "attitude_error_rad": "body (rotation vector of q_ref^-1 (x) q: roll, pitch, yaw about body"
    " x, y, z)",
    "omega_body_rad_s": "body FRD",
    "q_body_to_ned": "body to NED, scalar first (w, x, y, z)",
    "euler_rad": "ZYX Euler angles of body relative to NED (roll, pitch, yaw)",
    "reference_rad": "offsets (roll, pitch, yaw) from the task's base attitude",
    "airspeed_m_s": "scalar",
    "airspeed_error_m_s": "scalar",
    "altitude_error_m": "scalar (up positive)",
    "position_error_ned_m": "NED",
    "velocity_ned_m_s": "NED",
    "alpha_rad": "scalar (wind axes)",
    "beta_rad": "scalar (wind axes)",
    "gyro_rad_s": "sensor (body FRD)",
    "accel_m_s2": "sensor (body FRD)",
    "mag": "sensor (body FRD)",
    "previous_action": "env action units ([-1, 1])",
}


class ExportError(ValueError):
    """A model that cannot be exported; the message names the file."""


@dataclass
class PolicyGraph:
    """Everything between the env observation and the env action, as plain arrays.

    Attributes:
        obs_size: Width D of the env observation (the export's input).
        columns: The model's columns of it (int64).
        integral_columns: Columns of the integrated error, within the model's fields.
        integral_dt: ``dt`` of the integral [s]; ``integral_clip`` its bound; ``integral_gate``
            the conditional-integration bound (None: off).
        mean, std: Normalization of the actor's input ``[fields, integral]`` (float64, std
            ``sqrt(var + eps)``); None: no normalization. ``norm_clip`` its clip.
        layers: ``(weight (out, in) float32, bias float32, activation)``; activation ``tanh``,
            ``relu`` or ``none``.
        squash: ``tanh`` on the last layer's output, then rescaled from [-1, 1] to
            [``low``, ``high``]; else clipped to it.
    """

    obs_size: int
    columns: np.ndarray
    integral_columns: np.ndarray
    integral_dt: float
    integral_clip: float
    integral_gate: float | None
    mean: np.ndarray | None
    std: np.ndarray | None
    norm_clip: float
    layers: list[tuple[np.ndarray, np.ndarray, str]]
    squash: bool
    low: np.ndarray
    high: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def state_size(self) -> int:
        """Width S of the policy state (the integral)."""
        return int(self.integral_columns.size)

    @property
    def action_size(self) -> int:
        """Width A of the action."""
        return int(self.layers[-1][1].size)


def _activation(module: Any, path: Path) -> str:
    from torch import nn

    if isinstance(module, nn.Tanh):
        return "tanh"
    if isinstance(module, nn.ReLU):
        return "relu"
    raise ExportError(f"{path}: activation {type(module).__name__} is not exportable (Tanh, ReLU)")


def _mlp_layers(modules: Sequence[Any], path: Path) -> list[tuple[np.ndarray, np.ndarray, str]]:
    """``[(W, b, activation)]`` of a sequence of Linear and activation modules."""
    from torch import nn

    layers: list[tuple[np.ndarray, np.ndarray, str]] = []
    for module in modules:
        if isinstance(module, nn.Linear):
            weight = module.weight.detach().cpu().numpy().astype(np.float32)
            bias = module.bias.detach().cpu().numpy().astype(np.float32)
            layers.append((weight, bias, "none"))
        elif isinstance(module, nn.Identity | nn.Flatten):
            continue
        else:
            if not layers or layers[-1][2] != "none":
                raise ExportError(f"{path}: unexpected {type(module).__name__} in the actor")
            weight, bias, _ = layers[-1]
            layers[-1] = (weight, bias, _activation(module, path))
    return layers


def _actor(model: Any, algorithm: str, path: Path) -> tuple[list, bool]:
    """The actor's layers and whether its output is squashed (module docstring, step 4)."""
    from stable_baselines3.common.torch_layers import FlattenExtractor

    policy = model.policy
    if algorithm == "ppo":
        if not isinstance(policy.pi_features_extractor, FlattenExtractor):
            raise ExportError(f"{path}: only MLP policies on flat observations are exportable")
        layers = _mlp_layers(list(policy.mlp_extractor.policy_net), path)
        layers += _mlp_layers([policy.action_net], path)
        return layers, bool(policy.squash_output)
    actor = policy.actor
    if not isinstance(actor.features_extractor, FlattenExtractor):
        raise ExportError(f"{path}: only MLP policies on flat observations are exportable")
    if algorithm == "sac":
        layers = _mlp_layers(list(actor.latent_pi), path) + _mlp_layers([actor.mu], path)
        return layers, True
    modules = list(actor.mu)
    from torch import nn

    if not modules or not isinstance(modules[-1], nn.Tanh):
        raise ExportError(f"{path}: a TD3 actor ending in Tanh expected")
    return _mlp_layers(modules[:-1], path), True


def _sensor_overrides(path: Path) -> dict[str, Any]:
    """The ``sensors`` / ``estimator`` overrides of the recipe beside the model (``config.yaml``).

    So the spec records the sensors the policy was trained with; {} without a recipe.
    """
    recipe = path.with_name("config.yaml")  # a model folder (models/<name>/)
    if not recipe.is_file():  # a run's best/ or final/ (run.json and config.yaml one up)
        recipe = path.parent.parent / "config.yaml"
        if not (recipe.is_file() and recipe.with_name("run.json").is_file()):
            return {}
    import yaml

    try:
        data = yaml.safe_load(recipe.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ExportError(f"{recipe}: not readable YAML: {exc}") from exc
    env = data.get("env") if isinstance(data, dict) else None
    overrides = (env or {}).get("overrides") or {} if isinstance(env, dict) else {}
    return {k: overrides[k] for k in ("sensors", "estimator") if k in overrides}


def _load_env(env_id: str, path: Path, source: str | None = None) -> Any:
    """The model's env (one row) through ``source`` (None: its default), the recipe's sensors."""
    import gymnasium as gym

    import tvc_gym  # noqa: F401  (registers the envs)

    overrides: dict[str, Any] = {"observation": {"source": source}} if source else {}
    overrides.update(_sensor_overrides(path))
    try:
        return gym.make_vec(env_id, num_envs=1, overrides=overrides)
    except Exception as exc:  # an env id this package does not know
        raise ExportError(f"{path}: cannot make the model's env {env_id!r}: {exc}") from exc


def _source(meta: dict[str, Any]) -> str | None:
    record = meta.get("observation")
    return record.get("source") if isinstance(record, dict) else None


def extract_policy(model_path: str | Path, env: Any | None = None) -> PolicyGraph:
    """Read ``model_path`` (with its ``vecnormalize.pkl`` and ``model.json``) as a ``PolicyGraph``.

    Args:
        model_path: An SB3 ``.zip`` saved by ``scripts/train.py``.
        env: The env whose observation is the export's input (default: ``model.json``'s env).

    Raises:
        ExportError: Naming the file: not a model, no ``vecnormalize.pkl`` for a model that was
            trained with normalization, an unknown algorithm, a non-exportable network.
    """
    from tvc_gym.agents.policy import METADATA_FILE, detect_algorithm, load_policy

    path = Path(model_path)
    if not path.is_file():
        raise ExportError(f"model file {str(path)!r} not found")
    meta_path = path.with_name(METADATA_FILE)
    try:
        meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {}
    except (OSError, json.JSONDecodeError) as exc:
        raise ExportError(f"{meta_path}: not a readable model.json: {exc}") from exc
    algorithm = meta.get("algorithm")
    if algorithm is not None and algorithm not in ("ppo", "sac", "td3"):
        raise ExportError(f"{meta_path}: unknown algorithm {algorithm!r} (ppo, sac, td3)")
    try:
        algorithm = detect_algorithm(path)
    except ValueError as exc:
        raise ExportError(str(exc)) from exc
    from tvc_gym.agents.policy import normalization_path

    stats = normalization_path(path)
    if meta.get("normalization", {}).get("observations") and not stats.is_file():
        raise ExportError(f"{stats}: missing (the model {path} was trained with normalization)")
    if env is None:
        if "env" not in meta:
            raise ExportError(f"{meta_path}: no 'env' to export the observation of")
        env = _load_env(meta["env"], path, _source(meta))
    try:
        policy = load_policy(path, env)
    except (ValueError, KeyError, OSError) as exc:
        raise ExportError(f"{path}: {exc}") from exc
    except Exception as exc:  # pickle and zip errors of a damaged file
        raise ExportError(f"{path}: cannot be loaded: {type(exc).__name__}: {exc}") from exc
    obs_size = int(env.single_observation_space.shape[0])
    columns = np.arange(obs_size) if policy.columns is None else np.asarray(policy.columns)
    integ = policy.integrator
    width = columns.size + (integ.size if integ is not None else 0)
    mean = std = None
    norm_clip = np.inf
    normalizer = policy.normalizer
    if normalizer is not None and normalizer.norm_obs:
        rms = normalizer.obs_rms
        if not hasattr(rms, "mean"):
            raise ExportError(f"{stats}: dict observations are not exportable")
        mean = np.asarray(rms.mean, dtype=np.float64)[:width]
        std = np.sqrt(np.asarray(rms.var, dtype=np.float64) + normalizer.epsilon)[:width]
        norm_clip = float(normalizer.clip_obs)
    layers, squash = _actor(policy.policy, algorithm, path)
    if layers[0][0].shape[1] != width:
        raise ExportError(
            f"{path}: the actor reads {layers[0][0].shape[1]} inputs, the export gives {width}"
        )
    space = policy.policy.action_space
    return PolicyGraph(
        obs_size=obs_size,
        columns=columns.astype(np.int64),
        integral_columns=(
            np.zeros(0, np.int64) if integ is None else integ.columns.astype(np.int64)
        ),
        integral_dt=0.0 if integ is None else float(integ.spec.dt),
        integral_clip=0.0 if integ is None else float(integ.spec.clip),
        integral_gate=None if integ is None else integ.spec.gate,
        mean=mean,
        std=std,
        norm_clip=norm_clip,
        layers=layers,
        squash=squash,
        low=np.asarray(space.low, dtype=np.float32),
        high=np.asarray(space.high, dtype=np.float32),
        meta={"model": str(path), "algorithm": algorithm, **meta},
    )


# -- observation spec -------------------------------------------------------------------------


def _sensor_record(config: Any, control_rate_hz: float) -> dict[str, Any]:
    sensors = config.sensors
    out: dict[str, Any] = {}
    for name, sensor in (
        ("gyro", sensors.imu.gyro), ("accelerometer", sensors.imu.accel),
        ("magnetometer", sensors.magnetometer), ("barometer", sensors.barometer),
        ("pitot", sensors.pitot),
    ):  # fmt: skip
        rate = sensor.rate_hz if sensor.rate_hz is not None else control_rate_hz
        out[name] = {
            "rate_hz": rate,
            "latency_samples": sensor.latency_samples,
            "latency_s": sensor.latency_samples / rate,
        }
    return out


def observation_spec(graph: PolicyGraph, env: Any) -> dict[str, Any]:
    """The JSON spec of the export's input and output (``docs/deployment.md``)."""
    from tvc_gym.envs.layout import ACTION_NAMES, feature_spec

    inner = getattr(env, "unwrapped", env)
    layout, config = inner.observation_layout, inner.config
    source = config.observation.source
    control_dt = float(inner.control_dt_s)
    fields = []
    for name, sl in layout.slices.items():
        unit = "-" if name == "previous_action" else feature_spec(name).unit
        fields.append({
            "name": name, "slice": [sl.start, sl.stop], "size": sl.stop - sl.start,
            "unit": unit, "frame": _FRAMES.get(name, ""),
            "used_by_policy": bool(np.isin(np.arange(sl.start, sl.stop), graph.columns).any()),
        })  # fmt: skip
    mode = config.action.mode if hasattr(config, "action") else "tvc"
    names = list(ACTION_NAMES.get(mode, ()))
    spec: dict[str, Any] = {
        "format": "tvc-gym policy export 1",
        "model": graph.meta.get("model"),
        "algorithm": graph.meta.get("algorithm"),
        "env": graph.meta.get("env"),
        "observation": {
            "dtype": "float32",
            "size": graph.obs_size,
            "source": source,
            "needs_privileged_state": source == "true",
            "fields": fields,
            "quaternion": "q_body_to_ned: scalar first (w, x, y, z), rotates body to NED",
            "clipping": "each field clipped to +-its bound by the env (docs/envs.md)",
        },
        "control_rate_hz": 1.0 / control_dt,
        "sensors": _sensor_record(config, 1.0 / control_dt),
        "state": {
            "size": graph.state_size,
            "dtype": "float64",
            "meaning": "integral of the observed fields below [field unit x s], zero at reset",
            "fields": list(graph.meta.get("augment", {}).get("integral", {}).get("fields", [])),
            "dt_s": graph.integral_dt,
            "clip": graph.integral_clip,
            "gate": graph.integral_gate,
        },
        "action": {
            "dtype": "float32",
            "size": graph.action_size,
            "names": names,
            "mode": mode,
            "units": "normalized, [-1, 1] (the env's action; docs/envs.md maps it to deflections"
            " and throttle)",
        },
    }
    return spec


# -- ONNX -------------------------------------------------------------------------------------


def _torch_module(graph: PolicyGraph) -> Any:
    import torch
    from torch import nn

    class Exported(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.register_buffer("columns", torch.as_tensor(graph.columns))
            self.register_buffer("icolumns", torch.as_tensor(graph.integral_columns))
            self.linears = nn.ModuleList()
            for weight, bias, _ in graph.layers:
                linear = nn.Linear(weight.shape[1], weight.shape[0])
                linear.weight.data = torch.as_tensor(weight)
                linear.bias.data = torch.as_tensor(bias)
                self.linears.append(linear)
            if graph.mean is not None:
                self.register_buffer("mean", torch.as_tensor(graph.mean))
                self.register_buffer("std", torch.as_tensor(graph.std))
            self.register_buffer("low", torch.as_tensor(graph.low))
            self.register_buffer("high", torch.as_tensor(graph.high))

        def forward(self, obs: Any, state: Any | None = None) -> Any:
            x = obs[:, self.columns]
            new_state = None
            if graph.state_size:
                e = x[:, self.icolumns]
                if graph.integral_gate is not None:
                    # float32 comparison and product (python scalars), as NumPy's in augment.py
                    e = torch.where(e.abs() <= graph.integral_gate, e, torch.zeros_like(e))
                step = (e * graph.integral_dt).double()
                new_state = torch.clamp(state + step, -graph.integral_clip, graph.integral_clip)
                x = torch.cat([x, new_state.float()], dim=1)
            if graph.mean is not None:
                x = torch.clamp((x.double() - self.mean) / self.std, -graph.norm_clip,
                                graph.norm_clip).float()  # fmt: skip
            h = x
            for linear, (_, _, activation) in zip(self.linears, graph.layers, strict=True):
                h = linear(h)
                if activation == "tanh":
                    h = torch.tanh(h)
                elif activation == "relu":
                    h = torch.relu(h)
            if graph.squash:
                h = self.low + 0.5 * (torch.tanh(h) + 1.0) * (self.high - self.low)
            else:
                h = torch.maximum(torch.minimum(h, self.high), self.low)
            action = torch.clamp(h, -1.0, 1.0)
            return action if new_state is None else (action, new_state)

    return Exported().eval()


def write_onnx(graph: PolicyGraph, out: Path, spec: dict[str, Any]) -> None:
    """Write the ONNX graph (``torch.onnx.export``, TorchScript exporter) with ``spec`` embedded.

    Written to a temporary file in ``out``'s folder and renamed: nothing half-written is left.
    """
    import onnx
    import torch

    module = _torch_module(graph)
    obs = torch.zeros((1, graph.obs_size), dtype=torch.float32)
    args: tuple[Any, ...] = (obs,)
    inputs, outputs = ["obs"], ["action"]
    axes = {"obs": {0: "batch"}, "action": {0: "batch"}}
    if graph.state_size:
        args = (obs, torch.zeros((1, graph.state_size), dtype=torch.float64))
        inputs.append("state")
        outputs.append("new_state")
        axes.update({"state": {0: "batch"}, "new_state": {0: "batch"}})
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".onnx", dir=out.parent)
    os.close(fd)
    try:
        with torch.no_grad(), warnings.catch_warnings():
            # the TorchScript exporter (dynamo=False): the dynamo one needs onnxscript
            warnings.simplefilter("ignore", DeprecationWarning)
            torch.onnx.export(
                module, args, tmp, dynamo=False, input_names=inputs, output_names=outputs,
                dynamic_axes=axes, opset_version=ONNX_OPSET,
            )  # fmt: skip
        proto = onnx.load(tmp)
        entry = proto.metadata_props.add()
        entry.key, entry.value = "tvc_gym_spec", json.dumps(spec)
        onnx.checker.check_model(proto)
        onnx.save(proto, tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 otherwise
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


# -- C ----------------------------------------------------------------------------------------


def _c_array(name: str, values: np.ndarray, ctype: str = "float") -> str:
    flat = np.asarray(values).ravel()
    if ctype == "float":
        items = [f"{float(np.float32(v))!r}f" for v in flat]
    elif ctype == "double":
        items = [repr(float(v)) for v in flat]
    else:
        items = [str(int(v)) for v in flat]
    rows = [", ".join(items[i : i + 6]) for i in range(0, len(items), 6)]
    body = ",\n    ".join(rows) if rows else "0"
    size = max(flat.size, 1)
    return f"static const {ctype} {name}[{size}] = {{\n    {body}\n}};\n"


def _c_field_macros(spec: dict[str, Any]) -> str:
    """``#define TVC_OBS_<FIELD> offset`` and ``..._SIZE`` of every observation field."""
    lines = ["/* Where each field sits in obs (the env's layout, observation_spec.json). */"]
    for f in spec["observation"]["fields"]:
        name = f"TVC_OBS_{f['name'].upper()}"
        unused = "" if f["used_by_policy"] else ", not read by the policy"
        lines.append(f"#define {name} {f['slice'][0]}  /* [{f['unit']}] {f['frame']}{unused} */")
        lines.append(f"#define {name}_SIZE {f['size']}")
    lines.append(f"/* The action ({spec['action']['units']}). */")
    for k, name in enumerate(spec["action"]["names"]):
        lines.append(f"#define TVC_ACTION_{name.upper()} {k}")
    return "\n".join(lines) + "\n"


def _c_source(graph: PolicyGraph, spec: dict[str, Any]) -> tuple[str, str]:
    """The header and source text."""
    s, d, a = graph.state_size, graph.obs_size, graph.action_size
    n_in = graph.columns.size + s
    fields = _c_field_macros(spec)
    header = f"""/* Generated by tvc-export from {graph.meta.get("model")}: do not edit.
 * Observation spec: {SPEC_FILE} (fields, units, frames, sensors); docs/deployment.md.
 * C99, no allocation, no libc beyond math.h. Not thread-safe per state: one state per vehicle.
 */
#ifndef TVC_POLICY_H
#define TVC_POLICY_H

#define TVC_POLICY_OBS_SIZE {d}     /* float32 env observation (the env's layout) */
#define TVC_POLICY_ACTION_SIZE {a}  /* env action, [-1, 1] */
#define TVC_POLICY_STATE_SIZE {s}   /* integral of the observed error (0: stateless policy) */

{fields}
typedef struct {{
    double integral[TVC_POLICY_STATE_SIZE > 0 ? TVC_POLICY_STATE_SIZE : 1];
}} tvc_policy_state;

/* Zero the state: call at the start of every episode (flight). */
void tvc_policy_reset(tvc_policy_state *state);

/* One control step: action from obs; advances the state. */
void tvc_policy(tvc_policy_state *state, const float *obs, float *action);

#endif
"""
    parts = [
        f"/* Generated by tvc-export from {graph.meta.get('model')}: do not edit. */\n",
        f'#include <math.h>\n#include "{C_HEADER}"\n\n',
        _c_array("COLUMNS", graph.columns, "int"),
    ]
    if s:
        parts.append(_c_array("ICOLUMNS", graph.integral_columns, "int"))
    if graph.mean is not None:
        parts += [_c_array("MEAN", graph.mean, "double"), _c_array("STD", graph.std, "double")]
    width = n_in
    for k, (weight, bias, _) in enumerate(graph.layers):
        parts += [_c_array(f"W{k}", weight), _c_array(f"B{k}", bias)]
        width = max(width, weight.shape[0])
    parts += [_c_array("LOW", graph.low), _c_array("HIGH", graph.high)]
    gated = graph.integral_gate is not None
    body = [
        "\nvoid tvc_policy_reset(tvc_policy_state *state)\n{\n    int i;\n",
        "    for (i = 0; i < (TVC_POLICY_STATE_SIZE > 0 ? TVC_POLICY_STATE_SIZE : 1); ++i)",
        " state->integral[i] = 0.0;\n}\n\n",
        "static void dense(const float *w, const float *b, const float *x, float *y,",
        " int n_out, int n_in, int act)\n{\n    int i, j;\n",
        "    for (i = 0; i < n_out; ++i) {\n        float acc = b[i];\n",
        "        for (j = 0; j < n_in; ++j) acc += w[i * n_in + j] * x[j];\n",
        "        y[i] = act == 1 ? tanhf(acc) : (act == 2 ? (acc > 0.0f ? acc : 0.0f) : acc);\n",
        "    }\n}\n\n",
        "void tvc_policy(tvc_policy_state *state, const float *obs, float *action)\n{\n",
        f"    float buf0[{width}], buf1[{width}];\n    int i;\n",
        f"    for (i = 0; i < {graph.columns.size}; ++i) buf0[i] = obs[COLUMNS[i]];\n",
    ]
    if s:
        gate_f32 = float(np.float32(graph.integral_gate or 0.0))
        dt_f32, bound = float(np.float32(graph.integral_dt)), graph.integral_clip
        body += [
            f"    for (i = 0; i < {s}; ++i) {{\n",
            "        float e = buf0[ICOLUMNS[i]];\n        double v;\n",
            f"        if (!(fabsf(e) <= {gate_f32!r}f)) e = 0.0f;\n" if gated else "",
            f"        v = state->integral[i] + (double)(e * {dt_f32!r}f);\n",
            f"        if (v > {bound!r}) v = {bound!r};\n",
            f"        if (v < -{bound!r}) v = -{bound!r};\n",
            "        state->integral[i] = v;\n",
            f"        buf0[{graph.columns.size} + i] = (float)v;\n",
            "    }\n",
        ]
    else:
        body.append("    (void)state;\n")
    if graph.mean is not None:
        c = graph.norm_clip
        body += [
            f"    for (i = 0; i < {n_in}; ++i) {{\n",
            "        double z = ((double)buf0[i] - MEAN[i]) / STD[i];\n",
            f"        if (z > {c!r}) z = {c!r};\n        if (z < -{c!r}) z = -{c!r};\n",
            "        buf0[i] = (float)z;\n    }\n",
        ]
    src, dst = "buf0", "buf1"
    for k, (weight, _, activation) in enumerate(graph.layers):
        act = {"none": 0, "tanh": 1, "relu": 2}[activation]
        body.append(
            f"    dense(W{k}, B{k}, {src}, {dst}, {weight.shape[0]}, {weight.shape[1]}, {act});\n"
        )
        src, dst = dst, src
    body.append(f"    for (i = 0; i < {a}; ++i) {{\n        float u = {src}[i];\n")
    if graph.squash:
        body.append("        u = LOW[i] + 0.5f * (tanhf(u) + 1.0f) * (HIGH[i] - LOW[i]);\n")
    else:
        body.append("        if (u > HIGH[i]) u = HIGH[i];\n        if (u < LOW[i]) u = LOW[i];\n")
    body.append(
        "        if (u > 1.0f) u = 1.0f;\n        if (u < -1.0f) u = -1.0f;\n"
        "        action[i] = u;\n    }\n}\n"
    )
    return header, "".join(parts + body)


def write_c(graph: PolicyGraph, directory: Path, spec: dict[str, Any]) -> None:
    """Write ``tvc_policy.h``, ``tvc_policy.c``, the spec and a README into ``directory``.

    The files are written beside their final names and renamed.
    """
    directory.mkdir(parents=True, exist_ok=True)
    header, source = _c_source(graph, spec)
    readme = (
        f"# C export of {graph.meta.get('model')}\n\n"
        f"Generated by `tvc-export`. `{C_HEADER}` / `{C_SOURCE}`: C99, weights as `const float`"
        " arrays, no allocation, `math.h` only. The observation the policy reads, its units,"
        f" frames, the quaternion convention and the sensors it was trained with: `{SPEC_FILE}`"
        " (docs/deployment.md shows how to read it from C).\n\n"
        f"    cc -std=c99 -O2 -c {C_SOURCE}\n"
    )
    files = {
        C_HEADER: header, C_SOURCE: source, SPEC_FILE: json.dumps(spec, indent=2) + "\n",
        "README.md": readme,
    }  # fmt: skip
    _write_all(directory, files)


def _write_all(directory: Path, files: dict[str, str]) -> None:
    tmps = {}
    try:
        for name, text in files.items():
            tmp = directory / f".{name}.tmp"
            tmp.write_text(text)
            tmps[name] = tmp
        for name, tmp in tmps.items():
            os.replace(tmp, directory / name)
    finally:
        for tmp in tmps.values():
            if tmp.exists():
                tmp.unlink()


def spec_path_of(onnx_path: Path) -> Path:
    """The spec written beside ``OUT.onnx``: ``OUT.spec.json``."""
    return onnx_path.with_suffix(".spec.json")


# -- command line -----------------------------------------------------------------------------


def main(argv: Sequence[str] | None = None, prog: str | None = "tvc-export") -> int:
    """``tvc-export MODEL.zip --onnx OUT.onnx [--c DIR]``; the exit code (2: bad input)."""
    parser = argparse.ArgumentParser(
        prog=prog,
        description="Export a saved SB3 model (model.zip beside vecnormalize.pkl and model.json)"
        " to ONNX and/or dependency-free C99, with its observation spec (docs/deployment.md).",
    )
    parser.add_argument("model", type=Path, help="path/to/model.zip")
    parser.add_argument("--onnx", type=Path, help="write the ONNX graph here (OUT.onnx)")
    parser.add_argument("--c", type=Path, dest="c_dir", help="write tvc_policy.[ch] into DIR")
    args = parser.parse_args(argv)
    if args.onnx is None and args.c_dir is None:
        parser.error("give --onnx OUT.onnx and/or --c DIR")
    if args.onnx is not None and args.onnx.suffix != ".onnx":
        parser.error(f"--onnx {str(args.onnx)!r}: the file name must end in .onnx")
    try:
        graph = extract_policy(args.model)
        env = _load_env(graph.meta["env"], args.model, _source(graph.meta))
        spec = observation_spec(graph, env)
        env.close()
        if args.onnx is not None:
            write_onnx(graph, args.onnx, spec)
            _write_all(args.onnx.parent, {spec_path_of(args.onnx).name: json.dumps(spec, indent=2)})
            print(f"wrote {args.onnx} and {spec_path_of(args.onnx)}")
        if args.c_dir is not None:
            write_c(graph, args.c_dir, spec)
            names = ", ".join(str(args.c_dir / n) for n in (C_HEADER, C_SOURCE, SPEC_FILE))
            print(f"wrote {names}")
    except ExportError as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
    return 0
