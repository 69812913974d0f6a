"""Classical inputs in the design: the limits and the pilot's rules kept, Hall, Gupta and Tyler's
baseline beaten on the table aircraft, maneuver.toml read back equal, channels the model lacks refused."""
import dataclasses
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from maneuvers import Doublet, Maneuver, Multistep, load_maneuver
from maneuvers.flyable import CLASSICAL_KINDS, PilotRules
from planner import linear, optimal
from planner.cli.app import app
from planner.compare import compare
from planner.config import Experiment
from planner.loop import design
from planner.optimal.allocation import score
from planner.optimal.placement import Placed, refine
from sid.errors import ConfigError
from sid.model.terms import parse_effect
from tests.planner.conftest import ROOT, write_experiment
from tests.planner.test_optimal import AMPLITUDE, EXCURSION, problem, setup  # noqa: F401 (fixture)

# Hall, Gupta and Tyler's limits: 10 s, aileron 7 deg, rudder 10 deg (those of examples/f16-lateral.toml)
SEED_LIMITS = "duration = 10.0\nda = 0.122\ndr = 0.175\nbeta = 0.15\np = 1.0"
CLASSICAL = 'rate_hz = 25.0\niterations = 3\nmonte_carlo = 0\ninputs = "classical"'


@pytest.fixture(scope="module")
def designed(setup):  # noqa: F811
    limited = problem(setup, excursion=EXCURSION, duration=12.0, dt=0.04)
    band = linear.excitation_band(setup[4], ("da", "dr"))
    rules = PilotRules(min_width_s=0.5, grid_s=0.2, max_signals=2)
    return limited, {
        "default": optimal.design_classical(limited, band, modes=setup[4]),
        "stricter": optimal.design_classical(limited, band, modes=setup[4], rules=rules),
    }, rules


@pytest.mark.parametrize("which", ["default", "stricter"])
def test_the_classical_design_keeps_the_limits_and_the_pilot_rules(designed, which):
    limited, designs, stricter = designed
    design, rules = designs[which], PilotRules() if which == "default" else stricter
    assert design.rules == rules
    maneuver = design.maneuver()
    assert rules.violations(maneuver) == []
    assert all(signal.kind in CLASSICAL_KINDS for _, _, signal in design.schedule)
    maneuver.check_limits(amplitude=AMPLITUDE)
    peaks = optimal.record_peaks(limited, maneuver)
    for output, limit in EXCURSION.items():
        assert peaks[output] <= limit * (1 + 1e-9), output
    assert {c for _, c, _ in design.schedule} == {"da", "dr"}
    assert np.all(design.crb / np.abs(limited.values) < 5.0)


def test_rate_limits_ramp_the_steps_and_cap_the_sines(designed, setup):  # noqa: F811
    limited = designed[0]
    rate = {"da": np.radians(20.0), "dr": np.radians(15.0)}
    design = optimal.design_classical(limited, linear.excitation_band(setup[4], ("da", "dr")), modes=setup[4], rate=rate)
    maneuver = design.maneuver()
    maneuver.check_limits(amplitude=AMPLITUDE, rate=rate)
    assert PilotRules().violations(maneuver) == []
    with pytest.raises(Exception, match="rate limit"):
        designed[1]["default"].maneuver().check_limits(rate=rate)


def test_refinement_raises_the_criterion_and_keeps_the_limits(designed):
    limited, _, _ = designed
    unit = [Placed(0.0, "da", Doublet(1.0, 1.0), AMPLITUDE["da"]), Placed(3.0, "dr", Multistep(1.0, 0.8), AMPLITUDE["dr"])]
    start = np.array([0.5, 0.5]) * [p.limit for p in unit]
    placed, amplitudes = refine(limited, unit, start, PilotRules(), "D", [])
    before = optimal.record_information(limited, _maneuver(unit, start))
    after = optimal.record_information(limited, _maneuver(placed, amplitudes))
    assert np.linalg.slogdet(after)[1] > np.linalg.slogdet(before)[1] + 1.0
    assert np.all(np.abs(amplitudes) <= [p.limit for p in placed])
    assert all(PilotRules().on_grid(p.start) for p in placed)
    peaks = optimal.record_peaks(limited, _maneuver(placed, amplitudes))
    assert all(peaks[y] <= EXCURSION[y] * (1 + 1e-6) for y in EXCURSION)


def test_a_sequence_flies_every_channel(setup):  # noqa: F811
    # the rounding must keep time for a signal on each channel: one long rudder multistep filling
    # the maneuver scores well per second but leaves the aileron derivatives unseen
    short = problem(setup, excursion=EXCURSION, duration=6.0, dt=0.04)
    band = linear.excitation_band(setup[4], ("da", "dr"))
    design = optimal.design_classical(short, band, modes=setup[4], layouts=("sequence",))
    assert {c for _, c, _ in design.schedule} == {"da", "dr"}
    assert np.isfinite(design.log_det()) and np.all(design.crb / np.abs(short.values) < 5.0)


def test_information_that_leaves_a_parameter_unseen_scores_minus_infinity(designed):
    # the rounding may fill a sequence with one long rudder signal: Cl: da is then unseen, and the
    # criterion must rank that schedule last rather than fail on its inverse
    limited = designed[0]
    index = list(range(len(limited.parameters)))
    seen = optimal.record_information(limited, _maneuver(
        [Placed(0.0, "dr", Multistep(1.0, 0.8), AMPLITUDE["dr"]), Placed(8.0, "da", Doublet(1.0, 1.0), AMPLITUDE["da"])],
        0.5 * np.array([AMPLITUDE["dr"], AMPLITUDE["da"]])))
    unseen = seen.copy()
    k = limited.parameters.index("Cl: da")
    unseen[k, :] = unseen[:, k] = 0.0
    for criterion in optimal.CRITERIA:
        both = score(limited, np.stack([unseen, seen]), criterion, index)
        assert both[0] == score(limited, unseen, criterion, index) == -np.inf, criterion
        assert np.isfinite(both[1]) and both[1] == pytest.approx(score(limited, seen, criterion, index)), criterion


@pytest.mark.slow
@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_the_classical_loop_on_the_table_aircraft_at_12_deg_runs_its_budget():
    # there rounded schedules come out singular (one channel's signal alone, or the same multistep on
    # both channels at once): they must not stop the design, nor go to the amplitude optimiser, whose
    # differences of an infinite criterion are not numbers
    example = Experiment.read(ROOT / "examples/f16-lateral.toml")
    # targets out of reach, so that every iteration of the budget is designed, most for the worst bound
    experiment = dataclasses.replace(example, truth="table", pitch_hold=False, inputs="classical", targets={"*": 0.01},
                                     condition=dataclasses.replace(example.condition, alpha_rad=float(np.radians(12.0))))
    plan = design(experiment, monte_carlo_draws=0)
    # the budget is the loop's own iterations; the trade table's shorter designs come after it
    assert len([it for it in plan.iterations if "(trade table)" not in it.change]) == experiment.iterations
    for iteration in plan.iterations[1:]:
        assert PilotRules().violations(iteration.maneuver) == [], iteration.index
        assert {c for c in iteration.maneuver.channels} == {"da", "dr"}, iteration.index


def _maneuver(placed, amplitudes):
    return Maneuver(channels={p.channel: [(p.start, dataclasses.replace(p.unit, amplitude=float(a)))]
                              for p, a in zip(placed, amplitudes)}, duration=12.0)


def test_the_layout_that_informs_more_is_chosen(designed, setup):  # noqa: F811
    limited, designs, _ = designed
    band = linear.excitation_band(setup[4], ("da", "dr"))
    by_layout = {layout: optimal.design_classical(limited, band, modes=setup[4], layouts=(layout,))
                 for layout in optimal.LAYOUTS}
    best = max(by_layout.values(), key=lambda d: d.log_det())
    assert designs["default"].layout == best.layout and designs["default"].log_det() == pytest.approx(best.log_det())


@pytest.fixture(scope="module")
def classical_plan(tmp_path_factory):
    experiment = Experiment.read(write_experiment(tmp_path_factory.mktemp("classical") / "exp.toml",
                                                  targets="rel_crb = 0.10", limits=SEED_LIMITS, design=CLASSICAL))
    return experiment, design(experiment)


def test_the_loop_flies_classical_inputs_that_keep_the_rules(classical_plan):
    experiment, plan = classical_plan
    assert experiment.inputs == "classical" and len(plan.iterations) > 1
    for iteration in plan.iterations[1:]:
        assert "classical sequence" in iteration.change
        assert PilotRules().violations(iteration.maneuver) == [], iteration.index
        iteration.maneuver.check_limits(amplitude=experiment.limits.amplitude)
    assert plan.to_json()["inputs"] == "classical"


def test_the_classical_design_beats_the_baseline_of_hall_gupta_and_tyler_on_the_table_aircraft(classical_plan):
    # Both inputs fitted on one model (every term either record's structure step selected), each bound
    # relative to one value per parameter (planner.compare): on each record's own terms a poorer
    # record's estimate stands in for the terms it lacks and its bounds do not compare. By the issue's
    # factor of 2, over the terms of degree one a blanket target covers.
    experiment, plan = classical_plan
    baseline = load_maneuver(ROOT / "examples/lateral-baseline.toml")
    results = [compare(baseline, it.maneuver, experiment) for it in plan.iterations[1:]]
    best = max(results, key=lambda r: r.ratio)
    assert best.ratio > 2.0, best.summary()


def test_maneuver_toml_lists_the_signals_by_kind_and_reads_back_equal(tmp_path):
    config = write_experiment(tmp_path / "exp.toml", targets="rel_crb = 0.5", limits=SEED_LIMITS,
                              design='rate_hz = 25.0\niterations = 2\nmonte_carlo = 0\ninputs = "classical"')
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["design", str(config), "--out", str(out), "--report", "html"])
    assert result.exit_code == 0, result.output
    plan = json.loads((out / "plan.json").read_text())
    text = (out / "maneuver.toml").read_text()
    read = Maneuver.from_toml(out / "maneuver.toml")
    assert read == Maneuver.from_dict(plan["maneuver"])
    assert Maneuver.from_toml(read.to_toml()) == read
    kinds = [seg.signal.kind for segs in read.channels.values() for seg in segs]
    assert kinds and all(k in CLASSICAL_KINDS for k in kinds) and all(f'kind = "{k}"' in text for k in kinds)
    assert plan["inputs"] == "classical"
    assert "Sequence card" in (out / "report.html").read_text()


def test_classical_inputs_on_a_channel_the_model_lacks_are_refused(experiment_file):
    with pytest.raises(ConfigError, match=r"de, but the model 'lateral' has no term in de .*remove de from \[limits\]"):
        Experiment.read(experiment_file(limits="duration = 10.0\nde = 0.1\nda = 0.1\ndr = 0.1", design=CLASSICAL))
    # the same limits with multisines are not this check's business
    assert Experiment.read(experiment_file(limits="duration = 10.0\nde = 0.1\nda = 0.1\ndr = 0.1")).inputs == "multisine"
    with pytest.raises(ConfigError, match="inputs must be one of"):
        Experiment.read(experiment_file(design='inputs = "sweep"'))


def test_pilot_rules_are_read_from_the_design_table(experiment_file):
    rules = Experiment.read(experiment_file(design=CLASSICAL + "\nmin_step_s = 0.5\nstep_grid_s = 0.25\n"
                                                               "signals_per_channel = 2")).pilot_rules
    assert rules == PilotRules(min_width_s=0.5, grid_s=0.25, max_signals=2)
    assert Experiment.read(experiment_file(design=CLASSICAL)).pilot_rules == PilotRules()
    assert Experiment.read(experiment_file(design=CLASSICAL + "\npilot_rules = false")).pilot_rules is None
    with pytest.raises(ConfigError, match="min_step_s would be ignored"):
        Experiment.read(experiment_file(design=CLASSICAL + "\npilot_rules = false\nmin_step_s = 0.5"))
    with pytest.raises(ConfigError, match=r"signals_per_channel must be a number \(whole, at least 1\)"):
        Experiment.read(experiment_file(design=CLASSICAL + "\nsignals_per_channel = 0"))


def test_the_linear_design_aims_at_the_terms_of_degree_one(setup):  # noqa: F811
    truth, trim, spec, theta, modes = setup
    richer = spec.with_effect(parse_effect("Cn: alpha*beta"))
    values = np.append(theta, 0.02)[[list(spec.parameter_names).index(n) if n in spec.parameter_names else -1
                                     for n in richer.parameter_names]]
    options = {"channels": ("da", "dr"), "amplitude": AMPLITUDE, "duration": 12.0, "dt": 0.04}
    default = optimal.DesignProblem(richer, values, truth.aircraft, trim, **options)
    assert "Cn: alpha*beta" not in default.parameters and not any(n.endswith(": 1") for n in default.parameters)
    assert set(default.parameters) == {n for n in spec.parameter_names if not n.endswith(": 1")}
    band = linear.excitation_band(modes, ("da", "dr"))
    # asked for alpha*beta, which the linearisation sees as a multiple of beta, the design refuses
    every = optimal.DesignProblem(richer, values, truth.aircraft, trim, parameters=tuple(
        n for n in richer.parameter_names if not n.endswith(": 1")), **options)
    with pytest.raises(ConfigError, match="alpha\\*beta"):
        optimal.design_classical(every, band, modes=modes)
    assert np.isfinite(optimal.design_classical(default, band, modes=modes).log_det())
