"""The default truth aircraft: a JSBSim aircraft flown as a bare airframe (:class:`JSBSimTruth`).

``airframe`` reads an aircraft's own XML files (control channels, limits, the tables' range) and
writes the bare-airframe copy; ``conditions`` gives each aircraft's default flight condition;
``trim`` trims; ``truth`` flies.
"""
from __future__ import annotations

import importlib
from typing import Any

_HOME = {
    "FT": "airframe", "LBF": "airframe", "SLUG": "airframe", "SLUG_FT2": "airframe", "SLUG_FT3": "airframe",
    "installed_aircraft": "airframe", "DEFAULT_CONDITIONS": "conditions", "DefaultCondition": "conditions",
    "INTEGRATORS": "truth", "JSBSimTruth": "truth",
}
"""Loaded on first use, so the defaults table (``conditions``) reads without JSBSim or numpy."""

__all__ = sorted(_HOME)


def __getattr__(name: str) -> Any:
    if name in _HOME:
        return getattr(importlib.import_module(f"sid.truth.jsbsim.{_HOME[name]}"), name)
    raise AttributeError(f"module 'sid.truth.jsbsim' has no attribute {name!r}")
