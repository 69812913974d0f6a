"""Local estimates joined into a global model: every parameter of Eq. (1) as a polynomial in alpha.

One maneuver at one trim gives local derivatives; a simulation needs them as functions of alpha
(Hall, Gupta and Tyler's Eq. (1) with polynomials in alpha). Each parameter's estimates at the
flown trims ``alpha_i`` with their bounds ``s_i`` are fitted by weighted least squares,
``theta(alpha) = sum_k c_k x^k`` with ``x = (alpha - center) / scale`` (the flown span mapped to
[-1, 1], for conditioning), weights ``1 / s_i^2``. The order is chosen on the points by the
partial F-ratio of the next power against the weighted residual (forward, as stepwise regression
enters terms: the next power enters while its partial F exceeds the threshold at the confidence
asked), up to :data:`MAX_ORDER` and always leaving a residual degree of freedom.

The covariance of the polynomial's coefficients is ``(A^T W A)^-1`` times the weighted residual
variance where that exceeds one (the points scatter more than their bounds say, as Cramér-Rao
bounds of flight data usually do), so the band ``sqrt(a^T P a)`` is never narrower than either the
bounds or the scatter allow.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sid.errors import ModelError
from sid.regression import f_threshold

MAX_ORDER = 3
"""Highest power of alpha a parameter's global polynomial may take."""

CONFIDENCE = 0.95
"""Confidence of the partial-F test that admits the next power of alpha."""


@dataclasses.dataclass(frozen=True)
class OrderStep:
    """One test of the order selection: ``order`` tried, its partial F and the threshold it had to pass."""

    order: int
    partial_f: float
    f_in: float

    @property
    def entered(self) -> bool:
        return self.partial_f > self.f_in


@dataclasses.dataclass(frozen=True)
class TermFit:
    """One parameter's global polynomial in alpha.

    Attributes
    ----------
    name : the parameter, ``"COEF: TERM"``.
    alpha, value, std : the local estimates it was fitted to: trim alpha (rad), value and bound
        (units of the parameter).
    center, scale : rad; the polynomial's variable is ``(alpha - center) / scale``.
    coefficients : of the powers 0..order of that variable, lowest first.
    covariance : of ``coefficients``.
    variance_factor : the weighted residual variance the covariance was scaled by (1 where the
        points scatter within their bounds, or no degree of freedom is left).
    steps : the order selection's tests.
    """

    name: str
    alpha: NDArray[np.float64]
    value: NDArray[np.float64]
    std: NDArray[np.float64]
    center: float
    scale: float
    coefficients: NDArray[np.float64]
    covariance: NDArray[np.float64]
    variance_factor: float
    steps: tuple[OrderStep, ...] = ()

    @property
    def order(self) -> int:
        return len(self.coefficients) - 1

    @property
    def alpha_range(self) -> tuple[float, float]:
        """The flown span of this parameter's points, rad."""
        return float(np.min(self.alpha)), float(np.max(self.alpha))

    def basis(self, alpha: ArrayLike) -> NDArray[np.float64]:
        x = (np.atleast_1d(np.asarray(alpha, dtype=float)) - self.center) / self.scale
        return np.vander(x, self.order + 1, increasing=True)

    def evaluate(self, alpha: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Value and standard deviation (from the fit's covariance) at ``alpha`` (rad)."""
        A = self.basis(alpha)
        variance = np.einsum("ni,ij,nj->n", A, self.covariance, A)
        return A @ self.coefficients, np.sqrt(np.maximum(variance, 0.0))

    def extrapolated(self, alpha: float) -> bool:
        low, high = self.alpha_range
        return not low - 1e-9 <= alpha <= high + 1e-9

    def to_json(self) -> dict[str, Any]:
        return {
            "order": self.order, "center_rad": self.center, "scale_rad": self.scale,
            "coefficients": [float(c) for c in self.coefficients],
            "covariance": [[float(v) for v in row] for row in self.covariance],
            "variance_factor": self.variance_factor,
            "points": {"alpha_rad": [float(a) for a in self.alpha], "value": [float(v) for v in self.value],
                       "std": [float(s) for s in self.std]},
            "order_tests": [{"order": s.order, "partial_f": s.partial_f, "f_in": s.f_in, "entered": s.entered}
                            for s in self.steps],
        }

    @classmethod
    def from_json(cls, name: str, data: Mapping[str, Any]) -> TermFit:
        points = data["points"]
        steps = tuple(OrderStep(int(s["order"]), float(s["partial_f"]), float(s["f_in"])) for s in data.get("order_tests", ()))
        return cls(name, np.asarray(points["alpha_rad"], float), np.asarray(points["value"], float),
                   np.asarray(points["std"], float), float(data["center_rad"]), float(data["scale_rad"]),
                   np.asarray(data["coefficients"], float), np.asarray(data["covariance"], float),
                   float(data["variance_factor"]), steps)


def _weighted_fit(A: NDArray, y: NDArray, w: NDArray) -> tuple[NDArray, NDArray, float]:
    """Coefficients, ``(A^T W A)^-1`` and the weighted residual sum of squares."""
    Aw = A * np.sqrt(w)[:, None]
    yw = y * np.sqrt(w)
    coefficients, *_ = np.linalg.lstsq(Aw, yw, rcond=None)
    unscaled = np.linalg.pinv(Aw.T @ Aw)
    residual = yw - Aw @ coefficients
    return coefficients, unscaled, float(residual @ residual)


def fit_term(name: str, alpha: ArrayLike, value: ArrayLike, std: ArrayLike, *, max_order: int = MAX_ORDER,
             confidence: float = CONFIDENCE) -> TermFit:
    """The global polynomial of one parameter from its local estimates (see the module docstring).

    ``alpha`` in rad, ``value`` and ``std`` (positive) in the parameter's units, one entry per point.
    """
    alpha, value, std = (np.asarray(v, dtype=float).ravel() for v in (alpha, value, std))
    if not (len(alpha) == len(value) == len(std)) or len(alpha) == 0:
        raise ModelError(f"{name}: the global fit needs as many alphas, values and bounds, at least one (got "
                         f"{len(alpha)}, {len(value)}, {len(std)})")
    if not np.all(np.isfinite(np.concatenate([alpha, value, std]))) or np.any(std <= 0.0):
        raise ModelError(f"{name}: every local estimate needs a finite value and a positive finite bound")
    n = len(alpha)
    low, high = float(alpha.min()), float(alpha.max())
    center = 0.5 * (low + high)
    scale = 0.5 * (high - low) if high > low else 1.0
    x = (alpha - center) / scale
    w = 1.0 / std**2
    distinct = len(np.unique(np.round(alpha, 9)))
    top = min(max_order, distinct - 2, n - 2) if n >= 3 else 0
    order = 0
    coefficients, unscaled, rss = _weighted_fit(np.ones((n, 1)), value, w)
    steps = []
    for k in range(1, max(top, 0) + 1):
        trial = _weighted_fit(np.vander(x, k + 1, increasing=True), value, w)
        dof = n - (k + 1)
        if trial[2] > 0.0:
            partial = (rss - trial[2]) / (trial[2] / dof)
        else:  # the lower order fits exactly already, or only the higher one does
            partial = math.inf if rss > 0.0 else 0.0
        step = OrderStep(k, float(partial), f_threshold(confidence, dof))
        steps.append(step)
        if not step.entered:
            break
        order, (coefficients, unscaled, rss) = k, trial
    dof = n - (order + 1)
    factor = max(1.0, rss / dof) if dof > 0 else 1.0
    return TermFit(name, alpha, value, std, center, scale, coefficients, unscaled * factor, float(factor), tuple(steps))


@dataclasses.dataclass(frozen=True)
class GlobalModel:
    """Every parameter's global polynomial; ``alpha_range`` (rad) spans all the flown points."""

    terms: Mapping[str, TermFit]
    alpha_range: tuple[float, float]

    def extrapolated(self, alpha: float) -> bool:
        """True where ``alpha`` (rad) lies outside the flown points."""
        low, high = self.alpha_range
        return not low - 1e-9 <= alpha <= high + 1e-9

    def at(self, alpha: float) -> dict[str, tuple[float, float]]:
        """Parameter name -> (value, std) at ``alpha`` (rad)."""
        out = {}
        for name, fit in self.terms.items():
            value, std = fit.evaluate(alpha)
            out[name] = (float(value[0]), float(std[0]))
        return out

    def to_json(self) -> dict[str, Any]:
        return {"alpha_range_rad": list(self.alpha_range), "terms": {n: f.to_json() for n, f in self.terms.items()}}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> GlobalModel:
        low, high = data["alpha_range_rad"]
        return cls({n: TermFit.from_json(n, f) for n, f in data["terms"].items()}, (float(low), float(high)))

    def summary(self) -> str:
        low, high = (math.degrees(a) for a in self.alpha_range)
        width = max([9] + [len(n) for n in self.terms])
        lines = [f"global model over alpha {low:.1f}-{high:.1f} deg: {len(self.terms)} parameters",
                 f"{'parameter':<{width}}  points  order  variance factor"]
        lines += [f"{n:<{width}}  {len(f.alpha):>6}  {f.order:>5}  {f.variance_factor:>15.3g}" for n, f in self.terms.items()]
        return "\n".join(lines)


def fit_global(estimates: Sequence[tuple[float, Mapping[str, tuple[float, float]]]], *, max_order: int = MAX_ORDER,
               confidence: float = CONFIDENCE) -> GlobalModel:
    """Join local estimates: ``[(alpha_rad, {parameter: (value, std)}), ...]``, one entry per point.

    A parameter is fitted on the points that estimated it (structure determination may keep a
    term at some trims only).
    """
    if not estimates:
        raise ModelError("the global model needs at least one identified point")
    names: list[str] = []
    for _, local in estimates:
        names += [n for n in local if n not in names]
    terms = {}
    for name in names:
        rows = [(a, *local[name]) for a, local in estimates if name in local]
        a, v, s = (np.array(c) for c in zip(*rows))
        terms[name] = fit_term(name, a, v, s, max_order=max_order, confidence=confidence)
    alphas = [a for a, _ in estimates]
    return GlobalModel(terms, (float(min(alphas)), float(max(alphas))))
