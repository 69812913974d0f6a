"""Identified coefficients as functions of alpha, with their uncertainty from the parameter covariance.

Hall, Gupta and Tyler show the identified model as curves against alpha with bounds (their
Figs. 6 and 9). The terms of a coefficient that differ only in their power of alpha,
``theta_k alpha^k * rest``, add up to one such curve, ``sum_k theta_k alpha^k``: the coefficient
of ``rest`` as a function of alpha (``rest = 1``: the static coefficient at zero of every other
variable). Its standard deviation is ``sqrt(a^T P a)`` with ``a = (alpha^k)`` (alpha less the
reference in terms of degree two or more, Eq. (1)) and ``P`` the covariance of the group's parameters (the inverse Fisher information).
"""
from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from sid.model.terms import Term

if TYPE_CHECKING:
    from sid.estimation.base import EstimationResult
    from sid.model.spec import ModelSpec

LATERAL_COEFFICIENTS = ("CY", "Cl", "Cn")
"""Coefficients whose sideslip derivative is shown even where it does not vary with alpha (Fig. 9)."""


@dataclasses.dataclass(frozen=True)
class CoefficientCurve:
    """``coefficient``'s multiplier of ``rest`` against alpha: ``value`` and ``std`` (units of the
    parameters: per unit of ``rest``) at ``alpha`` (rad)."""

    coefficient: str
    rest: Term
    alpha: NDArray[np.float64]
    value: NDArray[np.float64]
    std: NDArray[np.float64]

    @property
    def static(self) -> bool:
        """True for the coefficient itself (``rest = 1``)."""
        return not self.rest.factors


def coefficient_groups(spec: ModelSpec) -> dict[tuple[str, Term], list[tuple[int, str]]]:
    """Terms of each coefficient grouped by what multiplies the powers of alpha.

    ``(coefficient, rest) -> [(k, parameter name)]`` for terms ``alpha^k * rest``.
    """
    groups: dict[tuple[str, Term], list[tuple[int, str]]] = {}
    for coef, c in spec.coefficients.items():
        for term in c.terms:
            rest = Term(tuple(f for f in term.factors if f[0] != "alpha"))
            groups.setdefault((coef, rest), []).append((term.power("alpha"), f"{coef}: {term.name}"))
    return groups


def coefficient_curves(estimate: EstimationResult, alpha_range: tuple[float, float],
                       points: int = 61) -> list[CoefficientCurve]:
    """The curves of ``estimate`` over ``alpha_range`` (rad) that vary with alpha, and the sideslip
    derivative of each lateral coefficient; a range narrower than 0.5 deg is widened to 0.5 deg
    about its middle. Empty when the model has no such group."""
    chosen = [(key, members) for key, members in coefficient_groups(estimate.spec).items()
              if any(k > 0 for k, _ in members) or (key[1].name == "beta" and key[0] in LATERAL_COEFFICIENTS)]
    low, high = alpha_range
    if high - low < math.radians(0.5):
        middle = 0.5 * (low + high)
        low, high = middle - math.radians(0.25), middle + math.radians(0.25)
    alpha = np.linspace(low, high, points)
    names = list(estimate.names)
    values = np.asarray(estimate.values)
    covariance = np.asarray(estimate.information.covariance)
    reference = estimate.reference.alpha
    curves = []
    for (coef, rest), members in chosen:
        index = [names.index(name) for _, name in members]
        # In a term of degree two or more alpha is the deviation from the reference (Eq. (1)).
        A = np.stack([(alpha - (reference if k + rest.degree >= 2 else 0.0)) ** k for k, _ in members], axis=1)
        variance = np.einsum("ni,ij,nj->n", A, covariance[np.ix_(index, index)], A)
        curves.append(CoefficientCurve(coef, rest, alpha, A @ values[index], np.sqrt(np.maximum(variance, 0.0))))
    return curves
