"""The result of ``sidplan design``: every iteration of the loop and the plan it ends with."""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from maneuvers import Maneuver
from planner.config import Experiment
from planner.evaluate import Evaluation


@dataclasses.dataclass(frozen=True)
class Iteration:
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


@dataclasses.dataclass(frozen=True)
class MonteCarlo:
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

    def to_json(self) -> dict[str, Any]:
        return {"draws": self.draws, "parameters": {
            n: {"mean": float(m), "std": float(s), "crb": float(c), "ratio": float(s / c)}
            for n, m, s, c in zip(self.names, self.mean, self.std, self.crb)}}


@dataclasses.dataclass(frozen=True)
class Plan:
    """What ``sidplan design`` found.

    Attributes
    ----------
    experiment : the experiment file read.
    iterations : every iteration, in order.
    best : index of the iteration chosen as the plan.
    met : whether every target is met by the plan.
    message : the verdict in a sentence (which parameters miss, which limit binds).
    monte_carlo : confirmation of the plan's bounds by noise draws, when run.
    timings : stage -> wall time, s.
    """

    experiment: Experiment
    iterations: Sequence[Iteration]
    best: int
    met: bool
    message: str
    monte_carlo: MonteCarlo | None = None
    timings: Mapping[str, float] = dataclasses.field(default_factory=dict)

    @property
    def final(self) -> Iteration:
        return self.iterations[self.best]

    def to_json(self) -> dict[str, Any]:
        """``plan.json``: the final maneuver, its bounds, every iteration's bounds."""
        final = self.final
        return {
            "met": self.met,
            "message": self.message,
            "maneuver": final.maneuver.to_dict(),
            "duration": final.evaluation.duration,
            "reference": final.evaluation.estimate.reference.as_json(),
            "parameters": final.bounds_json(),
            "iterations": [
                {"index": it.index, "change": it.change, "duration": it.evaluation.duration,
                 "worst": {"parameter": it.evaluation.worst[0], "rel_over_target": it.evaluation.worst[1]},
                 "parameters": it.bounds_json(), "predicted": dict(it.predicted)}
                for it in self.iterations
            ],
            "best_iteration": self.best,
            "monte_carlo": None if self.monte_carlo is None else self.monte_carlo.to_json(),
            "timings_s": dict(self.timings),
            "truth": self.experiment.truth,
            "condition": self.experiment.condition.describe(),
        }
