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

from planner.optimal.problem import DesignProblem
from planner.optimal.reach import InputBound, bounded_parameters

SEARCH_STEPS = 60
"""Iterations of the search over ``z`` per parameter (L-BFGS): any ``z`` gives a valid bound, the search
only tightens it."""

SEARCHED = 3
"""Parameters whose ``z`` is searched: those of the largest floors from the starting ``z`` (each
floor holds either way, so the worst of them still bounds every input's worst relative bound). On
the F-16 at 25 deg (5 s) the worst was CY: da's, 13.3 %; searching all fourteen gave 13.6 % in 44 s, three
took 17 s."""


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
    pulses = np.zeros((n, n_t, n_ch))
    pulses[np.arange(n), np.arange(n) // n_ch, np.arange(n) % n_ch] = 1.0
    _, ds = problem.linear.simulate(pulses, problem.dt)  # (pulse, sample, output, q)
    n_out = len(problem.outputs)
    limit = np.tile([problem.amplitude[c] for c in problem.channels], n_t)
    # H[p] (rows: sample and output, noise-weighted; columns: pulse at its channel's limit)
    H = np.moveaxis(ds[:, :, :n_out, :] / np.sqrt(problem.variances)[:, None] * limit[:, None, None, None],
                    0, -2).reshape(n_t * n_out, n, len(names))
    white = np.einsum("rap,raq->pq", H, H) + problem.prior  # an input of mean square A_c^2 on every sample alike
    def negative(z: np.ndarray, j: int) -> tuple[float, np.ndarray]:
        """``-z_j / sqrt(n sigma_max(H_z)^2 + z^T P z)`` (``P`` the prior information) and its gradient in ``z``."""
        U, s, Vt = np.linalg.svd(H @ z, full_matrices=False)
        prior = problem.prior @ z
        r = np.sqrt(n * s[0] ** 2 + z @ prior)
        grad = -(n * s[0] * np.einsum("r,rap,a->p", U[:, 0], H, Vt[0]) + prior) * z[j] / r**3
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
