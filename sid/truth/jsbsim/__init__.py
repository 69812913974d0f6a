"""The default truth aircraft: a JSBSim aircraft flown as a bare airframe (:class:`JSBSimTruth`).

``airframe`` reads an aircraft's own XML files (control channels, limits, the tables' range) and
writes the bare-airframe copy; ``conditions`` gives each aircraft's default flight condition;
``trim`` trims; ``truth`` flies.
"""
from sid.truth.jsbsim.airframe import FT, LBF, SLUG, SLUG_FT2, SLUG_FT3, installed_aircraft
from sid.truth.jsbsim.conditions import DEFAULT_CONDITIONS, DefaultCondition
from sid.truth.jsbsim.truth import INTEGRATORS, JSBSimTruth

__all__ = [
    "DEFAULT_CONDITIONS", "DefaultCondition", "FT", "INTEGRATORS", "JSBSimTruth", "LBF", "SLUG", "SLUG_FT2",
    "SLUG_FT3", "installed_aircraft",
]
