"""Models, simulation and estimation for flight-test system identification.

The public names below are loaded on first use (``sid.FlightRecord`` imports :mod:`sid.data.record`
then), so ``import sid`` stays cheap and a module deep in the package can import its neighbours
without a cycle through this file. Units are SI and radians throughout; the file formats are in
the project's ``docs/``.
"""
from __future__ import annotations

import importlib
from typing import Any

_HOME = {
    "Aircraft": "sid.flight.aircraft", "Condition": "sid.flight.condition", "TrimPoint": "sid.flight.condition",
    "SidplanError": "sid.errors", "RecordError": "sid.errors", "ModelError": "sid.errors", "ConfigError": "sid.errors",
    "SimulationError": "sid.errors", "EstimationError": "sid.errors",
    "FlightRecord": "sid.data.record", "ColumnMap": "sid.data.convert", "convert": "sid.data.convert",
    "ModelSpec": "sid.model.spec", "read_model": "sid.model.spec",
    "StructureResult": "sid.structure.determine", "determine_structure": "sid.structure.determine",
    "Identification": "sid.identification", "identify": "sid.identification",
    "EstimationResult": "sid.estimation.base", "OutputError": "sid.estimation.output_error",
    "FilterError": "sid.estimation.filter_error",
    "Information": "sid.estimation.information", "WeakDirection": "sid.estimation.information",
    "Diagnosis": "sid.diagnosis.result", "diagnose": "sid.diagnosis.tracing",
    "CoefficientCurve": "sid.estimation.curves", "coefficient_curves": "sid.estimation.curves",
    "TruthSimulator": "sid.truth.base", "make_truth": "sid.truth",
    "atomic_write": "sid.data.files",
}

__all__ = sorted(_HOME)


def __getattr__(name: str) -> Any:
    if name in _HOME:
        return getattr(importlib.import_module(_HOME[name]), name)
    raise AttributeError(f"module 'sid' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
