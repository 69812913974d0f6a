"""Flight conditions and trimmed steady flight, shared by the simulators and the planner."""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from sid.errors import ConfigError


@dataclasses.dataclass(frozen=True)
class Condition:
    """A flight condition to trim at: altitude and one of angle of attack, airspeed or Mach.

    Attributes
    ----------
    altitude_m : float
        m.
    alpha_rad : float, optional
        Angle of attack of level flight, rad.
    airspeed_mps : float, optional
        True airspeed, m/s.
    mach : float, optional
    """

    altitude_m: float
    alpha_rad: float | None = None
    airspeed_mps: float | None = None
    mach: float | None = None

    def __post_init__(self) -> None:
        given = [k for k in ("alpha_rad", "airspeed_mps", "mach") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ConfigError(
                "a flight condition needs exactly one of alpha_deg, airspeed_mps or mach besides altitude_m"
                + (f" (got {', '.join(given)})" if given else "")
            )
        if not -500.0 <= self.altitude_m <= 20000.0:
            raise ConfigError(f"condition altitude_m = {self.altitude_m} m is outside -500..20000 m")

    def describe(self) -> str:
        if self.alpha_rad is not None:
            what = f"alpha {np.degrees(self.alpha_rad):.2f} deg"
        elif self.airspeed_mps is not None:
            what = f"V {self.airspeed_mps:.1f} m/s"
        else:
            what = f"Mach {self.mach:.3f}"
        return f"{what} at {self.altitude_m:.0f} m"


@dataclasses.dataclass(frozen=True)
class TrimPoint:
    """A trimmed steady level flight.

    Attributes
    ----------
    condition : the condition asked for.
    state : channel -> value for every name of :data:`sid.model.spec.STATES` (SI, rad).
    controls : ``de``, ``da``, ``dr`` (rad) and ``thrust`` (N).
    rho : air density, kg/m^3.
    mach : Mach number.
    """

    condition: Condition
    state: Mapping[str, float]
    controls: Mapping[str, float]
    rho: float
    mach: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "condition": dataclasses.asdict(self.condition),
            "state": {k: float(v) for k, v in self.state.items()},
            "controls": {k: float(v) for k, v in self.controls.items()},
            "rho": float(self.rho),
            "mach": float(self.mach),
        }
