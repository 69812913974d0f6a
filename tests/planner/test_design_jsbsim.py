"""The design loop on the JSBSim F-16, a truth whose aerodynamics are not the model's: lateral at two
trims with every objective, and longitudinal with the pitch hold flying the elevator beside the
design's command. Short maneuvers and no Monte Carlo keep them at a few seconds per design."""
import dataclasses

import numpy as np
import pytest

from planner.compare import compare
from planner.config import Experiment
from planner.loop import design, peak_excursions
from tests.planner.conftest import ROOT

pytestmark = pytest.mark.slow

OBJECTIVES = ("targets", "bounds", "time")


def _lateral(tmp_path, alpha_deg, duration=8.0):
    path = tmp_path / "lateral.toml"
    path.write_text(f"""
[truth]
aircraft = "jsbsim:f16"
[condition]
alpha_deg = {alpha_deg}
altitude_m = 4572.0
[model]
file = "{ROOT / 'examples/models/lateral.toml'}"
[limits]
duration = {duration}
da = 0.122
dr = 0.175
beta = 0.15
p = 1.0
[targets]
rel_crb = 0.20
[design]
rate_hz = 25.0
iterations = 3
seed = 1
monte_carlo = 0
""")
    return Experiment.read(path)


@pytest.fixture(scope="module", params=[(12.0, 8.0), (25.0, 10.0)], ids=["12deg-8s", "25deg-10s"])
def lateral(request, tmp_path_factory):
    """Every objective at a trim. At 25 deg directional stability is nearly lost: 8 s met the
    targets only at the edge (Cn: da 16 % against 20 %), leaving the search nothing shorter."""
    experiment = _lateral(tmp_path_factory.mktemp("lateral"), *request.param)
    return experiment, {o: design(dataclasses.replace(experiment, objective=o)) for o in OBJECTIVES}


def _keeps_the_limits(experiment, plan):
    final = plan.final.evaluation
    assert final.duration <= experiment.limits.duration + 1e-9
    peaks = peak_excursions(final, final.trim, experiment.limits.excursion)
    for channel, peak in peaks.items():
        assert peak <= experiment.limits.excursion[channel], (channel, peak)
    samples = plan.final.maneuver.sample(experiment.rate_hz)
    for channel, limit in experiment.limits.amplitude.items():
        if not (experiment.pitch_hold and channel == "de"):  # the hold's command is not the deflection
            assert np.max(np.abs(getattr(samples, channel))) <= limit * (1 + 1e-9), channel
        # the deflection flown, with whatever the truth's loops add
        flown = final.record[channel] - final.trim.controls[channel]
        assert np.max(np.abs(flown)) <= limit * (1 + 1e-6), channel


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_lateral_objectives_keep_the_limits(lateral, objective):
    experiment, plans = lateral
    plan = plans[objective]
    assert plan.objective == objective
    _keeps_the_limits(experiment, plan)


def test_time_is_shorter_than_targets_and_bounds_no_worse(lateral, request):
    experiment, plans = lateral
    if np.isclose(np.degrees(experiment.condition.alpha_rad), 12.0):
        request.applymarker(pytest.mark.xfail(strict=True, reason=(
            "at 12 deg and 8 s no flight meets the 20 % targets on one model of every term flown (the plan's "
            "Cn: phat, which its own structure selected, at 21 %; measured 2026-12-21 with the fit's unknowns "
            "counted in the design), so there is no met flight for the time search to shorten: open in issue 15")))
    else:
        request.applymarker(pytest.mark.xfail(strict=True, reason=(
            "at 25 deg and 10 s (three iterations) the targets plan misses CY: da, which its own structure "
            "selected, at 20.3 % against its 20 % target (measured 2026-12-21 with the fit's unknowns counted in "
            "the design; 154 % before), so there is no met flight for the time search to shorten: open in issue 15")))
    assert plans["targets"].met and plans["time"].met, (plans["targets"].message, plans["time"].message)
    assert plans["time"].final.evaluation.duration < plans["targets"].final.evaluation.duration
    # on one model (planner.compare): each on its own structure, a flight that selects fewer terms looks tighter
    both = compare(plans["targets"].final.maneuver, plans["bounds"].final.maneuver, experiment)
    assert both.worst("design")[1] <= both.worst("baseline")[1], both.summary()


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_trade_table_durations_increase_as_bounds_decrease(lateral, objective):
    _, plans = lateral
    trade = plans[objective].trade
    assert len(trade) >= 2
    assert all(a.duration < b.duration and a.worst_rel > b.worst_rel for a, b in zip(trade, trade[1:]))


@pytest.fixture(scope="module")
def longitudinal(tmp_path_factory):
    path = tmp_path_factory.mktemp("longitudinal") / "longitudinal.toml"
    path.write_text(f"""
[truth]
aircraft = "jsbsim:f16"
pitch_hold = true
[condition]
alpha_deg = 20.0
altitude_m = 4572.0
[model]
file = "{ROOT / 'examples/models/longitudinal.toml'}"
[limits]
duration = 10.0
de = 0.07
alpha = 0.12
[targets]
rel_crb = 0.10
[design]
rate_hz = 25.0
iterations = 3
monte_carlo = 0
""")
    experiment = Experiment.read(path)
    return experiment, design(experiment)


def test_longitudinal_design_with_the_pitch_hold_keeps_the_deflection_flown_within_its_limit(longitudinal):
    experiment, plan = longitudinal
    assert experiment.pitch_hold and "de" in experiment.limits.channels
    _keeps_the_limits(experiment, plan)
    # the hold fights the command, so the command may exceed the deflection's limit; the loop says so
    assert "de flew" in plan.iterations[1].change


def test_longitudinal_design_beats_the_baseline(longitudinal):
    experiment, plan = longitudinal
    both = compare(plan.iterations[0].maneuver, plan.final.maneuver, experiment)  # on one model, as the loop ranks
    assert both.ratio > 2.0, both.summary()


def test_longitudinal_design_predicts_the_closed_loop(longitudinal):
    experiment, plan = longitudinal
    final = plan.final
    both = compare(plan.iterations[0].maneuver, final.maneuver, experiment)
    # the linear design, with the hold's feedback in it, predicts the bounds flown on the truth, fitted on
    # the model the flights are ranked on. Its prediction counts what that fit estimates beside the terms of
    # degree one (planner.unknowns.Unknowns: constants, powers of alpha, initial states): without them CZ: alpha
    # and Cm: alpha flew 3.1 and 8.3 times the prediction (median 1.69); with them the design flew another input,
    # and they flew 1.35 and 0.96 times its prediction (median 0.96, measured 2026-12-21)
    flown = both.design.parameters
    shared = [n for n in final.predicted if n in flown]
    ratio = np.array([flown[n].crb / abs(both.values[n]) / final.predicted[n] for n in shared])
    assert len(shared) >= 6 and np.median(ratio) == pytest.approx(1.0, abs=0.35), dict(zip(shared, ratio.round(2)))


def test_bounds_at_25_deg_is_well_below_the_baseline_on_one_model():
    """The example's experiment at 25 deg with objective ``bounds``, against Hall, Gupta and Tyler's
    baseline on one model (benchmarks/design_vs_baseline.py): 2.52x before the worst-bound designs
    flew the best of their harmonic assignments and phase sets, overdriven up to gain 10; 2.87x
    measured after (the issue's 3x is not reached)."""
    from maneuvers import load_maneuver
    from sid.truth import make_truth
    from sid.truth.probe import probe_derivatives

    example = Experiment.read(ROOT / "examples/f16-lateral.toml")
    experiment = dataclasses.replace(example, objective="bounds", condition=dataclasses.replace(
        example.condition, alpha_rad=float(np.radians(25.0))))
    truth = make_truth(experiment.truth, pitch_hold=experiment.pitch_hold)
    trim = truth.trim(experiment.condition)
    plan = design(experiment, monte_carlo_draws=0)
    result = compare(load_maneuver(ROOT / "examples/lateral-baseline.toml"), plan.final.maneuver, experiment,
                     truth=truth, trim=trim, truth_values=probe_derivatives(truth, trim).parameters)
    assert result.ratio > 2.7, result.summary()
