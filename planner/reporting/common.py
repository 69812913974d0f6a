"""What the report builders share: units a person reads (degrees), parameter units, decimation."""
from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from sid.data.record import CHANNELS as RECORD_UNITS
from sid.estimation.parameters import ParameterId
from sid.model.terms import ABSOLUTE, Term, parse_effect

DEG = 180.0 / math.pi

CONTROL_NAMES = {"de": "elevator", "da": "aileron", "dr": "rudder"}
CONTROL_SENSE = {"de": "+ = trailing edge down, nose down", "da": "+ = right wing down",
                 "dr": "+ = nose left"}
"""Sign conventions of the flight record (``docs/records.md``), for the pilot card."""

MAX_POINTS = 2000
"""Longest series a time-history panel draws; longer records are decimated for display."""


def display_unit(channel: str) -> tuple[float, str]:
    """Scale and unit a channel is shown in: angles in deg (deg/s, deg/s²), the rest in SI."""
    unit = RECORD_UNITS.get(channel, "")
    return {"rad": (DEG, "deg"), "rad/s": (DEG, "deg/s"), "rad/s^2": (DEG, "deg/s²"),
            "m/s^2": (1.0, "m/s²"), "kg/m^3": (1.0, "kg/m³")}.get(unit, (1.0, unit or "–"))


_SUPERSCRIPTS = {"": 1, "²": 2, "³": 3}


def squared_unit(unit: str) -> str:
    """``unit`` squared, each power doubled: ``deg/s²`` -> ``deg²/s⁴`` (the unit of a power spectrum per Hz)."""
    if unit == "–":
        return unit
    parts = []
    for part in unit.split("/"):
        base, power = (part[:-1], part[-1]) if part[-1:] in _SUPERSCRIPTS and part[-1:] else (part, "")
        parts.append(base + "²³⁴⁵⁶"[2 * _SUPERSCRIPTS[power] - 2])
    return "/".join(parts)


def axis_label(channel: str) -> str:
    return f"{channel} ({display_unit(channel)[1]})"


def term_unit(term: Term) -> str:
    """Unit of a parameter multiplying ``term``: 1/rad per power of an angle, ``–`` when dimensionless."""
    power = sum(k for v, k in term.factors if v in ("alpha", "beta", "de", "da", "dr", *ABSOLUTE))
    return "–" if power == 0 else "1/rad" if power == 1 else f"1/rad{'²³⁴⁵⁶⁷⁸⁹'[power - 2] if power <= 9 else f'^{power}'}"


def parameter_unit(parameter: ParameterId | str) -> str:
    """Unit of an estimated parameter (or of an aerodynamic one given as ``"COEF: TERM"``): per unit
    of the term, an initial state or a bias in its channel's SI unit, an estimator's own ``–``."""
    if isinstance(parameter, str):
        parameter = ParameterId("aero", parameter)
    if parameter.kind == "aero":
        return term_unit(parse_effect(parameter.name).term)
    return RECORD_UNITS.get(parameter.name, "–") if parameter.kind in ("x0", "bias") else "–"


def stride(n: int) -> int:
    """Step that decimates a series of ``n`` points to at most :data:`MAX_POINTS` for display."""
    return max(1, math.ceil(n / MAX_POINTS))


def none_nan(values: Iterable[float | None]) -> list[float]:
    return [np.nan if v is None else v for v in values]


def flight_condition(records) -> str:
    """The aircraft and the flight condition of ``records`` in words a flight-test engineer reads:
    mean true airspeed, angle of attack and sideslip (deg), altitude when recorded, air density."""
    first = records[0]
    name = first.aircraft_data.name if first.aircraft_data is not None else "aircraft unnamed"
    parts = []
    for channel, label, digits in (("V", "V", 1), ("alpha", "alpha", 1), ("beta", "beta", 1), ("h", "altitude", 0)):
        if all(channel in r for r in records):
            scale, unit = display_unit(channel)
            mean = float(np.mean(np.concatenate([r[channel] for r in records]))) * scale
            mean = 0.0 if round(mean, digits) == 0.0 else mean  # no "-0.0"
            parts.append(f"{label} {mean:.{digits}f} {unit}")
    if first.rho is not None:
        parts.append(f"rho {first.rho:.3g} kg/m³")
    flown = sum(r.duration for r in records)
    what = f"{len(records)} records, {flown:.1f} s" if len(records) > 1 else f"{flown:.1f} s"
    return f"{name}; flight condition (mean over the {what}): " + ", ".join(parts)
