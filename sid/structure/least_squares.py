"""Least squares with the statistics of model-structure determination.

Equation-error regression of a measured force or moment coefficient (or an acceleration) on
candidate regressors, ``y = X theta + eps`` (Hall, Gupta and Tyler, Appendix, Eq. A1), on plain
arrays: ``X`` is ``(m, n)`` (m samples, n regressors), ``y`` is ``(m,)``, and ``names`` names the
columns of ``X``. A column named ``"1"`` is the constant (bias) term; its presence changes what R^2
and the total F-ratio are measured against (see :func:`least_squares`). Which candidates belong in
the model is :mod:`sid.structure.stepwise`'s question.

Statistics, with m samples, p parameters (constant included) and SSE the residual sum of squares:

* residual variance ``s^2 = SSE / (m - p)``;
* standard errors ``s_i = s sqrt([(X^T X)^-1]_ii)`` (Hall, Gupta and Tyler, Eq. A5), ``t_i = theta_i / s_i``;
* partial F-ratio of a term in the model ``F_i = theta_i^2 / s_i^2 = t_i^2`` (Eq. A7);
* partial F-ratio of a candidate j not in the model
  ``F_j = r_j^2 (m - p) / (1 - r_j^2)`` (Eq. A9), p counted with j in and ``r_j`` the partial
  correlation of x_j with y, both adjusted for the terms already in; ``F_j`` equals the ``t_j^2``
  that the refit with j would give;
* total F-ratio ``(SSR / (p - 1)) / (SSE / (m - p))``, SSR the regression sum of squares about the
  mean of y, the constant not counted as a regressor;
* predicted square error ``PSE = SSE / m + sigma_max^2 p / m`` (Barron; Klein & Morelli, *Aircraft
  System Identification*, 2006, sec. 5.4), a fit-error term plus a penalty growing with p.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.special

from sid.display import Summarised
from sid.errors import ModelError

__all__ = ["CONSTANT", "RegressionResult", "f_threshold", "least_squares"]

CONSTANT = "1"
"""Name of the constant (bias) regressor, a column of equal values."""

_COLLINEAR_TOL = 1e-10
"""Relative size below which a column's part orthogonal to the others counts as zero.

A column whose component orthogonal to the other columns is smaller than this fraction of its own
norm carries no information of its own in double precision: its estimate would be fixed by rounding
error. :func:`least_squares` refuses such a design and :func:`~sid.structure.stepwise.stepwise` never enters such a candidate.
"""


@dataclass(frozen=True, repr=False)
class RegressionResult(Summarised):
    """Ordinary (or weighted) least-squares fit of ``y = X theta + eps`` with its statistics.

    Attributes
    ----------
    names : tuple of str
        Regressor names, in the column order of ``X``.
    theta : ndarray, shape (p,)
        Estimates, in the units of y per unit of each regressor.
    std : ndarray, shape (p,)
        Standard errors ``s sqrt([(X^T W X)^-1]_ii)``.
    cov : ndarray, shape (p, p)
        Estimated covariance of ``theta``, ``s^2 (X^T W X)^-1``.
    s2 : float
        Residual variance ``SSE / (m - p)`` (units of y squared).
    sse : float
        Residual sum of squares ``sum_k w_k e_k^2``.
    r2 : float
        Coefficient of determination. With a constant ``"1"`` among the regressors it is measured
        about the (weighted) mean of y, ``1 - SSE / sum w (y - ybar)^2``; without one it is the
        uncentred ``1 - SSE / sum w y^2`` (the convention of statsmodels), because a model without a
        constant cannot be credited with fitting the mean.
    t : ndarray, shape (p,)
        t-statistics ``theta / std``.
    partial_f : ndarray, shape (p,)
        Partial F-ratios ``t^2``: the significance of each term given all the others.
    total_f : float
        Total F-ratio: regression mean square over residual mean square. With a constant,
        ``((SST - SSE) / (p - 1)) / s^2`` with SST about the mean; without one,
        ``((sum w y^2 - SSE) / p) / s^2``. NaN when the model has no regressor besides the constant.
    pse : float
        Predicted square error ``SSE / m + sigma2_max p / m`` (units of y squared).
    sigma2_max : float
        The ``sigma_max^2`` used in ``pse``.
    residual : ndarray, shape (m,)
        ``y - X theta`` (not weighted).
    m, p : int
        Number of samples and of parameters (constant included).
    """

    names: tuple[str, ...]
    theta: np.ndarray
    std: np.ndarray
    cov: np.ndarray
    s2: float
    sse: float
    r2: float
    t: np.ndarray
    partial_f: np.ndarray
    total_f: float
    pse: float
    sigma2_max: float
    residual: np.ndarray
    m: int
    p: int

    @property
    def s(self) -> float:
        """Residual standard deviation ``sqrt(s2)``, in the units of y."""
        return float(np.sqrt(self.s2))

    def to_json(self) -> dict:
        """Per term its estimate, standard error and partial F; the fit's statistics (units of y)."""
        terms = {n: {"value": float(v), "std": float(s), "partial_f": float(f)}
                 for n, v, s, f in zip(self.names, self.theta, self.std, self.partial_f)}
        return {"terms": terms, "s2": self.s2, "sse": self.sse, "r2": self.r2,
                "total_f": None if np.isnan(self.total_f) else self.total_f,
                "pse": self.pse, "sigma2_max": self.sigma2_max, "m": self.m, "p": self.p}

    def summary(self) -> str:
        """A table of the estimates and their statistics, followed by the fit statistics."""
        width = max([4, *map(len, self.names)])
        lines = [
            f"Least-squares fit: m = {self.m} samples, p = {self.p} parameters",
            f"{'term':<{width}}  {'estimate':>12}  {'std err':>10}  {'t':>10}  {'partial F':>10}",
        ]
        for row in zip(self.names, self.theta, self.std, self.t, self.partial_f):
            name, est, se, t, f = row
            lines.append(f"{name:<{width}}  {est:>12.5g}  {se:>10.4g}  {t:>10.4g}  {f:>10.4g}")
        lines.append(
            f"R^2 = {self.r2:.6f}   s = {self.s:.5g}   total F = {self.total_f:.5g}   "
            f"PSE = {self.pse:.5g}   m = {self.m}   p = {self.p}"
        )
        return "\n".join(lines)


def f_threshold(confidence: float, dof: int, tests: int = 1) -> float:
    """F-ratio a term must exceed to be significant: an ``F_(1, dof)`` quantile.

    With ``tests = 1`` it is the quantile at ``confidence``. With ``tests = k`` it is the quantile at
    ``confidence ** (1 / k)`` (Sidak): the bar the *largest* of k partial F-ratios of pure-noise
    terms stays below with probability ``confidence`` when they are independent, and at least that
    when they are correlated (Sidak's inequality), so the best of k candidates passing it is real at
    that confidence.

    Parameters
    ----------
    confidence : float
        Confidence level in (0, 1), for example 0.95 or 0.99.
    dof : int
        Residual degrees of freedom ``m - p`` of the model with the term in.
    tests : int
        Number of partial F-ratios of which the largest is tested.
    """
    _check_confidence(confidence)
    if dof < 1:
        raise ModelError(
            f"An F threshold needs at least one residual degree of freedom (m - p >= 1); got {dof}: "
            "the model has as many parameters as there are samples."
        )
    if int(tests) != tests or tests < 1:
        raise ModelError(f"An F threshold is for one test or more; got tests = {tests!r}.")
    # fdtri is the quantile scipy.stats.f.ppf computes, without its argument checking, which cost
    # a stepwise run on a 70-term pool a third of its time (a threshold per entry and per removal).
    return float(scipy.special.fdtri(1, dof, confidence ** (1.0 / tests)))


def _check_confidence(confidence) -> None:
    if not 0.0 < confidence < 1.0:
        raise ModelError(
            f"The confidence level must lie strictly between 0 and 1 (for example 0.95 or 0.99); "
            f"got {confidence!r}."
        )


def least_squares(X, y, names, *, weights=None, sigma2_max=None) -> RegressionResult:
    """Fit ``y = X theta + eps`` by (weighted) least squares, with full statistics.

    The solve uses a column-pivoted QR factorisation of X with its columns scaled to unit norm, not
    the normal equations, so the conditioning is that of X, not of X^T X.

    Parameters
    ----------
    X : array_like, shape (m, p)
        Regressors, one column per term. A column named ``"1"`` must be constant (the bias).
    y : array_like, shape (m,)
        Dependent variable.
    names : sequence of str, length p
        Distinct names of the columns of X.
    weights : array_like, shape (m,), optional
        Positive weights ``w_k``: minimises ``sum w_k e_k^2`` (for example ``1 / variance_k``). All
        sums of squares and R^2 are then weighted; ``residual`` is not.
    sigma2_max : float, optional
        The ``sigma_max^2`` of ``PSE = SSE / m + sigma_max^2 p / m``: the residual variance of the fit
        of the whole candidate pool (what :func:`~sid.structure.stepwise.stepwise` passes), an estimate of the noise variance
        that does not depend on the model being scored. Klein & Morelli use instead the variance of y
        about its mean, a more conservative bound. Default: this fit's own ``s2``.

    Returns
    -------
    RegressionResult

    Raises
    ------
    ModelError
        On mismatched shapes, non-finite values, bad weights, ``m <= p``, or linearly dependent
        columns (the message names them and the combination found).
    """
    X, y, names = _check_design(X, y, names)
    m, p = X.shape
    if m <= p:
        raise ModelError(
            f"A least-squares fit of {p} parameters needs more than {p} samples to leave a residual "
            f"degree of freedom; got m = {m}."
        )
    if weights is None:
        sqrt_w = np.ones(m)
    else:
        w = np.asarray(weights, dtype=float)
        if w.shape != (m,) or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise ModelError(
                f"The weights must be {m} finite positive numbers, one per sample; got an array of "
                f"shape {w.shape} with {np.count_nonzero(~np.isfinite(w) | (w <= 0))} non-positive "
                "or non-finite entries."
            )
        sqrt_w = np.sqrt(w)
    Xw = X * sqrt_w[:, None]
    yw = y * sqrt_w

    norms = np.linalg.norm(Xw, axis=0)
    Q, R, perm = _pivoted_qr(Xw / norms, names, norms)
    Rinv = scipy.linalg.solve_triangular(R, np.eye(p))
    theta = np.empty(p)
    theta[perm] = Rinv @ (Q.T @ yw)
    theta /= norms
    ew = yw - Xw @ theta
    sse = float(ew @ ew)
    s2 = sse / (m - p)
    cov = np.empty((p, p))
    cov[np.ix_(perm, perm)] = Rinv @ Rinv.T
    cov *= s2 / np.outer(norms, norms)
    std = np.sqrt(np.diag(cov))

    has_constant = CONSTANT in names
    tss = _total_sum_of_squares(yw, sqrt_w, has_constant)
    n_regressors = p - 1 if has_constant else p
    with np.errstate(divide="ignore", invalid="ignore"):
        t = theta / std
        total_f = ((tss - sse) / n_regressors) / s2 if n_regressors else np.nan
    if sigma2_max is None:
        sigma2_max = s2
    return RegressionResult(
        names=tuple(names),
        theta=theta,
        std=std,
        cov=cov,
        s2=s2,
        sse=sse,
        r2=1.0 - sse / tss,
        t=t,
        partial_f=t**2,
        total_f=float(total_f),
        pse=sse / m + float(sigma2_max) * p / m,
        sigma2_max=float(sigma2_max),
        residual=y - X @ theta,
        m=m,
        p=p,
    )


def _total_sum_of_squares(yw: np.ndarray, sqrt_w: np.ndarray, has_constant: bool) -> float:
    if not has_constant:
        return float(yw @ yw)
    w = sqrt_w**2
    ybar = float(w @ (yw / sqrt_w)) / float(w.sum())
    d = yw - sqrt_w * ybar
    return float(d @ d)


def _pivoted_qr(Xs: np.ndarray, names, norms):
    """Economic QR with column pivoting of unit-norm columns ``Xs``; raises ModelError naming the
    columns that are (numerically) linear combinations of the others. ``norms`` are the original
    column norms, to state the combination in the original units."""
    Q, R, perm = scipy.linalg.qr(Xs, mode="economic", pivoting=True)
    diag = np.abs(np.diag(R))
    rank = int(np.count_nonzero(diag > _COLLINEAR_TOL))
    if rank == Xs.shape[1]:
        return Q, R, perm
    R11 = R[:rank, :rank]
    relations = []
    for col in range(rank, Xs.shape[1]):
        d = perm[col]
        z = scipy.linalg.solve_triangular(R11, R[:rank, col]) if rank else np.zeros(0)
        coef = z * norms[d] / norms[perm[:rank]]
        keep = np.flatnonzero(np.abs(z) > 1e-6 * max(1.0, np.abs(z).max(initial=0.0)))
        if keep.size == 0:
            relations.append(f"'{names[d]}' is numerically zero")
            continue
        order = keep[np.argsort(-np.abs(z[keep]))]
        terms = " + ".join(f"{coef[i]:.4g}*'{names[perm[i]]}'" for i in order[:5])
        more = f" + ({order.size - 5} more)" if order.size > 5 else ""
        relations.append(f"'{names[d]}' = {terms}{more}")
    dependent = sorted({names[perm[c]] for c in range(rank, Xs.shape[1])})
    raise ModelError(
        f"The regressors are linearly dependent (rank {rank} of {Xs.shape[1]} columns): "
        f"{'; '.join(relations)}. Remove {', '.join(map(repr, dependent))} or the columns they "
        "duplicate; their coefficients cannot be told apart from these data."
    )


def _check_design(X, y, names, *, allow_zero=False):
    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    names = [str(name) for name in names]
    if X.ndim != 2:
        raise ModelError(f"X must be a 2-D array (samples x regressors); got shape {X.shape}.")
    m, n = X.shape
    if y.shape != (m,):
        raise ModelError(
            f"y must be a 1-D array with one value per row of X ({m}); got shape {y.shape}."
        )
    if len(names) != n:
        raise ModelError(f"{len(names)} names were given for the {n} columns of X.")
    duplicates = sorted({name for name in names if names.count(name) > 1})
    if duplicates:
        raise ModelError(f"Regressor names must be distinct; repeated: {', '.join(duplicates)}.")
    bad_cols = np.flatnonzero(~np.all(np.isfinite(X), axis=0))
    if bad_cols.size:
        j = bad_cols[0]
        k = int(np.flatnonzero(~np.isfinite(X[:, j]))[0])
        raise ModelError(
            f"Regressor '{names[j]}' has {np.count_nonzero(~np.isfinite(X[:, j]))} non-finite "
            f"values (the first at sample {k})."
        )
    if not np.all(np.isfinite(y)):
        k = int(np.flatnonzero(~np.isfinite(y))[0])
        raise ModelError(
            f"y has {np.count_nonzero(~np.isfinite(y))} non-finite values (the first at sample {k})."
        )
    zero = [names[j] for j in np.flatnonzero(~np.any(X != 0.0, axis=0))]
    if zero and not allow_zero:
        raise ModelError(f"Regressor(s) {', '.join(map(repr, zero))} are zero at every sample.")
    if CONSTANT in names:
        c = X[:, names.index(CONSTANT)]
        if np.ptp(c) > 1e-12 * np.abs(c).max():
            raise ModelError(
                f"The column named '{CONSTANT}' is the constant term but varies from {c.min():.6g} "
                f"to {c.max():.6g}; name it otherwise or make it a column of ones."
            )
    return X, y, names
