"""Real-time frequency-domain equation error: the estimate available at every sample of a maneuver.

Morelli's real-time estimator: the regressors and the measured coefficient are transformed by
:class:`~sid.frequency.fourier.RecursiveFourier` as the samples arrive, and the least squares of
``C~ = X~ theta`` (real and imaginary parts stacked, as :func:`~sid.frequency.equation_error.frequency_regression`
solves it) is solved from the running sums whenever an estimate is wanted; its size is the number
of frequencies, not of samples, so a solve costs the same at the maneuver's end as at its start.
The frequencies are fixed before the maneuver (its band at a chosen resolution). Each channel is
taken from its first sample, the trim the maneuver starts from: the record's mean is not known
until the end, and on the record's own harmonics a constant transforms to zero, so at the last
sample the estimate is the batch one whatever constant was removed.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from sid.errors import EstimationError
from sid.frequency.fourier import RecursiveFourier


@dataclasses.dataclass(frozen=True)
class RealTimeEstimate:
    """One coefficient's slopes from the samples so far.

    Attributes
    ----------
    names : the terms, in the order of ``values``.
    values : the slopes (per unit of each term).
    std : their standard errors ``s^2 [(X^T X)^-1]_ii`` on the stacked rows.
    samples : the samples the estimate is made from.
    """

    names: tuple[str, ...]
    values: np.ndarray
    std: np.ndarray
    samples: int

    def summary(self) -> str:
        rows = [f"{n:<12} {v:>11.5g} +- {s:.2g}" for n, v, s in zip(self.names, self.values, self.std)]
        return f"after {self.samples} samples\n" + "\n".join(rows)


class RecursiveEquationError:
    """Frequency-domain equation error of one coefficient on ``names`` regressors, updated per sample.

    ``update(regressors, coefficient)`` costs one recursive-transform step of ``len(names) + 1``
    channels; ``estimate()`` solves the least squares on the running transforms.
    """

    def __init__(self, names: Sequence[str], omega: np.ndarray, dt: float) -> None:
        self.names = tuple(names)
        self.transform = RecursiveFourier(omega, dt, len(self.names) + 1)
        self._trim: np.ndarray | None = None

    def update(self, regressors: np.ndarray, coefficient: float) -> None:
        row = np.append(np.asarray(regressors, dtype=float), float(coefficient))
        if self._trim is None:
            self._trim = row
        self.transform.update(row - self._trim)

    def estimate(self) -> RealTimeEstimate:
        p = len(self.names)
        sums = self.transform.transform
        X = np.vstack([sums[:, :p].real, sums[:, :p].imag])
        y = np.concatenate([sums[:, p].real, sums[:, p].imag])
        if X.shape[0] <= p:
            raise EstimationError(f"{X.shape[0] // 2} frequencies cannot give {p} slopes; choose more frequencies in the band")
        gram = X.T @ X
        if np.linalg.cond(gram) > 1e12:
            raise EstimationError(f"after {self.transform.samples} samples the regressors {', '.join(self.names)} are not yet "
                                  "excited apart in the band; wait for more of the maneuver")
        theta = np.linalg.solve(gram, X.T @ y)
        residual = y - X @ theta
        s2 = float(residual @ residual) / (X.shape[0] - p)
        return RealTimeEstimate(self.names, theta, np.sqrt(s2 * np.diag(np.linalg.inv(gram))), self.transform.samples)
