"""Output-error maximum likelihood: known truth, noise covariance, start values, model error, failures."""
import json

import numpy as np
import pytest

from sid.flight.condition import Condition
from sid.errors import EstimationError
from sid.estimation.output_error import OutputError
from sid.flight.sensors import DEFAULT_NOISE, SensorModel
from sid.truth.tables import TableTruth
from tests.known_truth import LATERAL_MODEL, VALUES, fly, maneuver, model_spec



def _spec(text=LATERAL_MODEL):
    return model_spec(text)


def _truth(spec, scale=1.0):
    return {n: scale * VALUES.get(n, 0.0) for n in spec.parameter_names}


@pytest.fixture(scope="module")
def record():
    return fly(seed=11, rate_hz=25.0)


@pytest.fixture(scope="module")
def fitted(record):
    spec = _spec()
    return OutputError(spec).fit(record, _truth(spec, 0.5)).result_


def test_known_truth_is_recovered_within_three_bounds(fitted):
    assert fitted.converged
    for name in fitted.spec.parameter_names:
        i = fitted.names.index(name)
        assert abs(fitted.values[i] - VALUES.get(name, 0.0)) < 3.0 * fitted.crb[i], name


def test_noise_covariance_is_estimated_within_ten_percent():
    # 1500 samples: the sampling scatter of a variance is sqrt(2/1500) = 3.7 %, so 10 % is 2.7 sigma.
    # Only the fitted outputs are noisy here: noise on the states read from the record (alpha, V)
    # would rightly add to the residuals.
    outputs = ["beta", "p", "r", "phi", "ay"]
    record = fly(seed=13, rate_hz=50.0, duration=30.0, sensors=SensorModel(noise={k: DEFAULT_NOISE[k] for k in outputs}))
    spec = _spec()
    fitted = OutputError(spec).fit(record, _truth(spec)).result_
    for name, variance in zip(fitted.spec.outputs, fitted.R):
        assert variance == pytest.approx(DEFAULT_NOISE[name] ** 2, rel=0.10), name


def test_same_fit_from_start_values_fifty_percent_off(record, fitted):
    spec = _spec()
    other = OutputError(spec).fit(record, _truth(spec, 1.5)).result_
    np.testing.assert_allclose(other.values, fitted.values, atol=0.05 * fitted.crb.max())
    assert np.all(np.abs(other.values - fitted.values) < 0.05 * fitted.crb)


def test_two_maneuvers_each_with_its_own_initial_state(record):
    spec = _spec()
    second = fly(seed=12, rate_hz=25.0)
    both = OutputError(spec).fit([record, second], _truth(spec)).result_
    assert "x0[beta] #2" in both.names
    single = OutputError(spec).fit(record, _truth(spec)).result_
    i = both.names.index("Cn: beta")
    assert both.crb[i] < single.crb[single.names.index("Cn: beta")] * 0.85  # twice the data
    assert abs(both.values[i] - VALUES["Cn: beta"]) < 3 * both.crb[i]


def test_output_biases_are_recovered_per_record():
    spec = _spec(LATERAL_MODEL.replace("fit_initial_state = true", 'fit_initial_state = true\noutput_bias = ["ay", "p"]'))
    biased = [fly(seed=seed, rate_hz=25.0, sensors=SensorModel(noise=dict(DEFAULT_NOISE), bias={"ay": bias, "p": -0.004}))
              for seed, bias in ((21, 0.08), (22, -0.05))]
    both = OutputError(spec).fit(biased, _truth(spec)).result_
    assert both.converged
    for name, value in (("bias(ay) #1", 0.08), ("bias(ay) #2", -0.05), ("bias(p) #1", -0.004), ("bias(p) #2", -0.004),
                        ("Cn: beta", VALUES["Cn: beta"]), ("Cl: da", VALUES["Cl: da"])):
        i = both.names.index(name)
        assert abs(both.values[i] - value) < 3.0 * both.crb[i], name
        assert both.crb[i] < 0.3 * abs(value), name


def test_model_error_converges_and_coloured_bounds_exceed_plain():
    truth = TableTruth()
    # At 16 deg the tables' curvature in alpha and beta is well beyond the linear model's reach.
    trim = truth.trim(Condition(4572.0, alpha_rad=np.radians(16.0)))
    t = np.arange(0.0, 12.0 + 1e-9, 0.04)
    record = truth.fly(maneuver(t, 1.5), trim, seed=5)
    spec = _spec()
    result = OutputError(spec).fit(record, _truth(spec)).result_
    assert result.converged
    ratio = result.crb_coloured[: result.n_aero] / result.crb[: result.n_aero]
    assert np.all(ratio >= 1.0) and np.median(ratio) > 1.3


def _record_without_aileron():
    """The known truth flown with the elevator and rudder of :func:`maneuver` and the aileron held."""
    from tests.known_truth import polynomial_truth

    t = np.arange(0.0, 8.0 + 1e-9, 0.04)
    inputs = maneuver(t)
    inputs["da"] = np.zeros_like(t)
    truth = polynomial_truth()
    return truth.fly(inputs, truth.trim(Condition(4572.0, alpha_rad=np.radians(6.0))), seed=1)


def test_unexcited_parameter_gives_a_clear_message():
    record, spec = _record_without_aileron(), _spec()
    with pytest.raises(EstimationError, match=r"cannot separate.*\[CY: da\]"):
        OutputError(spec).fit(record, _truth(spec))


def test_a_fit_at_its_cost_floor_returns_unconverged_instead_of_failing(record, fitted):
    # A step tolerance of zero can never be met, so the fit goes on at its minimum until no step lowers
    # the cost (rounding): the cost has stopped changing, so that is the end of the fit, not a failure,
    # and the estimate is the minimum's.
    spec = _spec()
    floor = OutputError(spec, step_tol=0.0, max_iter=200).fit(record, dict(zip(fitted.names, fitted.values))).result_
    assert not floor.converged and "the cost reached its floor" in floor.message
    assert np.all(np.abs(floor.values - fitted.values) < 0.05 * fitted.crb)


def test_a_fit_out_of_iterations_says_so_and_what_still_moves(record):
    # From half the truth two iterations leave the parameters moving by many bounds: the result says
    # it is not converged, at which limit, by how much and which parameters, not a bare "limit reached".
    spec = _spec()
    short = OutputError(spec, max_iter=2).fit(record, _truth(spec, 0.5)).result_
    last = short.iterations[-1]
    assert not short.converged and len(short.iterations) == 2 and last.step > 1.0
    assert f"iteration limit of 2 reached; the last iteration still moved the parameters by up to {last.step:.2g} bounds" in short.message
    assert all(name in short.message for name, _ in last.moved)
    assert "NOT converged" in short.summary().splitlines()[0] and short.message in short.summary()


def test_diverging_start_gives_a_clear_message(record):
    spec = _spec()
    start = _truth(spec) | {"Cn: beta": -3.0, "Cn: rhat": 2.0}
    with pytest.raises(EstimationError, match="diverges .* at the start values"):
        OutputError(spec).fit(record, start)


def test_json_is_the_interface_shape(fitted):
    out = json.loads(json.dumps(fitted.to_json()))
    assert out["converged"] is True
    assert set(out["coefficients"]) == {"CY", "Cl", "Cn"}
    beta = out["coefficients"]["Cl"]["beta"]
    assert set(beta) >= {"value", "std"} and beta["std"] > 0
    assert "1" in out["coefficients"]["Cl"]
    assert out["fit"]["nrmse"] == pytest.approx(np.mean([o["nrmse"] for o in out["fit"]["outputs"].values()]))
    assert set(out["fit"]["outputs"]) == {"beta", "p", "r", "phi", "ay"}
    assert "std_kind" in out


def test_after_newton_fails_from_the_record_the_fit_restarts_from_its_own_flight(record, fitted, monkeypatch):
    # A model that drifts from the record (an unstable airframe over a long record) is where Newton's
    # method from the record's states does not converge. Planted here: it never converges from them.
    # The fit then flies the iterate once and restarts Newton from that flight; it must not fall back
    # to the 2P + 1 perturbed flights of the time loop, which it did at every iteration while each
    # one restarted from the record, and its estimate must be the usual one.
    from sid.estimation.record_model import RecordModel
    from sid.flight.tangent import NotConverged

    linearise = RecordModel.linearise

    def drifting(self, theta, x0, around=None, change=None, *, flown=None):
        if around is None and flown is None:
            raise NotConverged("planted: the record's states are too far from the model's trajectory")
        return linearise(self, theta, x0, around, change, flown=flown)

    def perturbed(self, *args):
        pytest.fail("the fit flew the 2P + 1 perturbed parameter sets in the time loop")

    monkeypatch.setattr(RecordModel, "linearise", drifting)
    monkeypatch.setattr(OutputError, "_differences", perturbed)
    spec = _spec()
    again = OutputError(spec).fit(record, _truth(spec, 0.5)).result_
    assert again.converged
    assert np.all(np.abs(again.values - fitted.values) < 0.05 * fitted.crb)


def test_a_fit_its_information_cannot_determine_says_which_bounds_are_infinite():
    # Without the identifiability check, a record without aileron still fits; the aileron terms'
    # bounds are infinite, never a finite (or zero) number, and the message says so and why.
    record, spec = _record_without_aileron(), _spec()
    start = _truth(spec)
    result = OutputError(spec, check_identifiable=False, max_iter=3).fit(record, start).result_
    unknown = [name for name, bound in zip(result.names, result.crb) if np.isinf(bound)]
    # The aileron is exactly zero throughout: its terms have no information and the constants still
    # have theirs (only a held aileron that is not zero would make its terms one column with them).
    assert set(unknown) == {"CY: da", "Cl: da", "Cn: da"}
    # Without information a parameter stays where it started (it had gone to 1e140 in three steps).
    assert all(result.values[result.names.index(n)] == start[n] for n in unknown)
    assert np.all(np.isinf(result.crb_coloured[[result.names.index(n) for n in unknown]]))
    assert np.all(np.isfinite(result.crb[[i for i, n in enumerate(result.names) if n not in unknown]]))
    assert f"the information at the estimate is singular, so the bounds of {', '.join(unknown)} are infinite" in result.message
    weakest = result.message.split("(weakest: ")[1]
    assert any(f"[{name}]" in weakest for name in ("CY: da", "Cl: da", "Cn: da"))
    rows = {line.split("  ")[0].strip(): line for line in result.summary().splitlines()[2:2 + len(result.names)]}
    assert {n for n, line in rows.items() if "not determined by the record" in line} == set(unknown)
    assert not any("inf" in line for line in rows.values())
