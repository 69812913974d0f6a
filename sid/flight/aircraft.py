"""Mass, inertia and geometry of an aircraft, and the ISA atmosphere.

SI units throughout: kg, kg m^2, m^2, m, Pa, K, kg/m^3.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from sid.errors import RecordError

G0 = 9.80665
"""Standard gravity, m/s^2."""

_REQUIRED = ("mass", "Ixx", "Iyy", "Izz", "Ixz", "S", "b", "cbar")
_OPTIONAL = ("thrust_angle", "thrust_z")


@dataclasses.dataclass(frozen=True)
class Aircraft:
    """Rigid-body and reference-geometry data of an aircraft (the sidecar's ``aircraft`` table).

    Attributes
    ----------
    name : str
    mass : float
        kg.
    Ixx, Iyy, Izz, Ixz : float
        Body-axis moments and product of inertia about the CG, kg m^2. ``Ixz`` is the product of
        inertia in the usual sign (``Ixz = integral of x z dm``), positive for most aircraft with
        the nose down of the principal axis.
    S, b, cbar : float
        Reference wing area (m^2), span (m) and mean aerodynamic chord (m).
    thrust_angle : float
        Inclination of the thrust line above the body x axis, rad, positive nose-up.
    thrust_z : float
        Offset of the thrust line along body z, m; negative above the CG.
    extra : dict
        Unknown sidecar keys, kept so a record round-trips.
    """

    name: str
    mass: float
    Ixx: float
    Iyy: float
    Izz: float
    Ixz: float
    S: float
    b: float
    cbar: float
    thrust_angle: float = 0.0
    thrust_z: float = 0.0
    extra: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        for key in ("mass", "Ixx", "Iyy", "Izz", "S", "b", "cbar"):
            value = getattr(self, key)
            if not np.isfinite(value) or value <= 0.0:
                raise RecordError(f"aircraft '{self.name}': '{key}' must be a positive number, got {value!r}")
        if self.Ixx * self.Izz - self.Ixz**2 <= 0.0:
            raise RecordError(
                f"aircraft '{self.name}': the inertia tensor is not positive definite "
                f"(Ixx*Izz - Ixz^2 = {self.Ixx * self.Izz - self.Ixz ** 2:.4g} kg^2 m^4)"
            )

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str = "sidecar") -> Aircraft:
        """Build from the sidecar's ``aircraft`` table; ``source`` names the file in errors."""
        missing = [key for key in _REQUIRED if key not in data]
        if missing:
            raise RecordError(
                f"{source}: the 'aircraft' table lacks {', '.join(repr(k) for k in missing)} "
                f"(required: {', '.join(_REQUIRED)}; kg, kg m^2, m^2, m)"
            )
        values: dict[str, float] = {}
        for key in _REQUIRED + _OPTIONAL:
            if key in data:
                try:
                    values[key] = float(data[key])
                except (TypeError, ValueError):
                    raise RecordError(f"{source}: aircraft '{key}' is not a number: {data[key]!r}") from None
        extra = {k: v for k, v in data.items() if k not in _REQUIRED + _OPTIONAL and k != "name"}
        return cls(name=str(data.get("name", "aircraft")), extra=extra, **values)

    def to_dict(self) -> dict[str, Any]:
        """The sidecar's ``aircraft`` table (unknown keys included)."""
        out: dict[str, Any] = {"name": self.name}
        for key in _REQUIRED + _OPTIONAL:
            out[key] = getattr(self, key)
        out.update(self.extra)
        return out

    @property
    def inertia(self) -> np.ndarray:
        """The 3x3 inertia tensor, kg m^2 (products of inertia with the minus sign)."""
        return np.array(
            [[self.Ixx, 0.0, -self.Ixz], [0.0, self.Iyy, 0.0], [-self.Ixz, 0.0, self.Izz]]
        )


@dataclasses.dataclass(frozen=True)
class Atmosphere:
    """Air state at one altitude: temperature (K), pressure (Pa), density (kg/m^3), speed of sound (m/s)."""

    temperature: float
    pressure: float
    density: float
    speed_of_sound: float


def isa(altitude_m: float | np.ndarray) -> Atmosphere:
    """The International Standard Atmosphere (troposphere and lower stratosphere, to 20 km).

    Parameters
    ----------
    altitude_m : geopotential altitude, m.
    """
    h = np.asarray(altitude_m, dtype=float)
    if np.any(h < -1000.0) or np.any(h > 20000.0):
        raise ValueError(f"ISA is implemented from -1000 m to 20000 m, got {altitude_m} m")
    t0, p0, lapse, r_air, gamma = 288.15, 101325.0, -0.0065, 287.05287, 1.4
    h_trop = 11000.0
    t_trop = t0 + lapse * h_trop
    p_trop = p0 * (t_trop / t0) ** (-G0 / (lapse * r_air))
    temperature = np.where(h <= h_trop, t0 + lapse * h, t_trop)
    pressure = np.where(
        h <= h_trop,
        p0 * (np.maximum(temperature, 1.0) / t0) ** (-G0 / (lapse * r_air)),
        p_trop * np.exp(-G0 * (h - h_trop) / (r_air * t_trop)),
    )
    density = pressure / (r_air * temperature)
    a = np.sqrt(gamma * r_air * temperature)
    if np.ndim(h) == 0:
        return Atmosphere(float(temperature), float(pressure), float(density), float(a))
    return Atmosphere(temperature, pressure, density, a)
