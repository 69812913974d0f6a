"""The library of candidate missing effects: one module per kind, each a :class:`~sid.diagnosis.effects.base.Detector`.

- :mod:`sid.diagnosis.effects.aero_terms`: missing aerodynamic terms (any term of the grammar up to an order)
  and unsteady ``alphadot_hat`` terms;
- :mod:`sid.diagnosis.effects.sensors`: bias, scale and delay of sensor and control channels;
- :mod:`sid.diagnosis.effects.compatibility`: kinematic inconsistency of the recorded channels (flight-path
  reconstruction).
"""
from __future__ import annotations

from sid.diagnosis.effects.aero_terms import AeroTerms, UnsteadyTerms
from sid.diagnosis.effects.base import Candidate, Detector, FitContext
from sid.diagnosis.effects.compatibility import Compatibility
from sid.diagnosis.effects.sensors import SensorErrors


def default_detectors() -> list[Detector]:
    """One detector of each kind with its default settings."""
    return [AeroTerms(), UnsteadyTerms(), SensorErrors(), Compatibility()]


__all__ = ["AeroTerms", "Candidate", "Compatibility", "Detector", "FitContext", "SensorErrors", "UnsteadyTerms",
           "default_detectors"]
