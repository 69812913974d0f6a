"""How a result shows itself: a short ``repr`` and a notebook view, both from its ``summary()``.

A result holds records, Jacobians and covariances; the dataclass ``repr`` of an evaluation ran to
150,000 characters, which a notebook prints whole. A class that mixes in :class:`Summarised`
(declared ``@dataclasses.dataclass(repr=False)``, so the mixin's ``__repr__`` stands) writes its
``summary()`` and gets ``repr`` as that summary's first line and ``_repr_html_`` as the whole of it.
A bound the data cannot give (infinite) shows as :data:`NOT_IDENTIFIABLE`, and is null in JSON.
"""
from __future__ import annotations

import html
import math

REPR_WIDTH = 160
"""Longest ``repr``, characters."""


class Summarised:
    """Mixin: ``__repr__`` and ``_repr_html_`` from :meth:`summary`."""

    def summary(self) -> str:
        raise NotImplementedError

    def __repr__(self) -> str:
        head = self.summary().split("\n", 1)[0]
        if len(head) > REPR_WIDTH:
            head = head[: REPR_WIDTH - 3] + "..."
        return f"<{type(self).__name__}: {head}>"

    def _repr_html_(self) -> str:
        return f"<pre>{html.escape(self.summary())}</pre>"


NOT_IDENTIFIABLE = "not identifiable (no information)"
"""How a summary shows an infinite Cramér-Rao bound: a parameter the data cannot determine."""


def bound_text(bound: float, spec: str) -> str:
    """A Cramér-Rao bound (or a bound relative to a value) in format ``spec``, or
    :data:`NOT_IDENTIFIABLE` where it is infinite."""
    return NOT_IDENTIFIABLE if math.isinf(bound) else format(bound, spec)


def json_number(value: float) -> float | None:
    """``value`` as a JSON number: None (null) where it is infinite or NaN, which JSON cannot hold."""
    value = float(value)
    return value if math.isfinite(value) else None
