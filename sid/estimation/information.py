"""Fisher information, Cramér-Rao bounds and identifiability.

For output sensitivities ``S_k = d y_k / d theta`` (``(n_samples, n_outputs, p)``) and a
measurement-noise covariance ``R``, the information is ``M = sum_k S_k^T R^-1 S_k`` (one matrix product)
and the Cramér-Rao bounds are ``sqrt(diag(M^-1))``. With coloured residuals the plain bound is
optimistic; :func:`coloured_covariance` gives Morelli and Klein's corrected covariance
``M^-1 [sum_i sum_j S_i^T R^-1 Rvv(i - j) R^-1 S_j] M^-1`` from the residual autocorrelation,
computed through FFTs instead of the double sum.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from sid.display import Summarised, bound_text, json_number

UNEXCITED = 1e3
"""A parameter whose bound alone is this many times its magnitude (or 0.01) is taken as not excited."""

UNIDENTIFIABLE = 1e-10
"""Smallest eigenvalue of the normalised information (unit diagonal) below which a combination of
parameters is taken as not separable by the data: sensitivities correlated to 1 - 5e-11."""


def fisher_information(S: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``M = sum_k S_k^T R^-1 S_k`` for sensitivities ``S`` (``(n, n_out, p)``), ``R`` (``(n_out,)`` diagonal or full)."""
    R = np.asarray(R, dtype=float)
    if R.ndim == 1:
        # One matrix product (BLAS) of the whitened sensitivities, not an einsum's loop over samples.
        W = (S / np.sqrt(R)[None, :, None]).reshape(-1, S.shape[-1])
        return W.T @ W
    return np.einsum("kip,ij,kjq->pq", S, np.linalg.inv(R), S)


def coloured_covariance(S: np.ndarray, residuals: np.ndarray, R: np.ndarray, M_inverse: np.ndarray) -> np.ndarray:
    """Parameter covariance corrected for coloured residuals (Morelli and Klein).

    Parameters
    ----------
    S : sensitivities, ``(n, n_out, p)``.
    residuals : ``(n, n_out)`` measured minus model.
    R : ``(n_out,)`` noise variances used in the fit (diagonal R).
    M_inverse : the plain covariance ``M^-1``.

    Cross-correlations between outputs are neglected (diagonal ``Rvv``), as in the method's usual
    form. The double sum over samples is a product in the frequency domain: with the biased
    autocorrelation estimate ``r(tau) = (1/n) sum_k v_k v_(k+tau)`` the sum equals
    ``(1/L) sum_f |V(f)|^2/n  conj(A(f)) A(f)^T`` over an FFT of length ``L >= 2n``.
    """
    R = np.asarray(R, dtype=float)
    n, n_out, p = S.shape
    L = 1 << int(np.ceil(np.log2(2 * n)))
    # rfft keeps half the spectrum: interior bins stand for two, DC and Nyquist for one.
    weight = np.full(L // 2 + 1, 2.0)
    weight[0] = 1.0
    if L % 2 == 0:
        weight[-1] = 1.0
    # One output at a time: the spectra of all outputs' sensitivities at once, (L/2, n_out, p)
    # complex, were the largest arrays of a 100,000-sample fit.
    middle = np.zeros((p, p))
    for i in range(n_out):
        A = np.fft.rfft(S[:, i, :] / R[i], n=L, axis=0)  # (nf, p)
        power = np.abs(np.fft.rfft(residuals[:, i], n=L)) ** 2 / n  # (nf,)
        middle += ((weight * power)[:, None] * np.conj(A)).T.dot(A).real / L
    return M_inverse @ middle @ M_inverse


def scaled_inverse(A: np.ndarray) -> np.ndarray:
    """The inverse of the symmetric positive semi-definite ``A``, taken on ``D A D`` with
    ``D = diag(A)^-1/2`` (a unit diagonal) and scaled back: initial states, biases and aerodynamic
    derivatives differ in scale by many decades, and unscaled, a pseudo-inverse's cutoff relative to
    the largest singular value drops the well-determined directions. Pseudo-inverse where singular:
    zero along a direction ``A`` has no information on (:func:`undetermined` names its parameters)."""
    return _inverse(A)[0]


def undetermined(A: np.ndarray) -> np.ndarray:
    """Which parameters the information ``A`` cannot determine at all (bool, ``(p,)``): those with a
    weight above :data:`UNDETERMINED` in a direction :func:`scaled_inverse` finds singular, an
    unexcited parameter among them. Their Cramér-Rao bound is infinite; the pseudo-inverse gives
    them a finite one, 0 for an unexcited parameter."""
    return _inverse(A)[1]


UNDETERMINED = 1e-8
"""Squared weight in a singular direction of the normalised information above which a parameter
counts as undetermined: a component of 1e-4, well above the round-off of an exactly null direction."""

_SINGULAR = 1e-14
"""Eigenvalues of the normalised information (unit diagonal) at most this times the largest are taken as
zero: the rank test. Round-off leaves an exactly singular direction at up to 9.6e-16 times the largest
(4.3 machine epsilons; 3000 random sets of 2-7 parameters, 50-20000 samples, one a combination of
others), so numpy's pinv default of 1e-15 left little margin; a direction at 1e-14 has a bound 1e7 times
its parameters' own and carries ``inv``'s round-off of a few per cent."""


def _inverse(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`scaled_inverse` and :func:`undetermined` of ``A``.

    The rank is decided first, on the eigenvalues (:data:`_SINGULAR`; a negative one is a singular
    direction too): on an exactly singular matrix ``inv`` often returns without error and a huge finite bound. Of full rank, the inverse is ``inv``'s,
    unless that fails or is not positive on the diagonal (``A`` indefinite by round-off)."""
    d = np.sqrt(np.maximum(np.diag(A), 0.0))
    with np.errstate(divide="ignore"):
        scale = np.where(d > 0.0, 1.0 / d, 0.0)
    scaled = A * np.outer(scale, scale)
    values, vectors = np.linalg.eigh(scaled)
    # A negative eigenvalue is no information, whatever its size: an information has none but by
    # round-off, and inverted it made the diagonal negative, floored to a bound of 0. (Filter error's
    # information is a difference of blocks, whose round-off can turn a direction known to 1e-9 of
    # the largest negative: that direction's bounds are then infinite, where they were 0 before.)
    singular = values <= _SINGULAR * np.max(np.abs(values), initial=0.0)
    if not singular.any():
        try:
            inverse = np.linalg.inv(scaled)
            if np.all(np.isfinite(inverse)) and np.all(np.diag(inverse) > 0.0):
                return inverse * np.outer(scale, scale), np.zeros(len(d), dtype=bool)
        except np.linalg.LinAlgError:
            pass
    kept = vectors[:, ~singular]
    inverse = (kept / values[~singular]) @ kept.T
    unknown = np.sum(vectors[:, singular] ** 2, axis=1) > UNDETERMINED
    return inverse * np.outer(scale, scale), unknown


@dataclasses.dataclass(frozen=True)
class WeakDirection:
    """A combination of parameters the data determine poorly.

    Attributes
    ----------
    eigenvalue : of the normalised information (1 for an independent, well-excited parameter; 0 for a
        combination the data cannot separate).
    combination : parameter name -> weight of the unit eigenvector (largest first; small ones dropped).
    """

    eigenvalue: float
    combination: dict[str, float]

    def describe(self) -> str:
        terms = " ".join(f"{w:+.2f}*[{name}]" for name, w in self.combination.items())
        return f"{terms} (eigenvalue {self.eigenvalue:.2e} of the normalised information)"


@dataclasses.dataclass(frozen=True, repr=False)
class Information(Summarised):
    """Fisher information of a parameter set and what follows from it.

    Attributes
    ----------
    names : parameter names.
    matrix : the Fisher information ``M`` (``(p, p)``).
    covariance : ``M^-1`` (pseudo-inverse where ``M`` is singular).
    crb : Cramér-Rao bounds (standard deviations), ``sqrt(diag(M^-1))``; ``inf`` for a parameter the
        information cannot determine (:func:`undetermined`), where the pseudo-inverse's diagonal would
        make it look well determined (0 for an unexcited one).
    correlation : parameter correlation matrix from ``M^-1`` (NaN on the rows of an infinite bound).
    """

    names: tuple[str, ...]
    matrix: np.ndarray
    covariance: np.ndarray
    crb: np.ndarray
    correlation: np.ndarray

    @classmethod
    def from_matrix(cls, M: np.ndarray, names: Sequence[str]) -> Information:
        M = 0.5 * (M + M.T)
        cov, unknown = _inverse(M)
        return cls._of(names, M, cov, unknown)

    @classmethod
    def from_covariance(cls, covariance: np.ndarray, names: Sequence[str],
                        unknown: np.ndarray | None = None) -> Information:
        """The information of an estimate known by its covariance (a sandwich covariance, say): the
        bounds come from the covariance itself, not from inverting its inverse, which on a flight
        that hardly sees one parameter loses that parameter's large variance to round-off.
        ``unknown`` (bool, ``(p,)``) marks the parameters the information the covariance was built
        from cannot determine (:func:`undetermined`); a singular direction of the covariance, as a
        pseudo-inverse's sandwich gives, marks its parameters too."""
        cov = 0.5 * (covariance + covariance.T)
        M, singular = _inverse(cov)
        return cls._of(names, M, cov, singular if unknown is None else singular | unknown)

    @classmethod
    def _of(cls, names: Sequence[str], M: np.ndarray, cov: np.ndarray, unknown: np.ndarray) -> Information:
        crb = np.where(unknown, np.inf, np.sqrt(np.maximum(np.diag(cov), 0.0)))
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = cov / np.outer(crb, crb)
        corr[unknown, :] = corr[:, unknown] = np.nan
        return cls(tuple(names), M, cov, crb, corr)

    @classmethod
    def from_sensitivities(cls, S: np.ndarray, R: np.ndarray, names: Sequence[str]) -> Information:
        return cls.from_matrix(fisher_information(S, R), names)

    def to_json(self) -> dict[str, Any]:
        """Bounds, covariance and information as plain data (rows in :attr:`names` order); a bound
        that is infinite (a parameter the data cannot determine) is null, as JSON has no infinity."""
        return {"parameters": list(self.names), "crb": [json_number(b) for b in self.crb],
                "covariance": self.covariance.tolist(), "information": self.matrix.tolist()}

    def summary(self) -> str:
        width = max([9] + [len(n) for n in self.names])
        lines = [f"Fisher information of {len(self.names)} parameters, condition number "
                 f"{np.linalg.cond(self.normalised()):.3g} (normalised)"]
        lines += [f"{n:<{width}}  CRB {bound_text(b, '.4g')}" for n, b in zip(self.names, self.crb)]
        lines += [f"weak: {w.describe()}" for w in self.weak_directions()]
        return "\n".join(lines)

    def _diagonal(self) -> np.ndarray:
        """The diagonal, floored at zero: an information matrix obtained by inverting an
        ill-conditioned covariance can carry round-off of either sign on a direction the data do not
        see, and a negative information is none."""
        return np.maximum(np.diag(self.matrix), 0.0)

    def normalised(self) -> np.ndarray:
        """``D M D`` with ``D = diag(M)^-1/2``: unit diagonal, off-diagonals the sensitivity correlations."""
        d = np.sqrt(self._diagonal())
        with np.errstate(divide="ignore"):
            scale = np.where(d > 0.0, 1.0 / d, 0.0)
        return self.matrix * np.outer(scale, scale)

    def weak_directions(self, count: int = 3, threshold: float = 0.1) -> list[WeakDirection]:
        """The ``count`` weakest directions, each named by the parameters with weight above ``threshold``:
        first each unexcited parameter (no information) alone, then the eigenvectors of the others'
        normalised information. An unexcited parameter's row of :meth:`normalised` is zero, so it is
        an eigenvector of eigenvalue 0 too; decomposing the excited parameters alone keeps it from
        being listed twice."""
        unexcited = self._diagonal() <= 0.0
        out = [WeakDirection(0.0, {self.names[i]: 1.0}) for i in np.flatnonzero(unexcited)]
        excited = np.flatnonzero(~unexcited)
        values, vectors = np.linalg.eigh(self.normalised()[np.ix_(excited, excited)])
        for k in range(min(count, len(values))):
            vec = vectors[:, k]
            vec = vec * np.sign(vec[np.argmax(np.abs(vec))])
            order = np.argsort(-np.abs(vec))
            combo = {self.names[excited[i]]: float(vec[i]) for i in order if abs(vec[i]) >= threshold}
            out.append(WeakDirection(float(max(values[k], 0.0)), combo))
        return out[:count]

    def unidentifiable(self, values: np.ndarray | None = None, threshold: float = UNIDENTIFIABLE) -> list[WeakDirection]:
        """Directions the data cannot separate: unexcited parameters and near-singular combinations.

        With ``values``, a parameter is also unexcited when even alone (all others known) its bound
        ``1/sqrt(M_ii)`` exceeds :data:`UNEXCITED` times ``max(|value|, 0.01)``: the normalised
        information cannot see that, as it scales every parameter's sensitivity to one.
        """
        weak = [w for w in self.weak_directions(count=len(self.names)) if w.eigenvalue < threshold]
        if values is not None:
            with np.errstate(divide="ignore"):
                alone = 1.0 / np.sqrt(self._diagonal())
            named = {n for w in weak if len(w.combination) == 1 for n in w.combination}
            for i in np.flatnonzero(alone > UNEXCITED * np.maximum(np.abs(values), 0.01)):
                if self.names[i] not in named:
                    weak.insert(0, WeakDirection(0.0, {self.names[i]: 1.0}))
        return weak

    def relative(self, values: np.ndarray) -> np.ndarray:
        """Bounds relative to ``|values|`` (inf where a value is zero)."""
        with np.errstate(divide="ignore"):
            return self.crb / np.abs(values)
