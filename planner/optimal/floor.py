"""A lower bound on the relative bounds that any input within the amplitude limits can give, flown from rest.

The reach (:func:`planner.optimal.reach`) optimises over periodic inputs of the record's length: it
leaves out the transient from rest and the content below ``1/T``, so a record flown from rest may
beat it. This floor does not. On the linear model the output sensitivities of a record of ``N``
samples flown from rest are linear in the input, ``s = H u`` (``H`` from the model's responses to
unit pulses on each channel at each sample, noise-weighted).

The fit also estimates nuisances (:class:`planner.unknowns.Unknowns`), and the design's bound on the
parameters is then that of the Schur complement ``K`` of the nuisances' block
(:func:`~planner.optimal.problem.flown_information`). Those whose sensitivities ``G`` (noise-weighted,
one column each) the input does not change are counted here: the initial states (the free response
from each), the output biases (a constant on the output) and the constants whose forcing
``d[xdot; y]/dC``, taken along the flight, has no part of first order in the input (its value at
trim then: the lateral constants on a symmetric airframe; a constant with such a part is left out,
see below). With ``Pi`` the projection off the span of ``G`` and ``P`` the prior information, for a
direction ``z`` of the parameters

    z^T K z = min_v |H_z u + G v|^2 + z^T P z = |Pi H_z u|^2 + z^T P z

(``H_z = sum_p z_p H_p``; the least-squares residual, as ``G`` is fixed), and ``[K^-1]_jj >= z_j^2 /
(z^T K z)`` (Cauchy-Schwarz in ``K``'s inner product). With ``D`` the amplitude limits squared per
sample, ``|Pi H_z u|^2 <= sigma_max(Pi H_z D^1/2)^2 |D^-1/2 u|^2 <= N n_channels sigma_max^2``, since
every sample keeps ``|u_c| <= A_c``. So every input of that length within the limits has

    CRB_j / |theta_j| >= |z_j| / (|theta_j| sqrt(N n_channels sigma_max(Pi H_z D^1/2)^2 + z^T P z))

for every ``z``; ``z`` is searched to raise it (from the information of an input of mean square
``A_c^2`` on every sample and channel alike, and from the floor's direction without the nuisances),
and any ``z`` gives a valid bound. Projecting can only lower ``sigma_max``, so for the same ``z``
the counted floor is at least the one of the parameters alone (``Pi = I``: as if the fit knew the
rest, what :attr:`~planner.optimal.DesignProblem.count_unknowns` False gives, as it does the design's
bounds). Why the projection and not one direction ``(z, v)`` of every unknown: that bounds
``max_u |H_z u + G v|^2``, which is at least ``max_u |H_z u|^2 + |G v|^2`` (the limits are symmetric:
average ``u`` and ``-u``), so its best ``v`` is zero and it never counts them; the projection takes
the nuisances' best ``v`` for each input.

What it leaves out, each of which could only raise the bounds (a nuisance left out enlarges ``K``):
the excursion limits; the terms of degree two or more, the pool's powers of alpha and the constants
whose forcing changes with the input at first order (their sensitivities depend on the input, so
no fixed span holds them); the nonlinear truth; and the peak limit beyond its mean square (only
``|u|^2 <= N A^2`` is used). Where it is not exact: a constant counted is taken at its value at trim,
to first order in the deviations from it, as the linear model takes everything; the design's
prediction (:meth:`~planner.unknowns.Unknowns.sensitivities`) evaluates it along the flight, whose
part of second order on the table aircraft's lateral case at 5 deg of aileron and rudder was 1e-7
of the part at rest. The initial states and biases are exact.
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
took 17 s (both with a full SVD per step, before the Lanczos one). Counting the nuisances searches
again from the parameters' directions, projected: about twice the time."""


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
    prior value) over inputs of ``problem.duration`` s at ``problem.dt``, counting the fit's initial
    states, output biases and constants where ``problem.count_unknowns`` (as the design's predicted
    bounds do, :func:`~planner.optimal.problem.flown_information`)."""
    chosen, index = bounded_parameters(problem, targets)
    n_t, n_ch = int(round(problem.duration / problem.dt)), len(problem.channels)
    n_out = len(problem.outputs)
    # The linear model flown from rest is time-invariant: the response to a pulse at sample i is the
    # response to one at sample 0 delayed by i samples (bit for bit: the recursion starts from exact
    # zeros), so one pulse per channel gives every column of H, and H_z is block Toeplitz.
    pulses = np.zeros((n_ch, n_t, n_ch))
    pulses[np.arange(n_ch), 0, np.arange(n_ch)] = 1.0
    _, ds = problem.linear.simulate(pulses, problem.dt)  # (channel, sample, output, q)
    amplitude = np.array([problem.amplitude[c] for c in problem.channels])
    weight = 1.0 / np.sqrt(problem.variances)[:, None]
    # base[c, d, o, p]: output o's sensitivity to parameter p, noise-weighted, d samples after a pulse
    # of channel c at its limit
    base = ds[:, :, :n_out, :] * weight * amplitude[:, None, None, None]
    bound = _Bound(base, problem.prior)
    # the parameters alone first, as if the fit knew the rest: the same directions give the counted
    # floor at least as high, so counting the nuisances never lowers it
    found, directions = bound.floors(index)
    if problem.count_unknowns and problem.unknowns.names:
        rest = (_fixed(problem, pulses) * weight).reshape(n_t * n_out, -1)
        counted = _Bound(base, problem.prior, rest)
        more, _ = counted.floors(index, directions, white=bound.white)
        found = {j: max(found[j], more[j]) for j in index}
    rel = [found[j] / abs(problem.values[j]) for j in index]
    return Floor(problem.duration, tuple(chosen), np.array(rel))


class _Bound:
    """The module docstring's bound on ``sqrt(CRB_j)`` over directions ``z`` of the parameters, from the
    pulse responses ``base[c, d, o, p]`` (:func:`floor`), the prior information ``prior`` and the
    noise-weighted sensitivities ``rest`` (``(n_t n_out, r)``) of the counted nuisances, which the
    input does not change (None: the parameters alone)."""

    def __init__(self, base: np.ndarray, prior: np.ndarray, rest: np.ndarray | None = None) -> None:
        self.base, self.prior = base, prior
        n_ch, n_t, n_out, _ = base.shape
        self.n = n_t * n_ch
        self.reads, self.ahead = _toeplitz(n_t, n_out, n_ch)
        # an orthonormal basis of the nuisances' span (collinear ones, e.g. a bias and an initial
        # state that both hold an output constant, count once)
        self.span = None
        if rest is not None and rest.shape[1]:
            left, sizes, _ = np.linalg.svd(rest, full_matrices=False)
            self.span = left[:, sizes > 1e-10 * sizes[0]]
        # an input of mean square A_c^2 on every sample alike: a response d samples late is seen n_t - d times
        self.white = np.einsum("cdop,d,cdoq->pq", base, n_t - np.arange(n_t), base) + prior

    def negative(self, z: np.ndarray, j: int) -> tuple[float, np.ndarray]:
        """``-z_j / sqrt(n sigma_max(Pi H_z)^2 + z^T P z)`` (``Pi`` the projection off the nuisances'
        span, ``P`` the prior information) and its gradient in ``z``."""
        sigma, dsigma = _largest(self.base, z, self.reads, self.ahead, self.span)
        prior = self.prior @ z
        r = np.sqrt(self.n * sigma**2 + z @ prior)
        grad = -(self.n * sigma * dsigma + prior) * z[j] / r**3
        grad[j] += 1.0 / r
        return -z[j] / r, -grad

    def floors(self, index: Sequence[int], given: dict[int, np.ndarray] | None = None,
               white: np.ndarray | None = None) -> tuple[dict[int, float], dict[int, np.ndarray]]:
        """The bound of each parameter of ``index`` (the parameter's units) and its direction: from
        the white input's ``z`` (of ``white``'s information, default this bound's own) or the
        ``given`` one, whichever is higher, searched for the :data:`SEARCHED` highest."""
        columns = np.linalg.solve(self.white if white is None else white, np.eye(len(self.white))[:, index])
        found, directions = {}, {}
        for j, z in zip(index, columns.T):
            candidates = [z * (np.sign(z[j]) or 1.0) / np.linalg.norm(z)] + ([given[j]] if given else [])
            values = [-self.negative(v, j)[0] for v in candidates]
            found[j], directions[j] = max(values), candidates[int(np.argmax(values))]
        for j in sorted(found, key=found.get)[-SEARCHED:]:
            result = minimize(self.negative, directions[j], args=(j,), jac=True, method="L-BFGS-B",
                              options={"maxiter": SEARCH_STEPS})
            if -float(result.fun) > found[j]:
                found[j], directions[j] = -float(result.fun), result.x
        return found, directions


def _fixed(problem: DesignProblem, pulses: np.ndarray, step: float = 1e-3, still: float = 1e-9) -> np.ndarray:
    """The outputs' sensitivities ``(n_t, n_out, r)`` (``problem.outputs``, unweighted) to the nuisances
    the module docstring counts, flown from rest (:meth:`planner.unknowns.Unknowns.sensitivities`):
    the initial states and biases, and the constants whose part linear in the input (by central
    differences of pulses of ``step`` rad on each channel of ``pulses``) is below ``still`` of their
    part at rest."""
    unknowns, n_out = problem.unknowns, len(problem.outputs)
    n_ch = pulses.shape[0]
    drives = np.concatenate([np.zeros((1,) + pulses.shape[1:]), step * pulses, -step * pulses])
    _, _, flight = problem.linear.flight(drives, problem.dt)
    s = unknowns.sensitivities(problem.linear, flight, problem.dt)[..., :n_out, :]
    linear = np.max(np.abs(s[1: n_ch + 1] - s[n_ch + 1:]), axis=(0, 1, 2)) / (2.0 * step)
    at_rest = np.max(np.abs(s[0]), axis=(0, 1))
    aero = len(unknowns.parameters)
    kept = [k for k, e in enumerate(unknowns.parameters) if e.term.degree == 0 and linear[k] <= still * at_rest[k]]
    return s[0][..., kept + list(range(aero, len(unknowns.names)))]


def _toeplitz(n_t: int, n_out: int, n_ch: int) -> tuple[np.ndarray, np.ndarray]:
    """Where :func:`_largest` reads ``H_z`` and the gradient's lags from the pulse responses: ``reads``
    ``(n_t n_out, n_t n_ch)``, for row (sample ``k``, output ``o``) and column (sample ``i``, channel
    ``c``), the flat index of ``pulse[c, k - i, o]`` in a pulse padded with a zero sample at delay
    ``n_t``, which every ``k < i`` reads; ``ahead[d, i]`` the sample ``d`` after sample ``i``, ``n_t``
    (a padded zero) past the end."""
    k, o, i, c = np.meshgrid(np.arange(n_t), np.arange(n_out), np.arange(n_t), np.arange(n_ch), indexing="ij", sparse=True)
    reads = ((c * (n_t + 1) + np.where(k >= i, k - i, n_t)) * n_out + o).reshape(n_t * n_out, n_t * n_ch)
    return reads, np.minimum(np.arange(n_t)[:, None] + np.arange(n_t)[None, :], n_t)


def _largest(base: np.ndarray, z: np.ndarray, reads: np.ndarray, ahead: np.ndarray,
             span: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    """``sigma_max(Pi H_z)`` and its gradient in ``z``, ``u^T H_p v`` for its singular vectors
    (``Pi u = u``), from the pulse responses ``base[c, d, o, p]`` (:func:`floor`), the indices of
    :func:`_toeplitz` and ``Pi`` the projection off the orthonormal columns ``span`` (none: ``Pi = I``)."""
    n_ch, n_t, n_out, _ = base.shape
    pulse = np.concatenate([base @ z, np.zeros((n_ch, 1, n_out))], axis=1)  # (channel, delay, output)
    H = pulse.reshape(-1)[reads]
    if span is not None:
        H = H - span @ (span.T @ H)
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
