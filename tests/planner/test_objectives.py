"""The design loop's objectives on the table aircraft: every one keeps the limits, "time" flies a
shorter maneuver than "targets", "bounds" a smaller worst bound, and the trade table trades one for
the other."""
import dataclasses

import numpy as np
import pytest

from planner.compare import compare
from planner.config import Experiment
from planner.loop import design, peak_excursions
from planner.plan import MonteCarlo
from tests.planner.conftest import REACHABLE, write_experiment


@pytest.fixture(scope="module")
def plans(tmp_path_factory):
    """The three objectives on one experiment (about 90 s of designs on two shared cores, 2026-12-21,
    and 100 s for the file: hence the tests' slow mark)."""
    experiment = Experiment.read(write_experiment(tmp_path_factory.mktemp("objectives") / "exp.toml", targets=REACHABLE,
                                                  design="rate_hz = 25.0\niterations = 4\nmonte_carlo = 0"))
    return experiment, {o: design(dataclasses.replace(experiment, objective=o)) for o in ("targets", "bounds", "time")}


@pytest.mark.slow
@pytest.mark.parametrize("objective", ["targets", "bounds", "time"])
def test_every_objective_keeps_the_limits(plans, objective):
    experiment, plans = plans
    plan = plans[objective]
    final = plan.final.evaluation
    assert plan.to_json()["objective"] == objective
    assert final.duration <= experiment.limits.duration + 1e-9
    peaks = peak_excursions(final, final.trim, experiment.limits.excursion)
    assert peaks["beta"] <= experiment.limits.excursion["beta"]
    samples = plan.final.maneuver.sample(experiment.rate_hz)
    for channel, limit in experiment.limits.amplitude.items():
        assert np.max(np.abs(getattr(samples, channel))) <= limit * (1 + 1e-9), channel


@pytest.mark.slow
def test_time_flies_a_shorter_maneuver_that_meets_the_targets(plans):
    _, plans = plans
    assert plans["targets"].met and plans["time"].met
    # 5.19 s against 8 s (measured 2026-12-21 with numpy 2.4.6, scipy 1.17.1, clarabel 0.11.1; 5.66 s with
    # earlier releases)
    assert plans["time"].final.evaluation.duration < 0.8 * plans["targets"].final.evaluation.duration


@pytest.mark.slow
def test_bounds_refines_past_the_targets(plans):
    experiment, plans = plans

    def full(plan):
        return [it for it in plan.iterations[1:] if it.evaluation.duration == experiment.limits.duration]

    assert len(full(plans["bounds"])) > len(full(plans["targets"]))
    # on one model (planner.compare): each on its own structure, a flight that selects fewer terms looks tighter
    both = compare(plans["targets"].final.maneuver, plans["bounds"].final.maneuver, experiment)
    assert both.worst("design")[1] <= both.worst("baseline")[1], both.summary()
    assert "smallest worst bound" in plans["bounds"].message


@pytest.mark.slow
@pytest.mark.parametrize("objective", ["targets", "bounds", "time"])
def test_trade_table_durations_increase_as_bounds_decrease(plans, objective):
    experiment, plans = plans
    plan = plans[objective]
    trade = plan.trade
    assert len(trade) >= 2
    durations = [p.duration for p in trade]
    bounds = [p.worst_rel for p in trade]
    assert all(d1 < d2 for d1, d2 in zip(durations, durations[1:]))
    assert all(b1 > b2 for b1, b2 in zip(bounds, bounds[1:])), list(zip(durations, bounds))
    # every flight left out is no better, on the same model, than a row at most as long
    for flight in plan.flights:
        assert any(p.duration <= flight.duration + 1e-9 and p.worst_rel <= flight.worst_rel for p in trade), flight
    assert plan.to_json()["trade"][0]["duration"] == durations[0]


def test_monte_carlo_verdict_names_the_parameters_outside_the_band():
    names = ("Cl: beta", "Cl: 1", "Cn: rhat", "Cn: dr")
    crb = np.array([1.0, 1.0, 2.0, 4.0])
    confirmed = MonteCarlo(20, names, np.ones(4), crb * np.array([0.9, 5.0, 1.1, 1.25]), crb)
    assert confirmed.verdict() == ("Monte Carlo (20 draws): scatter / predicted bound median 1.10, range 0.90-1.25: "
                                   "the bounds are confirmed (median within 0.8-1.3, each within 0.63-1.39)")  # the constant's 5.0 left out
    refuted = MonteCarlo(20, names, np.ones(4), crb * np.array([0.5, 1.0, 1.1, 1.6]), crb)
    assert refuted.verdict().endswith("NOT within 0.63-1.39 (the band of 3 parameters at 20 draws) for Cl: beta, Cn: dr")
    assert "the bounds are confirmed" in refuted.verdict(["Cn: rhat"])
    optimistic = MonteCarlo(20, names, np.ones(4), crb * np.array([1.5, 1.0, 1.4, 1.35]), crb)
    assert optimistic.verdict().endswith("NOT confirmed, the median is outside 0.8-1.3")


def test_monte_carlo_band_is_the_sampling_spread_of_the_draws_never_narrower_than_the_median_band():
    from scipy.stats import chi2

    mc = MonteCarlo(20, ("Cl: beta",), np.ones(1), np.ones(1), np.ones(1))
    # one parameter, 20 draws: the 2.5 and 97.5 % points of sqrt(chi2(19) / 19)
    assert mc.band(1) == pytest.approx((np.sqrt(chi2.ppf(0.025, 19) / 19), np.sqrt(chi2.ppf(0.975, 19) / 19)))
    assert mc.band(16)[0] < mc.band(1)[0] and mc.band(16)[1] > mc.band(1)[1]  # every one of 16 at once: wider
    assert MonteCarlo(400, ("Cl: beta",), np.ones(1), np.ones(1), np.ones(1)).band(16) == (0.8, 1.3)
    # the band holds what it claims: right bounds, 16 parameters, 20 draws, 2000 trials
    rng = np.random.default_rng(0)
    ratios = rng.standard_normal((2000, 20, 16)).std(axis=1, ddof=1)
    low, high = mc.band(16)
    assert 0.93 < np.mean(np.all((ratios >= low) & (ratios <= high), axis=1)) < 0.97
