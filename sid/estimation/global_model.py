"""Local estimates joined into a global model: every parameter of Eq. (1) as a piecewise polynomial in alpha.

One maneuver at one trim gives local derivatives; a simulation needs them as functions of alpha
(Hall, Gupta and Tyler's Eq. (1) with piecewise polynomials or splines in alpha). Each parameter's
estimates at the flown trims ``alpha_i`` with their bounds ``s_i`` are fitted by weighted least
squares, ``theta(alpha) = sum_k c_k x^k`` with ``x = (alpha - center) / scale`` (the flown span
mapped to [-1, 1], for conditioning), weights ``1 / (s_i^2 + tau^2)``.

``tau`` is the points' scatter beyond their bounds, estimated for each order as the smallest value
that brings the weighted residual to its expectation, ``sum r_i^2 / (s_i^2 + tau^2) = n - order - 1``
(zero where the points scatter within their bounds). Cramér-Rao bounds of flight data are optimistic,
by factors of several, and a local estimate carries the error of the local model's structure
besides: weights ``1 / s_i^2`` alone hand a curve to the two or three points with the smallest
bounds, whose misfit then hides every power of alpha from the order test (measured on JSBSim's F-16,
whose Cn_beta falls from 0.22 to 0.06 between 10 and 30 deg with bounds of 0.0003-0.005: it kept
order zero).

With the join ``select`` the order is chosen on the points (the default, ``average``, weighs every
order instead: below): the lowest order that no higher one (up to :data:`MAX_ORDER`,
always leaving :data:`MIN_DOF` residual degrees of freedom) improves significantly, by the partial
F-ratio of the powers it adds, both weighted with the higher order's ``tau`` and against its
residual mean square, never less than the bounds' (points that agree better than their bounds do so
by chance), at the confidence asked over all the higher orders tried (Sidak). Testing every
higher order, not only the next, keeps a hump without a linear trend (the F-16's Cl_beta rises to 15
deg and falls past 25) from hiding the quadratic, as a forward test of the next power would. The covariance of the polynomial's coefficients is
``(A^T W A)^-1``, so the band ``sqrt(a^T P a)`` holds both the bounds and the scatter.

Why an F quantile with the higher order's residual degrees of freedom, with six points a high bar
(one slope against a constant: F(1, 4) at Sidak's 0.983, 15.5; a single test's 7.7): the statistic's
null distribution depends on how far the bounds understate the points' errors, which is not known.
Where they are right (``tau`` zero, the floor binding) it is a chi-square over its degrees of
freedom; where the scatter beyond them dominates it is the unweighted partial F, F(added, n - k - 1)
exactly (``tau`` rescales the weights so the residual mean square is one, and that scale carries its
degrees of freedom); in between it lies below the F. For a scatter common to the points the F is
the least favourable case, so the test keeps its level however large that scatter; errors that are a
large multiple of bounds differing from point to point are not covered (the weights become equal
while the errors are not). Measured (``benchmarks/global_order.py``) over 600 constant truths at six
alphas with the bounds of the F-16 longitudinal campaign's CX_de (0.014-0.057): a power of alpha
entered 0 % of the time with the errors at their bounds, 1.7 % at 3 times, 2.8 % at 5 times, 4.2 %
with one common scatter of 5-20 times the bounds besides, but 6.7 % at 30 times and 8.3 % at 10 000
times the bounds themselves; with the chi-square's bar instead, 2.5 %, 37 % (3 times) and 31 % (one
scatter). Sidak's count is the higher orders tried; in the F's limit the three nested tests' family
level is 4.1 %, not 5 % (the common level that makes it 5 % was tried: the benchmark has its
figures). The price is power: the probe's CX_de (0.080 at 5 deg to -0.036 at 30) got its slope in
53 % of draws at the bounds, 9 % at 3 times.

On the F-16 campaign's CX_de the test is not what keeps the curve a constant: with the probe's own
values at the points' bounds the slope's F is 23 against 15.5; the points' noise and their local models'
bias are (``benchmarks/campaign.py``'s docstring has the figures). On six points no test that keeps its
level however far the bounds understate the errors does much better: in that limit the F is the
uniformly most powerful invariant test of one added power.

**The join ``average``** (``fit_global(..., join="average")``, ``[campaign] join``). A test that cannot
show a power of alpha does not show that it is absent, and the band of the order it keeps is the band
of that order taken as the truth's. On six points that band can be far too narrow where the
precise points are on one side: JSBSim's F-16 CY_rhat is 0.96 to 15 deg and falls to 0.48 at 25,
and with the probe's own values at the lateral campaign's bounds (0.06-0.10 at 5-15 deg, 0.2-0.43
beyond) the slope's F is 1.8, the curve a constant, 0.941 +- 0.043 at 27.5 deg against 0.537: 9.5
of its bands. So the join ``average`` keeps every order, 0 to the highest the points allow, each
weighted by its approximate posterior probability ``exp(-BIC / 2)`` (Schwarz's criterion: the
likelihood with that order's ``tau``, its unknowns counted, ``tau`` among them where it is not
zero), and the curve is the mixture: its coefficients the weighted mean, its covariance ``sum w (P +
d d^T)`` with ``d`` each order's coefficients less the mean (Burnham and Anderson's unconditional
variance), so an order the points can neither show nor exclude widens the band where it differs. The
same CY_rhat: 0.731 +- 0.235 at 27.5 deg, 0.8 of its band. A derivative by alpha with cell slopes
keeps its selected order and steps.

**The values at the trims** (``fit_global`` with each point's
:class:`~sid.estimation.trim_values.TrimValues`). A term of degree
one in a variable is joined as the local model's partial derivative by it at the trim, cross terms
with the trim's other variables included (``Cm: alpha*de`` times the trim elevator adds to
``dCm/dalpha`` there): the local derivative a simulation at that alpha has. A coefficient's value
at the trim is pinned down by the trim itself (Cm is near zero at every trim of the F-16, to 1e-4),
where its local derivative by alpha is not: aerodynamic tables interpolate linearly between
breakpoints, so a derivative changes at a breakpoint and a local estimate there averages two cells
(JSBSim's F-16 has breakpoints every 5 deg; its Cm_alpha changes sign twice between 10 and 30 deg,
while the local estimates at the breakpoints scatter by 0.1 about the cells' means). Between two
neighbouring trims the change of the value is ``int dC/dalpha dalpha`` plus what the other
variables' change along the trims adds (:data:`~sid.estimation.trim_values.PATH_VARIABLES`, by the trapezoid of the two points'
partials, exact where the truth is bilinear): the *cell slope*, the mean of ``dC/dalpha`` over
the cell, to second order its value in the middle for a smooth truth. The alpha derivative's curve
is fitted to the point derivatives and the cell slopes together, each datum the mean of the curve
over its interval of alpha (a point's of zero width), by generalised least squares with the data's
covariance (neighbouring cells share a value). Its structure adds to the polynomial a step of the
derivative at each flown alpha inside the span (the value curve's kink there: one half of the step
at the point itself), removed one at a time by the partial F while one is not significant; the
points and the cells each get their own scatter ``tau`` (restricted maximum likelihood, the cells'
at most the points'), since a point derivative carries its local model's structure error and one scatter for both handed it to
the cells. Where every step stays, the curve is the derivative of the values' linear interpolation;
where the cells pin the curve down alone, its band is theirs, and their bounds are as optimistic
as the local estimates' (by factors of several on the F-16).
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import solve_triangular
from scipy.optimize import brentq, minimize
from scipy.stats import f as f_distribution

from sid.errors import ModelError
from sid.estimation.information import scaled_inverse
from sid.estimation.trim_values import PARTIAL_VARIABLES, TrimValues, partial_data

MAX_ORDER = 3
"""Highest power of alpha a parameter's global polynomial may take."""

CONFIDENCE = 0.95
"""Confidence of the partial-F tests that admit a higher power of alpha."""

JOINS = ("average", "select")
"""How a parameter's curve is made from its points: ``average`` (the default) every order's polynomial
weighted by its approximate posterior probability, ``select`` the polynomial of the order the tests
choose (module docstring; a derivative by alpha with cell slopes is always selected, its steps with it)."""

MIN_DOF = 2
"""Residual degrees of freedom a global polynomial always leaves: with one, ``tau`` and the order
test rest on a single residual, and a cubic through five points chased one estimate 1.5 of its bounds
off the table aircraft's linear Cn_p."""


@dataclasses.dataclass(frozen=True)
class OrderStep:
    """One test of the structure selection: ``order`` tried against ``lower``, or (``knots``, rad, not
    empty) steps of the curve at those flown alphas added to the polynomial of ``order`` = ``lower``
    and the steps kept; the partial F of what it adds and the threshold it had to pass."""

    lower: int
    order: int
    partial_f: float
    f_in: float
    knots: tuple[float, ...] = ()

    @property
    def entered(self) -> bool:
        return self.partial_f > self.f_in


@dataclasses.dataclass(frozen=True)
class TermFit:
    """One parameter's global curve in alpha: a polynomial, plus steps at flown alphas where chosen.

    Attributes
    ----------
    name : the parameter, ``"COEF: TERM"``.
    alpha, value, std : the local estimates it was fitted to: trim alpha (rad), value and bound
        (units of the parameter).
    center, scale : rad; the polynomial's variable is ``(alpha - center) / scale``.
    coefficients : of the powers 0..order of that variable, lowest first, then of the steps.
    covariance : of ``coefficients``.
    scatter : ``tau``, the points' scatter beyond their bounds (units of the parameter; 0 where
        they scatter within them, or no degree of freedom is left); ``cell_scatter`` the cell slopes'.
    steps : the structure selection's tests.
    knots : rad; the curve steps up by its step coefficient at each (half of it at the knot itself).
    cells : the cell slopes it was fitted to besides: ``(low, high, value, std)``, the mean of the
        curve over ``[low, high]`` (rad) from the coefficient's values at two neighbouring trims.
    weights : the join ``average``: each order's weight, 0 to the highest (the coefficients are
        their mixture, of the highest order); empty where the order was selected.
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
    knots: tuple[float, ...] = ()
    cells: tuple[tuple[float, float, float, float], ...] = ()
    cell_scatter: float = 0.0
    weights: tuple[float, ...] = ()

    @property
    def order(self) -> int:
        return len(self.coefficients) - len(self.knots) - 1

    @property
    def alpha_range(self) -> tuple[float, float]:
        """The flown span of this parameter's points, rad."""
        return float(np.min(self.alpha)), float(np.max(self.alpha))

    def basis(self, alpha: ArrayLike) -> NDArray[np.float64]:
        alpha = np.atleast_1d(np.asarray(alpha, dtype=float))
        return _interval_basis(alpha, alpha, self.center, self.scale, self.order, self.knots)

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
            "knots_rad": [float(k) for k in self.knots],
            "coefficients": [float(c) for c in self.coefficients],
            "covariance": [[float(v) for v in row] for row in self.covariance],
            "scatter": self.scatter, "cell_scatter": self.cell_scatter,
            "points": {"alpha_rad": [float(a) for a in self.alpha], "value": [float(v) for v in self.value],
                       "std": [float(s) for s in self.std]},
            "cells": [{"low_rad": c[0], "high_rad": c[1], "value": c[2], "std": c[3]} for c in self.cells],
            "order_tests": [{"lower": s.lower, "order": s.order, "knots_rad": list(s.knots), "partial_f": s.partial_f,
                             "f_in": s.f_in, "entered": s.entered} for s in self.steps],
            "order_weights": [float(w) for w in self.weights],
        }

    @classmethod
    def from_json(cls, name: str, data: Mapping[str, Any]) -> TermFit:
        points = data["points"]
        steps = tuple(OrderStep(int(s["lower"]), int(s["order"]), float(s["partial_f"]), float(s["f_in"]),
                                tuple(float(k) for k in s.get("knots_rad", ())))
                      for s in data.get("order_tests", ()))
        cells = tuple((float(c["low_rad"]), float(c["high_rad"]), float(c["value"]), float(c["std"])) for c in data.get("cells", ()))
        return cls(name, np.asarray(points["alpha_rad"], float), np.asarray(points["value"], float),
                   np.asarray(points["std"], float), float(data["center_rad"]), float(data["scale_rad"]),
                   np.asarray(data["coefficients"], float), np.asarray(data["covariance"], float),
                   float(data["scatter"]), steps, tuple(float(k) for k in data.get("knots_rad", ())), cells,
                   float(data.get("cell_scatter", 0.0)), tuple(float(w) for w in data.get("order_weights", ())))


def _interval_basis(low: NDArray, high: NDArray, center: float, scale: float, order: int,
                    knots: Sequence[float]) -> NDArray[np.float64]:
    """Rows: the mean of each basis function over ``[low, high]`` (rad; its value where they are
    equal): the powers 0..order of ``(alpha - center) / scale``, then a unit step at each knot (one
    half at the knot itself, where a local estimate sees both sides)."""
    width = high - low
    wide = width > 1e-12
    span = np.where(wide, width, 1.0)
    a, b = (low - center) / scale, (high - center) / scale
    columns = [np.where(wide, (b ** (p + 1) - a ** (p + 1)) / ((p + 1) * np.where(wide, b - a, 1.0)), a**p)
               for p in range(order + 1)]
    for knot in knots:
        at = np.where(low > knot + 1e-9, 1.0, np.where(low < knot - 1e-9, 0.0, 0.5))
        columns.append(np.where(wide, np.clip((high - knot) / span, 0.0, 1.0), at))
    return np.column_stack(columns)


def _whiten(A: NDArray, y: NDArray, C: NDArray) -> tuple[NDArray, NDArray]:
    """``A`` and ``y`` times ``L^-1``, ``C = L L^T``: ordinary least squares on them is the fit weighted by ``C^-1``."""
    L = np.linalg.cholesky(C)
    return solve_triangular(L, A, lower=True), solve_triangular(L, y, lower=True)


def _weighted_fit(A: NDArray, y: NDArray, C: NDArray) -> tuple[NDArray, NDArray]:
    """Coefficients and ``(A^T C^-1 A)^-1``."""
    Aw, yw = _whiten(A, y, C)
    coefficients, *_ = np.linalg.lstsq(Aw, yw, rcond=None)
    return coefficients, scaled_inverse(Aw.T @ Aw)


def _rss(A: NDArray, y: NDArray, C: NDArray) -> float:
    """The weighted residual sum of squares ``r^T C^-1 r`` of the fit."""
    Aw, yw = _whiten(A, y, C)
    coefficients, *_ = np.linalg.lstsq(Aw, yw, rcond=None)
    residual = yw - Aw @ coefficients
    return float(residual @ residual)


def _scatter(A: NDArray, y: NDArray, C: NDArray) -> float:
    """``tau`` of the module docstring for the basis ``A``: the root of ``chi2(tau^2) = n - columns``
    with the covariance ``C + tau^2 I`` (``chi2`` falls as ``tau`` grows, so the root is bracketed and unique)."""
    dof = len(y) - A.shape[1]
    if dof <= 0:
        return 0.0
    eye = np.eye(len(y))

    def excess(tau2: float) -> float:
        return _rss(A, y, C + tau2 * eye) - dof

    if excess(0.0) <= 0.0:
        return 0.0
    # At the unweighted residual variance chi2 is at most dof: r^T (C + tau^2 I)^-1 r <= |r|^2 / tau^2.
    high = _rss(A, y, eye) / dof
    return math.sqrt(brentq(excess, 0.0, high, xtol=1e-12 * high, rtol=1e-10)) if excess(high) < 0.0 else math.sqrt(high)


def _inflated(A: NDArray, y: NDArray, C: NDArray, cells: NDArray) -> tuple[NDArray, float, float]:
    """The data's covariance with their scatter beyond the bounds added for the basis ``A``, and that
    scatter: ``tau`` of the points and of the cell slopes (``cells`` marks those rows).

    Points alone: :func:`_scatter`. With cell slopes, two scatters, by restricted maximum likelihood:
    a local derivative carries the error of its local model's structure, a cell slope (from the
    coefficient's values, which the trims pin down) less, and one ``tau`` for both handed the
    points' scatter to the cells. The cells' is at most the points'."""
    eye = np.eye(len(y))
    if not np.any(cells):
        tau = _scatter(A, y, C)
        return C + tau**2 * eye, tau, 0.0
    if len(y) <= A.shape[1]:
        return C, 0.0, 0.0
    high = math.sqrt(_rss(A, y, eye) / (len(y) - A.shape[1]))

    def covariance(taus: NDArray) -> NDArray:
        return C + np.diag(np.where(cells, taus[1] ** 2, taus[0] ** 2))

    def restricted(u: NDArray) -> float:  # minus the restricted log-likelihood, constants dropped
        L = np.linalg.cholesky(covariance(high * np.array([u[0], u[0] * u[1]])))
        Aw, yw = solve_triangular(L, A, lower=True), solve_triangular(L, y, lower=True)
        coefficients, *_ = np.linalg.lstsq(Aw, yw, rcond=None)
        residual = yw - Aw @ coefficients
        return float(2.0 * np.sum(np.log(np.diag(L))) + np.linalg.slogdet(Aw.T @ Aw)[1] + residual @ residual)

    # The cells' scatter as a fraction of the points': where the model leaves few residuals the
    # likelihood cannot tell whose scatter they are (a flat ridge), and the values are the better data.
    # The likelihood may have more than one minimum: the best of a few starts.
    best = min((minimize(restricted, np.array(start), method="L-BFGS-B", bounds=[(0.0, 1.0), (0.0, 1.0)])
                for start in ((0.5, 0.1), (0.5, 0.9), (0.1, 0.5))), key=lambda r: r.fun)
    taus = high * np.array([best.x[0], best.x[0] * best.x[1]])
    return covariance(taus), float(taus[0]), float(taus[1])


def _partial_f(small: NDArray, large: NDArray, y: NDArray, C: NDArray) -> float:
    """Partial F of the columns ``large`` adds to ``small``, against the residual mean square of
    ``large`` and never less than one, the data's own bounds (``C``): residuals within them are
    chance, as ``tau`` floored at zero says, and dividing by them handed powers of alpha to points that
    agree better than their bounds (JSBSim's F-16 CY_da, -0.023 at every alpha: six local estimates
    with a mean square of 0.3 about a line took its slope at F = 21 against the bounds' 6.4)."""
    rss_small, rss = _rss(small, y, C), _rss(large, y, C)
    added, dof = large.shape[1] - small.shape[1], len(y) - large.shape[1]
    return float((rss_small - rss) / added / max(rss / dof, 1.0))


def _select_order(low: NDArray, high: NDArray, value: NDArray, C: NDArray, center: float, scale: float, top: int,
                  confidence: float) -> tuple[int, list[OrderStep]]:
    """The polynomial's order (module docstring) and its tests."""
    basis = _interval_basis(low, high, center, scale, top, ())
    inflated = [_inflated(basis[:, : k + 1], value, C, high > low)[0] for k in range(top + 1)]
    steps: list[OrderStep] = []
    for order in range(top + 1):
        for k in range(order + 1, top + 1):
            # Sidak over the higher orders tried: a constant truth gains a power at most 1 - confidence of the time.
            level = confidence ** (1.0 / (top - order))
            partial = _partial_f(basis[:, : order + 1], basis[:, : k + 1], value, inflated[k])
            steps.append(OrderStep(order, k, partial, float(f_distribution.ppf(level, k - order, len(value) - k - 1))))
            if steps[-1].entered:
                break
        else:  # no higher order improves on this one
            return order, steps
    return top, steps


def _select_knots(low: NDArray, high: NDArray, value: NDArray, C: NDArray, center: float, scale: float, order: int,
                  candidates: list[float], most: int, confidence: float) -> tuple[int, list[float], list[OrderStep]]:
    """The structure with cell slopes: the polynomial of ``order`` against it with a step at every
    candidate (as many as ``most`` columns allow, those nearest the middle of the span first), all
    steps at once; where they are significant the curve is instead the steps on a constant, removed
    one at a time, the smallest partial F first, while one fails its test at the confidence asked.

    All at once and then backward, not one at a time forward: a derivative that changes sign from cell
    to cell (the F-16's Cm_alpha) is a set of steps none of which explains much alone. On a constant:
    with the steps in, the cells carry the curve's shape, and a power of alpha would describe it within
    a cell, which only the points see, with their structure error.

    The removal test is a single test, not Sidak over the steps left: the step tested is the weakest
    of them, not the best. A null step stays only if its own partial F passes the single-test
    quantile, which happens with probability ``1 - confidence``, and the joint test has already asked
    whether the steps together are chance. Sidak's quantile is the bar for the largest of k draws; for
    the smallest it removes real steps whose partial F falls between the two, and the cells either
    side of them are then averaged. Measured on JSBSim's F-16 (``benchmarks/campaign.py``): the
    table's CX_alpha is 0.41 between the rows at 15 and 20 deg, 0.06 to 25 and 0.27 to 30. The
    weakest step, at 25 deg, had partial F 6.6 against Sidak's 12.3 (single test 6.0) and left, then
    the one at 20 deg (2.9 against 9.7), and the curve past 15 deg was one constant, 0.25, missing the
    truth at 17.5 and 22.5 deg by 39 and 300 %; now every step stays (0.38 +- 0.05 and 0.10 +- 0.05,
    against 0.41 and 0.06). The lateral campaigns' joins pass as before (75 of 75 on the F-16, 44 of
    44 on the table aircraft)."""
    middle = 0.5 * (low.min() + high.max())
    knots = sorted(candidates, key=lambda k: abs(k - middle))[: max(most - order - 1, 0)]
    if not knots:
        return order, [], []
    cells = high > low
    large = _interval_basis(low, high, center, scale, order, knots)
    joint = OrderStep(order, order, _partial_f(_interval_basis(low, high, center, scale, order, ()), large, value,
                                               _inflated(large, value, C, cells)[0]),
                      float(f_distribution.ppf(confidence, len(knots), len(value) - large.shape[1])), tuple(knots))
    steps = [joint]
    if not joint.entered:
        return order, [], steps
    knots = sorted(candidates, key=lambda k: abs(k - middle))[: max(most - 1, 0)]
    while knots:
        large = _interval_basis(low, high, center, scale, 0, knots)
        V = _inflated(large, value, C, cells)[0]
        f_in = float(f_distribution.ppf(confidence, 1, len(value) - large.shape[1]))
        tried = [OrderStep(0, 0, _partial_f(_interval_basis(low, high, center, scale, 0, [k for k in knots if k != knot]),
                                            large, value, V), f_in, (knot,)) for knot in knots]
        weakest = min(tried, key=lambda s: s.partial_f)
        steps.append(weakest)
        if weakest.entered:
            break
        knots = [k for k in knots if k not in weakest.knots]
    return 0, sorted(knots), steps


def _averaged(name: str, alpha: NDArray, value: NDArray, C: NDArray, center: float, scale: float, top: int) -> TermFit:
    """The join ``average`` (module docstring): every order's fit, 0 to ``top``, weighted by
    ``exp(-BIC / 2)`` with the likelihood's covariance ``C + tau^2 I`` of that order (its ``tau``
    counted among the parameters where it is not zero), and the mixture's covariance."""
    basis = _interval_basis(alpha, alpha, center, scale, top, ())
    criteria, coefficients, covariances, taus = [], [], [], []
    for order in range(top + 1):
        A = basis[:, : order + 1]
        tau = _scatter(A, value, C)
        V = C + tau**2 * np.eye(len(value))
        c, P = _weighted_fit(A, value, V)
        L = np.linalg.cholesky(V)
        residual = solve_triangular(L, value - A @ c, lower=True)
        unknowns = order + 1 + (tau > 0.0)
        criteria.append(2.0 * np.sum(np.log(np.diag(L))) + residual @ residual + unknowns * math.log(len(value)))
        coefficients.append(np.pad(c, (0, top - order)))
        covariances.append(np.pad(P, (0, top - order)))
        taus.append(tau)
    weights = np.exp(-0.5 * (np.array(criteria) - min(criteria)))
    weights /= weights.sum()
    mean = sum(w * c for w, c in zip(weights, coefficients))
    covariance = sum(w * (P + np.outer(c - mean, c - mean)) for w, c, P in zip(weights, coefficients, covariances))
    return TermFit(name, alpha, value, np.sqrt(np.diag(C)), center, scale, mean, covariance, float(weights @ np.array(taus)),
                   weights=tuple(float(w) for w in weights))


def fit_intervals(name: str, low: ArrayLike, high: ArrayLike, value: ArrayLike, covariance: ArrayLike, *,
                  max_order: int = MAX_ORDER, confidence: float = CONFIDENCE, join: str = "average") -> TermFit:
    """The global curve of one parameter from data that are its mean over intervals of alpha (rad):
    a local estimate is its value at a trim (``low == high``), a cell slope its mean between two.

    ``covariance`` is the data's (positive definite). The polynomial's order is chosen first (or, with
    ``join="average"`` and no cell slopes, every order weighted); where there are cell slopes, steps at
    the flown alphas inside the span are then offered (module docstring).
    """
    if join not in JOINS:
        raise ModelError(f"{name}: the global fit's join must be one of {', '.join(JOINS)}, got {join!r}")
    low, high, value = (np.asarray(v, dtype=float).ravel() for v in (low, high, value))
    C = np.atleast_2d(np.asarray(covariance, dtype=float))
    n = len(value)
    if not (len(low) == len(high) == n) or n == 0 or C.shape != (n, n):
        raise ModelError(f"{name}: the global fit needs as many alphas, values and bounds, at least one (got "
                         f"{len(low)}, {n}, {C.shape[0]})")
    std = np.sqrt(np.maximum(np.diag(C), 0.0))
    if not np.all(np.isfinite(np.concatenate([low, high, value, C.ravel()]))) or np.any(std <= 0.0) or np.any(high < low):
        raise ModelError(f"{name}: every local estimate needs a finite value and a positive finite bound")
    span_low, span_high = float(low.min()), float(high.max())
    center = 0.5 * (span_low + span_high)
    scale = 0.5 * (span_high - span_low) if span_high > span_low else 1.0
    distinct = len({(round(a, 9), round(b, 9)) for a, b in zip(low, high)})
    most = min(distinct, n) - MIN_DOF
    top = max(min(max_order, most - 1), 0)
    wide = high > low
    if join == "average" and not np.any(wide):
        return _averaged(name, low, value, C, center, scale, top)
    order, steps = _select_order(low, high, value, C, center, scale, top, confidence)
    knots: list[float] = []
    if np.any(wide):
        inside = sorted({round(float(a), 12) for a in np.concatenate([low[wide], high[wide]])} - {round(span_low, 12), round(span_high, 12)})
        order, knots, knot_steps = _select_knots(low, high, value, C, center, scale, order, inside, most, confidence)
        steps += knot_steps
    A = _interval_basis(low, high, center, scale, order, knots)
    V, tau, cell_tau = _inflated(A, value, C, wide)
    coefficients, unscaled = _weighted_fit(A, value, V)
    points = ~wide
    cells = tuple((float(a), float(b), float(v), float(s)) for a, b, v, s in zip(low[wide], high[wide], value[wide], std[wide]))
    return TermFit(name, low[points], value[points], std[points], center, scale, coefficients, unscaled, tau,
                   tuple(steps), tuple(knots), cells, cell_tau)


def fit_term(name: str, alpha: ArrayLike, value: ArrayLike, std: ArrayLike, *, max_order: int = MAX_ORDER,
             confidence: float = CONFIDENCE, join: str = "average") -> TermFit:
    """The global polynomial of one parameter from its independent local estimates (see the module docstring).

    ``alpha`` in rad, ``value`` and ``std`` (positive) in the parameter's units, one entry per point.
    """
    alpha, value, std = (np.asarray(v, dtype=float).ravel() for v in (alpha, value, std))
    if not (len(alpha) == len(value) == len(std)) or len(alpha) == 0:
        raise ModelError(f"{name}: the global fit needs as many alphas, values and bounds, at least one (got "
                         f"{len(alpha)}, {len(value)}, {len(std)})")
    if not np.all(np.isfinite(std)) or np.any(std <= 0.0):
        raise ModelError(f"{name}: every local estimate needs a finite value and a positive finite bound")
    return fit_intervals(name, alpha, alpha, value, np.diag(std**2), max_order=max_order, confidence=confidence, join=join)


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
                 f"{'parameter':<{width}}  points  cells  order  scatter beyond bounds  steps at (deg)"]
        lines += [f"{n:<{width}}  {len(f.alpha):>6}  {len(f.cells):>5}  {f'0-{f.order}' if f.order and f.weights else f.order:>5}  {f.scatter:>21.3g}  "
                  + (", ".join(f"{math.degrees(k):.1f}" for k in f.knots) or "-") for n, f in self.terms.items()]
        return "\n".join(lines)


def fit_global(estimates: Sequence[tuple[float, Mapping[str, tuple[float, float]]]],
               at_trim: Sequence[Mapping[str, TrimValues]] | None = None, *, max_order: int = MAX_ORDER,
               confidence: float = CONFIDENCE, join: str = "average") -> GlobalModel:
    """Join local estimates: ``[(alpha_rad, {parameter: (value, std)}), ...]``, one entry per point.

    A parameter is fitted on the points that estimated it (structure determination may keep a
    term at some trims only). ``at_trim``, one mapping per point (coefficient -> :class:`TrimValues`),
    makes a term of degree one in a variable of :data:`PARTIAL_VARIABLES` the partial derivative at
    the trims, and adds the cell slopes to a coefficient's ``alpha`` (module docstring).
    """
    if not estimates:
        raise ModelError("the global model needs at least one identified point")
    if at_trim is not None and len(at_trim) != len(estimates):
        raise ModelError(f"the global model got {len(at_trim)} points' values at the trim for {len(estimates)} points")
    names: list[str] = []
    for _, local in estimates:
        names += [n for n in local if n not in names]
    terms = {}
    for name in names:
        coefficient, term = name.split(": ", 1)
        if at_trim is not None and term in PARTIAL_VARIABLES and all(coefficient in t for t in at_trim):
            data = partial_data(term, [(a, t[coefficient], name in local) for (a, local), t in zip(estimates, at_trim)])
            terms[name] = fit_intervals(name, *data, max_order=max_order, confidence=confidence, join=join)
            continue
        rows = [(a, *local[name]) for a, local in estimates if name in local]
        a, v, s = (np.array(c) for c in zip(*rows))
        terms[name] = fit_term(name, a, v, s, max_order=max_order, confidence=confidence, join=join)
    alphas = [a for a, _ in estimates]
    return GlobalModel(terms, (float(min(alphas)), float(max(alphas))))
