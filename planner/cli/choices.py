"""The values the options with a fixed set of answers take, as choice lists typer shows and checks.

The values are the interface's spellings (``--method output-error``); plain enums of strings, so
this module imports nothing and ``sidplan --help`` stays quick.
"""
from __future__ import annotations

from enum import Enum


class Method(str, Enum):
    """Maximum-likelihood estimator of ``identify``."""

    output_error = "output-error"
    filter_error = "filter-error"
    frequency = "frequency"


class Domain(str, Enum):
    """Where ``regress`` determines the structure."""

    time = "time"
    frequency = "frequency"


class Criterion(str, Enum):
    """Which model of the stepwise path structure determination keeps."""

    total_f = "total_f"
    pse = "pse"
    none = "none"


class Multiplicity(str, Enum):
    """How F-in treats the several candidates offered at a step."""

    sidak = "sidak"
    none = "none"


class ReportFormat(str, Enum):
    """A rendering of a report besides its report.json."""

    html = "html"
    pdf = "pdf"


def values(chosen: list[Enum] | None) -> tuple[str, ...]:
    """The chosen members' values, each once, in the order given."""
    return tuple(dict.fromkeys(c.value for c in chosen or ()))
