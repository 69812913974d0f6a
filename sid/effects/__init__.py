"""The library of candidate missing effects: one module per kind, each a :class:`~sid.effects.base.Detector`.

- :mod:`sid.effects.aero_terms`: missing aerodynamic terms (any term of the grammar up to an order)
  and unsteady ``alphadot_hat`` terms;
- :mod:`sid.effects.sensors`: bias, scale and delay of sensor and control channels;
- :mod:`sid.effects.compatibility`: kinematic inconsistency of the recorded channels (flight-path
  reconstruction).
"""
from __future__ import annotations

from sid.effects.aero_terms import AeroTerms, UnsteadyTerms
from sid.effects.base import Candidate, Detector, FitContext
from sid.effects.compatibility import Compatibility
from sid.effects.sensors import SensorErrors


def default_detectors() -> list[Detector]:
    """One detector of each kind with its default settings."""
    return [AeroTerms(), UnsteadyTerms(), SensorErrors(), Compatibility()]


__all__ = ["AeroTerms", "Candidate", "Compatibility", "Detector", "FitContext", "SensorErrors", "UnsteadyTerms",
           "default_detectors"]
