"""Policy-side observation augmentation: the running integral of observed fields.

A feed-forward policy has no memory, so on a vehicle whose trim differs from the nominal one
(the randomization sets) it holds a steady-state error, like a proportional controller. The
classical fix is integral action; here the policy *observes* the integral of its own observed
attitude error, computed outside the env from the observations alone (the env, its kernels and
its default behaviour are untouched, and the integral needs no privileged data):

    I_0 = g(e_0) dt,   I_k = clip(I_k-1 + g(e_k) dt, -clip, clip)

per episode (zeroed at every reset), where ``e`` are the observation columns of ``fields`` (e.g.
``attitude_error_rad``), ``dt`` the env's control step and ``g`` the identity, or with a
``gate`` the conditional integration of classical anti-windup (Astrom & Hagglund, *Advanced PID
Control*, 2006, sec. 3.5): ``g(e) = e`` where ``|e| <= gate`` and 0 elsewhere, per column, so a
large step does not wind the integral up while the error is being closed. The augmented
observation is ``[obs, I]``. The same ``Integrator`` runs in training (``IntegralVecEnv``, an SB3
``VecEnvWrapper`` between ``VecMonitor`` and ``VecNormalize``), in the training evaluation and in
``tvc_gym.agents.policy.load_policy`` (``model.json``'s ``augment`` record), so a saved model is
flown exactly as it was trained.

>>> spec = IntegralSpec(fields=("attitude_error_rad",), clip=0.5)
>>> # venv = IntegralVecEnv(VecMonitor(Sb3VecEnv(env)), spec, env)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["IntegralSpec", "IntegralVecEnv", "Integrator", "augment_columns", "policy_inputs"]


@dataclass(frozen=True)
class IntegralSpec:
    """What to integrate, and how (module docstring).

    ``fields`` (observation field names), ``clip`` [field unit x s], ``dt`` [s], ``gate`` [field
    unit] (None: integrate every error).
    """

    fields: tuple[str, ...]
    clip: float = 0.5
    dt: float = 0.01
    gate: float | None = None

    def to_json(self) -> dict[str, Any]:
        """The ``model.json`` record (``gate`` only when set: older records stay valid)."""
        record: dict[str, Any] = {"fields": list(self.fields), "clip": self.clip, "dt": self.dt}
        if self.gate is not None:
            record["gate"] = self.gate
        return {"integral": record}

    @classmethod
    def from_json(cls, record: Mapping[str, Any] | None) -> IntegralSpec | None:
        """Inverse of ``to_json`` (None: no augmentation).

        Raises:
            ValueError: Naming the key that is missing or wrong.
        """
        if not record:
            return None
        integral = record.get("integral")
        if not isinstance(integral, Mapping):
            raise ValueError(f"augment: expected a mapping with key 'integral', got {record!r}")
        for key in ("fields", "clip", "dt"):
            if key not in integral:
                raise ValueError(f"augment.integral.{key}: missing")
        fields = tuple(str(f) for f in integral["fields"])
        if not fields:
            raise ValueError("augment.integral.fields: empty")
        clip, dt = float(integral["clip"]), float(integral["dt"])
        if not clip > 0.0:
            raise ValueError(f"augment.integral.clip: must be > 0, got {clip}")
        if not dt > 0.0:
            raise ValueError(f"augment.integral.dt: must be > 0, got {dt}")
        gate = integral.get("gate")
        if gate is not None:
            gate = float(gate)
            if not gate > 0.0:
                raise ValueError(f"augment.integral.gate: must be > 0, got {gate}")
        return cls(fields=fields, clip=clip, dt=dt, gate=gate)


def augment_columns(layout: Any, fields: Sequence[str]) -> np.ndarray:
    """Columns of ``fields`` in an observation of ``layout`` (``ObservationLayout``).

    Raises:
        ValueError: Naming a field the layout lacks.
    """
    slices = layout.slices
    missing = [f for f in fields if f not in slices]
    if missing:
        raise ValueError(
            f"augment.integral.fields: the observation lacks {missing} (it has {list(slices)})"
        )
    return np.concatenate([np.arange(slices[f].start, slices[f].stop) for f in fields])


class Integrator:
    """Per-row running integral of observation columns (module docstring).

    Args:
        spec: What to integrate.
        columns: Their columns in the observations passed to ``update``.
    """

    def __init__(self, spec: IntegralSpec, columns: np.ndarray) -> None:
        self.spec = spec
        self.columns = np.asarray(columns, dtype=np.int64)
        self.value = np.zeros((0, self.columns.size), dtype=np.float64)

    @classmethod
    def for_layout(cls, spec: IntegralSpec, layout: Any) -> Integrator:
        """The integrator of ``spec``'s fields in observations of ``layout``."""
        return cls(spec, augment_columns(layout, spec.fields))

    @property
    def size(self) -> int:
        """Width of the appended block."""
        return int(self.columns.size)

    def reset(self, num_envs: int) -> None:
        """Zero every row (a new batch of episodes)."""
        self.value = np.zeros((int(num_envs), self.size), dtype=np.float64)

    def update(self, obs: np.ndarray, restart: np.ndarray | None = None) -> np.ndarray:
        """Integrate the rows of ``obs`` (``restart`` rows from 0); ``[obs, I]`` as float32."""
        obs = np.asarray(obs)
        if self.value.shape[0] != obs.shape[0]:
            self.reset(obs.shape[0])
        if restart is not None and np.any(restart):
            self.value[np.asarray(restart, dtype=bool)] = 0.0
        self.value = self.advanced(self.value, obs)
        return self.append(obs, self.value)

    def advanced(self, value: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """``clip(value + g(e) dt)`` for rows ``obs`` (module docstring), a new array."""
        error = np.asarray(obs)[:, self.columns]
        if self.spec.gate is not None:
            error = np.where(np.abs(error) <= self.spec.gate, error, 0.0)
        return np.clip(value + error * self.spec.dt, -self.spec.clip, self.spec.clip)

    @staticmethod
    def append(obs: np.ndarray, value: np.ndarray) -> np.ndarray:
        """``[obs, value]`` as float32."""
        return np.concatenate([obs, value], axis=1).astype(np.float32)


def policy_inputs(
    obs: np.ndarray, integrator: Integrator | None = None, privileged: Any | None = None,
    normalizer: Any | None = None,
) -> np.ndarray:  # fmt: skip
    """What a trained model sees for raw observations ``obs`` (N, D), in training's order.

    The integral block appended (``integrator.update``: this advances the integrator), then a
    privileged critic's zero block (``PrivilegedSpec.pad``, ``tvc_gym.training.privileged``),
    then the observation normalization (``normalizer.normalize_obs`` when it normalizes).
    """
    obs = np.asarray(obs, dtype=np.float32)
    if integrator is not None:
        obs = integrator.update(obs)
    if privileged is not None:
        obs = privileged.pad(obs)
    if normalizer is not None and normalizer.norm_obs:
        obs = normalizer.normalize_obs(obs)
    return obs


def _vec_env_wrapper():
    from stable_baselines3.common.vec_env.base_vec_env import VecEnvWrapper

    return VecEnvWrapper


class IntegralVecEnv(_vec_env_wrapper()):
    """SB3 ``VecEnvWrapper`` appending the integral block to every observation.

    ``infos[i]["terminal_observation"]`` of a finished row is augmented with that episode's
    integral (what the critic bootstraps a truncated episode from).

    Args:
        venv: SB3 VecEnv (e.g. ``VecMonitor(Sb3VecEnv(env))``).
        spec: What to integrate.
        layout: The env's ``ObservationLayout``.
    """

    def __init__(self, venv: Any, spec: IntegralSpec, layout: Any) -> None:
        import gymnasium as gym

        self.integrator = Integrator.for_layout(spec, layout)
        space = venv.observation_space
        bound = np.full(self.integrator.size, spec.clip, dtype=np.float32)
        augmented = gym.spaces.Box(
            np.concatenate([space.low, -bound]).astype(np.float32),
            np.concatenate([space.high, bound]).astype(np.float32),
            dtype=np.float32,
        )
        super().__init__(venv, observation_space=augmented)

    def reset(self) -> np.ndarray:
        """Reset every row; the integrals start at ``e_0 dt``."""
        obs = self.venv.reset()
        self.integrator.reset(obs.shape[0])
        return self.integrator.update(obs)

    def step_wait(self):
        """Step; finished rows restart their integral on the new episode's first observation."""
        obs, rewards, dones, infos = self.venv.step_wait()
        integ = self.integrator
        if np.any(dones):
            for i in np.flatnonzero(dones):
                final = infos[i].get("terminal_observation")
                if final is not None:
                    value = integ.advanced(integ.value[i : i + 1], final[None, :])
                    infos[i]["terminal_observation"] = Integrator.append(final[None, :], value)[0]
        return integ.update(obs, restart=dones), rewards, dones, infos
