"""A lower bound on the relative bounds that any input within the amplitude limits can give, flown from rest.

The reach (:func:`planner.optimal.reach`) optimises over periodic inputs of the record's length: it
leaves out the transient from rest and the content below ``1/T``, so a record flown from rest may
beat it. This floor does not. On the linear model the output sensitivities of a record of ``N``
samples flown from rest are linear in the input, ``s = H u`` (``H`` from the model's responses to
unit pulses on each channel at each sample, noise-weighted), and for any direction ``z`` of the
parameters ``[M^-1]_jj >= z_j^2 / (z^T M z)`` (Cauchy-Schwarz in the information's inner product).
With ``H_z = sum_p z_p H_p`` and ``D`` the amplitude limits squared per sample,
``z^T M z = |H_z u|^2 + z^T P z <= sigma_max(H_z D^1/2)^2 |D^-1/2 u|^2 + z^T P z <= N n_channels sigma_max^2
+ z^T P z`` (``P`` the prior information), since every sample keeps ``|u_c| <= A_c``. So every input of
that length within the limits has

    CRB_j / |theta_j| >= |z_j| / (|theta_j| sqrt(N n_channels sigma_max(H_z D^1/2)^2 + z^T P z))

for every ``z``; ``z`` is searched (from the information of an input of mean square ``A_c^2`` on
every sample and channel alike) to raise it, and any ``z`` gives a valid bound. What it leaves out,
each of which could only raise the bounds: the excursion limits, the constants, initial states and
terms of degree two the fit also estimates, the nonlinear truth, and the peak limit beyond its mean
square (only ``|u|^2 <= N A^2`` is used).
"""
from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
from scipy.optimize import minimize
from scipy.sparse.linalg import ArpackNoConvergence, svds

from planner.optimal.problem import DesignProblem
from planner.optimal.reach import InputBound, bounded_parameters

SEARCH_STEPS = 60
"""Iterations of the search over ``z`` per parameter (L-BFGS): any ``z`` gives a valid bound, the search
only tightens it."""

SEARCHED = 3
"""Parameters whose ``z`` is searched: those of the largest floors from the starting ``z`` (each
floor holds either way, so the worst of them still bounds every input's worst relative bound). On
the F-16 at 25 deg (5 s) the worst was CY: da's, 13.3 %; searching all fourteen gave 13.6 % in 44 s, three
took 17 s (both with a full SVD per step, before the Lanczos one)."""


@dataclasses.dataclass(frozen=True, repr=False)
class Floor(InputBound):
    """The bound of the module docstring for one problem (:class:`planner.optimal.reach.InputBound`):
    ``rel`` below which no input within the amplitude limits, flown from rest, brings each parameter."""

    def summary(self) -> str:
        name, rel = self.worst
        return (f"in {self.duration:.2f} s no input within the amplitude limits, of any form, flown from rest gives "
                f"a worst relative bound below {100 * rel:.1f} % ({name}, linear model)")


def floor(problem: DesignProblem, targets: Sequence[str] | None = None) -> Floor:
    """The floor of the module docstring for ``targets`` (default: every parameter with a non-zero
    prior value) over inputs of ``problem.duration`` s at ``problem.dt``."""
    names = problem.parameters
    chosen, index = bounded_parameters(problem, targets)
    n_t, n_ch = int(round(problem.duration / problem.dt)), len(problem.channels)
    n = n_t * n_ch
    n_out = len(problem.outputs)
    # The linear model flown from rest is time-invariant: the response to a pulse at sample i is the
    # response to one at sample 0 delayed by i samples (bit for bit: the recursion starts from exact
    # zeros), so one pulse per channel gives every column of H, and H_z is block Toeplitz.
    pulses = np.zeros((n_ch, n_t, n_ch))
    pulses[np.arange(n_ch), 0, np.arange(n_ch)] = 1.0
    _, ds = problem.linear.simulate(pulses, problem.dt)  # (channel, sample, output, q)
    amplitude = np.array([problem.amplitude[c] for c in problem.channels])
    # base[c, d, o, p]: output o's sensitivity to parameter p, noise-weighted, d samples after a pulse
    # of channel c at its limit
    base = ds[:, :, :n_out, :] / np.sqrt(problem.variances)[:, None] * amplitude[:, None, None, None]
    reads, ahead = _toeplitz(n_t, n_out, n_ch)
    # an input of mean square A_c^2 on every sample alike: a response d samples late is seen n_t - d times
    white = np.einsum("cdop,d,cdoq->pq", base, n_t - np.arange(n_t), base) + problem.prior

    def negative(z: np.ndarray, j: int) -> tuple[float, np.ndarray]:
        """``-z_j / sqrt(n sigma_max(H_z)^2 + z^T P z)`` (``P`` the prior information) and its gradient in ``z``."""
        sigma, dsigma = _largest(base, z, reads, ahead)
        prior = problem.prior @ z
        r = np.sqrt(n * sigma ** 2 + z @ prior)
        grad = -(n * sigma * dsigma + prior) * z[j] / r**3
        grad[j] += 1.0 / r
        return -z[j] / r, -grad

    columns = np.linalg.solve(white, np.eye(len(names))[:, index])
    starts = {j: z * (np.sign(z[j]) or 1.0) / np.linalg.norm(z) for j, z in zip(index, columns.T)}
    found = {j: -negative(z, j)[0] for j, z in starts.items()}
    for j in sorted(found, key=found.get)[-SEARCHED:]:
        result = minimize(negative, starts[j], args=(j,), jac=True, method="L-BFGS-B", options={"maxiter": SEARCH_STEPS})
        found[j] = max(found[j], -float(result.fun))
    rel = [found[j] / abs(problem.values[j]) for j in index]
    return Floor(problem.duration, tuple(chosen), np.array(rel))


def _toeplitz(n_t: int, n_out: int, n_ch: int) -> tuple[np.ndarray, np.ndarray]:
    """Where :func:`_largest` reads ``H_z`` and the gradient's lags from the pulse responses: ``reads``
    ``(n_t n_out, n_t n_ch)``, for row (sample ``k``, output ``o``) and column (sample ``i``, channel
    ``c``), the flat index of ``pulse[c, k - i, o]`` in a pulse padded with a zero sample at delay
    ``n_t``, which every ``k < i`` reads; ``ahead[d, i]`` the sample ``d`` after sample ``i``, ``n_t``
    (a padded zero) past the end."""
    k, o, i, c = np.meshgrid(np.arange(n_t), np.arange(n_out), np.arange(n_t), np.arange(n_ch), indexing="ij", sparse=True)
    reads = ((c * (n_t + 1) + np.where(k >= i, k - i, n_t)) * n_out + o).reshape(n_t * n_out, n_t * n_ch)
    return reads, np.minimum(np.arange(n_t)[:, None] + np.arange(n_t)[None, :], n_t)


def _largest(base: np.ndarray, z: np.ndarray, reads: np.ndarray, ahead: np.ndarray) -> tuple[float, np.ndarray]:
    """``sigma_max(H_z)`` and its gradient in ``z``, ``u^T H_p v`` for its singular vectors, from the
    pulse responses ``base[c, d, o, p]`` (:func:`floor`) and the indices of :func:`_toeplitz`."""
    n_ch, n_t, n_out, _ = base.shape
    pulse = np.concatenate([base @ z, np.zeros((n_ch, 1, n_out))], axis=1)  # (channel, delay, output)
    H = pulse.reshape(-1)[reads]
    # The largest singular triple alone, by Lanczos from a fixed start (the same bound run to run):
    # a full SVD of H_z at every step was four fifths of the search. Where the largest singular values
    # cluster, Lanczos may not converge (the table aircraft at 12 deg): then the full SVD.
    try:
        m = min(H.shape)  # svds starts from a vector of the smaller side
        u, s, vt = svds(H, k=1, tol=0.0, v0=np.full(m, 1.0 / np.sqrt(m)))
    except ArpackNoConvergence:
        full_u, full_s, full_vt = np.linalg.svd(H, full_matrices=False)
        u, s, vt = full_u[:, :1], full_s[:1], full_vt[:1]
    U = np.concatenate([u[:, 0].reshape(n_t, n_out), np.zeros((1, n_out))])
    V = vt[0].reshape(n_t, n_ch)
    # u^T H_p v = sum over channel c, delay d, output o of base[c, d, o, p] sum_i V[i, c] U[i + d, o]
    lagged = np.matmul(V.T, U[ahead]).transpose(1, 0, 2)  # (channel, delay, output)
    return float(s[0]), np.tensordot(base, lagged, axes=([0, 1, 2], [0, 1, 2]))
