"""The input design loop, its CLI (``sidplan``) and the pytest plugin, over :mod:`sid` and :mod:`maneuvers`.

The public names below are loaded on first use, as in :mod:`sid`.
"""
from __future__ import annotations

import importlib
from typing import Any

_HOME = {
    "Experiment": "planner.config", "Limits": "planner.config",
    "Evaluation": "planner.evaluate", "ParameterBound": "planner.evaluate", "evaluate": "planner.evaluate",
    "fly": "planner.evaluate",
    "Plan": "planner.plan", "Iteration": "planner.plan", "MonteCarlo": "planner.plan",
    "design": "planner.loop", "baseline": "planner.loop",
    "DesignProblem": "planner.optimal", "MultisineDesign": "planner.optimal", "ClassicalDesign": "planner.optimal",
    "design_multisine": "planner.optimal", "design_classical": "planner.optimal",
    "monte_carlo": "planner.parallel",
    "plan_report": "planner.reporting", "identification_report": "planner.reporting",
    "diagnosis_report": "planner.reporting",
}

__all__ = sorted(_HOME)


def __getattr__(name: str) -> Any:
    if name in _HOME:
        return getattr(importlib.import_module(_HOME[name]), name)
    raise AttributeError(f"module 'planner' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
