"""Turning a randomization set into applied parameter values: inverse-CDF draws, checks.

``ParameterSampler`` is built once per env (it checks the set against the nominal vehicle) and
maps each reset's uniform draws, one per parameter, to the applied values that the engine writes
into the simulator's parameter records and reports in ``info["episode_record"]["parameters"]``
(``tvc_gym.config.randomization`` declares the sets and the parameters).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from scipy.special import ndtr, ndtri

from tvc_gym.config.randomization import (
    INTENSITIES,
    PARAMETERS,
    TURBULENCE_MODELS,
    Distribution,
    RandomizationConfig,
)
from tvc_gym.config.reading import ConfigError, format_problem

_KIND_CODES = {"uniform": 0, "log_uniform": 1, "normal": 2, "truncated_normal": 3}
_HALF_ULP = 2.0**-54  # maps the (0, 1] uniforms of tvc_gym.physics.rng into the open (0, 1)


class _Draws:
    """Inverse-CDF transform of uniform draws for a list of distributions (one column each)."""

    def __init__(self, dists: list[Distribution]) -> None:
        kinds = np.array([_KIND_CODES[d.distribution] for d in dists], dtype=np.int64)
        self.groups = [np.flatnonzero(kinds == code) for code in range(4)]
        nan = math.nan
        self.low = np.array([nan if d.low is None else d.low for d in dists])
        self.high = np.array([nan if d.high is None else d.high for d in dists])
        self.mean = np.array([nan if d.mean is None else d.mean for d in dists])
        self.std = np.array([nan if d.std is None else d.std for d in dists])
        trunc = self.groups[_KIND_CODES["truncated_normal"]]
        self.cdf_low = np.zeros(len(dists))
        self.cdf_span = np.ones(len(dists))
        if trunc.size:
            a = ndtr((self.low[trunc] - self.mean[trunc]) / self.std[trunc])
            b = ndtr((self.high[trunc] - self.mean[trunc]) / self.std[trunc])
            self.cdf_low[trunc], self.cdf_span[trunc] = a, b - a
        self.scale = np.array([d.mode == "scale" for d in dists])
        self.offset = np.array([d.mode == "offset" for d in dists])

    def __call__(self, uniforms: np.ndarray, nominal: np.ndarray) -> np.ndarray:
        u = np.asarray(uniforms, dtype=np.float64) - _HALF_ULP
        x = np.empty_like(u)
        lo, hi = self.low, self.high
        g = self.groups[0]
        if g.size:
            x[:, g] = lo[g] + u[:, g] * (hi[g] - lo[g])
        g = self.groups[1]
        if g.size:
            x[:, g] = np.exp(np.log(lo[g]) + u[:, g] * (np.log(hi[g]) - np.log(lo[g])))
        g = self.groups[2]
        if g.size:
            x[:, g] = self.mean[g] + self.std[g] * ndtri(u[:, g])
        g = self.groups[3]
        if g.size:
            z = ndtri(self.cdf_low[g] + u[:, g] * self.cdf_span[g])
            x[:, g] = np.clip(self.mean[g] + self.std[g] * z, lo[g], hi[g])
        return np.where(self.scale, nominal * x, np.where(self.offset, nominal + x, x))


class ParameterSampler:
    """Turn uniform draws into applied parameter values for one vehicle and one set.

    Args:
        config: The randomization set.
        nominal: (1,) ``PARAMS_DTYPE`` record of the nominal vehicle.
        prefix: Dotted key of the set in its configuration (for error messages).

    Raises:
        ConfigError: If a distribution can give a non-physical value (a non-positive mass, time
            constant, ...), a CG behind the pivot, or an inertia tensor that violates the triangle
            inequality, naming the parameter.
    """

    def __init__(
        self, config: RandomizationConfig, nominal: np.ndarray, prefix: str = "randomization"
    ) -> None:
        self.config = config
        self.names = tuple(name for name in PARAMETERS if name in config.parameters)
        self.servo_dynamics = any(PARAMETERS[n].servo_dynamics for n in self.names)
        self.inertia = any(n.startswith("inertia_") for n in self.names)
        self.nominal = np.array([float(PARAMETERS[n].get(nominal)[0]) for n in self.names])
        self._draws = _Draws([config.parameters[n] for n in self.names])
        # One transform for every continuous draw of a reset: parameters, noise scale, wind speed
        # (a unit uniform stands in for a disabled option: its column is ignored).
        unit = Distribution(distribution="uniform", mode="absolute", low=0.0, high=1.0)
        wind = config.wind
        self._noise = config.sensor_noise_scale
        self._speed = None if wind is None else wind.steady_speed_m_s
        self._all = _Draws(
            [config.parameters[n] for n in self.names] + [self._noise or unit, self._speed or unit]
        )
        self._all_nominal = np.concatenate([self.nominal, [1.0, 1.0]])
        self._wind = wind
        self._wind_cdfs = None
        if wind is not None:
            self._wind_cdfs = [
                _cdf(TURBULENCE_MODELS, wind.turbulence_models),
                _cdf(INTENSITIES, wind.intensities),
            ]
        self._check(nominal, prefix)

    @property
    def size(self) -> int:
        """Number of randomized parameters (uniform draws per reset)."""
        return len(self.names)

    def values(self, uniforms: np.ndarray) -> np.ndarray:
        """Applied values ``(k, J)`` [SI] from uniform draws ``(k, J)`` in (0, 1]."""
        return self._draws(uniforms, self.nominal)

    @property
    def num_draws(self) -> int:
        """Uniforms per reset: parameters, noise scale, wind model/intensity/speed/direction."""
        return self.size + 1 + 4

    def draw(self, uniforms: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(values (k, J), noise scales (k,), wind choices (k, 4)) from (k, ``num_draws``) draws.

        The layout is fixed per set: each option consumes its draws whether enabled or not.
        """
        size = self.size
        u = np.asarray(uniforms, dtype=np.float64)
        columns = np.concatenate([u[:, : size + 1], u[:, size + 3 : size + 4]], axis=1)
        drawn = self._all(columns, self._all_nominal)
        values = drawn[:, :size]
        noise = drawn[:, size] if self._noise is not None else np.ones(u.shape[0])
        winds = np.full((u.shape[0], 4), np.nan)
        if self._wind is not None:
            for col, cdf in enumerate(self._wind_cdfs):
                winds[:, col] = np.minimum(np.searchsorted(cdf, u[:, size + 1 + col]), cdf.size - 1)
            if self._speed is not None:
                winds[:, 2] = drawn[:, size + 1]
            winds[:, 3] = 360.0 * (u[:, size + 4] - _HALF_ULP)
        return values, noise, winds

    def apply(self, params: np.ndarray, values: np.ndarray) -> None:
        """Write applied values ``(k, J)`` into ``(k,)`` records (nominal copies), in place.

        Derived fields follow (the inertia inverse); the caller re-discretizes the servos when
        ``servo_dynamics`` is true.
        """
        for j, name in enumerate(self.names):
            PARAMETERS[name].put(params, values[:, j])
        if self.inertia:
            params["inertia_inv_kg_m2"] = np.linalg.inv(params["inertia_kg_m2"])

    def from_record(self, record: Mapping[str, float], num: int = 1) -> np.ndarray:
        """Applied values ``(num, J)`` from an ``info["episode_record"]["parameters"]`` record.

        Raises:
            ValueError: If the record misses a parameter of this set or has an extra one.
        """
        if set(record) != set(self.names):
            raise ValueError(
                f"replay parameters {sorted(record)} do not match the randomized parameters "
                f"{list(self.names)} of this env's randomization set"
            )
        row = np.array([float(np.asarray(record[n]).reshape(-1)[0]) for n in self.names])
        return np.repeat(row[None, :], num, axis=0)

    def _check(self, nominal: np.ndarray, prefix: str) -> None:
        problems = []
        extremes = {}
        for j, name in enumerate(self.names):
            dist = self.config.parameters[name]
            lo, hi = dist.support()
            base = self.nominal[j]
            if dist.mode == "scale":
                ends = (
                    sorted((base * lo, base * hi)) if math.isfinite(lo) else (-math.inf, math.inf)
                )
            elif dist.mode == "offset":
                ends = (base + lo, base + hi)
            else:
                ends = (lo, hi)
            extremes[name] = ends
            if PARAMETERS[name].positive and not ends[0] > 0.0:
                problems.append(
                    format_problem(
                        f"{prefix}.parameters.{name}",
                        f"can give a non-positive {PARAMETERS[name].description} "
                        f"(nominal {base:g} {PARAMETERS[name].unit}); bound the distribution",
                        "values > 0 (truncated_normal, uniform or log_uniform)",
                        dist.model_dump(exclude_none=True),
                    )
                )
        cg = extremes.get("cg_x_m", (float(nominal["cg_station_m"][0, 0]),) * 2)
        arm = extremes.get("pivot_arm_m")
        if arm is None and "cg_x_m" in extremes:
            pivot = float(nominal["pivot_station_m"][0, 0])
            if not cg[1] < pivot:
                problems.append(
                    format_problem(
                        f"{prefix}.parameters.cg_x_m", "can move the CG behind the pivot",
                        f"CG station < pivot station {pivot:g} m", cg[1],
                    )
                )  # fmt: skip
        if self.inertia:
            diag = np.diag(nominal["inertia_kg_m2"][0])
            ranges = [
                extremes.get(f"inertia_{a}_kg_m2", (diag[k], diag[k]))
                for k, a in enumerate(("xx", "yy", "zz"))
            ]
            for k in range(3):
                others = sum(ranges[m][0] for m in range(3) if m != k)
                if not others >= ranges[k][1]:
                    problems.append(
                        format_problem(
                            f"{prefix}.parameters.inertia_*",
                            "can violate the triangle inequality of the principal moments",
                            "I1 + I2 >= I3 at the extremes of the distributions",
                            [list(r) for r in ranges],
                        )
                    )
                    break
        if problems:
            raise ConfigError(problems)


def _cdf(names: tuple[str, ...], weights) -> np.ndarray:
    """Normalized cumulative weights of ``names`` (categorical inverse CDF by searchsorted)."""
    cdf = np.cumsum([weights.get(name, 0.0) for name in names])
    return cdf / cdf[-1]
