"""planner.optimal on the table aircraft with a lateral model: DCP, limits kept, sensible designs."""
import warnings

import cvxpy as cp
import numpy as np
import pytest

from planner import linear, optimal
from planner.optimal.allocation import _solve
from sid.errors import ConfigError
from sid.truth.tables import TableTruth
from tests.planner.test_linear import CONDITION, lateral_spec, table_prior

AMPLITUDE = {"da": np.radians(5.0), "dr": np.radians(5.0)}
EXCURSION = {"beta": np.radians(3.0), "phi": np.radians(20.0), "p": np.radians(30.0)}
DURATION = 20.0


@pytest.fixture(scope="module")
def setup():
    truth = TableTruth()
    trim = truth.trim(CONDITION)
    spec = lateral_spec()
    theta = table_prior(truth, trim, spec)
    modes = linear.modes(linear.linearise_truth(truth, trim), trim.state["V"])
    return truth, trim, spec, theta, modes


@pytest.fixture(scope="module")
def band(setup):
    return linear.excitation_band(setup[4], ("da", "dr"))


@pytest.fixture(scope="module")
def dutch_roll(setup):
    return next(m for m in setup[4] if m.name == "dutch roll")


def problem(setup, **changes):
    truth, trim, spec, theta, _ = setup
    options = {"channels": ("da", "dr"), "amplitude": AMPLITUDE, "duration": DURATION, "dt": 0.02} | changes
    return optimal.DesignProblem(spec, theta, truth.aircraft, trim, **options)


@pytest.fixture(scope="module")
def free(setup):
    return problem(setup)


@pytest.fixture(scope="module")
def limited(setup):
    return problem(setup, excursion=EXCURSION)


@pytest.fixture(scope="module")
def free_design(free, band):
    return optimal.design_multisine(free, band)


@pytest.fixture(scope="module")
def limited_design(limited, band):
    return optimal.design_multisine(limited, band)


def powers(design):
    return {c: np.asarray(a) ** 2 / 2.0 for c, a in design.amplitudes.items()}


def test_multisine_problem_is_dcp_and_the_design_keeps_its_limits(limited, limited_design):
    design = limited_design
    assert design.program.is_dcp() and design.program.status == "optimal"
    (weights,) = [v for v in design.program.variables() if v.ndim == 1]
    assert np.all(weights.value >= -1e-9)  # powers non-negative
    rpf, response_rpf = 1.1, 1.5
    power = powers(design)
    for channel, p in power.items():
        assert np.all(p > 0.0)
        assert p.sum() <= (AMPLITUDE[channel] / rpf) ** 2 / 2.0 * (1 + 1e-6), channel
    assert not set(design.harmonics["da"]) & set(design.harmonics["dr"])  # orthogonal channels
    response = limited.linear
    for output, limit in EXCURSION.items():
        i = response.outputs.index(output)
        total = sum(
            np.sum(p * np.abs(response.response(design.frequencies_hz(c))[:, i, limited.channels.index(c)]) ** 2)
            for c, p in power.items()
        )
        assert total <= (limit / response_rpf) ** 2 / 2.0 * (1 + 1e-6), output
    assert design.binding and set(design.binding) <= {"amplitude da", "amplitude dr"} | {f"excursion {y}" for y in EXCURSION}
    assert "excursion beta" in design.binding  # the dutch roll's sideslip is what limits this design
    np.testing.assert_allclose(design.crb, np.sqrt(np.diag(np.linalg.inv(design.information))), rtol=1e-8)


def test_d_optimal_power_sits_near_the_dutch_roll(free_design, dutch_roll):
    power = powers(free_design)
    f_dr = dutch_roll.frequency_hz
    strongest = free_design.frequencies_hz("dr")[np.argmax(power["dr"])]
    assert strongest == pytest.approx(f_dr, rel=0.25)
    mean = sum(np.sum(p * free_design.frequencies_hz(c)) for c, p in power.items()) / sum(p.sum() for p in power.values())
    assert 0.6 * f_dr < mean < 1.6 * f_dr
    assert set(free_design.binding) == {"amplitude da", "amplitude dr"}  # without response limits, all the power


@pytest.fixture(scope="module")
def single_sines(free, band):
    """The best ``log det`` of one sine per channel, at the power a 1.1 peak factor leaves."""
    budget = (AMPLITUDE["da"] / 1.1) ** 2 / 2.0
    amplitude = (np.sqrt(2.0 * budget),)
    k = np.arange(np.ceil(band[0] * DURATION), np.floor(band[1] * DURATION) + 1).astype(int)
    return max(
        np.linalg.slogdet(optimal.multisine_information(free, DURATION, {"da": (a,), "dr": (r,)}, {"da": amplitude, "dr": amplitude}))[1]
        for a in k for r in k if a != r
    )


def test_design_beats_every_single_sine_of_the_same_power(free_design, single_sines):
    assert free_design.log_det() > single_sines + 50.0


def test_the_maneuver_keeps_the_amplitude_and_flies_the_predicted_information(free, free_design):
    maneuver = free_design.maneuver()
    maneuver.check_limits(amplitude=AMPLITUDE)
    assert maneuver.duration == DURATION and set(maneuver.channels) == {"da", "dr"}
    flown = optimal.record_information(free, maneuver)  # from rest, in the time domain
    # The prediction is the periodic steady state; flown from rest, the free response of the start
    # adds information where the design has few sines, but scaling a channel down to its amplitude
    # limit (a peak factor the phases did not reach) would lose it.
    assert np.linalg.slogdet(flown)[1] > free_design.log_det() - 2.0
    for channel, (_, peak) in optimal.multisine._phased(free_design.period, free_design.harmonics, free_design.amplitudes).items():
        assert peak <= AMPLITUDE[channel] * (1.0 + optimal.multisine._PEAK_FACTOR_SLACK)


def test_relative_variance_criteria(limited, limited_design, band):
    values = np.abs(limited.values)
    worst = optimal.design_multisine(limited, band, criterion="worst", assignment="interleave")
    d_opt = optimal.design_multisine(limited, band, criterion="D", assignment="interleave")
    assert worst.program.is_dcp()
    assert np.max(worst.crb / values) < np.max(d_opt.crb / values)
    assert worst.log_det() < d_opt.log_det()
    targets = ["Cl: beta", "Cn: dr"]
    index = [limited.parameters.index(t) for t in targets]
    aimed = optimal.design_multisine(limited, band, criterion="A", targets=targets, assignment="interleave")
    assert np.sum((aimed.crb[index] / values[index]) ** 2) < np.sum((d_opt.crb[index] / values[index]) ** 2)


def test_interleaved_harmonics_alternate(free, band):
    design = optimal.design_multisine(free, band, assignment="interleave")
    assert all(k % 2 == 0 for k in design.harmonics["da"]) and all(k % 2 == 1 for k in design.harmonics["dr"])


def test_classical_doublet_width_follows_the_dutch_roll(setup, band, dutch_roll):
    # rudder alone: the aileron derivatives are out of reach, so they are not designed for
    spec = setup[2]
    rudder = problem(setup, channels=("dr",), parameters=tuple(p for p in spec.parameter_names
                                                              if not p.endswith(": 1") and not p.endswith("da")))
    design = optimal.design_classical(rudder, band, kinds=("doublet",), n_widths=16)
    assert design.program.is_dcp()
    dominant = design.candidates[int(np.argmax(design.plays))]
    assert 0.7 * 2.3 < dutch_roll.omega_rad_s * dominant.width_s < 1.5 * 2.3


def test_classical_schedule_fits_and_keeps_its_limits(limited, band):
    design = optimal.design_classical(limited, band)
    assert design.program.is_dcp() and np.all(design.plays >= 0.0)
    # in sequence every signal has a slot of its own; overlapping, each channel's signals follow one another
    # (counting the initial states and constants the fit estimates, the overlap scores better here)
    assert design.schedule[0][0] == 0.0
    for lane in [None] if design.layout == "sequence" else ["da", "dr"]:
        starts = [s for s, c, _ in design.schedule if lane in (None, c)]
        ends = [s + signal.duration for s, c, signal in design.schedule if lane in (None, c)]
        assert all(e <= s for e, s in zip(ends[:-1], starts[1:])) and ends[-1] <= DURATION
    assert {c for _, c, _ in design.schedule} == {"da", "dr"}
    maneuver = design.maneuver()
    maneuver.check_limits(amplitude=AMPLITUDE)
    peaks = optimal.record_peaks(limited, maneuver)
    for output, limit in EXCURSION.items():
        assert peaks[output] <= limit * (1 + 1e-9), output
    # the relaxation's budget is the whole duration in sequence, each channel's when they overlap
    assert {"duration"} <= set(design.binding) if design.layout == "sequence" else {"duration da", "duration dr"} <= set(design.binding)
    assert np.isfinite(design.log_det()) and np.all(design.crb / np.abs(limited.values) < 5.0)


def test_what_cannot_be_designed_is_refused(setup, band):
    with pytest.raises(ConfigError, match="excites CY: da, Cl: da, Cn: da"):
        optimal.design_multisine(problem(setup, channels=("dr",)), band)
    with pytest.raises(ConfigError, match="channels da, dr: .*no harmonic"):
        optimal.design_multisine(problem(setup), (0.01, 0.04))
    with pytest.raises(ConfigError, match="excursion limit of beta"):
        problem(setup, excursion={"beta": -0.1})
    with pytest.raises(ConfigError, match="channel dr"):
        problem(setup, amplitude={"da": 0.1})
    with pytest.raises(ConfigError, match="duration"):
        optimal.design_classical(problem(setup, duration=3.0), (0.05, 0.1))
    with pytest.raises(ConfigError, match="criterion"):
        optimal.design_multisine(problem(setup), band, criterion="E")


def test_solver_assignment_gives_each_harmonic_one_channel(free, band, single_sines):
    design = optimal.design_multisine(free, band, assignment="solver")
    assert design.program.is_dcp()
    assert not set(design.harmonics["da"]) & set(design.harmonics["dr"])
    assert design.log_det() > single_sines + 50.0


class _Program:
    """A stand-in for a cvxpy problem whose solvers answer with given statuses, warning of an
    inaccurate one as cvxpy does; ``answers`` maps (solver, with settings) to a status."""

    def __init__(self, answers):
        self.answers, self.calls, self.status = answers, [], None

    def solve(self, solver, **settings):
        self.calls.append(solver)
        self.status = self.answers[solver, bool(settings)]
        if self.status == cp.OPTIMAL_INACCURATE:
            warnings.warn("Solution may be inaccurate.", UserWarning)


def test_an_inaccurate_optimum_is_solved_again_and_never_handed_to_scs():
    # Clarabel left some worst-bound programs inaccurate; with more regularisation it reaches their
    # optimum, and SCS, which called them optimal at worse designs, is not asked (_SOLVERS)
    program = _Program({("CLARABEL", False): cp.OPTIMAL_INACCURATE, ("CLARABEL", True): cp.OPTIMAL, ("SCS", False): cp.OPTIMAL})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing of cvxpy's reaches the user
        _solve(program, "the design", {})
    assert program.calls == ["CLARABEL", "CLARABEL"] and program.status == cp.OPTIMAL
    program = _Program({("CLARABEL", False): cp.OPTIMAL_INACCURATE, ("CLARABEL", True): cp.OPTIMAL_INACCURATE, ("SCS", False): cp.OPTIMAL})
    _solve(program, "the design", {})
    assert program.calls == ["CLARABEL", "CLARABEL"]
    # where Clarabel finds nothing, SCS is still tried, and a program none solves is refused by name
    program = _Program({("CLARABEL", False): cp.INFEASIBLE, ("CLARABEL", True): cp.INFEASIBLE, ("SCS", False): cp.OPTIMAL})
    _solve(program, "the design", {})
    assert program.calls == ["CLARABEL", "CLARABEL", "SCS"]
    program = _Program({("CLARABEL", False): cp.INFEASIBLE, ("CLARABEL", True): cp.INFEASIBLE, ("SCS", False): cp.INFEASIBLE})
    with pytest.raises(ConfigError, match=r"the design found no solution \(infeasible\) under the constraints amplitude da"):
        _solve(program, "the design", {"amplitude da": None})
