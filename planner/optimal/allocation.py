"""The convex program of input design: weights of candidate informations under linear limits, for a
D-, A- or worst-case criterion, solved with cvxpy."""
from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Mapping, Sequence

import cvxpy as cp
import numpy as np

from planner.optimal.problem import DesignProblem
from sid.errors import ConfigError
from sid.estimation.information import Information

CRITERIA: tuple[str, ...] = ("D", "A", "worst")
"""``D``: maximise ``log det M``. ``A``: minimise the sum of the targets' relative variances
``[M^-1]_ii / theta_i^2``. ``worst``: minimise the largest of them."""

_SOLVERS: tuple[tuple[str, dict], ...] = (("CLARABEL", {}), ("CLARABEL", {"static_regularization_constant": 1e-7}), ("SCS", {}))
"""Solvers (and settings) tried in turn. Clarabel 0.11 stops some worst-bound programs of the table
aircraft's lateral case as "optimal_inaccurate" after 26 iterations; ten times its default static
regularisation takes them to "optimal" at the same design (worst relative variance 69.87 and 102.6,
against 69.87 and 103.4 inaccurate, evaluated from the weights). SCS, the last resort, called the
same programs optimal at a worse design (78.1 and 150.9): its default accuracy is lower."""
_BINDING = 1e-3  # relative slack below which a constraint counts as binding
_UNEXCITED = 1e-12  # relative information (of the best excited parameter's) that is round-off


@dataclasses.dataclass(frozen=True)
class Allocation:
    """Solved weights, each limit's use (1 = at the limit), the binding limits and the cvxpy program."""

    weights: np.ndarray
    usage: dict[str, float]
    binding: tuple[str, ...]
    program: cp.Problem


def allocate(
    problem: DesignProblem,
    candidates: np.ndarray,
    limits: Mapping[str, np.ndarray],
    criterion: str,
    targets: Sequence[str] | None,
) -> Allocation:
    """Weights ``v >= 0`` of ``candidates`` (``(n, q, q)`` information at weight 1) under ``limits``.

    ``limits`` maps a constraint's name to its row ``g`` (``g @ v <= 1``). The problem is solved
    in the coordinates ``D M D`` with ``D = diag(M_all)^-1/2`` (``M_all`` the prior plus every
    candidate at weight 1), which leaves the D-optimum unchanged and keeps the solver's numbers near
    one.
    """
    if criterion not in CRITERIA:
        raise ConfigError(f"unknown design criterion '{criterion}' (criteria: {', '.join(CRITERIA)})")
    names = problem.parameters
    total = problem.prior + candidates.sum(axis=0)
    _check_separable(problem, total)
    scale = 1.0 / np.sqrt(np.diag(total))
    outer = np.outer(scale, scale)
    q, n = len(names), len(candidates)
    v = cp.Variable(n, nonneg=True)
    flat = (candidates * outer).reshape(n, q * q)
    M = problem.prior * outer + cp.reshape(flat.T @ v, (q, q), order="C")
    M = (M + M.T) / 2.0
    rows = np.array([limits[name] for name in limits])
    constraints = [rows @ v <= 1.0]
    if criterion == "D":
        objective = cp.Maximize(cp.log_det(M))
    else:
        relative, constraint = relative_variances(M, scale, problem.values, target_index(problem, targets))
        constraints.append(constraint)
        objective = cp.Minimize(cp.sum(relative) if criterion == "A" else cp.max(relative))
    design = cp.Problem(objective, constraints)
    assert design.is_dcp(), "the design problem must follow the DCP rules"
    _solve(design, f"the {criterion}-optimal input design", limits)
    weights = np.maximum(np.asarray(v.value, dtype=float), 0.0)
    usage = {name: float(row @ weights) for name, row in zip(limits, rows)}
    binding = tuple(name for name, used in usage.items() if used >= 1.0 - _BINDING)
    return Allocation(weights, usage, binding, design)


def relative_variances(M: cp.Expression, scale: np.ndarray, values: np.ndarray, index: Sequence[int]):
    """The relative variances ``[M^-1]_ii / theta_i^2`` of the parameters ``index`` (up to one common
    factor) as a convex expression of the information ``D M D`` in the coordinates ``D = diag(scale)``,
    and the constraint that makes them so.

    Schur complement: ``[[DMD, I_t], [I_t^T, Z]] >= 0`` (``I_t`` the parameters' columns of the
    identity) gives ``Z >=`` their block of ``(DMD)^-1``, variances near 1 in the scaled coordinates;
    the relative variance is ``(D_ii / theta_i)^2 Z_ii``, here divided by the largest ``(D_ii / theta_i)^2``
    to keep the solver's numbers near one.
    """
    index = list(index)
    selection = np.eye(M.shape[0])[:, index]
    weight = (scale[index] / values[index]) ** 2
    weight /= weight.max()
    Z = cp.Variable((len(index), len(index)), symmetric=True)
    return cp.multiply(weight, cp.diag(Z)), cp.bmat([[M, selection], [selection.T, Z]]) >> 0


def _check_separable(problem: DesignProblem, total: np.ndarray) -> None:
    """A :class:`ConfigError` when no weighting of the candidates (information ``total`` at weight 1
    each) excites every parameter or separates them."""
    names = problem.parameters
    # information on each parameter alone, relative to its size: 1 / (relative bound)^2
    alone = np.diag(total) * np.maximum(np.abs(problem.values), 0.01) ** 2
    unexcited = [names[i] for i in np.flatnonzero(alone <= _UNEXCITED * alone.max())]
    if unexcited:
        raise ConfigError(
            f"no candidate input on {', '.join(problem.channels)} excites {', '.join(unexcited)}; add a channel "
            "that moves it, an output that sees it, or prior information"
        )
    weak = Information.from_matrix(total, names).unidentifiable()
    if weak:
        raise ConfigError(
            f"no input on {', '.join(problem.channels)} can separate {weak[0].describe()}; add a channel, an "
            "output or prior information"
        )


def _solve(design: cp.Problem, what: str, limits: Mapping[str, np.ndarray]) -> None:
    """Solve with the first of :data:`_SOLVERS` that reaches an optimum, or else with Clarabel's
    inaccurate one where it gave one (nearer the optimum than SCS's, :data:`_SOLVERS`); a
    :class:`ConfigError` if none does."""
    status = "not solved"
    for solver, settings in _SOLVERS:
        if solver == "SCS" and status == cp.OPTIMAL_INACCURATE:
            return
        try:
            with warnings.catch_warnings():
                # cvxpy warns of an inaccurate solution; its status says so, and is acted on here
                warnings.simplefilter("ignore", UserWarning)
                design.solve(solver=solver, **settings)
        except cp.SolverError:
            continue
        status = design.status
        if status == cp.OPTIMAL or (status == cp.OPTIMAL_INACCURATE and solver == "SCS"):
            return
    raise ConfigError(f"{what} found no solution ({status}) under the constraints {', '.join(limits)}; relax the "
                      "tightest of them")


def target_index(problem: DesignProblem, targets: Sequence[str] | None) -> list[int]:
    names = problem.parameters
    chosen = list(names) if targets is None else list(targets)
    unknown = [t for t in chosen if t not in names]
    if unknown:
        raise ConfigError(f"target(s) {', '.join(unknown)} are not among the design's parameters ({', '.join(names)})")
    index = [names.index(t) for t in chosen]
    zero = [t for t, i in zip(chosen, index) if problem.values[i] == 0.0]
    if zero:
        raise ConfigError(f"target(s) {', '.join(zero)} have the prior value 0, so their relative variance is undefined")
    return index


def score(problem: DesignProblem, M: np.ndarray, criterion: str, index: list[int]) -> np.ndarray:
    """The criterion of information matrices ``M`` (``(..., q, q)``) as a number to maximise;
    ``-inf`` where ``M`` is singular to working precision (a parameter the maneuver leaves unseen:
    its determinant not positive, or its inverse with a diagonal that is not), as
    :meth:`sid.estimation.information.Information.from_matrix` judges it."""
    sign, log_det = np.linalg.slogdet(M)
    if criterion == "D":
        return np.where(sign > 0.0, log_det, -np.inf)
    singular = sign <= 0.0
    inverse = np.linalg.inv(np.where(singular[..., None, None], np.eye(M.shape[-1]), M))
    diagonal = np.diagonal(inverse, axis1=-2, axis2=-1)
    singular = singular | ~np.all(np.isfinite(diagonal) & (diagonal > 0.0), axis=-1)
    relative = diagonal[..., index] / problem.values[index] ** 2
    return np.where(singular, -np.inf, -(relative.sum(axis=-1) if criterion == "A" else relative.max(axis=-1)))
