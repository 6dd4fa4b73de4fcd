"""One batched controller interface for PID, LQR and learned policies.

A controller drives N vehicles at once: ``reset(num_envs)`` clears its internal state (integrators,
filters), ``act(observation, info) -> action`` maps (N, D) observations to (N, 4) actions in
[-1, 1] (``tvc`` mode: gimbal pitch, gimbal yaw, roll, throttle). Controllers read observations
through the env's named layout (``ControlContext.field``), never by bare indices, and command
*physical* deflections that ``ControlContext.to_actions`` turns into actions by inverting the env's
action map (``tvc_gym.envs.actions``):

    a = (u - c) / (H - c)   for u >= c,     a = (u - c) / (c - L)   for u < c

per gimbal channel and throttle (center c, range [L, H]), and ``a = (d - d_c) / R`` for the canard
roll deflection d (the mixer's roll column, ``R`` the env's roll range). The center c is the
start trim of the episode's operating point (``action.center = "trim"``) or neutral (``"zero"``).

Same-step autoreset (``tvc_gym.envs.vector``): when ``info`` carries the ``_final_obs`` mask, the
rows that just started a new episode are reset before acting, so one controller can drive a vector
env through any number of episodes. The operating point of a new episode is read from
``info["episode_record"]["operating_point"]`` when present (an env with several operating points).

>>> import gymnasium as gym, tvc_gym
>>> from tvc_gym.agents.pid import PIDController
>>> env = gym.make_vec("TvcGym/AttitudeTracking-v0", num_envs=8)
>>> controller = PIDController.from_env(env)
>>> obs, info = env.reset(seed=0)
>>> controller.reset(env.num_envs, info)
>>> obs, reward, terminated, truncated, info = env.step(controller.act(obs, info))
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from tvc_gym.analysis.trim import TrimResult
from tvc_gym.envs.actions import command_limits
from tvc_gym.envs.layout import TVC_ACTION_NAMES, ObservationLayout
from tvc_gym.envs.starts import cached_vehicle, start_points
from tvc_gym.envs.tasks import pitot_airspeed_m_s
from tvc_gym.physics import state as sx

__all__ = [
    "ControlContext",
    "Controller",
    "PolicyController",
    "airspeed_reading",
    "unwrap_env",
]


def unwrap_env(env: Any) -> Any:
    """The innermost env (``gym.make`` wrappers removed); vector envs are returned as they are."""
    return getattr(env, "unwrapped", env)


@dataclass(frozen=True, eq=False)
class ControlContext:
    """What a controller knows about the env it drives (built once from the env's config).

    Attributes:
        layout: The observation layout.
        task_kind: ``"attitude_tracking"`` or ``"hover"``.
        source: Observation source (``"estimated"``, ``"sensors"``, ``"true"``).
        control_dt_s: Control step [s].
        vehicle_name: Vehicle preset name or YAML path.
        params: (1,) nominal ``PARAMS_DTYPE`` record (the controller never sees the sampled one).
        trims: The start trim of each operating point (P of them; hover: 1).
        center: (P, NU) action centers [rad, throttle] per operating point.
        low: (NU,) command lower limits (servo ranges, throttle 0).
        high: (NU,) command upper limits.
        roll_range_rad: Canard roll deflection of a full roll action, R.
        canard_roll_center_rad: (P,) canard roll deflection at the center (mixer roll column).
        airspeed_m_s: (P,) target (trim) true airspeed per operating point.
        altitude_m: (P,) target altitude per operating point.
        trim_reading_m_s: (P,) what the airspeed observation reads at each start trim
            (``airspeed_reading``): the pitot senses the axial component only.
    """

    layout: ObservationLayout
    task_kind: str
    source: str
    control_dt_s: float
    vehicle_name: str
    params: np.ndarray
    trims: tuple[TrimResult, ...]
    center: np.ndarray
    low: np.ndarray
    high: np.ndarray
    roll_range_rad: float
    canard_roll_center_rad: np.ndarray
    airspeed_m_s: np.ndarray
    altitude_m: np.ndarray
    trim_reading_m_s: np.ndarray

    @classmethod
    def from_env(cls, env: Any) -> ControlContext:
        """Context of a ``TvcEnv`` or ``TvcVectorEnv`` (wrappers allowed)."""
        inner = unwrap_env(env)
        return cls.from_config(inner.config, inner.observation_layout)

    @classmethod
    def from_config(cls, config, layout: ObservationLayout) -> ControlContext:
        """Context of an ``EnvConfig`` and its observation layout.

        Raises:
            ValueError: If the env's action mode is not ``tvc`` (the baselines command the four
                TVC actions).
        """
        if config.action.mode != "tvc" or tuple(layout.action_names) != TVC_ACTION_NAMES:
            raise ValueError(
                f"the classical controllers need action.mode 'tvc' ({', '.join(TVC_ACTION_NAMES)})"
                f", got {config.action.mode!r}"
            )
        vehicle = cached_vehicle(config.vehicle)
        params = vehicle.params.copy()
        _, commands, trims = start_points(config)
        low, high, roll_range = command_limits(params)
        if config.action.center == "trim":
            center = commands.copy()
        else:
            center = np.zeros_like(commands)
            center[:, sx.CMD_THROTTLE] = 0.5
        mix = np.asarray(params["canard_mix"][0])
        canards = slice(sx.SERVO_CANARD0, sx.SERVO_CANARD0 + sx.NUM_CANARDS)
        roll_center = np.array([np.linalg.lstsq(mix, c[canards], rcond=None)[0][0] for c in center])
        source = config.observation.source
        airspeed = np.array([t.airspeed_m_s for t in trims])
        altitude = np.array([t.altitude_m for t in trims])
        reading = np.array([airspeed_reading(t, source) for t in trims])
        return cls(
            layout=layout, task_kind=config.task.kind, source=source,
            control_dt_s=float(config.control_dt_s), vehicle_name=config.vehicle, params=params,
            trims=tuple(trims), center=center, low=low[0], high=high[0],
            roll_range_rad=float(roll_range[0]), canard_roll_center_rad=roll_center,
            airspeed_m_s=airspeed, altitude_m=altitude, trim_reading_m_s=reading,
        )  # fmt: skip

    # -- observations -------------------------------------------------------------------------

    def has(self, name: str) -> bool:
        """Whether the observation carries field ``name``."""
        return name in self.layout.names

    def field(self, observation: np.ndarray, name: str) -> np.ndarray:
        """(N, size) float64 view of one named field of (N, D) observations.

        Raises:
            KeyError: If the layout has no such field (naming the ones it has).
        """
        if name not in self.layout.names:
            raise KeyError(
                f"observation field {name!r} is needed but the env observes only "
                f"{', '.join(self.layout.names)} (set observation.fields)"
            )
        return np.asarray(observation[:, self.layout[name]], dtype=np.float64)

    def airspeed(self, observation: np.ndarray, point: np.ndarray) -> np.ndarray:
        """(N,) the airspeed reading [m/s]: ``airspeed_error_m_s`` plus the trim's reading.

        The env takes the error against the target in the observation's own terms.
        """
        return self.field(observation, "airspeed_error_m_s")[:, 0] + self.trim_reading_m_s[point]

    # -- actions ------------------------------------------------------------------------------

    def to_actions(
        self,
        gimbal_pitch_rad: np.ndarray,
        gimbal_yaw_rad: np.ndarray,
        canard_roll_rad: np.ndarray,
        throttle: np.ndarray,
        point: np.ndarray,
    ) -> np.ndarray:
        """(N, 4) actions in [-1, 1] commanding the given physical values (inverse action map).

        Args:
            gimbal_pitch_rad: (N,) gimbal pitch command [rad].
            gimbal_yaw_rad: (N,) gimbal yaw command [rad].
            canard_roll_rad: (N,) canard roll deflection (mixer roll column) [rad].
            throttle: (N,) throttle [0, 1].
            point: (N,) int operating-point index of each row (the action center).
        """
        c = self.center[point]
        out = np.empty((c.shape[0], 4))
        out[:, 0] = _inverse(
            gimbal_pitch_rad,
            c[:, sx.SERVO_GIMBAL_PITCH],
            self.low[sx.SERVO_GIMBAL_PITCH],
            self.high[sx.SERVO_GIMBAL_PITCH],
        )
        out[:, 1] = _inverse(
            gimbal_yaw_rad,
            c[:, sx.SERVO_GIMBAL_YAW],
            self.low[sx.SERVO_GIMBAL_YAW],
            self.high[sx.SERVO_GIMBAL_YAW],
        )
        r = self.roll_range_rad
        out[:, 2] = (canard_roll_rad - self.canard_roll_center_rad[point]) / r if r > 0 else 0.0
        t = sx.CMD_THROTTLE
        out[:, 3] = _inverse(throttle, c[:, t], self.low[t], self.high[t])
        np.clip(out, -1.0, 1.0, out=out)
        return out  # fmt: skip


def _inverse(u: np.ndarray, c: np.ndarray, low: float, high: float) -> np.ndarray:
    """Inverse of the env's piecewise-linear map (``actions._piecewise``) for one channel."""
    up = np.where(high > c, high - c, 1.0)
    down = np.where(c > low, c - low, 1.0)
    d = u - c
    return np.where(d >= 0.0, d / up, d / down)


def airspeed_reading(trim: TrimResult, source: str) -> float:
    """What the env's airspeed observation reads at a trim [m/s].

    ``true``: the true airspeed. Otherwise the pitot's calibrated airspeed: the probe points along
    body +x and senses the axial air velocity ``u`` only (``tvc_gym.physics.sensing.models.
    pitot_sample``), so at the trim's 50-70 deg angle of attack it reads ``CAS(u) ~ V cos(alpha)``.
    """
    if source == "true":
        return float(trim.airspeed_m_s)
    return float(pitot_airspeed_m_s(float(trim.altitude_m), float(trim.state[sx.VEL_U])))


class Controller(abc.ABC):
    """Batched controller (module docstring).

    Subclasses implement ``_reset_rows(rows)`` (clear the internal state of some rows) and
    ``_act(observation) -> (N, 4)``; this class handles autoreset masks, operating points and
    input checks.

    Args:
        context: What the controller knows about the env (``ControlContext.from_env``).
    """

    def __init__(self, context: ControlContext) -> None:
        self.context = context
        self.num_envs = 0
        self.point = np.zeros(0, dtype=np.int64)

    @classmethod
    def from_env(cls, env: Any, **kwargs: Any) -> Controller:
        """A controller for ``env`` (single or vector; keyword arguments go to the constructor)."""
        return cls(ControlContext.from_env(env), **kwargs)

    def reset(self, num_envs: int, info: Mapping[str, Any] | None = None) -> None:
        """Clear every row's state for ``num_envs`` vehicles (``info``: the env's reset info)."""
        if int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self.point = np.zeros(self.num_envs, dtype=np.int64)
        self._allocate(self.num_envs)
        rows = np.arange(self.num_envs)
        self._read_points(info, rows)
        self._reset_rows(rows)

    def act(self, observation: np.ndarray, info: Mapping[str, Any] | None = None) -> np.ndarray:
        """(N, 4) float64 actions in [-1, 1] for (N, D) observations (or one (D,) observation)."""
        obs = np.asarray(observation)
        single = obs.ndim == 1
        if single:
            obs = obs[None]
        if obs.ndim != 2 or obs.shape[1] != self.context.layout.size:
            raise ValueError(
                f"observation must have shape (N, {self.context.layout.size}), got {obs.shape}"
            )
        if self.num_envs != obs.shape[0]:
            self.reset(obs.shape[0])
        if info:
            done = info.get("_final_obs")
            if done is not None and np.any(done):
                rows = np.flatnonzero(done)
                self._read_points(info, rows)
                self._reset_rows(rows)
        action = self._act(obs)
        return action[0] if single else action

    def _read_points(self, info: Mapping[str, Any] | None, rows: np.ndarray) -> None:
        if not info or "episode_record" not in info:
            return
        point = np.asarray(info["episode_record"].get("operating_point", 0), dtype=np.int64)
        if point.ndim == 0:
            self.point[rows] = int(point)
        else:
            self.point[rows] = point[rows]
        np.clip(self.point, 0, len(self.context.trims) - 1, out=self.point)

    @abc.abstractmethod
    def _allocate(self, num_envs: int) -> None:
        """Allocate the per-row state arrays."""

    @abc.abstractmethod
    def _reset_rows(self, rows: np.ndarray) -> None:
        """Clear the state of ``rows``."""

    @abc.abstractmethod
    def _act(self, observation: np.ndarray) -> np.ndarray:
        """(N, 4) actions for (N, D) observations."""


class PolicyController:
    """A learned policy (anything with SB3's ``predict(obs, deterministic=True)``) as a controller.

    Stateless policies only (SB3's MLP policies): ``reset`` only records N.

    Args:
        policy: e.g. ``stable_baselines3.PPO.load(path)``.
        deterministic: Passed to ``predict``.
    """

    def __init__(self, policy: Any, deterministic: bool = True) -> None:
        self.policy = policy
        self.deterministic = deterministic
        self.num_envs = 0

    def reset(self, num_envs: int, info: Mapping[str, Any] | None = None) -> None:
        """Record N (a feed-forward policy has no state)."""
        self.num_envs = int(num_envs)

    def act(self, observation: np.ndarray, info: Mapping[str, Any] | None = None) -> np.ndarray:
        """Actions of the policy, clipped to [-1, 1]."""
        action, _ = self.policy.predict(observation, deterministic=self.deterministic)
        return np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
