"""The design loop on the table aircraft: reachable and unreachable targets, excursion limits,
and predicted bounds against the Monte Carlo scatter of maximum likelihood."""
import dataclasses
import re
import types

import numpy as np
import pytest

from maneuvers import Doublet, Maneuver
from planner.config import Experiment
from planner.evaluate import evaluate, outside_blanket_target, parameter_target
from planner.inputs import multisine_input
from planner.loop import _Session, _shortest, design, peak_excursions
from planner.parallel import monte_carlo
from planner.plan import Iteration
from sid.model.terms import parse_term
from sid.truth import make_truth
from tests.planner.conftest import DECLARED, REACHABLE, write_experiment


@pytest.fixture(scope="module")
def reachable(tmp_path_factory):
    experiment = Experiment.read(write_experiment(tmp_path_factory.mktemp("loop") / "exp.toml", targets=REACHABLE))
    return experiment, design(experiment)


def test_reachable_targets_are_met(reachable):
    experiment, plan = reachable
    assert plan.met, plan.message
    for name, bound in plan.final.evaluation.parameters.items():
        assert bound.rel <= (0.15 if name in DECLARED else 0.5) or outside_blanket_target(name), name
    assert "every target is met" in plan.message
    assert plan.to_json()["iterations"][0]["change"].startswith("baseline")


def test_excursion_limits_hold_on_the_nonlinear_flight(reachable):
    experiment, plan = reachable
    trim = plan.final.evaluation.trim
    peaks = peak_excursions(plan.final.evaluation, trim, experiment.limits.excursion)
    assert peaks["beta"] <= experiment.limits.excursion["beta"]
    for channel, limit in experiment.limits.amplitude.items():
        assert np.max(np.abs(plan.final.maneuver.sample(25.0).__getattribute__(channel))) <= limit * (1 + 1e-9)


def test_unreachable_target_ends_with_the_best_plan_and_the_binding_limit(experiment_file):
    experiment = Experiment.read(experiment_file(targets="rel_crb = 0.002", design="rate_hz = 25.0\niterations = 2\nmonte_carlo = 0"))
    plan = design(experiment)
    assert not plan.met
    assert "cannot be met within the limits" in plan.message
    assert "binding: " in plan.message and ("amplitude" in plan.message or "excursion" in plan.message)
    # the message names the flight the plan ends on (ranked on one model of every term flown: test_compare)
    best = int(plan.message.split("the best plan is iteration ")[1].split(";")[0])
    assert best == plan.best
    # judged as the flights were ranked (test_met_is_judged_on_the_model_the_flights_are_ranked_on)
    row = next(p for p in plan.flights if p.iteration == plan.best)
    assert not row.met and row.worst_parameter in plan.message


@pytest.mark.slow
def test_met_is_judged_on_the_model_the_flights_are_ranked_on(experiment_file):
    """Every relative bound within 20 %: the plan's own structure meets it, but fitted on the terms
    the other flights selected (CY: rhat among them), the model its flights are ranked on, it misses
    CY: rhat. ``met``, the verdict and the trade table's row must say the same."""
    plan = design(Experiment.read(experiment_file(targets="rel_crb = 0.2")))
    row = next(p for p in plan.flights if p.iteration == plan.best)
    assert plan.final.evaluation.met, "the case this test guards: met on its own structure"
    assert plan.met == row.met and not plan.met, plan.message
    # CY: rhat over its 20 % target on the model of every flight (the figure moves with the bounds' numerics)
    missed = re.search(r"CY: rhat \((\d+) % against 20 %\)", plan.message)
    assert "cannot be met" in plan.message and missed and int(missed.group(1)) > 20, plan.message
    assert plan.to_json()["met"] is False


def test_predicted_bounds_agree_with_the_monte_carlo_scatter(reachable):
    experiment, plan = reachable
    mc = monte_carlo(experiment, plan.final.evaluation, 24)
    main = [i for i, n in enumerate(mc.names) if not n.endswith(": 1")]
    ratio = mc.ratio[main]
    # The bound is the true-noise one, so scatter / bound is 1 but for sampling. 24 draws: one
    # parameter's ratio scatters by about 15 %, the RMS over the 12 by about 5 % (more where they
    # correlate); predicted bounds 1.3 times too wide give 0.77, too narrow 1.3.
    pooled = float(np.sqrt(np.mean(ratio**2)))
    assert 0.82 < pooled < 1.2, dict(zip(mc.names, np.round(mc.ratio, 2)))
    assert np.all((ratio > 0.5) & (ratio < 1.6)), dict(zip(mc.names, np.round(mc.ratio, 2)))


def test_the_verdict_follows_the_model_the_flights_are_ranked_on():
    from types import SimpleNamespace

    from planner.evaluate import ParameterBound
    from planner.verdict import Judged, verdict

    own = {"CY: beta": ParameterBound(-0.5, 0.05, 0.1, None, True), "CY: rhat": ParameterBound(0.3, 0.03, 0.1, None, True)}
    best = SimpleNamespace(index=2, evaluation=SimpleNamespace(parameters=own, worst_bound=("CY: beta", 0.1), duration=8.0))
    missed = Judged({"CY: rhat": (0.25, 0.2)}, ("CY: rhat", 0.25), 3)
    met, message = verdict(best, ("amplitude da",), "targets", missed)
    assert not met and "CY: rhat (25 % against 20 %) miss" in message and "binding: amplitude da" in message
    met, message = verdict(best, (), "bounds", Judged({}, ("CY: rhat", 0.15), 3))
    assert met and "all 3 parameters fitted on the model of every flight kept" in message and "15.0 % (CY: rhat)" in message
    # a plan outside that model (it passed a limit, or cannot fit it) is judged on its own structure
    own["CY: rhat"] = ParameterBound(0.3, 0.09, 0.3, 0.2, False)
    met, message = verdict(best, (), "targets", None)
    assert not met and "CY: rhat (30 % against 20 %)" in message


def test_a_missed_parameter_says_why_it_missed():
    from planner.evaluate import ParameterBound
    from planner.verdict import why_missed

    assert why_missed("Cn: rhat", ParameterBound(-0.4, 0.088, 0.22, 0.15, False)) == "Cn: rhat (22 % against 15 %)"
    assert why_missed("Cl: beta", ParameterBound(-0.1, 0.06, 0.6, None, False)) == "Cl: beta (60 % against 50 %)"
    # within its bound, or a constant or higher-order term with no target: lost in a direction the flight cannot separate
    for name, target in (("Cm: de", 0.1), ("Cm: alpha^4", None), ("Cm: 1", None)):
        assert why_missed(name, ParameterBound(1.0, 0.02, 0.02, target, False)) == f"{name} (not separable from the others)"


def _abs_de_flights(tmp_path, crossing: float, below: float):
    """The table aircraft trims at -5.5 deg of elevator: an elevator doublet of ``crossing`` rad crosses
    zero, one of ``below`` rad stays below it, where abs_de is -de. The first flight's structure (de
    and abs_de declared to stand for a selection) is carried to the second's fit on the model of both.
    Returns the experiment (de and abs_de not declared), the truth, the trim and the two flights."""
    experiment = Experiment.read(write_experiment(tmp_path / "experiment.toml", limits="duration = 8.0\nde = 0.2\nalpha = 0.2",
                                                  model="longitudinal"))
    truth = make_truth(experiment.truth)
    trim = truth.trim(experiment.condition)
    assert trim.controls["de"] < -0.09
    cx = experiment.model.coefficients["CX"]
    both = cx.terms + (parse_term("de"), parse_term("abs_de"))
    crossed = dataclasses.replace(experiment, model=experiment.model.with_terms({"CX": both}))
    flights = []
    for index, (amplitude, setup) in enumerate(((crossing, crossed), (below, experiment))):
        maneuver = Maneuver(channels={"de": [(0.5, Doublet(amplitude=amplitude, dt=1.0))]}, duration=8.0, name=f"{amplitude} rad")
        flights.append(Iteration(index, maneuver, evaluate(maneuver, setup, truth=truth, trim=trim), ""))
    assert np.max(flights[1].evaluation.record["de"]) < 0.0 < np.max(flights[0].evaluation.record["de"])
    return experiment, truth, trim, flights


def test_a_carried_term_a_flight_cannot_separate_is_held_out_of_that_flights_fit(tmp_path):
    # the fit of the second flight on the model of both must not refuse the two
    experiment, truth, trim, flights = _abs_de_flights(tmp_path, 0.15, 0.02)
    lines = []
    session = _Session(experiment, truth, trim, multisine_input, lines.append, {})
    ranks = session.rank(flights, "bounds")
    # the second holds CX: abs_de out: it ranks at an infinite bound, then on the terms it estimates
    assert np.isfinite(ranks[0][0]) and ranks[1][0] == float("inf") and np.isfinite(ranks[1][1])
    assert "CX: abs_de" in session.model_of(flights[0]).parameters  # the flight that crosses zero estimates it
    assert "CX: abs_de" not in session.model_of(flights[1]).parameters
    assert "CX: de" in session.model_of(flights[1]).parameters
    assert "CX: abs_de" in session.values
    assert lines == ["iteration 1: CX: abs_de held out of its fit on the model of every flight (its record cannot tell "
                     "it from the other terms; the flights that can estimate it)"]


def _constructed_flights(experiment, short_beta_rel, long_beta_rel=0.1):
    """Two flights on ``experiment`` without flying: the first (8 s) selected CY: rhat and identifies it
    at 20 %, with CY: beta at ``long_beta_rel``; the second (4 s) did not select it and, fitted on the
    model of both, has it at 60 % and CY: beta at ``short_beta_rel``; every other first-order term at
    10 %, every value 1."""
    from types import SimpleNamespace

    from planner.compare import SharedFit, shared_model
    from planner.evaluate import ParameterBound

    def bounds(spec, rel):
        out = {}
        for n in spec.parameter_names:
            target = parameter_target(experiment, n)
            out[n] = ParameterBound(1.0, rel.get(n, 0.1), rel.get(n, 0.1), target, True)
        return out

    cy = experiment.model.coefficients["CY"].terms
    found = experiment.model.with_terms({"CY": cy + (parse_term("rhat"),)})
    own = [SimpleNamespace(structure=SimpleNamespace(spec=spec), parameters=bounds(spec, {}), duration=duration)
           for spec, duration in ((found, 8.0), (experiment.model, 4.0))]
    flights = [Iteration(i, None, e, "") for i, e in enumerate(own)]
    model = shared_model(own)
    fits = [SimpleNamespace(structure=SimpleNamespace(spec=model), parameters=bounds(model, rel))
            for rel in ({"CY: rhat": 0.2, "CY: beta": long_beta_rel}, {"CY: rhat": 0.6, "CY: beta": short_beta_rel})]
    session = _Session(experiment, None, None, multisine_input, lambda line: None, {})
    session.iterations.extend(flights)
    terms = tuple((c, coef.terms) for c, coef in model.coefficients.items())
    session.refits.update({(i, terms): SharedFit(fit, {}) for i, fit in enumerate(fits)})
    return session, flights


def test_a_term_only_another_flight_selected_is_estimated_but_not_held_to_the_rule_without_a_target(tmp_path):
    from planner.verdict import judge, verdict
    from planner.plan import TradePoint, WeakTerm

    experiment = Experiment.read(write_experiment(tmp_path / "experiment.toml", targets=REACHABLE))
    session, flights = _constructed_flights(experiment, 0.1)
    # the short flight meets the targets on the model of both: CY: rhat, which its own structure left out
    # and no target covers, is estimated there, not judged at the 50 % that identifies a term
    assert not session.rank(flights, "time")[1][0]
    points = [TradePoint(d, "", 0.0, True, i) for i, d in ((0, 8.0), (1, 4.0))]
    judged = judge(session, flights[1], points)
    assert judged.misses == {}
    assert judged.weak == (WeakTerm("CY: rhat", 0.6, 0.5, 8.0, 0),)
    met, message = verdict(flights[1], (), "time", judged)
    assert met and "CY: rhat 60 % (identified from 8.00 s, iteration 0)" in message
    # the targets are judged on that model, not on the flight's own: with CY: rhat estimated beside it,
    # CY: beta at 20 % misses its 15 %, though on its own structure it is at 10 %
    session, flights = _constructed_flights(experiment, 0.2)
    assert session.rank(flights, "time")[1][0]
    # a blanket target covers every first-order term selected: CY: rhat is the user's there, and at 60 % misses
    blanket = Experiment.read(write_experiment(tmp_path / "blanket.toml", targets="rel_crb = 0.15"))
    session, flights = _constructed_flights(blanket, 0.1)
    assert session.rank(flights, "time")[1][0]
    assert judge(session, flights[1], points).misses == {"CY: rhat": (0.6, 0.15)}


def test_where_no_flight_meets_the_targets_time_plans_the_one_nearest_them_not_the_searchs_last(tmp_path):
    from planner.verdict import chosen
    from planner.plan import TradePoint

    experiment = Experiment.read(write_experiment(tmp_path / "experiment.toml", targets=REACHABLE))
    # CY: beta misses its 15 % on both, at 30 % on the short flight the search ended on and 20 % on the long
    session, flights = _constructed_flights(experiment, 0.3, long_beta_rel=0.2)
    session.admissible = lambda iteration: True  # both kept the limits (nothing was flown to check)
    points = [TradePoint(d, "CY: beta", rel, False, i) for i, d, rel in ((0, 8.0, 0.2), (1, 4.0, 0.3))]
    assert chosen(session, flights[1], points, "time") is flights[0]
    assert chosen(session, flights[1], points, "targets") is flights[1]
    # one that meets them on the model of all is kept, and the shortest that does replaces one that misses
    met = [dataclasses.replace(p, met=True) for p in points]
    assert chosen(session, flights[0], met, "time") is flights[0]
    assert chosen(session, flights[0], [points[0], met[1]], "time") is flights[1]
    assert chosen(session, flights[0], points, "bounds") is flights[0]


def test_a_flight_that_holds_a_term_out_ranks_after_one_that_estimates_every_term(tmp_path):
    # 0.11 rad barely crosses zero: abs_de and de nearly one regressor, CX: de's bound 7 times its value;
    # at 0.09 rad the flight holds abs_de out and bounds CX: de at under 1: ranked on the terms it
    # estimates, it would be the better flight, though it leaves a term of the model unestimated
    experiment, truth, trim, flights = _abs_de_flights(tmp_path, 0.11, 0.09)
    session = _Session(experiment, truth, trim, multisine_input, lambda line: None, {})
    full, holding = session.on_one_model(flights, held=False)[0][1], session.on_one_model(flights, held=False)[1][1]
    assert holding < full, "the case this test guards: on the terms it estimates the holding flight looks tighter"
    for objective in ("bounds", "targets", "time"):
        ranks = session.rank(flights, objective)
        assert ranks[0] < ranks[1], objective
    assert session.on_one_model(flights)[1] == ("CX: abs_de", float("inf"))
    assert session.rank(flights, "targets")[1][0]  # its target counted as missed
    assert "CX: abs_de" not in session.model_of(flights[1]).parameters  # its fit, on the terms it separates, is kept
    assert session.model_of(flights[1]) is session.shared[1]


def test_a_bound_the_flight_cannot_give_is_said_so_not_as_inf_percent():
    from planner.evaluate import ParameterBound
    from planner.verdict import why_missed

    assert why_missed("CY: da", ParameterBound(0.1, float("inf"), float("inf"), 0.1, False)) == \
        "CY: da (no finite bound, against 10 %)"


@dataclasses.dataclass
class _Flight:
    index: int
    evaluation: object


class _GrowingStructure:
    """A stand-in for the loop's session in the ``time`` search: a flight meets the targets on the model
    of a set of flights when it is at least :attr:`need` s long, and a flight shorter than 3 s selects a
    term that raises that to 5 s (as the table aircraft's short candidates added Cl: alpha*da and CY: phat)."""

    def __init__(self, longest_s):
        self.experiment = types.SimpleNamespace(rate_hz=25.0)
        self.iterations = []
        self.fly(None, longest_s, "D", None)

    @staticmethod
    def need(flights):
        return 5.0 if any(f.evaluation.duration < 3.0 for f in flights) else 3.5

    def fly(self, prior, duration, criterion, targets, why=""):
        evaluation = types.SimpleNamespace(duration=duration, worst=("Cn: rhat", 0.67))  # the first candidate at half
        self.iterations.append(_Flight(len(self.iterations), evaluation))
        return self.iterations[-1]

    def admissible(self, iteration):
        return True

    def rank(self, flights, objective):
        need = self.need(flights)
        return {f.index: (f.evaluation.duration < need, 1.0 / f.evaluation.duration, 0.0) for f in flights}


def test_the_time_search_returns_a_flight_that_meets_the_targets_on_the_model_of_every_flight():
    # 8 s meets; the first candidate (4 s) meets on the model of itself and 8 s; the next (2 s) selects a
    # term on which 4 s misses. The search must go on between 4 and 8 s, not stop at the 4 s flight.
    session = _GrowingStructure(8.0)
    found = _shortest(session, session.iterations[0])
    assert [round(f.evaluation.duration, 2) for f in session.iterations][:3] == [8.0, 4.0, 2.0]
    assert found.evaluation.duration >= session.need(session.iterations)
    assert found.evaluation.duration < 8.0
