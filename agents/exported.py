"""Fly an exported policy (``tvc_gym.agents.export``): the ONNX graph or the C code as a controller.

``scripts/evaluate.py --agents NAME=OUT.onnx`` runs the graph in ONNX Runtime, ``NAME=DIR`` (a
``tvc-export --c DIR`` directory) compiles ``DIR/tvc_policy.c`` with the system C compiler (``cc``,
or ``$CC``) into a temporary shared library and calls it through ``ctypes``. Both keep the
policy state (the observed error integral) per row and zero it at ``reset``, as
``NormalizedPolicy.reset`` does, so the export is benchmarked on the same seeded episodes as the
``.zip``. Neither runs pickle: the ONNX file and the C source carry only numbers.
"""

from __future__ import annotations

import ctypes
import json
import os
import shutil
import subprocess
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from tvc_gym.agents.export import C_HEADER, C_SOURCE, SPEC_FILE

__all__ = ["CPolicy", "OnnxPolicy", "compile_c_policy", "load_exported"]


def _check_env(spec: Mapping[str, Any], env: Any, path: Path) -> None:
    """The env must observe what the export reads (source, fields, size).

    Raises:
        ValueError: Naming ``path`` and what differs.
    """
    inner = getattr(env, "unwrapped", env)
    observation = spec["observation"]
    fields = [f["name"] for f in observation["fields"]]
    layout, config = getattr(inner, "observation_layout", None), getattr(inner, "config", None)
    if layout is None or config is None:
        return
    have = {"source": config.observation.source, "fields": list(layout.names)}
    want = {"source": observation["source"], "fields": fields}
    if have != want:
        raise ValueError(f"{path}: the export reads {want}, the env observes {have}")


class _ExportedPolicy:
    """Shared state handling: one state row per env, zeroed at ``reset``."""

    def __init__(self, spec: Mapping[str, Any]) -> None:
        self.spec = spec
        self.state_size = int(spec["state"]["size"])
        self.state = np.zeros((0, self.state_size), dtype=np.float64)
        self.num_envs = 0

    def reset(self, num_envs: int, info: Mapping[str, Any] | None = None) -> None:
        """Zero the state of ``num_envs`` rows (a new batch of episodes)."""
        self.num_envs = int(num_envs)
        self.state = np.zeros((self.num_envs, self.state_size), dtype=np.float64)

    def _rows(self, obs: np.ndarray) -> np.ndarray:
        obs = np.ascontiguousarray(obs, dtype=np.float32)
        if self.state.shape[0] != obs.shape[0]:
            self.reset(obs.shape[0])
        return obs


class OnnxPolicy(_ExportedPolicy):
    """``tvc-export --onnx`` graph in ONNX Runtime (CPU, one thread) as a controller."""

    def __init__(self, path: str | Path) -> None:
        import onnxruntime as ort

        path = Path(path)
        options = ort.SessionOptions()
        options.intra_op_num_threads = 1
        options.inter_op_num_threads = 1
        try:
            self.session = ort.InferenceSession(
                str(path), options, providers=["CPUExecutionProvider"]
            )
        except Exception as exc:  # onnxruntime raises its own classes for a bad file
            raise ValueError(f"{path}: not a loadable ONNX model: {exc}") from exc
        meta = self.session.get_modelmeta().custom_metadata_map
        if "tvc_gym_spec" not in meta:
            raise ValueError(f"{path}: not a tvc-export graph (no 'tvc_gym_spec' metadata)")
        super().__init__(json.loads(meta["tvc_gym_spec"]))
        self.path = path

    def act(self, observation: np.ndarray, info: Mapping[str, Any] | None = None) -> np.ndarray:
        """(N, A) actions for (N, D) raw observations; advances the state."""
        obs = self._rows(observation)
        if self.state_size:
            action, self.state = self.session.run(None, {"obs": obs, "state": self.state})
        else:
            (action,) = self.session.run(None, {"obs": obs})
        return np.asarray(action, dtype=np.float64)


def compile_c_policy(directory: str | Path, out_dir: str | Path) -> Path:
    """Compile ``DIR/tvc_policy.c`` into ``out_dir/libtvc_policy.so``; its path.

    ``-std=c99 -O2 -Wall -Werror -pedantic``, no fast-math (the IEEE arithmetic the ONNX graph
    has).

    Raises:
        FileNotFoundError: If the source or the compiler is missing.
        RuntimeError: If the compiler fails (its output in the message).
    """
    directory = Path(directory)
    source = directory / C_SOURCE
    if not source.is_file():
        raise FileNotFoundError(f"{directory}: no {C_SOURCE} (not a tvc-export --c directory)")
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        raise FileNotFoundError("no C compiler (cc, gcc, or $CC) to build the C policy")
    lib = Path(out_dir) / "libtvc_policy.so"
    command = [compiler, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-fPIC",
               "-shared", "-I", str(directory), str(source), "-o", str(lib), "-lm"]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"{source}: {' '.join(command)} failed:\n{done.stderr}")
    return lib


class CPolicy(_ExportedPolicy):
    """A ``tvc-export --c`` directory, compiled and called row by row through ``ctypes``."""

    def __init__(self, directory: str | Path) -> None:
        directory = Path(directory)
        spec_file = directory / SPEC_FILE
        if not spec_file.is_file() or not (directory / C_HEADER).is_file():
            raise ValueError(
                f"{directory}: not a tvc-export --c directory (needs {C_HEADER}, {C_SOURCE}, "
                f"{SPEC_FILE})"
            )
        super().__init__(json.loads(spec_file.read_text()))
        self.path = directory
        self._build = tempfile.TemporaryDirectory(prefix="tvc_policy_")
        lib = compile_c_policy(directory, self._build.name)
        self.lib = ctypes.CDLL(str(lib))
        self.obs_size = int(self.spec["observation"]["size"])
        self.action_size = int(self.spec["action"]["size"])
        f32, f64 = ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_double)
        self.lib.tvc_policy.argtypes = [f64, f32, f32]
        self.lib.tvc_policy.restype = None
        self.lib.tvc_policy_reset.argtypes = [f64]
        self.lib.tvc_policy_reset.restype = None

    def reset(self, num_envs: int, info: Mapping[str, Any] | None = None) -> None:
        """Zero the state of every row with ``tvc_policy_reset``."""
        self.num_envs = int(num_envs)
        self.state = np.zeros((self.num_envs, max(self.state_size, 1)), dtype=np.float64)
        for row in self.state:
            self.lib.tvc_policy_reset(row.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))

    def act(self, observation: np.ndarray, info: Mapping[str, Any] | None = None) -> np.ndarray:
        """(N, A) actions for (N, D) raw observations, one ``tvc_policy`` call per row."""
        obs = np.ascontiguousarray(observation, dtype=np.float32)
        if self.state.shape[0] != obs.shape[0]:
            self.reset(obs.shape[0])
        action = np.zeros((obs.shape[0], self.action_size), dtype=np.float32)
        f32, f64 = ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_double)
        for i in range(obs.shape[0]):
            self.lib.tvc_policy(
                self.state[i].ctypes.data_as(f64), obs[i].ctypes.data_as(f32),
                action[i].ctypes.data_as(f32),
            )  # fmt: skip
        return action.astype(np.float64)


def load_exported(path: str | Path, env: Any | None = None) -> Any:
    """``OUT.onnx`` as an ``OnnxPolicy``, a C export directory as a ``CPolicy``.

    Raises:
        ValueError: For a path that is neither, or an export that does not fit ``env``.
    """
    path = Path(path)
    if path.is_dir():
        policy: Any = CPolicy(path)
    elif path.suffix == ".onnx":
        policy = OnnxPolicy(path)
    else:
        raise ValueError(f"{path}: not an exported policy (OUT.onnx or a tvc-export --c DIR)")
    if env is not None:
        _check_env(policy.spec, env, path)
    return policy
