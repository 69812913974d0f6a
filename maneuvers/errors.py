"""Errors of the maneuvers package (which depends on nothing else of ours)."""
from __future__ import annotations


class ManeuverError(ValueError):
    """A maneuver or signal that is not valid, or that breaks its limits."""
