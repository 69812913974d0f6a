"""The smallest worst relative bound that any input within the limits can give: what a target out of
reach is measured against.

Any input that keeps ``|u_c| <= A_c`` has a mean square of at most ``A_c^2`` (at ``+-A_c``
throughout), and any response that keeps ``|y| <= L_y`` a mean square of at most ``L_y^2``. Over
periodic inputs of the record's length ``T`` (the harmonics of ``1/T`` below the Nyquist frequency,
each with any spectral density matrix across the channels, so that channels may be coherent at one
frequency) the information is linear in those matrices (:mod:`planner.optimal`), and the smallest
worst relative bound under those two mean-square limits is a semidefinite program. No flyable input
does better on the linear model: a multisine spends ``RPF^2`` of its mean square on its peak
factor, a clipped one its power on harmonics it did not choose, and neither may put two channels on
one harmonic. What the bound leaves out: the transient from rest (the record is not periodic), the
nonlinear truth, and terms the structure determination of a new flight adds.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import cvxpy as cp
import numpy as np

from maneuvers import band_harmonics
from planner.optimal.allocation import _solve, relative_variances, target_index
from planner.optimal.problem import DesignProblem
from sid.display import Summarised
from sid.estimation.information import Information


@dataclasses.dataclass(frozen=True, repr=False)
class InputBound(Summarised):
    """Relative bounds that no input of one length within the limits brings a problem's parameters
    below, on the linear model (:class:`Reach`, :class:`planner.optimal.floor.Floor`).

    Attributes
    ----------
    duration : the record's length, s.
    parameters : the parameters bounded.
    rel : their relative bounds (CRB / |prior value|, dimensionless).
    """

    duration: float
    parameters: tuple[str, ...]
    rel: np.ndarray

    @property
    def worst(self) -> tuple[str, float]:
        """(parameter, relative bound) of the largest: no input within the limits gives a worst relative bound below it."""
        i = int(np.argmax(self.rel))
        return self.parameters[i], float(self.rel[i])


def bounded_parameters(problem: DesignProblem, targets: Sequence[str] | None) -> tuple[list[str], list[int]]:
    """The parameters an :class:`InputBound` bounds, ``targets`` or else every one with a non-zero
    prior value (a relative bound needs one), and their indices in ``problem.parameters``."""
    chosen = list(targets) if targets is not None else [n for n, v in zip(problem.parameters, problem.values) if v != 0.0]
    return chosen, target_index(problem, chosen)


@dataclasses.dataclass(frozen=True, repr=False)
class Reach(InputBound):
    """The bound of the module docstring for one problem (:class:`InputBound`; ``rel`` at the optimum).

    Attributes
    ----------
    binding : the mean-square limits at their bound (``amplitude da``, ``excursion beta``).
    """

    binding: tuple[str, ...]

    def summary(self) -> str:
        name, rel = self.worst
        return (f"in {self.duration:.2f} s no input within the limits gives a worst relative bound below "
                f"{100 * rel:.1f} % ({name}, linear model); binding: {', '.join(self.binding) or 'none'}")


def reach(problem: DesignProblem, targets: Sequence[str] | None = None) -> Reach:
    """The smallest worst relative bound of ``targets`` (default: every parameter of the problem
    with a non-zero prior) over every input of ``problem.duration`` s within its amplitude and
    excursion limits, as mean squares (see the module docstring)."""
    names = problem.parameters
    chosen, index = bounded_parameters(problem, targets)
    freqs = band_harmonics(problem.duration, 1.0 / problem.duration, (1.0 - 1e-9) / (2.0 * problem.dt)) / problem.duration
    n_ch, n_out = len(problem.channels), len(problem.outputs)
    S = problem.linear.sensitivities(freqs)[:, :n_out]  # (k, output, channel, q)
    # H[k, c, d] = (T/dt) S_c^H R^-1 S_d: the information of a unit cross-spectrum between channels c and d
    H = np.einsum("kicp,i,kidq->kcdpq", np.conj(S), 1.0 / problem.variances, S) * (problem.duration / problem.dt)
    power = np.array([problem.amplitude[c] ** 2 for c in problem.channels])  # largest mean square, rad^2
    total = problem.prior + np.einsum("c,kccpq->pq", power, H.real)
    scale = 1.0 / np.sqrt(np.diag(total))
    outer = np.outer(scale, scale)
    spectra = [cp.Variable((n_ch, n_ch), hermitian=True) for _ in freqs]
    # Re(sum_cd phi[d, c] H[c, d]) with phi[d, c] = U_d conj(U_c) / 2, one matrix product for all harmonics
    cross = cp.hstack([cp.vec(phi.T, order="C") for phi in spectra])  # [(k, c, d)] = phi_k[d, c]
    q = len(names)
    weights = (H * outer).reshape(-1, q * q)
    M = problem.prior * outer + cp.reshape(weights.real.T @ cp.real(cross) - weights.imag.T @ cp.imag(cross),
                                           (q, q), order="C")
    M = (M + M.T) / 2.0
    diagonal = np.zeros((n_ch, len(freqs) * n_ch * n_ch))
    for j in range(n_ch):
        diagonal[j, j * n_ch + j::n_ch * n_ch] = 1.0 / power[j]
    use = diagonal @ cp.real(cross)
    limits = {f"amplitude {c}": use[j] for j, c in enumerate(problem.channels)}
    if problem.excursion:
        G = problem.linear.response(freqs)[:, problem.excursion_index()]  # (k, output, channel)
        for i, (output, limit) in enumerate(problem.excursion.items()):
            gain = np.einsum("kc,kd->kcd", np.conj(G[:, i]), G[:, i]).reshape(-1) / limit**2  # conj(G_c) G_d
            limits[f"excursion {output}"] = gain.real @ cp.real(cross) - gain.imag @ cp.imag(cross)
    relative, schur = relative_variances(M, scale, problem.values, index)
    program = cp.Problem(cp.Minimize(cp.max(relative)),
                         [schur, *(phi >> 0 for phi in spectra), *(use <= 1.0 for use in limits.values())])
    _solve(program, "the bound on the worst relative bound", limits)
    information = np.einsum("kcd,kcdpq->pq", np.stack([phi.value.T for phi in spectra]), H).real + problem.prior
    crb = Information.from_matrix((information + information.T) / 2.0, names).crb
    binding = tuple(name for name, use in limits.items() if float(use.value) >= 1.0 - 1e-3)
    return Reach(problem.duration, tuple(chosen), crb[index] / np.abs(problem.values[index]), binding)
