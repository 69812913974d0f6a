"""The result of ``sidplan design``: every iteration of the loop and the plan it ends with."""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from maneuvers import Maneuver
from planner.config import Experiment
from planner.evaluate import Evaluation, is_constant
from sid.display import Summarised, json_number

CONSISTENT = (0.8, 1.3)
"""Scatter over predicted bound that confirms the bounds: the median over the parameters must lie
in it (an efficient estimator's ratio is 1; the band allows for the bound's approximations), and
each parameter's ratio in it or, with few draws, in its sampling band (:meth:`MonteCarlo.band`)."""

CONFIDENCE = 0.95
"""Chance that every judged parameter's ratio lies in :meth:`MonteCarlo.band` when every bound is right."""


@dataclasses.dataclass(frozen=True, repr=False)
class Iteration(Summarised):
    """One pass of the loop: the input tried, what it identified, and why the next one differs.

    Attributes
    ----------
    index : 0-based.
    maneuver : the input flown.
    evaluation : its bounds on the truth (:class:`~planner.evaluate.Evaluation`).
    change : what this iteration changed relative to the previous one (free text for the report).
    predicted : parameter name -> relative bound predicted by the linear design before flying (or empty).
    """

    index: int
    maneuver: Maneuver
    evaluation: Evaluation
    change: str
    predicted: Mapping[str, float] = dataclasses.field(default_factory=dict)

    def bounds_json(self) -> dict[str, Any]:
        return {n: b.to_json() for n, b in self.evaluation.parameters.items()}

    def to_json(self) -> dict[str, Any]:
        """The iteration as ``plan.json`` lists it."""
        return {"index": self.index, "change": self.change, "duration": self.evaluation.duration,
                "worst": {"parameter": self.evaluation.worst[0], "rel_over_target": json_number(self.evaluation.worst[1])},
                "parameters": self.bounds_json(), "predicted": dict(self.predicted)}

    def summary(self) -> str:
        return f"iteration {self.index} ({self.change}): {self.evaluation.summary()}"


@dataclasses.dataclass(frozen=True)
class TradePoint:
    """One row of the trade table: how long the maneuver flies against the worst bound it gives.

    Attributes
    ----------
    duration : the maneuver's length, s.
    worst_parameter, worst_rel : the parameter with the largest relative bound and that bound
        (``crb / |value|``, first-order terms), flown on the truth and fitted on one model with the
        other flights (:func:`planner.verdict.on_one_model`).
    met : whether every target is met on that model.
    iteration : the iteration flown.
    """

    duration: float
    worst_parameter: str
    worst_rel: float
    met: bool
    iteration: int

    def to_json(self) -> dict[str, Any]:
        return {"duration": self.duration, "worst_parameter": self.worst_parameter, "worst_rel_crb": json_number(self.worst_rel),
                "met": self.met, "iteration": self.iteration}


@dataclasses.dataclass(frozen=True)
class WeakTerm:
    """A term the plan's fit estimates but does not identify, which the verdict leaves out
    (:meth:`planner.loop._Session.excused`): another flight's structure selected it, neither the model
    file nor the plan's own structure did, and no target covers it.

    Attributes
    ----------
    parameter : ``"COEF: TERM"``.
    rel : its relative bound on the plan (CRB / |value|, on the model of every flight kept).
    limit : the relative bound that would count it identifiable (:data:`planner.evaluate.IDENTIFIABLE_REL`).
    identified_at : the shortest duration (s) among the flights kept at which it is within ``limit``
        on the same model, or None where none is.
    iteration : that flight's iteration, or None.
    """

    parameter: str
    rel: float
    limit: float
    identified_at: float | None
    iteration: int | None

    def to_json(self) -> dict[str, Any]:
        return {"parameter": self.parameter, "rel_crb": json_number(self.rel), "limit": self.limit,
                "identified_at_duration": self.identified_at, "iteration": self.iteration}

    def describe(self) -> str:
        """``CY: rhat 53 % (identified from 8.00 s, iteration 3)``."""
        where = ("no flight flown identifies it" if self.identified_at is None
                 else f"identified from {self.identified_at:.2f} s, iteration {self.iteration}")
        return f"{self.parameter} {100 * self.rel:.0f} % ({where})"


@dataclasses.dataclass(frozen=True, repr=False)
class MonteCarlo(Summarised):
    """Actual scatter of maximum-likelihood estimates over noise draws against the predicted bounds.

    Attributes
    ----------
    draws : number of noise draws.
    names : parameters compared.
    mean, std : mean and standard deviation of the estimates over the draws.
    crb : the predicted bounds.
    """

    draws: int
    names: tuple[str, ...]
    mean: np.ndarray
    std: np.ndarray
    crb: np.ndarray

    @property
    def ratio(self) -> np.ndarray:
        """Scatter over predicted bound, per parameter (1 for an efficient estimator)."""
        return self.std / self.crb

    def judged(self, names: Sequence[str] | None = None) -> list[int]:
        """Indices of the parameters judged: ``names``, by default all but the constants (often zero at
        trim by symmetry)."""
        return [i for i, n in enumerate(self.names) if (n in names if names is not None else not is_constant(n))]

    def band(self, judged: int) -> tuple[float, float]:
        """The range each of ``judged`` parameters' scatter / bound must lie in: :data:`CONSISTENT`,
        widened to the ratio's sampling spread over :attr:`draws` draws where that is wider.

        With the bound right, ``(draws - 1) s^2 / crb^2`` is chi-square with ``draws - 1`` degrees of
        freedom, so with 20 draws one parameter's ratio falls outside 0.69-1.32 one time in twenty,
        and one of sixteen outside 0.55-1.49 as often (Sidak: each tested at
        ``1 - CONFIDENCE**(1/judged)``). A narrower band flags parameters by chance alone."""
        from scipy.stats import chi2

        dof = self.draws - 1
        alpha = 1.0 - CONFIDENCE ** (1.0 / max(judged, 1))
        low, high = (float(np.sqrt(chi2.ppf(q, dof) / dof)) for q in (alpha / 2.0, 1.0 - alpha / 2.0))
        return min(low, CONSISTENT[0]), max(high, CONSISTENT[1])

    def verdict(self, names: Sequence[str] | None = None) -> str:
        """One line: the median and range of scatter / bound over the judged parameters
        (:meth:`judged`), and whether the median lies in :data:`CONSISTENT` and each in :meth:`band`."""
        chosen = self.judged(names)
        ratio = self.ratio[chosen]
        low, high = self.band(len(chosen))
        median = float(np.median(ratio))
        outside = [self.names[i] for i, r in zip(chosen, ratio) if not low <= r <= high]
        head = (f"Monte Carlo ({self.draws} draws): scatter / predicted bound median {median:.2f}, "
                f"range {ratio.min():.2f}-{ratio.max():.2f}: ")
        if not CONSISTENT[0] <= median <= CONSISTENT[1]:
            return head + f"NOT confirmed, the median is outside {CONSISTENT[0]:g}-{CONSISTENT[1]:g}"
        if outside:
            return head + f"NOT within {low:.2f}-{high:.2f} (the band of {len(chosen)} parameters at {self.draws} draws) for " + ", ".join(outside)
        return head + f"the bounds are confirmed (median within {CONSISTENT[0]:g}-{CONSISTENT[1]:g}, each within {low:.2f}-{high:.2f})"

    def to_json(self) -> dict[str, Any]:
        return {"draws": self.draws, "parameters": {
            n: {"mean": float(m), "std": float(s), "crb": json_number(c), "ratio": json_number(s / c) if np.isfinite(c) else None}
            for n, m, s, c in zip(self.names, self.mean, self.std, self.crb)}}

    def summary(self) -> str:
        width = max([9] + [len(n) for n in self.names])
        lines = [f"{self.draws} noise draws; scatter / bound from {np.min(self.ratio):.3g} to {np.max(self.ratio):.3g}",
                 f"{'parameter':<{width}}  {'mean':>11}  {'std':>9}  {'CRB':>9}  {'std/CRB':>7}"]
        lines += [f"{n:<{width}}  {m:>11.5g}  {s:>9.3g}  {c:>9.3g}  {s / c:>7.3g}"
                  for n, m, s, c in zip(self.names, self.mean, self.std, self.crb)]
        return "\n".join(lines)


@dataclasses.dataclass(frozen=True, repr=False)
class Plan(Summarised):
    """What ``sidplan design`` found.

    Attributes
    ----------
    experiment : the experiment file read.
    iterations : every iteration, in order.
    best : index of the iteration chosen as the plan.
    met : whether every target is met by the plan, judged as the flights were ranked: fitted on the
        model of every term the flights that kept the limits selected, each bound relative to one
        value per parameter (its row of ``flights``). On its own structure a plan can meet targets
        it misses on the terms another flight found (or the reverse), and the ranking would then
        contradict the verdict. A term only other flights selected, that no target covers, is
        estimated there but not judged (:attr:`weak`). A plan that passed a limit, or cannot fit
        that model, is judged on its own structure.
    message : the verdict in a sentence (which parameters miss, which limit binds).
    monte_carlo : confirmation of the plan's bounds by noise draws, when run.
    timings : stage -> wall time, s.
    objective : the experiment's objective (``targets``, ``bounds`` or ``time``).
    trade : the trade table, shortest duration first (:class:`TradePoint`).
    flights : every iteration that kept the limits as a :class:`TradePoint`, its worst bound on the
        same model as every other's (:func:`planner.verdict.on_one_model`): what ``trade`` is taken from.
    weak : the terms the plan's fit estimates without identifying them and that the verdict leaves out
        (:class:`WeakTerm`): found only by other flights, with no target.
    """

    experiment: Experiment
    iterations: Sequence[Iteration]
    best: int
    met: bool
    message: str
    monte_carlo: MonteCarlo | None = None
    timings: Mapping[str, float] = dataclasses.field(default_factory=dict)
    objective: str = "targets"
    trade: Sequence[TradePoint] = ()
    flights: Sequence[TradePoint] = ()
    weak: Sequence[WeakTerm] = ()

    @property
    def final(self) -> Iteration:
        return self.iterations[self.best]

    def to_json(self) -> dict[str, Any]:
        """``plan.json``: the final maneuver, its bounds, every iteration's bounds; the same for the
        same experiment and seed, byte for byte (the wall times go to ``timings.json``)."""
        final = self.final
        return {
            "met": self.met,
            "message": self.message,
            "objective": self.objective,
            "inputs": self.experiment.inputs,
            "maneuver": final.maneuver.to_dict(),
            "duration": final.evaluation.duration,
            "reference": final.evaluation.estimate.reference.to_json(),
            "parameters": final.bounds_json(),
            "iterations": [it.to_json() for it in self.iterations],
            "best_iteration": self.best,
            "trade": [p.to_json() for p in self.trade],
            "flights": [p.to_json() for p in self.flights],
            "weak_terms": [w.to_json() for w in self.weak],
            "monte_carlo": None if self.monte_carlo is None else self.monte_carlo.to_json(),
            "truth": self.experiment.truth,
            "condition": self.experiment.condition.describe(),
        }

    def summary(self) -> str:
        """The verdict, the plan's bounds, one line per iteration and the Monte Carlo check."""
        lines = [f"{'targets met' if self.met else 'targets NOT met'} after {len(self.iterations)} iteration(s) on "
                 f"{self.experiment.truth}: {self.message}", self.final.evaluation.summary(), "iterations:"]
        for it in self.iterations:
            worst, ratio = it.evaluation.worst
            mark = " *" if it.index == self.final.index else ""
            lines.append(f"  {it.index}{mark}: {it.change}; {it.evaluation.duration:.2f} s, worst {worst} at {ratio:.3g}")
        if self.trade:
            lines.append("trade table (duration against the worst relative bound flown):")
            lines += [f"  {p.duration:6.2f} s  {100 * p.worst_rel:6.2f} %  {p.worst_parameter}"
                      f"{'  all targets met' if p.met else ''}" for p in self.trade]
        if self.monte_carlo is not None:
            lines.append(self.monte_carlo.summary())
        return "\n".join(lines)
