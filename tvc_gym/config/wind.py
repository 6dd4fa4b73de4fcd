"""Wind configuration: frozen pydantic models, parsed once from YAML (``docs/wind.md``).

The same conventions as ``tvc_gym.config.vehicle``: SI units in the key, directions in degrees in
``*_deg`` keys (exposed as ``*_rad``), unknown keys rejected, every problem reported at once in a
``ConfigError`` line ``<dotted.key>: <what is wrong>, allowed <range>, got <value>``; numbers may be
``{value, source}`` wrappers.

Example:
    >>> config = parse_wind({"steady": {"speed_m_s": 4.0, "direction_from_deg": 90.0},
    ...                      "turbulence": {"model": "dryden", "intensity": "moderate"}})
    >>> config.turbulence.w20_m_s  # 30 kt
    15.433333333333334
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import (
    Discriminator,
    Field,
    Strict,
    Tag,
    model_validator,
)

from tvc_gym.config.base import FrozenModel, ProvenanceModel, parse_model
from tvc_gym.config.reading import (
    FieldProblems,
    Problem,
    load_yaml,
)
from tvc_gym.config.units import deg_to_rad, radians_of
from tvc_gym.physics.wind.mil import SEVERITY_INDEX, SEVERITY_INDEX_DEFAULT, W20_M_S
from tvc_gym.physics.wind.params import DEFAULT_AIRSPEED_MIN_M_S, DEFAULT_WINGSPAN_M

__all__ = [
    "GustConfig",
    "ShearConfig",
    "SteadyWindConfig",
    "TurbulenceConfig",
    "WindConfig",
    "parse_wind",
]

Real = Annotated[float, Strict()]
Speed = Annotated[float, Strict(), Field(ge=-100.0, le=100.0)]  # [m/s]
Direction = Annotated[float, Strict(), Field(ge=0.0, le=360.0)]  # [deg] clockwise from north
Sigma = Annotated[float, Strict(), Field(ge=0.0, le=50.0)]  # [m/s]
Length = Annotated[float, Strict(), Field(gt=0.0, le=1e5)]  # [m]


class SteadyWindConfig(FrozenModel):
    """Constant wind: speed and the direction it comes *from*, or the NED vector itself."""

    speed_m_s: Real = Field(default=0.0, ge=0.0, le=100.0, description="[m/s] horizontal speed")
    direction_from_deg: Direction = Field(default=0.0, description="[deg] from, clockwise from N")
    down_m_s: Speed = Field(default=0.0, description="[m/s] vertical component, NED (+ down)")
    ned_m_s: tuple[Speed, Speed, Speed] | None = Field(
        default=None, description="[m/s] the NED vector instead of speed/direction/down"
    )

    @model_validator(mode="after")
    def _one_form(self) -> SteadyWindConfig:
        polar = {"speed_m_s", "direction_from_deg", "down_m_s"} & self.model_fields_set
        if self.ned_m_s is not None and polar:
            raise FieldProblems(
                [Problem("ned_m_s", "give either ned_m_s or speed/direction/down",
                         "one of the two forms", sorted(polar))]
            )  # fmt: skip
        return self

    @property
    def velocity_ned_m_s(self) -> tuple[float, float, float]:
        """Wind velocity, NED [m/s] (a wind from the north blows toward -N)."""
        if self.ned_m_s is not None:
            return tuple(float(v) for v in self.ned_m_s)
        psi = deg_to_rad(self.direction_from_deg)
        return (-self.speed_m_s * math.cos(psi), -self.speed_m_s * math.sin(psi), self.down_m_s)


class ShearConfig(FrozenModel):
    """MIL-F-8785C logarithmic wind shear, ``W20 ln(h/z0) / ln(20/z0)`` (h in ft, 3-1000 ft)."""

    w20_m_s: Real = Field(ge=0.0, le=50.0, description="[m/s] mean wind at 20 ft (6.096 m)")
    direction_from_deg: Direction = Field(default=0.0, description="[deg] from, clockwise from N")
    flight_phase: Literal["C", "other"] = Field(
        default="other", description="C (terminal): z0 = 0.15 ft; other phases: z0 = 2.0 ft"
    )

    direction_from_rad = radians_of("direction_from_deg", "Direction the wind comes from [rad].")


class GustConfig(FrozenModel):
    """One MIL-F-8785C 1-cosine gust per axis, starting at ``start_s``, distance-based."""

    start_s: Real = Field(default=0.0, ge=0.0, le=1e6, description="[s] since reset")
    amplitude_m_s: tuple[Speed, Speed, Speed] = Field(description="[m/s] V_m per axis")
    length_m: tuple[Length, Length, Length] = Field(description="[m] build-up length d_m per axis")
    frame: Literal["body", "ned"] = Field(default="body", description="axes of the three values")


W20 = Annotated[float, Strict(), Field(ge=0.0, le=50.0)]


def _intensity_form(value: Any) -> str:
    return "name" if isinstance(value, str) else "w20"


Intensity = Annotated[
    Union[  # noqa: UP007 (the tagged members need the Union spelling)
        Annotated[Literal["light", "moderate", "severe"], Tag("name")],
        Annotated[W20, Tag("w20")],
    ],
    Discriminator(_intensity_form),
]


class TurbulenceConfig(FrozenModel):
    """Continuous or discrete turbulence, MIL-F-8785C or MIL-HDBK-1797 (FIDELITY 2)."""

    model: Literal["none", "dryden", "dryden_discrete", "von_karman"] = "none"
    spec: Literal["MIL-F-8785C", "MIL-HDBK-1797"] = "MIL-F-8785C"
    intensity: Intensity = Field(
        default="light",
        json_schema_extra={"allowed": "'light', 'moderate', 'severe' or W20 [m/s] in [0, 50]"},
    )
    severity_index: Annotated[int, Strict()] | None = Field(
        default=None, ge=1, le=7, description="POE curve above 1000 ft (default from intensity)"
    )
    sigma_m_s: tuple[Sigma, Sigma, Sigma] | None = Field(
        default=None, description="[m/s] explicit sigma_u, v, w (replaces the altitude rule)"
    )
    scale_length_m: tuple[Length, Length, Length] | None = Field(
        default=None, description="[m] explicit L_u, L_v, L_w in the spec's convention"
    )
    wingspan_m: Real = Field(
        default=DEFAULT_WINGSPAN_M, gt=0.0, le=100.0, description="[m] b of the rate gusts"
    )
    rates: Annotated[bool, Strict()] = Field(default=True, description="rotational gusts p, q, r")
    airspeed_min_m_s: Real = Field(
        default=DEFAULT_AIRSPEED_MIN_M_S, ge=0.0, le=50.0,
        description="[m/s] frozen-field clock clamp (hover, low speed)",
    )  # fmt: skip
    direction_from_deg: Direction | None = Field(
        default=None, description="[deg] u_g axis (from); default: the steady or shear wind's"
    )

    @property
    def w20_m_s(self) -> float:
        """Wind at 20 ft [m/s] setting the low-altitude intensity (15 / 30 / 45 kt by name)."""
        return W20_M_S[self.intensity] if isinstance(self.intensity, str) else self.intensity

    @property
    def severity(self) -> int:
        """POE curve 1..7 used above 1000 ft (light 3, moderate 4, severe 6; 3 for a number)."""
        if self.severity_index is not None:
            return self.severity_index
        if isinstance(self.intensity, str):
            return SEVERITY_INDEX[self.intensity]
        return SEVERITY_INDEX_DEFAULT

    direction_from_rad = radians_of(
        "direction_from_deg", "u_g axis direction (from) [rad], or None."
    )


class WindConfig(ProvenanceModel):
    """All wind components of a vehicle; they add. ``provenance`` maps keys to given sources."""

    ground_altitude_m: Real = Field(
        default=0.0, ge=-5000.0, le=20000.0,
        description="[m] ground above the NED origin: h_agl = -position_d - ground_altitude_m",
    )  # fmt: skip
    steady: SteadyWindConfig = SteadyWindConfig()
    shear: ShearConfig | None = None
    gusts: tuple[GustConfig, ...] = Field(default=(), max_length=16)
    turbulence: TurbulenceConfig = TurbulenceConfig()

    @classmethod
    def from_yaml(cls, path: str | Path) -> WindConfig:
        """Read and validate a wind file (see ``parse_wind``)."""
        return parse_wind(load_yaml(path), origin=path)


def parse_wind(data: Any, origin: str | Path | None = None, prefix: str = "") -> WindConfig:
    """Validate parsed YAML (a mapping; None or empty: still air) into a ``WindConfig``.

    Args:
        data: the wind mapping.
        origin: where it came from, for the error message.
        prefix: dotted key of the mapping in a larger file (e.g. "wind"), for the messages.

    Raises:
        ConfigError: listing every problem, ``<dotted.key>: <what>, allowed <range>, got <value>``.
    """
    return parse_model(
        WindConfig, data, origin, prefix=prefix, expected="a wind mapping", none_is_empty=True
    )
