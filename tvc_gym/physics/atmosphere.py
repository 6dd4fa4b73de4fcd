"""US Standard Atmosphere 1976 (identical to ISA below 32 km), -5 km to 86 km geometric altitude.

FIDELITY section 1. Constants are the US76 ones (NASA-TM-X-74335): R* = 8314.32 J/(kmol K),
M0 = 28.9644 kg/kmol, r0 = 6 356 766 m. The layers are defined in geopotential altitude H; callers
normally give geometric altitude Z and the functions convert (``geopotential=True`` takes H).
The lowest layer (-6.5 K/km) is extended down to -5 km, as ICAO does. The mean molar mass is held at
M0 throughout, so the temperature returned above 80 km is the molecular-scale temperature T_M (as in
fluids and ambiance; the kinetic temperature at 86 km is 0.04 % lower).

Layer base pressures are derived once, at import, from the same layer formula the kernel uses, so
pressure is continuous at every layer boundary; they agree with the published US76 values (FIDELITY
1.3) to better than 1e-7 relative.

Pitot and airspeed relations (subsonic, isentropic; valid for Mach < 1) are here too, for the
aerodynamic outputs and the pitot sensor.

Scalar kernels (``*_scalar``) take and return floats and never allocate or raise. The numpy
functions validate their input and return arrays of the input's shape (a numpy float64 for scalar
input).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from tvc_gym.physics.jit import jit

# Constants (FIDELITY 1.1). Derived values are computed from the defining ones, so that e.g. CAS
# equals TAS exactly at sea level; the comments give the rounded textbook figure.
G0 = 9.80665  # [m/s^2] standard gravity
R_STAR = 8314.32  # [J/(kmol K)] US76 universal gas constant
M0 = 28.9644  # [kg/kmol] sea-level mean molar mass
R_AIR = R_STAR / M0  # [J/(kg K)] 287.05307 (ICAO/ambiance: 287.05287)
GAMMA = 1.4  # [-] ratio of specific heats
R0_EARTH = 6_356_766.0  # [m] earth radius of the geopotential conversion
T0 = 288.15  # [K] sea-level temperature
P0 = 101_325.0  # [Pa] sea-level pressure
RHO0 = P0 / (R_AIR * T0)  # [kg/m^3] 1.2249991 (1.225 rounded)
A0 = math.sqrt(GAMMA * R_AIR * T0)  # [m/s] 340.294108 (340.294 rounded)
SUTHERLAND_BETA = 1.458e-6  # [kg/(m s K^0.5)]
SUTHERLAND_S = 110.4  # [K]
MU0 = SUTHERLAND_BETA * T0**1.5 / (T0 + SUTHERLAND_S)  # [Pa s] 1.789380e-5

ALTITUDE_MIN_M = -5_000.0  # [m] geometric, lower end of the model
ALTITUDE_MAX_M = 86_000.0  # [m] geometric, top of the US76 lower atmosphere
GEOPOTENTIAL_MIN_M = R0_EARTH * ALTITUDE_MIN_M / (R0_EARTH + ALTITUDE_MIN_M)  # -5003.94 m
GEOPOTENTIAL_MAX_M = R0_EARTH * ALTITUDE_MAX_M / (R0_EARTH + ALTITUDE_MAX_M)  # 84852.05 m

# Layer table (FIDELITY 1.3): base geopotential altitude [m], base temperature [K], lapse [K/m].
LAYER_BASE_M = np.array([0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0])
LAYER_LAPSE_K_M = np.array([-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3])
LAYER_TEMPERATURE_K = np.empty(7)
LAYER_PRESSURE_PA = np.empty(7)

_HYDROSTATIC = G0 * M0 / R_STAR  # [K/m] 0.0341632, g0 M0 / R*


@jit
def _layer_pressure(h, h_b, t_b, lapse, p_b):
    """US76 pressure [Pa] at geopotential ``h`` [m] in the layer with base ``(h_b, t_b, p_b)``.

    L != 0: p = p_b (T_b / T)^(g0 M0 / (R* L)); L = 0: p = p_b exp(-g0 M0 (H - H_b) / (R* T_b)).
    """
    if lapse == 0.0:
        return p_b * math.exp(-_HYDROSTATIC * (h - h_b) / t_b)
    t = t_b + lapse * (h - h_b)
    return p_b * (t_b / t) ** (_HYDROSTATIC / lapse)


# The plain-Python function (no compilation at import; also under NUMBA_DISABLE_JIT).
_layer_pressure_py = getattr(_layer_pressure, "py_func", _layer_pressure)


def _fill_layer_bases() -> None:
    """Integrate the base temperatures and pressures upward from sea level (import time only)."""
    LAYER_TEMPERATURE_K[0] = T0
    LAYER_PRESSURE_PA[0] = P0
    for b in range(1, 7):
        dh = LAYER_BASE_M[b] - LAYER_BASE_M[b - 1]
        t_prev, lapse = LAYER_TEMPERATURE_K[b - 1], LAYER_LAPSE_K_M[b - 1]
        LAYER_TEMPERATURE_K[b] = t_prev + lapse * dh
        LAYER_PRESSURE_PA[b] = _layer_pressure_py(
            LAYER_BASE_M[b], LAYER_BASE_M[b - 1], t_prev, lapse, LAYER_PRESSURE_PA[b - 1]
        )
    # The kernels freeze these arrays at compile time: make them read-only so nobody edits them.
    for table in (LAYER_BASE_M, LAYER_LAPSE_K_M, LAYER_TEMPERATURE_K, LAYER_PRESSURE_PA):
        table.setflags(write=False)


_fill_layer_bases()


@jit
def geopotential_from_geometric_scalar(z):
    """Geopotential altitude H = r0 Z / (r0 + Z) [m] of geometric altitude ``z`` [m]."""
    return R0_EARTH * z / (R0_EARTH + z)


@jit
def geometric_from_geopotential_scalar(h):
    """Geometric altitude Z = r0 H / (r0 - H) [m] of geopotential altitude ``h`` [m]."""
    return R0_EARTH * h / (R0_EARTH - h)


@jit
def gravity_at_altitude_scalar(z):
    """Gravity g = g0 (r0 / (r0 + Z))^2 [m/s^2] at geometric altitude ``z`` [m] (FIDELITY 1.2)."""
    ratio = R0_EARTH / (R0_EARTH + z)
    return G0 * ratio * ratio


@jit
def atmosphere_scalar(altitude_m, geopotential):
    """US76 state of the air at one altitude.

    The altitude is CLAMPED to the model's range (geometric -5 km .. 86 km, i.e. geopotential
    -5003.94 m .. 84852.05 m), so a diverging simulation gets edge values instead of an exception.
    A NaN altitude gives NaN outputs. Use ``standard_atmosphere`` for range-checked input.

    Args:
        altitude_m: geometric altitude above mean sea level [m] (geopotential if ``geopotential``).
        geopotential: True if ``altitude_m`` is geopotential altitude.

    Returns:
        ``(temperature_k, pressure_pa, density_kg_m3, speed_of_sound_m_s, dynamic_viscosity_pa_s)``.
    """
    h = altitude_m if geopotential else geopotential_from_geometric_scalar(altitude_m)
    if h < GEOPOTENTIAL_MIN_M:
        h = GEOPOTENTIAL_MIN_M
    elif h > GEOPOTENTIAL_MAX_M:
        h = GEOPOTENTIAL_MAX_M
    b = 0
    for i in range(1, 7):
        if h >= LAYER_BASE_M[i]:
            b = i
    h_b = LAYER_BASE_M[b]
    t_b = LAYER_TEMPERATURE_K[b]
    lapse = LAYER_LAPSE_K_M[b]
    t = t_b + lapse * (h - h_b)
    p = _layer_pressure(h, h_b, t_b, lapse, LAYER_PRESSURE_PA[b])
    rho = p / (R_AIR * t)  # ideal gas
    a = math.sqrt(GAMMA * R_AIR * t)
    mu = SUTHERLAND_BETA * t**1.5 / (t + SUTHERLAND_S)  # Sutherland's law
    return t, p, rho, a, mu


@jit
def pressure_altitude_scalar(pressure_pa):
    """Geometric altitude [m] at which the US76 atmosphere has static pressure ``pressure_pa``.

    The inverse of ``atmosphere_scalar``'s pressure, layer by layer (FIDELITY 1.3):
    ``H = H_b + (T_b / L) ((p / p_b)^(-L R* / (g0 M0)) - 1)`` for lapse ``L != 0`` and
    ``H = H_b - (R* T_b / (g0 M0)) ln(p / p_b)`` in isothermal layers; then
    ``Z = r0 H / (r0 - H)``. Clamped to the model's range (-5 km .. 86 km geometric); the
    pressure must be positive. Round trip with the forward model: ~1e-9 m.
    """
    b = 0
    for i in range(1, LAYER_BASE_M.shape[0]):
        if pressure_pa <= LAYER_PRESSURE_PA[i]:
            b = i
    t_b = LAYER_TEMPERATURE_K[b]
    lapse = LAYER_LAPSE_K_M[b]
    ratio = pressure_pa / LAYER_PRESSURE_PA[b]
    if lapse == 0.0:
        h = LAYER_BASE_M[b] - t_b / _HYDROSTATIC * math.log(ratio)
    else:
        h = LAYER_BASE_M[b] + t_b / lapse * (ratio ** (-lapse / _HYDROSTATIC) - 1.0)
    h = min(max(h, GEOPOTENTIAL_MIN_M), GEOPOTENTIAL_MAX_M)
    return geometric_from_geopotential_scalar(h)


@jit
def impact_pressure_scalar(pressure_pa, mach):
    """Pitot impact pressure qc = p ((1 + (gamma-1)/2 M^2)^(gamma/(gamma-1)) - 1) [Pa], subsonic.

    Isentropic compression (Saint-Venant); with gamma = 1.4 it is p ((1 + 0.2 M^2)^3.5 - 1). Valid
    for M < 1 (no normal-shock correction).

    Args:
        pressure_pa: static pressure [Pa].
        mach: Mach number of the flow at the probe [-].
    """
    y = 1.0 + 0.5 * (GAMMA - 1.0) * mach * mach
    # y^(gamma / (gamma - 1)) = y^3.5 = y^3 sqrt(y): no pow on the sensors' hot path.
    return pressure_pa * (y * y * y * math.sqrt(y) - 1.0)


@jit
def calibrated_airspeed_scalar(impact_pressure_pa):
    """Calibrated airspeed CAS = a0 sqrt(5 ((qc / p0 + 1)^(2/7) - 1)) [m/s], subsonic (CAS < a0).

    The impact-pressure relation inverted at sea-level conditions (gamma = 1.4 gives the 5 and 2/7).
    A negative qc (e.g. pitot noise at rest) gives a negative CAS instead of NaN (the sign of qc
    carried through the square root); qc must exceed -p0.

    Args:
        impact_pressure_pa: pitot impact pressure qc [Pa].
    """
    x = (impact_pressure_pa / P0 + 1.0) ** ((GAMMA - 1.0) / GAMMA) - 1.0
    return math.copysign(A0 * math.sqrt(2.0 / (GAMMA - 1.0) * abs(x)), x)


@jit
def equivalent_airspeed_scalar(true_airspeed_m_s, density_kg_m3):
    """Equivalent airspeed EAS = TAS sqrt(rho / rho0) [m/s] (same dynamic pressure at sea level)."""
    return true_airspeed_m_s * math.sqrt(density_kg_m3 / RHO0)


# ------------------------------------------------------------------------------------------------
# Compiled batch drivers over flat arrays.


@jit
def _atmosphere_batch(alt, geopotential, t, p, rho, a, mu):
    for i in range(alt.shape[0]):
        t[i], p[i], rho[i], a[i], mu[i] = atmosphere_scalar(alt[i], geopotential)


@jit
def _unary_batch(kind, x, out):
    for i in range(x.shape[0]):
        if kind == 0:
            out[i] = geopotential_from_geometric_scalar(x[i])
        elif kind == 1:
            out[i] = geometric_from_geopotential_scalar(x[i])
        elif kind == 2:
            out[i] = gravity_at_altitude_scalar(x[i])
        else:
            out[i] = calibrated_airspeed_scalar(x[i])


@jit
def _binary_batch(kind, x, y, out):
    for i in range(x.shape[0]):
        if kind == 0:
            out[i] = impact_pressure_scalar(x[i], y[i])
        else:
            out[i] = equivalent_airspeed_scalar(x[i], y[i])


# ------------------------------------------------------------------------------------------------
# Public numpy API.


class Atmosphere(NamedTuple):
    """Air properties, each of the shape of the altitude given (a numpy float64 for a scalar)."""

    temperature_k: np.ndarray  # [K]
    pressure_pa: np.ndarray  # [Pa]
    density_kg_m3: np.ndarray  # [kg/m^3]
    speed_of_sound_m_s: np.ndarray  # [m/s]
    dynamic_viscosity_pa_s: np.ndarray  # [Pa s]


def _finite_flat(x: ArrayLike, name: str) -> tuple[np.ndarray, tuple[int, ...]]:
    arr = np.asarray(x, dtype=np.float64)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or inf)")
    return np.ascontiguousarray(arr.ravel()), arr.shape


def _shaped(out: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    return out.reshape(shape)[()]


def standard_atmosphere(altitude_m: ArrayLike, geopotential: bool = False) -> Atmosphere:
    """US76 temperature, pressure, density, speed of sound and viscosity at given altitudes.

    Args:
        altitude_m: altitude above mean sea level [m], any shape: geometric by default, geopotential
            if ``geopotential`` is True.
        geopotential: interpret ``altitude_m`` as geopotential altitude.

    Returns:
        ``Atmosphere`` of arrays of the input's shape (numpy float64 scalars for scalar input).

    Raises:
        ValueError: for NaN/inf or altitudes outside -5000 m .. 86000 m geometric
            (-5003.94 m .. 84852.05 m geopotential).
    """
    flat, shape = _finite_flat(altitude_m, "altitude_m")
    lo, hi = (
        (GEOPOTENTIAL_MIN_M, GEOPOTENTIAL_MAX_M)
        if geopotential
        else (ALTITUDE_MIN_M, ALTITUDE_MAX_M)
    )
    if flat.size and (flat.min() < lo or flat.max() > hi):
        kind = "geopotential" if geopotential else "geometric"
        raise ValueError(
            f"{kind} altitude_m must be in [{lo:.2f}, {hi:.2f}] m, "
            f"got values in [{flat.min():.2f}, {flat.max():.2f}]"
        )
    outs = [np.empty_like(flat) for _ in range(5)]
    _atmosphere_batch(flat, bool(geopotential), *outs)
    return Atmosphere(*(_shaped(o, shape) for o in outs))


def _unary(kind: int, x, name: str) -> np.ndarray:
    flat, shape = _finite_flat(x, name)
    out = np.empty_like(flat)
    _unary_batch(kind, flat, out)
    return _shaped(out, shape)


def _binary(kind: int, x, y, names: tuple[str, str]) -> np.ndarray:
    xb, yb = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
    fx, shape = _finite_flat(xb, names[0])
    fy, _ = _finite_flat(yb, names[1])
    out = np.empty_like(fx)
    _binary_batch(kind, fx, fy, out)
    return _shaped(out, shape)


def geopotential_from_geometric(z: ArrayLike) -> np.ndarray:
    """Geopotential altitude H [m] of geometric altitude ``z`` [m] (any shape)."""
    return _unary(0, z, "z")


def geometric_from_geopotential(h: ArrayLike) -> np.ndarray:
    """Geometric altitude Z [m] of geopotential altitude ``h`` [m] (any shape)."""
    return _unary(1, h, "h")


def gravity_at_altitude(z: ArrayLike) -> np.ndarray:
    """Gravity magnitude [m/s^2] at geometric altitude ``z`` [m] (any shape), inverse-square law."""
    return _unary(2, z, "z")


def impact_pressure(pressure_pa: ArrayLike, mach: ArrayLike) -> np.ndarray:
    """Subsonic pitot impact pressure qc [Pa] (see ``impact_pressure_scalar``); inputs broadcast."""
    return _binary(0, pressure_pa, mach, ("pressure_pa", "mach"))


def calibrated_airspeed(impact_pressure_pa: ArrayLike) -> np.ndarray:
    """Calibrated airspeed [m/s] from impact pressure [Pa] (see ``calibrated_airspeed_scalar``)."""
    return _unary(3, impact_pressure_pa, "impact_pressure_pa")


def equivalent_airspeed(true_airspeed_m_s: ArrayLike, density_kg_m3: ArrayLike) -> np.ndarray:
    """Equivalent airspeed [m/s] from true airspeed [m/s] and density [kg/m^3]; inputs broadcast."""
    return _binary(1, true_airspeed_m_s, density_kg_m3, ("true_airspeed_m_s", "density_kg_m3"))
