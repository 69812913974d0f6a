"""Local estimates joined into a global model: every parameter of Eq. (1) as a polynomial in alpha.

One maneuver at one trim gives local derivatives; a simulation needs them as functions of alpha
(Hall, Gupta and Tyler's Eq. (1) with polynomials in alpha). Each parameter's estimates at the
flown trims ``alpha_i`` with their bounds ``s_i`` are fitted by weighted least squares,
``theta(alpha) = sum_k c_k x^k`` with ``x = (alpha - center) / scale`` (the flown span mapped to
[-1, 1], for conditioning), weights ``1 / (s_i^2 + tau^2)``.

``tau`` is the points' scatter beyond their bounds, estimated for each order as the smallest value
that brings the weighted residual to its expectation, ``sum r_i^2 / (s_i^2 + tau^2) = n - order - 1``
(zero where the points scatter within their bounds). Cramér-Rao bounds of flight data are optimistic,
by factors of several, and a local estimate carries the error of the local model's structure
besides: weights ``1 / s_i^2`` alone hand a curve to the two or three points with the smallest
bounds, whose misfit then hides every power of alpha from the order test (measured on JSBSim's F-16,
whose Cn_beta falls from 0.22 to 0.06 between 10 and 30 deg with bounds of 0.0003-0.005: it kept
order zero).

The order is chosen on the points: the lowest order that no higher one (up to :data:`MAX_ORDER`,
always leaving :data:`MIN_DOF` residual degrees of freedom) improves significantly, by the partial
F-ratio of the powers it adds, both weighted with the higher order's ``tau``, at the confidence
asked over all the higher orders tried (Sidak). Testing every
higher order, not only the next, keeps a hump without a linear trend (the F-16's Cl_beta rises to 15
deg and falls past 25) from hiding the quadratic, as a forward test of the next power would. The covariance of the polynomial's coefficients is
``(A^T W A)^-1``, so the band ``sqrt(a^T P a)`` holds both the bounds and the scatter.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq
from scipy.stats import f as f_distribution

from sid.errors import ModelError

MAX_ORDER = 3
"""Highest power of alpha a parameter's global polynomial may take."""

CONFIDENCE = 0.95
"""Confidence of the partial-F tests that admit a higher power of alpha."""

MIN_DOF = 2
"""Residual degrees of freedom a global polynomial always leaves: with one, ``tau`` and the order
test rest on a single residual, and a cubic through five points chased one estimate 1.5 of its bounds
off the table aircraft's linear Cn_p."""


@dataclasses.dataclass(frozen=True)
class OrderStep:
    """One test of the order selection: ``order`` tried against ``lower``, the partial F of the
    powers it adds and the threshold it had to pass."""

    lower: int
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
    scatter : ``tau``, the points' scatter beyond their bounds (units of the parameter; 0 where
        they scatter within them, or no degree of freedom is left).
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
    scatter: float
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
            "scatter": self.scatter,
            "points": {"alpha_rad": [float(a) for a in self.alpha], "value": [float(v) for v in self.value],
                       "std": [float(s) for s in self.std]},
            "order_tests": [{"lower": s.lower, "order": s.order, "partial_f": s.partial_f, "f_in": s.f_in, "entered": s.entered}
                            for s in self.steps],
        }

    @classmethod
    def from_json(cls, name: str, data: Mapping[str, Any]) -> TermFit:
        points = data["points"]
        steps = tuple(OrderStep(int(s["lower"]), int(s["order"]), float(s["partial_f"]), float(s["f_in"]))
                      for s in data.get("order_tests", ()))
        return cls(name, np.asarray(points["alpha_rad"], float), np.asarray(points["value"], float),
                   np.asarray(points["std"], float), float(data["center_rad"]), float(data["scale_rad"]),
                   np.asarray(data["coefficients"], float), np.asarray(data["covariance"], float),
                   float(data["scatter"]), steps)


def _weighted_fit(A: NDArray, y: NDArray, w: NDArray) -> tuple[NDArray, NDArray, float]:
    """Coefficients, ``(A^T W A)^-1`` and the weighted residual sum of squares."""
    Aw = A * np.sqrt(w)[:, None]
    yw = y * np.sqrt(w)
    coefficients, *_ = np.linalg.lstsq(Aw, yw, rcond=None)
    unscaled = np.linalg.pinv(Aw.T @ Aw)
    residual = yw - Aw @ coefficients
    return coefficients, unscaled, float(residual @ residual)


def _rss(A: NDArray, y: NDArray, w: NDArray) -> float:
    sw = np.sqrt(w)
    coefficients, *_ = np.linalg.lstsq(A * sw[:, None], y * sw, rcond=None)
    return float(np.sum(w * (y - A @ coefficients) ** 2))


def _scatter(A: NDArray, y: NDArray, std: NDArray) -> float:
    """``tau`` of the module docstring for the basis ``A``: the root of ``chi2(tau^2) = n - columns``
    (``chi2`` falls as ``tau`` grows, so the root is bracketed and unique)."""
    dof = len(y) - A.shape[1]
    if dof <= 0:
        return 0.0

    def excess(tau2: float) -> float:
        return _rss(A, y, 1.0 / (std**2 + tau2)) - dof

    if excess(0.0) <= 0.0:
        return 0.0
    # At the unweighted residual variance chi2 is at most dof: sum r^2 / (s^2 + tau^2) <= rss / tau^2.
    high = _rss(A, y, np.ones_like(y)) / dof
    return math.sqrt(brentq(excess, 0.0, high, xtol=1e-12 * high, rtol=1e-10)) if excess(high) < 0.0 else math.sqrt(high)


def _order_test(basis: NDArray, value: NDArray, w: NDArray, lower: int, order: int, confidence: float) -> OrderStep:
    """Partial F of the powers ``lower + 1 .. order`` against the residual of ``order``."""
    rss_lower = _rss(basis[:, : lower + 1], value, w)
    rss = _rss(basis[:, : order + 1], value, w)
    added, dof = order - lower, len(value) - (order + 1)
    if rss > 0.0:
        partial = (rss_lower - rss) / added / (rss / dof)
    else:  # the lower order fits exactly already, or only the higher one does
        partial = math.inf if rss_lower > 0.0 else 0.0
    return OrderStep(lower, order, float(partial), float(f_distribution.ppf(confidence, added, dof)))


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
    distinct = len(np.unique(np.round(alpha, 9)))
    top = max(min(max_order, distinct - 1 - MIN_DOF, n - 1 - MIN_DOF), 0)
    basis = np.vander(x, top + 1, increasing=True)
    taus = [_scatter(basis[:, : k + 1], value, std) for k in range(top + 1)]
    steps: list[OrderStep] = []
    for order in range(top + 1):
        for k in range(order + 1, top + 1):
            # Sidak over the higher orders tried: a constant truth gains a power at most 1 - confidence of the time.
            level = confidence ** (1.0 / (top - order))
            steps.append(_order_test(basis, value, 1.0 / (std**2 + taus[k] ** 2), order, k, level))
            if steps[-1].entered:
                break
        else:  # no higher order improves on this one
            break
    tau = taus[order]
    coefficients, covariance, _ = _weighted_fit(np.vander(x, order + 1, increasing=True), value, 1.0 / (std**2 + tau**2))
    return TermFit(name, alpha, value, std, center, scale, coefficients, covariance, float(tau), tuple(steps))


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
                 f"{'parameter':<{width}}  points  order  scatter beyond bounds"]
        lines += [f"{n:<{width}}  {len(f.alpha):>6}  {f.order:>5}  {f.scatter:>21.3g}" for n, f in self.terms.items()]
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
