"""Stepwise (subset) regression for model-structure determination.

The stepwise regression that picks which candidate regressors belong in the model (Hall, Gupta and
Tyler, "Model Structure Determination"): terms enter on their partial F-ratio and leave when their
F-ratio falls below F-out. By default the procedure runs to its end with F-in set for the best of
the candidates offered (Sidak), and its final model is kept; Hall, Gupta and Tyler's rule (the model
at the global maximum of the total F-ratio) and its per-test F-in are options. The arrays and the
statistics are :mod:`sid.structure.least_squares`'s.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from sid.display import Summarised
from sid.errors import ModelError
from sid.structure.exchange import refine
from sid.structure.hierarchy import entering_parent, term_parents
from sid.structure.least_squares import (
    _COLLINEAR_TOL,
    CONSTANT,
    RegressionResult,
    _check_confidence,
    _check_design,
    _pivoted_qr,
    f_threshold,
    least_squares,
)

__all__ = ["StepwiseResult", "stepwise"]

_CRITERIA = ("total_f", "pse", "none")
_MULTIPLICITY = ("none", "sidak")


@dataclass(frozen=True, repr=False)
class StepwiseResult(Summarised):
    """Outcome of :func:`stepwise`: the selected model, its fit and the whole history.

    Attributes
    ----------
    selected : tuple of str
        Names of the selected terms, in model order (forced terms first, then in order of entry).
    fit : RegressionResult
        Least-squares fit of the selected model, its PSE with the same ``sigma2_max``.
    history : list of dict
        One entry per step: ``{"action": "enter" | "remove", "term", "partial_f", "total_f", "r2",
        "pse", "n_params"}``, ``partial_f`` being the term's F-ratio when it entered or left, and the
        other statistics those of the model after the step. Plain floats and ints (``total_f`` is
        None for a model with no regressor besides the constant), ready for ``json.dumps``.
    start : dict
        The same statistics (``total_f``, ``r2``, ``pse``, ``n_params``) for the starting model of
        forced terms only, so a plot of the history (Hall, Gupta and Tyler's Fig. 3) can begin there.
    best_step : int
        How many steps of ``history`` the selected model keeps: it is the model after
        ``history[best_step - 1]``; 0 is the starting model.
    pruned : list of dict
        With ``prune=True``, the deletions made from that model afterwards, in the format of
        ``history``; empty otherwise. ``selected`` is the model after them.
    f_in, f_out : float
        Entry and removal thresholds. When they were derived from ``confidence`` they were recomputed
        at every step's degrees of freedom (and, with ``multiplicity="sidak"``, number of candidates);
        the values here are those at the selected model's ``m - p`` (and candidates outside it; F-out
        counts the term tested among them, so with ``"sidak"`` it exceeds F-in there).
    criterion : str
        The rule that chose ``best_step``: ``"total_f"``, ``"pse"`` or ``"none"``.
    sigma2_max : float
        The ``sigma_max^2`` of every PSE: by default the residual variance of the fit of the whole
        candidate pool.
    multiplicity : str
        How the thresholds derived from ``confidence`` count the candidates: ``"none"`` or
        ``"sidak"`` (see :func:`stepwise`).
    """

    selected: tuple[str, ...]
    fit: RegressionResult
    history: list[dict]
    start: dict
    best_step: int
    pruned: list[dict]
    f_in: float
    f_out: float
    criterion: str
    sigma2_max: float
    multiplicity: str

    def to_json(self) -> dict:
        """The selection, its thresholds, the history and the selected model's fit, as plain values."""
        return {
            "selected": list(self.selected), "criterion": self.criterion, "multiplicity": self.multiplicity,
            "f_in": self.f_in, "f_out": self.f_out, "sigma2_max": self.sigma2_max, "best_step": self.best_step,
            "start": dict(self.start), "history": [dict(h) for h in self.history],
            "pruned": [dict(h) for h in self.pruned], "fit": self.fit.to_json(),
        }

    def summary(self) -> str:
        """The step-by-step history (the best step starred) and the fit of the selected model."""
        width = max([4, *(len(h["term"]) for h in self.history + self.pruned)])
        lines = [
            f"Stepwise regression: m = {self.fit.m}, criterion = {self.criterion}, "
            f"F-in = {self.f_in:.4g}, F-out = {self.f_out:.4g}, multiplicity = {self.multiplicity}",
            f"{'step':>5}  {'action':<6}  {'term':<{width}}  {'partial F':>10}  {'total F':>10}  "
            f"{'R^2':>8}  {'PSE':>10}  {'p':>3}",
        ]
        def row(label, h):
            return (
                f"{label:>5}  {h['action']:<6}  {h['term']:<{width}}  {_fmt(h['partial_f']):>10}  "
                f"{_fmt(h['total_f']):>10}  {h['r2']:>8.5f}  {h['pse']:>10.4g}  {h['n_params']:>3}"
            )

        rows = [{"action": "start", "term": "-", "partial_f": None, **self.start}, *self.history]
        for step, h in enumerate(rows):
            lines.append(row(f"{'*' if step == self.best_step else ''}{step}", h))
        lines.extend(row("", {**h, "action": "prune"}) for h in self.pruned)
        pruned = f", then {len(self.pruned)} pruned" if self.pruned else ""
        lines.append(f"selected (step {self.best_step}{pruned}): {', '.join(self.selected)}")
        lines.append("")
        lines.append(self.fit.summary())
        return "\n".join(lines)


def stepwise(
    X,
    y,
    names,
    *,
    forced=(CONSTANT,),
    confidence=0.95,
    f_in=None,
    f_out=None,
    criterion="none",
    max_steps=None,
    prune=False,
    sigma2_max=None,
    multiplicity="sidak",
    hierarchy=False,
    exchange=False,
) -> StepwiseResult:
    """Stepwise (subset) regression: choose which candidate regressors belong in the model.

    Starting from the ``forced`` terms, every step (Hall, Gupta and Tyler, Fig. 2 and Appendix):

    1. computes for every candidate j not in the model its partial F-ratio
       ``F_j = r_j^2 (m - p) / (1 - r_j^2)``, with p the parameter count once j is in and r_j the
       partial correlation of x_j with the residual, both orthogonalised against the model;
    2. enters the candidate with the largest F_j if ``F_j > F-in``;
    3. removes the term in the model (forced terms excepted) with the smallest partial F-ratio
       ``theta_i^2 / s_i^2`` if it is below ``F-out``;

    until no term enters or leaves, a step would return to a model already visited (cycling), or
    ``max_steps`` steps were taken. Then the model kept is, by ``criterion``:

    * ``"none"`` (the default): the final model of the stepwise procedure, every term whose partial
      F passed the Sidak F-in and stayed above F-out;
    * ``"total_f"`` (Hall, Gupta and Tyler's rule): the model at the global maximum of the total F-ratio over the
      history; terms entered after it are deleted (Hall, Gupta and Tyler's Fig. 3: R^2 keeps rising, the total F
      peaks at the right size);
    * ``"pse"``: the model at the minimum predicted square error.

    Why the final model is the default (``benchmarks/structure.py``, measured on both families). The
    total-F maximum deletes any term whose partial F is below roughly total F / p, which on a real
    aircraft at high signal-to-noise is in the hundreds: on twelve records flown on JSBSim's F-16
    (trims at 7.5 to 27.5 deg, lateral and longitudinal, and two alpha sweeps, each coefficient
    offered the Eq. (1) pool of its own axis, up to 49 terms; pitch hold at 1.5 rad/s, before the
    benchmark's 1.0) it found 106 of the 145 dominant terms
    (>= 5 % of a coefficient's RMS variation along the record, beyond what the truth's other terms
    stand in for) and every one in 23 of the 42 coefficients; yaw damping in Cn on the 5 to 20 deg
    sweep was among those it deleted. Run to its end with the Sidak thresholds the procedure found
    140 and all of them in 39, and on 200 randomised known truths its F1 is 0.996 (the total-F rule
    0.994). Morelli's PSE with his bound ``sigma_max^2 = var(y)`` is as strict as the total F on the
    randomised truths (F1 0.994) and found 140 on the F-16 too; the PSE with the pool's residual
    variance found 140 but lets noise in on the randomised truths (F1 0.975). Those figures are of
    the records of then; what the default finds and misses on today's, and why, is
    ``benchmarks/structure.py``'s.

    With ``prune=True`` (not in Hall, Gupta and Tyler), the chosen model is then searched backwards on the same
    criterion: the term with the smallest partial F is deleted while that raises the total F-ratio
    (lowers the PSE). A weak term that entered before a later removal put the maximum after it
    survives Hall, Gupta and Tyler's rule; pruning deletes it. For the total F-ratio a term goes when its partial
    F is below roughly ``(m - p) / (p - 2)``, so pruning keeps only effects that each explain a
    sizeable share of the residual: the dominant terms, not every term that is significant.

    With ``multiplicity="none"`` (Hall, Gupta and Tyler's thresholds), F-in is the ``confidence`` quantile of a
    single partial F-ratio, yet the term tested is the best of all k candidates offered: were they
    all noise, the largest would pass with probability ``1 - confidence ** k``, 0.64 for 20
    candidates at 95 %, however high the signal-to-noise ratio. Once the real terms are in, the
    next entry is such a draw, and the total-F maximum does not always fall before it.
    ``multiplicity="sidak"`` (the default) tests the best candidate for what it is: F-in is the
    quantile at ``confidence ** (1 / k)`` (:func:`f_threshold` with ``tests=k``), k the candidates
    that could enter at that step, so a pure-noise pool lets a term in with probability
    ``1 - confidence`` at most. F-out is the bar the term would face if it were offered again, k + 1
    candidates with it, so F-out equals F-in for the same term and the same degrees of freedom. The
    price is a higher bar (at 95 % and m - p = 500, F-in is 3.9 for one test and 10.9 for the best
    of 50): a real term whose partial F falls between the two is left out. On 200 randomised known
    truths (``benchmarks/structure.py``, seed 0) it cuts the false positives from 41 to 3 and raises
    F1 from 0.978 to 0.994; with weak true effects (``--weak``) recall stays what the total-F rule
    already allowed (0.825 against 0.828). Hall, Gupta and Tyler's rule with pruning gets nearly as high an F1 (0.992)
    but with model error also deletes real effects (:func:`sid.structure.determine.determine_structure`).

    With ``hierarchy=True`` (Eq. (1)'s order: a derivative first, its variation with alpha and beta
    after), a candidate that would enter gives way to its lower-order parents that would pass F-in
    too: of the candidates outside the model that are the same derivative at lower order in alpha
    and beta (``da`` and ``alpha*da`` for ``alpha^2*da``; a term of alpha and beta alone has none),
    the one of lowest degree (then of largest partial F) enters instead. A product whose parents
    the record does not show still enters, and a parent that the product makes redundant leaves by
    F-out. Not the default: on the F-16's records it found the same 140 dominant terms (before the
    sweeps' lateral doublets were sized as a local card's it found the ``da`` of Cn the default
    missed on one sweep), and on the randomised truths, whose terms need not respect the
    hierarchy, its F1 is 0.992 against 0.996.

    The model is held as an orthonormal basis (Gram-Schmidt with re-orthogonalisation) of its
    columns, updated when a term enters and downdated by Givens rotations when one leaves, with every
    column of X and y kept orthogonalised against it. One matrix-vector product then gives the partial
    correlations of all candidates at once, and a step costs O(m n), not a refit per candidate.
    With ``exchange=True`` (sequential replacement, Miller's "Subset Selection in Regression"; needs
    ``criterion="none"``), the final model is then refined: the swap of a selected term for a
    candidate outside it that lowers the residual sum of squares most, among those after which every
    selected term still passes F-out, is made, and the F-in/F-out steps run again from the new model,
    until no swap lowers it, a round ends on a model reached before, ``max_steps`` steps (the swaps'
    included) are taken or 20 rounds are made (:func:`sid.structure.exchange.refine`). The swaps and the steps after them
    follow in ``history`` (a swap as a ``"remove"`` then an ``"enter"``). It undoes a stand-in that
    entered first and kept the better term out, which the search itself never does. Not the
    default: on the F-16's records it found the same dominant terms in the benchmark's draw and more
    of them over fresh draws (the figures: ``benchmarks/structure.py``, paragraph "Exchange").

    Candidates whose part orthogonal to the model is below 1e-10 of their norm (numerically collinear
    with the model), or that are zero throughout, are never entered.

    Parameters
    ----------
    X : array_like, shape (m, n)
        The candidate pool, forced terms included.
    y : array_like, shape (m,)
        Dependent variable (for example a moment coefficient).
    names : sequence of str, length n
        Distinct column names.
    forced : sequence of str
        Terms always in the model, never removed. The default forces the constant ``"1"``, which must
        then be a column of X; pass ``()`` for a model without forced terms.
    confidence : float
        Confidence level for the F thresholds not given: ``f_threshold(confidence, m - p)`` at each
        step, p counted with the term in.
    f_in, f_out : float, optional
        Fixed entry and removal thresholds. ``f_out`` must not exceed ``f_in``, or a term could enter
        and leave forever.
    criterion : {"none", "total_f", "pse"}
        Which model of the history to keep (see above); default the final one.
    max_steps : int, optional
        Upper bound on the number of steps (entries plus removals).
    prune : bool
        Prune the chosen model backwards on ``criterion`` (above); needs ``"total_f"`` or ``"pse"``.
    sigma2_max : float, optional
        The ``sigma_max^2`` of every PSE. A term lowers the PSE when its partial F exceeds about
        ``sigma_max^2 / s^2``. Default: the residual variance of the fit of the whole candidate
        pool, an estimate of the noise variance, so the bar is an F of about 1 and
        ``criterion="pse"`` keeps nearly every term that entered. Klein & Morelli's choice,
        ``np.var(y)``, raises the bar to about the signal-to-noise power ratio.
    hierarchy : bool
        Let a candidate's significant lower-order parents enter before it (above).
    exchange : bool
        Refine the final model by swaps (above); default off.
    multiplicity : {"none", "sidak"}
        How the thresholds derived from ``confidence`` allow for the entry test picking the best of
        many candidates (above): ``"sidak"`` (default) tests the best of the k candidates at
        ``confidence``, ``"none"`` each partial F on its own (Hall, Gupta and Tyler). Fixed ``f_in`` and ``f_out``
        are used as given.

    Returns
    -------
    StepwiseResult

    Raises
    ------
    ModelError
        On bad shapes or values, unknown forced terms, collinear forced terms, or bad options.
    """
    # A candidate that is zero throughout (a control never moved) is simply never entered.
    X, y, names = _check_design(X, y, names, allow_zero=True)
    m = X.shape[0]
    index = {name: j for j, name in enumerate(names)}
    _check_options(names, index, forced, criterion, multiplicity, prune, f_in, f_out, confidence, max_steps)
    if exchange and criterion != "none":
        raise ModelError(
            f"exchange=True refines the procedure's final model, so it needs criterion='none', not {criterion!r}."
        )
    forced_idx = list(dict.fromkeys(index[name] for name in forced))
    if len(forced_idx) >= m:
        raise ModelError(
            f"{len(forced_idx)} forced terms leave no residual degree of freedom with m = {m} samples."
        )
    norms = np.linalg.norm(X, axis=0)
    norms[norms == 0.0] = 1.0
    _pivoted_qr(X[:, forced_idx] / norms[forced_idx], [names[j] for j in forced_idx],
                norms[forced_idx])  # raises on collinear or zero forced terms
    if sigma2_max is None:
        sigma2_max = _pool_residual_variance(X / norms, y)
    elif not (np.isfinite(sigma2_max) and sigma2_max > 0):
        raise ModelError(f"sigma2_max must be a positive variance; got {sigma2_max!r}.")
    scorer = _Scorer(y, index.get(CONSTANT), float(sigma2_max), confidence, multiplicity)
    basis = _Basis(X / norms, y, forced_idx)
    start = scorer.stats(basis.model, basis.sse())
    parents = term_parents(names) if hierarchy else None
    history = _search(basis, names, set(forced_idx), scorer, f_in, f_out, max_steps, parents)
    if exchange:
        history += refine(basis, names, set(forced_idx), scorer, f_out, None if max_steps is None else max_steps - len(history),
                          lambda budget: _search(basis, names, set(forced_idx), scorer, f_in, f_out, budget, parents))

    best_step = _best_step(start, history, criterion)
    selected = [names[j] for j in forced_idx]
    for h in history[:best_step]:
        if h["action"] == "enter":
            selected.append(h["term"])
        else:
            selected.remove(h["term"])
    pruned = []
    # The selected model's own basis: pruning starts from it, and Sidak's reported thresholds count
    # the candidates outside it. When the rule keeps the procedure's final model (the default) that
    # is the search's basis at hand; rebuilding it would double the cost of every entry.
    if best_step < len(history) and (prune or multiplicity == "sidak"):
        basis = _Basis(X / norms, y, [index[name] for name in selected])
    if prune:
        pruned = _prune(basis, names, selected, set(forced_idx), scorer, [start, *history][best_step], criterion)
    cols = [index[name] for name in selected]
    fit = least_squares(X[:, cols], y, selected, sigma2_max=scorer.sigma2_max)
    return StepwiseResult(
        selected=tuple(selected),
        fit=fit,
        history=history,
        start=start,
        best_step=best_step,
        pruned=pruned,
        f_in=scorer.threshold(f_in, fit.p, basis),
        f_out=scorer.threshold(f_out, fit.p, basis, 1),
        criterion=criterion,
        sigma2_max=scorer.sigma2_max,
        multiplicity=multiplicity,
    )


def _check_options(names, index, forced, criterion, multiplicity, prune, f_in, f_out, confidence, max_steps) -> None:
    """Refuse :func:`stepwise`'s options that name no column or contradict one another."""
    unknown = [name for name in forced if name not in index]
    if unknown:
        raise ModelError(
            f"Forced term(s) {', '.join(map(repr, unknown))} are not among the regressors "
            f"({', '.join(names)}); add the column(s) (a column of ones named '1' for the constant) "
            "or leave them out of `forced`."
        )
    if criterion not in _CRITERIA:
        raise ModelError(
            f"Unknown stepwise criterion {criterion!r}; choose one of {', '.join(_CRITERIA)}."
        )
    if multiplicity not in _MULTIPLICITY:
        raise ModelError(
            f"Unknown multiplicity {multiplicity!r}; choose one of {', '.join(_MULTIPLICITY)}."
        )
    if prune and criterion == "none":
        raise ModelError("prune=True needs a criterion to prune by: 'total_f' or 'pse', not 'none'.")
    if f_in is not None and f_out is not None and f_out > f_in:
        raise ModelError(
            f"f_out ({f_out}) must not exceed f_in ({f_in}): a term could then enter and leave the "
            "model in turn."
        )
    for label, value in (("f_in", f_in), ("f_out", f_out)):
        if value is not None and not (np.isfinite(value) and value >= 0):
            raise ModelError(f"{label} must be a finite non-negative F-ratio; got {value!r}.")
    _check_confidence(confidence)
    if max_steps is not None and (int(max_steps) != max_steps or max_steps < 0):
        raise ModelError(f"max_steps must be a non-negative integer; got {max_steps!r}.")


class _Scorer:
    """The statistics of a model of :func:`stepwise` and the thresholds its terms face.

    ``y`` is the dependent variable, ``const_idx`` the constant's column (None without one),
    ``sigma2_max`` the PSE's bound; ``confidence`` and ``multiplicity`` as :func:`stepwise`'s.
    """

    def __init__(self, y: np.ndarray, const_idx: int | None, sigma2_max: float, confidence: float,
                 multiplicity: str) -> None:
        self.m = len(y)
        self.const_idx = const_idx
        self.sigma2_max = sigma2_max
        self.confidence = confidence
        self.multiplicity = multiplicity
        self.tss_c = float(np.sum((y - y.mean()) ** 2))
        self.tss_u = float(y @ y)

    def stats(self, model, sse: float) -> dict:
        """``total_f``, ``r2``, ``pse`` and ``n_params`` of the model of columns ``model`` with residual ``sse``."""
        m, k = self.m, len(model)
        has_constant = self.const_idx in model
        tss = self.tss_c if has_constant else self.tss_u
        n_regressors = k - 1 if has_constant else k
        if n_regressors == 0:
            total_f = None
        elif sse == 0.0:
            total_f = float("inf")
        else:
            total_f = float(((tss - sse) / n_regressors) / (sse / (m - k)))
        # A least-squares R^2 is never negative; clipping removes round-off at the constant-only model.
        return {"total_f": total_f, "r2": max(0.0, 1.0 - sse / tss),
                "pse": sse / m + self.sigma2_max * k / m, "n_params": k}

    def threshold(self, given: float | None, p: int, basis: _Basis | None, also_offered: int = 0) -> float:
        """The F a term must pass with ``p`` parameters in the model: ``given``, else from the confidence."""
        if given is not None:
            return float(given)
        # With no candidate left to offer nothing enters whatever the bar; one test is its limit.
        tests = max(1, basis.n_candidates() + also_offered) if self.multiplicity == "sidak" else 1
        return f_threshold(self.confidence, self.m - p, tests)


def _search(basis: _Basis, names, forced_set: set[int], scorer: _Scorer, f_in, f_out, max_steps,
            parents: list[list[int]] | None = None) -> list[dict]:
    """The F-in/F-out procedure from ``basis``'s model (updated in place) to its end: the history of
    :attr:`StepwiseResult.history`. With ``parents`` (:func:`sid.structure.hierarchy.term_parents`), a candidate's passing
    parents enter before it."""
    m = scorer.m
    history: list[dict] = []
    visited = {frozenset(basis.model)}
    while max_steps is None or len(history) < max_steps:
        changed = False
        k = len(basis.model)
        if k + 1 < m:
            f_cand = basis.candidate_f()
            j = int(np.argmax(np.where(np.isnan(f_cand), -np.inf, f_cand)))
            bar = scorer.threshold(f_in, k + 1, basis)
            if parents is not None and f_cand[j] > bar:
                j = entering_parent(j, f_cand, bar, parents, names,
                                    lambda i: frozenset([*basis.model, i]) not in visited)
            state = frozenset([*basis.model, j])
            if f_cand[j] > bar and state not in visited:
                basis.enter(j)
                visited.add(state)
                history.append({"action": "enter", "term": names[j], "partial_f": float(f_cand[j]),
                                **scorer.stats(basis.model, basis.sse())})
                changed = True
        if max_steps is not None and len(history) >= max_steps:
            break
        removable = [pos for pos, j in enumerate(basis.model) if j not in forced_set]
        if removable:
            f_model = basis.model_f()[removable]
            pos = removable[int(np.argmin(f_model))]
            j = basis.model[pos]
            state = frozenset(basis.model) - {j}
            # The term is tested as it would be if offered again, as one more candidate: F-out = F-in.
            if f_model.min() < scorer.threshold(f_out, len(basis.model), basis, 1) and state not in visited:
                basis.remove(pos)
                visited.add(state)
                history.append({"action": "remove", "term": names[j],
                                "partial_f": float(f_model.min()), **scorer.stats(basis.model, basis.sse())})
                changed = True
        if not changed:
            break
    return history


def _prune(basis: _Basis, names, selected: list[str], forced_set: set[int], scorer: _Scorer, state: dict,
           criterion: str) -> list[dict]:
    """Delete from ``basis``'s model (and ``selected``, both in place) the term of smallest partial F
    while that improves ``criterion`` over ``state``; the deletions, as :attr:`StepwiseResult.pruned`."""
    # Deleting term i adds theta_i^2 / [(X^T X)^-1]_ii = F_i s^2 to the SSE, so the deletion that
    # helps a criterion most is always that of the smallest partial F.
    m = scorer.m
    pruned = []
    while True:
        removable = [pos for pos, j in enumerate(basis.model) if j not in forced_set]
        if not removable:
            break
        f_model = basis.model_f()[removable]
        pos = removable[int(np.argmin(f_model))]
        j = basis.model[pos]
        k = len(basis.model)
        sse = basis.sse() * (1.0 + f_model.min() / (m - k))
        trial = scorer.stats([i for i in basis.model if i != j], sse)
        if not _improves(trial, state, criterion):
            break
        basis.remove(pos)
        selected.remove(names[j])
        state = scorer.stats(basis.model, basis.sse())
        pruned.append({"action": "remove", "term": names[j], "partial_f": float(f_model.min()),
                       **state})
    return pruned


class _Basis:
    """Orthonormal basis ``Q`` (``X_model = Q R``) of the model's columns, with every column of X and
    y kept orthogonalised against it, so the partial statistics of all candidates are one product.

    X's columns are given scaled to unit norm, so a residual norm is directly the collinearity
    measure and R is well scaled.
    """

    def __init__(self, X: np.ndarray, y: np.ndarray, initial: list[int]):
        m = X.shape[0]
        self.X = X
        self.y = y
        self.Q = np.empty((m, 0))
        self.R = np.empty((0, 0))
        self.model: list[int] = []
        self.Xt = X.copy()  # (I - Q Q^T) X
        self.e = y.copy()  # (I - Q Q^T) y: the residual of the current model
        for j in initial:
            self.enter(j)

    def sse(self) -> float:
        return float(self.e @ self.e)

    def n_candidates(self) -> int:
        """Number of columns that could enter: not in the model (zeroed in Xt), not collinear with it."""
        xx = np.einsum("ij,ij->j", self.Xt, self.Xt)
        return int(np.count_nonzero(xx >= _COLLINEAR_TOL**2))

    def candidate_f(self) -> np.ndarray:
        """Partial F of every column if it entered next; NaN for terms in the model or collinear."""
        m = self.X.shape[0]
        p = len(self.model) + 1
        xx = np.einsum("ij,ij->j", self.Xt, self.Xt)
        xe = self.Xt.T @ self.e
        ee = self.sse()
        with np.errstate(divide="ignore", invalid="ignore"):
            r2 = xe**2 / (xx * ee)
            f = r2 * (m - p) / (1.0 - r2)
        # sqrt(xx) is the part of a unit-norm column orthogonal to the model.
        f[xx < _COLLINEAR_TOL**2] = np.nan
        f[self.model] = np.nan
        return f

    def model_f(self) -> np.ndarray:
        """Partial F ``theta_i^2 / s_i^2`` of the terms in the model, in model order."""
        m = self.X.shape[0]
        k = len(self.model)
        Rinv = scipy.linalg.solve_triangular(self.R, np.eye(k))
        theta = Rinv @ (self.Q.T @ self.y)
        s2 = self.sse() / (m - k)
        with np.errstate(divide="ignore", invalid="ignore"):
            return theta**2 / (s2 * np.einsum("ij,ij->i", Rinv, Rinv))

    def enter(self, j: int) -> None:
        x = self.X[:, j]
        # Classical Gram-Schmidt applied twice keeps q orthogonal to Q to rounding error.
        r = self.Q.T @ x
        v = x - self.Q @ r
        dr = self.Q.T @ v
        v -= self.Q @ dr
        r += dr
        norm = np.linalg.norm(v)
        q = v / norm
        k = len(self.model)
        R = np.zeros((k + 1, k + 1))
        R[:k, :k] = self.R
        R[:k, k] = r
        R[k, k] = norm
        self.R = R
        self.Q = np.column_stack([self.Q, q])
        self.model.append(j)
        self.Xt -= np.outer(q, q @ self.Xt)
        self.Xt[:, j] = 0.0
        self.e -= q * (q @ self.e)

    def remove(self, pos: int) -> None:
        """Delete the model's column ``pos``: Givens rotations restore R to triangular form and
        rotate the direction leaving the span into the last column of Q, which is added back."""
        R = np.delete(self.R, pos, axis=1)
        Q = self.Q.copy()
        for c in range(pos, R.shape[1]):
            a, b = R[c, c], R[c + 1, c]
            h = np.hypot(a, b)
            G = np.array([[a, b], [-b, a]]) / h
            R[[c, c + 1], c:] = G @ R[[c, c + 1], c:]
            Q[:, [c, c + 1]] = Q[:, [c, c + 1]] @ G.T
        q_out = Q[:, -1]
        self.Q = Q[:, :-1]
        self.R = np.triu(R[:-1])
        del self.model[pos]
        self.Xt += np.outer(q_out, q_out @ self.X)
        self.Xt[:, self.model] = 0.0
        self.e += q_out * (q_out @ self.y)


def _improves(new: dict, old: dict, criterion: str) -> bool:
    if criterion == "pse":
        return new["pse"] < old["pse"]
    return new["total_f"] is not None and (old["total_f"] is None or new["total_f"] > old["total_f"])


def _best_step(start: dict, history: list[dict], criterion: str) -> int:
    """Number of history steps kept by ``criterion`` (ties go to the smaller model, the earlier step)."""
    if criterion == "none":
        return len(history)
    states = [start, *history]
    if criterion == "pse":
        return int(np.argmin([s["pse"] for s in states]))
    total_f = [-np.inf if s["total_f"] is None else s["total_f"] for s in states]
    return int(np.argmax(total_f))


def _pool_residual_variance(X: np.ndarray, y: np.ndarray) -> float:
    """Residual variance of y fitted on the whole candidate pool (unit-norm columns; a pivoted QR
    reveals the rank, so a collinear pool is fine); ``var(y)`` when the pool leaves no residual
    degree of freedom."""
    m = X.shape[0]
    Q, R, _ = scipy.linalg.qr(X, mode="economic", pivoting=True)
    rank = int(np.count_nonzero(np.abs(np.diag(R)) > _COLLINEAR_TOL))
    if m - rank < 1:
        return float(np.var(y))
    e = y - Q[:, :rank] @ (Q[:, :rank].T @ y)
    return float(e @ e) / (m - rank)


def _fmt(value) -> str:
    return "-" if value is None else f"{value:.4g}"
