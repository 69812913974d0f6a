"""Each JSBSim aircraft's default flight condition: where ``sidplan simulate`` trims it unless told.

The table below gives a typical cruise for the aircraft it names (altitude and true airspeed;
the 737's is the cruise of its own ``cruise_init.xml``, the F-16's the condition of Hall, Gupta and
Tyler's case at 15 000 ft). Any other aircraft flies at 3000 m at the airspeed that needs a lift
coefficient of 0.4 at its mass and wing area (a cruise lift coefficient), but never faster than
Mach 0.8.
"""
from __future__ import annotations

import dataclasses
import math

DEFAULT_CONDITIONS: dict[str, tuple[float, float, str]] = {
    "f16": (4572.0, 150.0, "Hall, Gupta and Tyler's altitude, 15 000 ft"),
    "f15": (6096.0, 200.0, "cruise at 20 000 ft"),
    "737": (9144.0, 228.6, "its cruise_init.xml: 30 000 ft, 750 ft/s"),
    "c172p": (1500.0, 55.0, "cruise at about 5000 ft, 107 kt"),
    "DHC6": (1500.0, 50.0, "about 5000 ft, 97 kt: its table of rolling moment due to sideslip starts at 4 deg alpha"),
    "pc7": (3000.0, 70.0, "10 000 ft, 136 kt: faster, its model lifts too much at its tables' least alpha, -1.1 deg"),
}
"""aircraft -> (altitude m, true airspeed m/s, where the figures come from)."""

_FALLBACK_ALTITUDE_M = 3000.0
_CRUISE_CL = 0.4
_FALLBACK_MACH = 0.8


@dataclasses.dataclass(frozen=True)
class DefaultCondition:
    """An aircraft's default trim condition.

    Attributes
    ----------
    altitude_m : m above sea level.
    airspeed_mps : true airspeed, m/s.
    source : where the figures come from, for people.
    """

    altitude_m: float
    airspeed_mps: float
    source: str

    def to_dict(self) -> dict[str, object]:
        return dataclasses.asdict(self)


def default_condition(aircraft: str, mass_kg: float, wing_area_m2: float) -> DefaultCondition:
    """The default condition of ``aircraft`` (a JSBSim name), from the table or from its mass and wing."""
    if aircraft in DEFAULT_CONDITIONS:
        altitude, airspeed, source = DEFAULT_CONDITIONS[aircraft]
        return DefaultCondition(altitude, airspeed, f"sidplan's table: {source}")
    from sid.flight.aircraft import isa  # numpy: not for the table, which ``sidplan simulate --help`` shows

    air = isa(_FALLBACK_ALTITUDE_M)
    speed = math.sqrt(2.0 * mass_kg * 9.80665 / (air.density * wing_area_m2 * _CRUISE_CL))
    speed = min(speed, _FALLBACK_MACH * air.speed_of_sound)
    return DefaultCondition(
        _FALLBACK_ALTITUDE_M, round(speed, 1),
        f"not in sidplan's table: lift coefficient {_CRUISE_CL} at its mass and wing area, at most Mach {_FALLBACK_MACH}",
    )


def describe_table() -> str:
    """The table in one line, for ``--help``."""
    return "; ".join(f"{name} {alt:g} m {speed:g} m/s" for name, (alt, speed, _) in DEFAULT_CONDITIONS.items())
