"""A local model's coefficients and their partial derivatives at its trim, what the global model joins.

A term of degree one in a variable of :data:`PARTIAL_VARIABLES` is joined across the trims as the
local model's partial derivative by that variable at the trim, cross terms included, and a
coefficient's derivative by alpha besides as the cell slopes between neighbouring trims from the
coefficient's values there (:mod:`sid.estimation.global_model`'s docstring, "The values at the
trims"). :func:`trim_values` takes them from a local estimate, :func:`partial_data` turns the
points' values into the data of one parameter's global fit.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sid.model.terms import ABSOLUTE, REFERENCE_OFFSETS, Term


def partial_data(variable: str, points: Sequence[tuple[float, TrimValues, bool]]) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """``(low, high, value, covariance)`` for :func:`sid.estimation.global_model.fit_intervals` of the partial derivative by
    ``variable``: at each point that holds the term (the flag), and for ``alpha`` the cell slope
    between each two neighbouring points besides (:mod:`sid.estimation.global_model`'s docstring). Every datum is linear in the
    points' :class:`TrimValues`, so their covariance maps through: neighbouring cells share a value."""
    points = sorted(points, key=lambda p: p[0])
    offsets = np.cumsum([0] + [len(t.mean) for _, t, _ in points])
    rows, low, high = [], [], []
    for k, (a, values, holds) in enumerate(points):
        if holds:
            rows.append(np.zeros(offsets[-1]))
            rows[-1][offsets[k] + values.index(f"d/{variable}")] = 1.0
            low.append(a), high.append(a)
    if variable == "alpha":
        for k in range(len(points) - 1):
            (a, first, _), (b, second, _) = points[k], points[k + 1]
            width = second.variables["alpha"] - first.variables["alpha"]
            row = np.zeros(offsets[-1])
            for at, values, sign in ((offsets[k], first, -1.0), (offsets[k + 1], second, 1.0)):
                row[at + values.index("value")] += sign / width
                for v in PATH_VARIABLES:  # the trapezoid of the other variables' part of the change
                    change = second.variables[v] - first.variables[v]
                    row[at + values.index(f"d/{v}")] -= 0.5 * change / width
            rows.append(row), low.append(a), high.append(b)
    L = np.array(rows)
    g = np.concatenate([t.mean for _, t, _ in points])
    G = np.zeros((offsets[-1], offsets[-1]))
    for k, (_, t, _) in enumerate(points):
        G[offsets[k]: offsets[k + 1], offsets[k]: offsets[k + 1]] = t.covariance
    return np.array(low), np.array(high), L @ g, L @ G @ L.T


PARTIAL_VARIABLES = ("alpha", "beta", "phat", "qhat", "rhat", "de", "da", "dr")
"""The variables a term of degree one may be in whose global curve is the local model's partial
derivative at the trim (cross terms included), not the term's parameter."""

PATH_VARIABLES = ("beta", "de", "da", "dr")
"""The variables besides alpha whose change between neighbouring trims is taken out of the change of
a coefficient's value (the rates are zero at every trim; ``vhat`` divides by each point's own
reference speed, so its change between points is not the airspeed's)."""


@dataclasses.dataclass(frozen=True)
class TrimValues:
    """One coefficient of one point's local model at its trim: what the cell slopes are made of.

    Attributes
    ----------
    names : ``"value"`` (the coefficient at the trim) and ``"d/VAR"``, its partial derivative by each
        of :data:`PARTIAL_VARIABLES` there (cross terms with the trim's other variables included; per
        rad or per unit nondimensional rate).
    mean : their values, same order.
    covariance : theirs, from the local estimate's covariance.
    variables : :data:`PARTIAL_VARIABLES` at the trim (rad; the rates zero).
    """

    names: tuple[str, ...]
    mean: NDArray[np.float64]
    covariance: NDArray[np.float64]
    variables: Mapping[str, float]

    def index(self, name: str) -> int:
        return self.names.index(name)

    def to_json(self) -> dict[str, Any]:
        return {"names": list(self.names), "mean": [float(v) for v in self.mean],
                "covariance": [[float(v) for v in row] for row in self.covariance],
                "variables": {k: float(v) for k, v in self.variables.items()}}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> TrimValues:
        return cls(tuple(data["names"]), np.asarray(data["mean"], float), np.asarray(data["covariance"], float),
                   {k: float(v) for k, v in data["variables"].items()})


def _term_partial(term: Term, variable: str, variables: Mapping[str, float]) -> float:
    """d term / d variable at ``variables`` (a term of degree two or more about the reference, as it
    is evaluated). A factor in the variable's absolute value (:data:`~sid.model.terms.ABSOLUTE`)
    counts with the variable's sign: the slope on the side of zero the point lies on (neither side,
    zero, at zero itself, where the term has no derivative)."""
    about_reference = term.degree >= 2
    x = [variables[var] - (variables.get(REFERENCE_OFFSETS[var], 0.0) if about_reference and var in REFERENCE_OFFSETS else 0.0)
         for var, _ in term.factors]
    out = 0.0
    for i, (var, power) in enumerate(term.factors):
        inner = 1.0 if var == variable else float(np.sign(variables[variable])) if ABSOLUTE.get(var) == variable else 0.0
        if inner:
            out += inner * power * x[i] ** (power - 1) * math.prod(x[j] ** k for j, (_, k) in enumerate(term.factors) if j != i)
    return float(out)


def trim_values(parameters: Sequence[Any], values: ArrayLike, covariance: ArrayLike,
                variables: Mapping[str, float]) -> dict[str, TrimValues]:
    """Coefficient -> :class:`TrimValues` of a local estimate at its trim.

    ``parameters``: the estimate's aerodynamic parameters (``AeroEffect``: ``coefficient``, ``term``),
    ``values`` and ``covariance`` theirs; ``variables``: every base variable at the trim with the
    reference angles under their :data:`~sid.model.terms.REFERENCE_OFFSETS` keys.
    """
    values, covariance = np.asarray(values, float), np.asarray(covariance, float)
    names = ("value", *(f"d/{v}" for v in PARTIAL_VARIABLES))
    out = {}
    for coefficient in dict.fromkeys(p.coefficient for p in parameters):
        J = np.zeros((len(names), len(parameters)))
        for j, p in enumerate(parameters):
            if p.coefficient == coefficient:
                J[0, j] = float(p.term.evaluate(variables)) if p.term.factors else 1.0
                J[1:, j] = [_term_partial(p.term, v, variables) for v in PARTIAL_VARIABLES]
        out[coefficient] = TrimValues(names, J @ values, J @ covariance @ J.T,
                                      {v: float(variables[v]) for v in PARTIAL_VARIABLES})
    return out
