"""Errors that sidplan reports to its user as one paragraph, without a traceback.

Every error raised on bad input or a failed estimate derives from :class:`SidplanError`, so the CLI
can tell a user's problem (exit 1, a message) from a bug (a traceback).
"""
from __future__ import annotations


class SidplanError(Exception):
    """Base of all errors that are the user's to fix: bad files, bad options, failed estimates."""


class RecordError(SidplanError):
    """A flight record (CSV + JSON sidecar) that cannot be read or fails validation."""


class ModelError(SidplanError):
    """A model file, term name or effect name that is not valid."""


class ConfigError(SidplanError):
    """An experiment file or option that is not valid."""


class SimulationError(SidplanError):
    """A simulation that cannot be run or that diverged (for example a departure)."""


class EstimationError(SidplanError):
    """An estimate that failed: divergence, unidentifiable parameters, no convergence."""
