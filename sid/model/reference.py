"""The reference point of Hall, Gupta and Tyler's Eq. (1): the condition a model's polynomials expand about.

In every term of degree two or more, ``alpha`` and ``beta`` are deviations from the reference
(``alpha*da`` is ``(alpha - alpha_ref)*da``), so a linear term's coefficient is the local derivative
there and a product with alpha does not duplicate the control it multiplies; terms of degree one
are unchanged (the constant absorbs the offset). ``vhat`` divides by the reference speed.

The model file may set the point (``[model] reference = {alpha = 0.21, beta = 0.0, V = 104.67}``,
rad and m/s); what it leaves out is decided here, once, from the records: alpha and beta are the
mean of the first record (``docs/models.md``), V the mean airspeed over all of
them (the records share one ``vhat``).
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np

from sid.errors import ModelError


@dataclasses.dataclass(frozen=True)
class Reference:
    """The reference condition: ``alpha`` and ``beta`` in rad, ``V`` in m/s."""

    alpha: float = 0.0
    beta: float = 0.0
    V: float = 1.0

    def to_json(self) -> dict[str, float]:
        """``{"alpha", "beta", "V"}`` as every command's JSON states it (rad, rad, m/s)."""
        return {"alpha": float(self.alpha), "beta": float(self.beta), "V": float(self.V)}

    def summary(self) -> str:
        return f"reference alpha {math.degrees(self.alpha):.2f} deg, beta {math.degrees(self.beta):.2f} deg, V {self.V:.2f} m/s"


def parse_reference(table: object, source: str) -> dict[str, float]:
    """The model file's ``[model] reference`` table as ``{"alpha", "beta", "V"}`` (the keys given).

    Angles must be in rad: an angle beyond 90 deg (e.g. ``alpha = 12``, degrees by mistake) is refused.
    """
    example = "{alpha = 0.21, beta = 0.0, V = 104.67} (rad, rad, m/s)"
    if not isinstance(table, Mapping) or set(table) - {"alpha", "beta", "V"}:
        keys = "" if not isinstance(table, Mapping) else f" (unknown key(s): {', '.join(sorted(set(table) - {'alpha', 'beta', 'V'}))})"
        raise ModelError(f"{source}: [model] reference must be a table like {example}{keys}")
    out = {}
    for key, value in table.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ModelError(f"{source}: [model] reference {key} must be a finite number, got {value!r}")
        out[key] = float(value)
    for angle in ("alpha", "beta"):
        if angle in out and abs(out[angle]) > math.pi / 2:
            raise ModelError(
                f"{source}: [model] reference {angle} = {out[angle]} is beyond 90 deg; the reference angles are in "
                f"rad (write {math.radians(out[angle]):.4f} for {out[angle]} deg)"
            )
    if "V" in out and not out["V"] > 0.0:
        raise ModelError(f"{source}: [model] reference V must be positive, got {out['V']}")
    return out


def decide_reference(alpha: float | None, beta: float | None, V: float | None, records: Sequence) -> Reference:
    """The reference with the model's given values (None where not given) completed from ``records``.

    Alpha and beta default to the mean of the first record (zero where it lacks the channel), V to
    the mean airspeed over all records (1 m/s without one: then no term may use ``vhat``).
    """
    first = records[0] if records else None
    mean = lambda ch: float(np.mean(first[ch])) if first is not None and ch in first else 0.0  # noqa: E731
    if V is None:
        speeds = [r["V"] for r in records if "V" in r]
        V = float(np.mean(np.concatenate(speeds))) if speeds else None
    return Reference(mean("alpha") if alpha is None else alpha, mean("beta") if beta is None else beta,
                     1.0 if V is None else V)
