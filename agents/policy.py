"""A trained SB3 model (PPO, SAC, TD3) as a batched controller (``tvc_gym.agents.base`` interface).

``scripts/train.py`` saves a model as ``<dir>/model.zip`` with ``<dir>/vecnormalize.pkl`` (the
observation normalization statistics of ``VecNormalize``, frozen at save time) and
``<dir>/model.json`` (algorithm, env id, observation size, the observation source and fields it
was trained on, and ``normalization``: the statistics file it needs and its SHA-256).
``load_policy`` reads all three and returns a ``NormalizedPolicy``
whose ``act`` normalizes the raw env observations exactly as during training, then calls
``predict(deterministic=True)``. A model trained on fewer fields than the env observes (the SAC
recipe leaves out ``previous_action``) is fed its own fields, picked by name from the env's
layout, so every model flies the benchmark's default env.

>>> import gymnasium as gym, tvc_gym
>>> from tvc_gym.agents.policy import load_policy
>>> env = gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=8)
>>> policy = load_policy("models/ppo_attitude/model.zip", env)
>>> obs, info = env.reset(seed=0)
>>> policy.reset(env.num_envs, info)
>>> obs, reward, terminated, truncated, info = env.step(policy.act(obs, info))

In ``scripts/evaluate.py`` a model is given as ``--agents NAME=path/to/model.zip``.

Nothing is flown silently wrong: a damaged ``model.zip`` (CRC check) or ``model.json``, a
statistics file that ``model.json`` names but is missing or whose checksum differs, is an error
naming the file. A ``model.json`` without a ``normalization`` record (files older than the
record) needs ``vecnormalize.pkl`` unless it says ``"normalization": {"file": null}``; a bare SB3
zip without ``model.json`` uses ``vecnormalize.pkl`` if present, raw observations otherwise.
"""

from __future__ import annotations

import json
import pickle
import zipfile
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from tvc_gym.agents.base import PolicyController
from tvc_gym.config.reading import file_sha256

__all__ = [
    "NormalizedPolicy",
    "detect_algorithm",
    "load_policy",
    "normalization_path",
    "read_metadata",
]

NORMALIZATION_FILE = "vecnormalize.pkl"
METADATA_FILE = "model.json"


def normalization_path(model_path: str | Path) -> Path:
    """Where the normalization statistics of ``model_path`` live (next to it)."""
    return Path(model_path).with_name(NORMALIZATION_FILE)


def read_metadata(model_path: str | Path) -> dict[str, Any] | None:
    """The ``model.json`` next to ``model_path`` as a dict, or None if there is none.

    Raises:
        ValueError: Naming the file, if it is not a JSON object.
    """
    meta = Path(model_path).with_name(METADATA_FILE)
    if not meta.is_file():
        return None
    try:
        data = json.loads(meta.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{meta}: damaged model metadata, not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{meta}: damaged model metadata, not a JSON object: {data!r:.80}")
    return data


def detect_algorithm(model_path: str | Path) -> str:
    """``"ppo"``, ``"sac"`` or ``"td3"``: from ``model.json``, else from the zip's saved attributes.

    Raises:
        ValueError: If the file is not an SB3 PPO/SAC/TD3 model, or is damaged.
    """
    path = Path(model_path)
    algorithm = (read_metadata(path) or {}).get("algorithm")
    if algorithm in ("ppo", "sac", "td3"):
        return algorithm
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path} is not a stable-baselines3 model file: {exc}") from exc
    if "policy_delay" in data:
        return "td3"
    if "target_entropy" in data or "ent_coef_optimizer" in data:
        return "sac"
    if "n_epochs" in data or "clip_range" in data:
        return "ppo"
    raise ValueError(f"{path}: cannot tell the algorithm (PPO, SAC, TD3) of this SB3 model")


class NormalizedPolicy(PolicyController):
    """An SB3 policy behind the observation normalization it was trained with.

    Args:
        policy: The SB3 model.
        normalizer: A ``VecNormalize`` (unpickled, no venv) or None for raw observations.
        deterministic: Passed to ``predict``.
    """

    def __init__(
        self, policy: Any, normalizer: Any | None = None, deterministic: bool = True,
        columns: np.ndarray | None = None, integrator: Any | None = None,
        privileged: Any | None = None,
    ) -> None:  # fmt: skip
        super().__init__(policy, deterministic)
        self.normalizer = normalizer
        self.columns = columns
        self.integrator = integrator
        self.privileged = privileged

    def reset(self, num_envs: int, info: Mapping[str, Any] | None = None) -> None:
        """Record N; zero the observed integrals (``model.json``'s ``augment``) if any."""
        super().reset(num_envs, info)
        if self.integrator is not None:
            self.integrator.reset(num_envs)

    def act(self, observation: np.ndarray, info: Mapping[str, Any] | None = None) -> np.ndarray:
        """(N, A) actions in [-1, 1] for raw (N, D) observations.

        Only ``columns`` of them if set; the integral block appended when the model was trained
        with one; a zero privileged block appended for a model trained with a privileged critic
        (its actor never reads it: ``tvc_gym.training.privileged``).
        """
        from tvc_gym.training.augment import policy_inputs

        obs = np.asarray(observation, dtype=np.float32)
        if self.columns is not None:
            obs = obs[:, self.columns]
        obs = policy_inputs(obs, self.integrator, self.privileged, self.normalizer)
        return super().act(obs, info)


def load_policy(model_path: str | Path, env: Any | None = None, device: str = "cpu") -> Any:
    """Load ``model_path`` (and its ``vecnormalize.pkl``) as a controller.

    Args:
        model_path: An SB3 ``.zip`` saved by ``scripts/train.py`` (or any PPO/SAC/TD3 zip).
        env: The env it will drive (checked: observation and action sizes must match).
        device: torch device.

    Raises:
        FileNotFoundError: If the model file does not exist.
        ValueError: If the model does not fit ``env``.
    """
    from stable_baselines3 import PPO, SAC, TD3

    path = Path(model_path)
    if not path.is_file():
        raise FileNotFoundError(f"model file {str(path)!r} not found")
    _check_archive(path)
    algorithm = detect_algorithm(path)
    stats = _normalization_file(path)
    try:
        model = {"ppo": PPO, "sac": SAC, "td3": TD3}[algorithm].load(path, device=device)
    except Exception as exc:  # SB3 and torch raise many types for a damaged file
        raise ValueError(f"{path}: cannot load the {algorithm} model: {exc}") from exc
    normalizer = None
    if stats is not None:
        try:
            with stats.open("rb") as stream:
                normalizer = pickle.load(stream)  # a VecNormalize without its venv
        except (pickle.UnpicklingError, EOFError, AttributeError, ImportError) as exc:
            raise ValueError(f"{stats}: damaged normalization statistics ({exc!r})") from exc
        normalizer.training = False
    columns = None
    integrator = None
    privileged = _model_privileged(path)
    if env is not None:
        columns = _model_columns(path, env)
        obs_shape = tuple(env.single_observation_space.shape)
        if columns is not None:
            obs_shape = (columns.size,)
        integrator = _model_integrator(path, env)
        if integrator is not None:
            obs_shape = (obs_shape[0] + integrator.size,)
        if privileged is not None:
            obs_shape = (obs_shape[0] + privileged.size,)
        act_shape = tuple(env.single_action_space.shape)
        if tuple(model.observation_space.shape) != obs_shape:
            raise ValueError(
                f"{path}: the model observes {model.observation_space.shape}, the env {obs_shape}"
                " (trained on another task or observation layout?)"
            )
        if tuple(model.action_space.shape) != act_shape:
            raise ValueError(
                f"{path}: the model acts {model.action_space.shape}, the env {act_shape}"
            )
    return NormalizedPolicy(
        model, normalizer, columns=columns, integrator=integrator, privileged=privileged
    )


def _model_privileged(path: Path) -> Any | None:
    """The ``PrivilegedSpec`` of a model trained with a privileged critic (None without).

    Raises:
        ValueError: For a malformed ``critic`` record, naming ``model.json``.
    """
    from tvc_gym.training.privileged import PrivilegedSpec

    meta = path.with_name(METADATA_FILE)
    data = json.loads(meta.read_text()) if meta.is_file() else {}
    try:
        return PrivilegedSpec.from_json(data.get("critic"))
    except ValueError as exc:
        raise ValueError(f"{meta}: {exc}") from None


def _check_archive(path: Path) -> None:
    """Refuse a truncated or corrupt ``model.zip`` (zip structure and every member's CRC)."""
    try:
        with zipfile.ZipFile(path) as archive:
            bad = archive.testzip()
    except (zipfile.BadZipFile, zlib.error, OSError, EOFError) as exc:
        raise ValueError(f"{path}: damaged model file, not an intact zip archive ({exc})") from None
    if bad is not None:
        raise ValueError(f"{path}: damaged model file, member {bad!r} fails its CRC check")


def _normalization_file(path: Path) -> Path | None:
    """The statistics file the model needs (checked present and intact), or None.

    Raises:
        FileNotFoundError: Naming the file, if ``model.json`` says the model needs it (or is
            older than the ``normalization`` record) and it is missing.
        ValueError: For a malformed record or a checksum that differs.
    """
    data = read_metadata(path)
    meta = path.with_name(METADATA_FILE)
    default = normalization_path(path)
    if data is None:  # a bare SB3 zip: nothing says what it needs
        return default if default.is_file() else None
    record = data.get("normalization")
    if record is None:
        if default.is_file():
            return default
        raise FileNotFoundError(
            f"{default} not found: {path} was saved with it (tvc-train saves observation "
            f"statistics next to every model); without it the policy would fly unnormalized "
            f"observations. If the model was trained without normalization, say so in {meta}: "
            '"normalization": {"file": null}'
        )
    if not isinstance(record, dict) or not isinstance(record.get("file"), (str, type(None))):
        raise ValueError(
            f"{meta}: normalization must be a mapping with file (a name or null), got {record!r}"
        )
    if record["file"] is None:
        return None
    stats = path.with_name(record["file"])
    if not stats.is_file():
        raise FileNotFoundError(
            f"{stats} not found: {path} needs its observation normalization statistics "
            f"({meta}: normalization.file); without them the policy would fly unnormalized "
            "observations"
        )
    expected = record.get("sha256")
    if expected is not None and file_sha256(stats) != expected:
        raise ValueError(
            f"{stats}: damaged normalization statistics, SHA-256 differs from {meta}'s "
            f"normalization.sha256 ({expected[:16]}...)"
        )
    return stats


def _model_integrator(path: Path, env: Any) -> Any | None:
    """The ``Integrator`` of a model trained with ``augment`` (None without), on its own fields.

    Raises:
        ValueError: For a malformed ``augment`` record or a field the model does not observe.
    """
    from tvc_gym.training.augment import IntegralSpec, Integrator

    meta = path.with_name(METADATA_FILE)
    data = read_metadata(path) or {}
    try:
        spec = IntegralSpec.from_json(data.get("augment"))
    except ValueError as exc:
        raise ValueError(f"{meta}: {exc}") from None
    if spec is None:
        return None
    layout = getattr(env, "unwrapped", env).observation_layout
    record = data.get("observation")
    fields = list(record["fields"]) if record else list(layout.names)
    sizes = {name: sl.stop - sl.start for name, sl in layout.slices.items()}
    offsets, start = {}, 0
    for name in fields:
        offsets[name] = start
        start += sizes[name]
    missing = [f for f in spec.fields if f not in offsets]
    if missing:
        raise ValueError(f"{meta}: augment.integral.fields {missing} are not among {fields}")
    columns = np.concatenate([np.arange(offsets[f], offsets[f] + sizes[f]) for f in spec.fields])
    return Integrator(spec, columns)


def _model_columns(path: Path, env: Any) -> np.ndarray | None:
    """Where the model's observation fields sit in the env's observation (None: as they are).

    From ``model.json``'s ``observation`` record (older files have none: the env's layout is
    taken as the model's, and only the sizes are checked).

    Raises:
        ValueError: If the env observes through another source, or lacks one of the fields.
    """
    from tvc_gym.training.callbacks import observation_metadata

    meta = path.with_name(METADATA_FILE)
    record = (read_metadata(path) or {}).get("observation")
    observed = observation_metadata(env)
    if record is None or observed is None:
        return None
    if (
        not isinstance(record, dict)
        or not isinstance(record.get("source"), str)
        or not isinstance(record.get("fields"), list)
    ):
        raise ValueError(f"{meta}: observation must be a mapping with source and fields, got "
                         f"{record!r:.80}")  # fmt: skip
    if record["source"] != observed["source"]:
        raise ValueError(
            f"{path}: the model was trained on the {record['source']!r} observation source, "
            f"the env observes through {observed['source']!r}"
        )
    fields = list(record["fields"])
    if fields == observed["fields"]:
        return None
    missing = [name for name in fields if name not in observed["fields"]]
    if missing:
        raise ValueError(
            f"{path}: the model observes {fields}; the env lacks {missing} "
            f"(it observes {observed['fields']})"
        )
    slices = getattr(env, "unwrapped", env).observation_layout.slices
    return np.concatenate([np.arange(slices[n].start, slices[n].stop) for n in fields])
