"""Physical plausibility of an effect's estimate, and which channels a model depends on.

A significant estimate can still be nonsense: a rate gyro biased by 15 deg/s, a term whose
contribution is larger than everything its coefficient does over the record. Such an estimate is
the model's error absorbed by a parameter that happens to fit it, not the effect named; the
diagnosis reports it as "implausible: model error?" and does not add it.

Default ranges (SI; a scale error ``k`` as a fraction, ``measured = (1 + k) true``):

=================  ==============================  ===========
kind               channels                        range
=================  ==============================  ===========
bias               rate gyros ``p q r``            1 deg/s
bias               vanes and attitudes, surfaces   3 deg
bias               accelerometers ``ax ay az``     0.5 m/s^2
bias               airspeed ``V``                  5 m/s
scale              any                             -0.2 .. +0.2
delay              any                             -0.3 .. +0.3 s
=================  ==============================  ===========

A model file overrides them in a ``[plausible]`` table keyed by effect (``"bias(p)" = 0.035``) or by
kind (``scale = [-0.1, 0.1]``), a number meaning ``-x .. +x``.

An aerodynamic term is implausible when its contribution's range over the record,
``max(c x) - min(c x)``, exceeds the range the record gives its coefficient (the equation-error
coefficient of :func:`sid.structure.equation_error.measured_coefficients`): a term cannot move the
coefficient by more than the coefficient moves.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from sid.errors import ModelError
from sid.model.spec import ModelSpec
from sid.model.terms import SENSOR_EFFECTS, SensorEffect, parse_effect

RATE_GYROS = ("p", "q", "r")
ACCELEROMETERS = ("ax", "ay", "az")

DEFAULT_RANGES: dict[str, tuple[float, float]] = {
    **{f"bias({ch})": (-np.radians(1.0), np.radians(1.0)) for ch in RATE_GYROS},
    **{f"bias({ch})": (-np.radians(3.0), np.radians(3.0)) for ch in ("alpha", "beta", "phi", "theta", "psi", "de", "da", "dr")},
    **{f"bias({ch})": (-0.5, 0.5) for ch in ACCELEROMETERS},
    "bias(V)": (-5.0, 5.0),
    "scale": (-0.2, 0.2),
    "delay": (-0.3, 0.3),
}
"""Plausible estimates by effect name or, for every channel, by kind (see the module docstring)."""

LONGITUDINAL_CHANNELS = ("V", "alpha", "q", "theta", "ax", "az", "de")
LATERAL_CHANNELS = ("beta", "p", "r", "phi", "ay", "da", "dr")
_CHANNEL_OF = {"alpha": "alpha", "beta": "beta", "phat": "p", "qhat": "q", "rhat": "r", "de": "de", "da": "da",
               "dr": "dr", "alphadot_hat": "alpha", "vhat": "V"}


@dataclasses.dataclass(frozen=True)
class Plausibility:
    """Plausible ranges of sensor errors: effect name or kind -> ``(low, high)`` (SI; see the module docstring)."""

    ranges: Mapping[str, tuple[float, float]] = dataclasses.field(default_factory=lambda: dict(DEFAULT_RANGES))

    @classmethod
    def from_table(cls, table: Mapping[str, Any], source: str = "<model>") -> Plausibility:
        """The defaults overridden by a model file's ``[plausible]`` table."""
        ranges = dict(DEFAULT_RANGES)
        for key, value in table.items():
            if key not in SENSOR_EFFECTS:
                effect = parse_effect(key) if "(" in key else None
                if not isinstance(effect, SensorEffect):
                    raise ModelError(f"{source}: [plausible] key '{key}' is neither a kind ({', '.join(SENSOR_EFFECTS)}) "
                                     "nor a sensor effect like 'bias(p)'")
            if isinstance(value, (int, float)) and not isinstance(value, bool) and value >= 0:
                ranges[key] = (-float(value), float(value))
            elif (isinstance(value, list) and len(value) == 2 and all(isinstance(v, (int, float)) for v in value)
                  and value[0] <= value[1]):
                ranges[key] = (float(value[0]), float(value[1]))
            else:
                raise ModelError(f"{source}: [plausible] '{key}' must be a limit x >= 0 (meaning -x .. x, SI) "
                                 f"or [low, high], got {value!r}")
        return cls(ranges)

    @classmethod
    def from_model_file(cls, data: Mapping[str, Any], source: str = "<model>") -> Plausibility:
        """From a parsed model file (its optional ``[plausible]`` table)."""
        table = data.get("plausible", {})
        if not isinstance(table, Mapping):
            raise ModelError(f"{source}: [plausible] must be a table like {{\"bias(p)\" = 0.02, scale = [-0.1, 0.1]}}")
        return cls.from_table(table, source)

    def range(self, effect: SensorEffect) -> tuple[float, float] | None:
        """The plausible range of ``effect`` (by name, else by kind); None when none is set."""
        return self.ranges.get(effect.name, self.ranges.get(effect.kind))

    def sensor(self, effect: SensorEffect, value: float) -> str:
        """Why ``value`` of ``effect`` is implausible, or '' when it is within its range."""
        from sid.diagnosis.effects.sensors import describe_value

        limits = self.range(effect)
        if limits is None or limits[0] <= value <= limits[1]:
            return ""
        low, high = (describe_value(effect, v) for v in limits)
        return (f"implausible: model error? {effect.name} = {describe_value(effect, value)} is outside the plausible "
                f"{low} .. {high}")


def term_implausible(name: str, contribution: np.ndarray, coefficient: np.ndarray) -> str:
    """Why a term whose contribution along the record is ``contribution`` is implausible for a coefficient
    the record gives as ``coefficient`` (both dimensionless, all records stacked), or ''."""
    moved, spread = float(np.ptp(contribution)), float(np.ptp(coefficient))
    if moved <= spread:
        return ""
    return (f"implausible: model error? {name} would move its coefficient by {moved:.3g} over the record, "
            f"more than the coefficient's own range {spread:.3g}")


def model_channels(spec: ModelSpec) -> set[str]:
    """The channels the model's equations depend on to first order about a symmetric trim.

    They are the outputs it fits, the states it integrates, the channels behind its terms' variables
    and the airspeed (dynamic pressure); the longitudinal states it reads (their trim values set the
    lateral kinematics: ``p sin(alpha)``, ``g cos(theta) sin(phi)``); the lateral states it reads
    only when it integrates, fits or uses a lateral quantity, since in a longitudinal model they enter
    in products of lateral quantities only (``p r``, ``beta^2``), which vanish in symmetric flight;
    and an accelerometer read for a force coefficient the model does not declare, when that force
    drives a state it integrates.
    """
    used = {_CHANNEL_OF[v] for c in spec.coefficients.values() for t in c.terms for v in t.variables if v in _CHANNEL_OF}
    own = set(spec.outputs) | set(spec.states) | used | {"V"}
    channels = own | {"V", "alpha", "q", "theta"}
    if own & set(LATERAL_CHANNELS):
        channels |= {"beta", "p", "r", "phi"}
    declared = set(spec.coefficients)
    for force, body, drives in (("CX", "ax", ("V", "alpha")), ("CY", "ay", ("beta",)), ("CZ", "az", ("V", "alpha"))):
        stability = {"CX": "CD", "CZ": "CL"}.get(force)
        if force not in declared and stability not in declared and set(drives) & set(spec.states):
            channels.add(body)
    return channels
