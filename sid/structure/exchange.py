"""Exchange (sequential replacement) refinement of a stepwise model.

The F-in/F-out procedure is path dependent: a term that enters early as a stand-in for a better one
(correlated with it over the record) is never swapped out, since leaving would cost more than the
F-out and the better term, once the stand-in is in, adds too little to pass F-in. Sequential
replacement (Miller, "Subset Selection in Regression") tries replacing each selected term by each
candidate outside the model, and keeps the replacement that lowers the residual sum of squares most,
provided every term of the new model still passes F-out. :func:`sid.structure.stepwise.stepwise`
calls it with ``exchange=True`` and lets the F-in/F-out steps run again after every swap.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

from sid.structure.least_squares import _COLLINEAR_TOL

__all__ = ["best_swap", "refine"]

# A swap must lower the SSE by more than round-off, or two equivalent models could swap forever.
_RELATIVE_GAIN = 1e-9
ROUNDS = 20


def refine(basis, names, forced_set: set[int], scorer, f_out, steps_left: int | None, search) -> list[dict]:
    """The rounds of ``stepwise(exchange=True)`` on ``basis`` (changed in place): :func:`best_swap`,
    then ``search(budget)`` (the F-in/F-out steps from the new model, at most ``budget`` of them, or
    without limit for ``None``), until no swap lowers the SSE, a round ends on a model reached before,
    ``steps_left`` history entries are used or :data:`ROUNDS` rounds are made; the history entries."""
    # A swap lowers the SSE, but the steps after it may raise it again, so a round can return to a
    # model reached before.
    history: list[dict] = []
    reached = {frozenset(basis.model)}
    for _ in range(ROUNDS):
        left = None if steps_left is None else steps_left - len(history)
        swap = best_swap(basis, names, forced_set, scorer, f_out) if left is None or left >= 2 else []
        if not swap:
            break
        history += swap + search(None if left is None else left - 2)
        if frozenset(basis.model) in reached:
            break
        reached.add(frozenset(basis.model))
    return history


def best_swap(basis, names, forced_set: set[int], scorer, f_out) -> list[dict]:
    """Make on ``basis`` (a :class:`sid.structure.stepwise._Basis`, changed in place) the swap of a
    non-forced term for a candidate that lowers the SSE most while every non-forced term of the new
    model passes F-out; its history entries (a ``"remove"`` then an ``"enter"``, in the format of
    :attr:`sid.structure.stepwise.StepwiseResult.history`), or ``[]`` when no swap does."""
    sse = basis.sse()
    swaps = _swap_sse(basis, forced_set)
    # The scores are by position in this model; a rejected trial's undo puts its term back at the
    # end, so the term a score belongs to is found by name, not by its position now.
    scored = list(basis.model)
    for flat in np.argsort(swaps, axis=None):
        pos, j = np.unravel_index(flat, swaps.shape)
        if not swaps[pos, j] < sse * (1.0 - _RELATIVE_GAIN):
            break
        i = scored[pos]
        where = basis.model.index(i)
        f_leaving = float(basis.model_f()[where])
        basis.remove(where)
        between = scorer.stats(basis.model, basis.sse())
        basis.enter(j)
        removable = [p for p, t in enumerate(basis.model) if t not in forced_set]
        f_model = basis.model_f()[removable]
        if f_model.min() >= scorer.threshold(f_out, len(basis.model), basis, 1):
            return [{"action": "remove", "term": names[i], "partial_f": f_leaving, **between},
                    {"action": "enter", "term": names[j], "partial_f": float(f_model[-1]),
                     **scorer.stats(basis.model, basis.sse())}]
        basis.remove(len(basis.model) - 1)
        basis.enter(i)
    return []


def _swap_sse(basis, forced_set: set[int]) -> np.ndarray:
    """SSE of the model with its term at position ``pos`` replaced by column ``j``, shape
    (model size, columns); +inf where the swap is not allowed (forced term, ``j`` in the model or
    collinear with the rest).

    Removing term i adds to the span's complement the direction ``u_i = X (X^T X)^-1 e_i``
    (normalised; ``Q R^-T e_i``), orthogonal to the other terms. With ``a_i = u_i . y`` and
    ``b_ij = u_i . x_j``, the residual and the candidates' orthogonalised columns grow by ``a_i u_i``
    and ``b_ij u_i``, both orthogonal to what they were, so every swap is O(1) from the basis's
    statistics: ``SSE = e.e + a_i^2 - (xt_j.e + a_i b_ij)^2 / (xt_j.xt_j + b_ij^2)``.
    """
    k = len(basis.model)
    U = basis.Q @ scipy.linalg.solve_triangular(basis.R, np.eye(k), trans="T")
    U /= np.linalg.norm(U, axis=0)
    a = U.T @ basis.y
    B = U.T @ basis.X
    xx = np.einsum("ij,ij->j", basis.Xt, basis.Xt)
    xe = basis.Xt.T @ basis.e
    xx_swap = xx[None, :] + B**2
    with np.errstate(divide="ignore", invalid="ignore"):
        sse = basis.sse() + a[:, None] ** 2 - (xe[None, :] + a[:, None] * B) ** 2 / xx_swap
    sse[xx_swap < _COLLINEAR_TOL**2] = np.inf
    sse[:, basis.model] = np.inf
    sse[[pos for pos, t in enumerate(basis.model) if t in forced_set], :] = np.inf
    return sse
