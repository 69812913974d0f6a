"""Filter-error maximum likelihood: unbiased in turbulence where output-error is not, the same as
output-error without it, the likelihood's gradient, failures.

Turbulence: Dryden "light", 1 m/s RMS on each axis (sideslip gusts of about 0.4 deg against the
maneuver's 2 deg): the mildest category already biases output-error by many bounds, so the point
does not rest on an extreme case.
"""
import json

import numpy as np
import pytest

from sid.errors import EstimationError
from sid.estimation.filter_error import FilterError, _neg_log_likelihood, _RecordFilter, _scoring
from sid.estimation.output_error import OutputError
from sid.estimation.record_model import RecordModel
from sid.flight.sensors import DEFAULT_NOISE
from sid.flight.turbulence import Dryden
from tests.known_truth import LATERAL_MODEL, VALUES, fly, model_spec

MAIN = ("Cl: beta", "Cl: phat", "Cl: da", "Cn: beta", "Cn: rhat", "Cn: dr")
TURBULENCE = Dryden.from_intensity("light")


def _spec():
    return model_spec(LATERAL_MODEL)


def _truth(spec):
    return {n: VALUES.get(n, 0.0) for n in spec.parameter_names}


def _both(record):
    """Output-error from the truth, then filter-error from output-error's estimate (the usual workflow)."""
    spec = _spec()
    oe = OutputError(spec).fit(record, _truth(spec)).result_
    fe = FilterError(spec).fit(record, {n: oe.value(n) for n in spec.parameter_names}).result_
    return oe, fe


@pytest.fixture(scope="module")
def turbulent():
    return _both(fly(seed=0, rate_hz=25.0, turbulence=TURBULENCE))


def _deviation(result, name):
    """Estimate minus truth in the estimate's own Cramér-Rao bounds."""
    i = result.names.index(name)
    return (result.values[i] - VALUES.get(name, 0.0)) / result.crb[i]


@pytest.mark.slow
def test_filter_error_recovers_the_truth_in_turbulence_where_output_error_is_biased(turbulent):
    oe, fe = turbulent
    assert fe.converged and fe.method == "filter-error"
    for name in fe.spec.parameter_names:
        assert abs(_deviation(fe, name)) < 3.0, name
    # Output-error on the same record: its main derivatives miss by far more than its bounds
    # (Cl_beta by ~30, Cn_rhat and Cn_dr by ~13), and its residuals are larger than the innovations.
    assert max(abs(_deviation(oe, name)) for name in MAIN) > 10.0
    assert sum(abs(_deviation(oe, name)) > 3.0 for name in MAIN) >= 3
    assert oe.nrmse > 2.0 * fe.nrmse


@pytest.mark.slow
def test_noise_statistics_in_turbulence(turbulent):
    oe, fe = turbulent
    # The sideslip gusts appear as process noise on beta, many bounds from zero ...
    i = fe.names.index("process_noise[beta]")
    assert fe.values[i] > 5.0 * fe.crb[i]
    # ... and the measurement noise is the sensors' (within 30 %: the white process noise stands in
    # for coloured gusts and takes a little of the sideslip noise), where output-error's residual
    # variances hold the turbulence's response, 4 to 40 times the sensors' on beta, p and r.
    sensors = np.array([DEFAULT_NOISE[name] ** 2 for name in fe.spec.outputs])
    np.testing.assert_allclose(fe.R, sensors, rtol=0.3)
    assert np.all(oe.R[:3] > 3.0 * sensors[:3])
    assert np.array_equal(fe.crb_coloured, fe.crb)


@pytest.mark.slow
def test_without_turbulence_filter_error_agrees_with_output_error():
    oe, fe = _both(fly(seed=11, rate_hz=25.0))
    assert fe.converged
    p = fe.n_aero
    np.testing.assert_array_less(np.abs(fe.values[:p] - oe.values[:p]), 0.5 * oe.crb[:p])
    # The process noise is not told from zero, and the bounds are output-error's, a little wider
    # where a derivative correlates with the (unknown) process noise on its state (Cn_rhat with
    # F_r: 1.25 times).
    for name in fe.names[p:]:
        if name.startswith("process_noise"):
            assert fe.value(name) < 2.0 * fe.crb[fe.names.index(name)], name
    ratio = fe.crb[:p] / oe.crb[:p]
    assert np.all((ratio > 0.95) & (ratio < 1.5))
    np.testing.assert_allclose(fe.R, oe.R, rtol=0.02)


def test_without_process_noise_the_innovations_are_output_errors_residuals():
    record = fly(seed=3, rate_hz=25.0, duration=4.0)
    spec = _spec()
    model = RecordModel(record, spec)
    theta = np.array([VALUES.get(n, 0.0) for n in spec.parameter_names])[None]
    nu, cov, departed = _RecordFilter(model, [0, 1, 2]).run(
        theta, model.x0[None], np.zeros((1, 5)), np.zeros((1, 3)), np.full((1, 5), 1e-6))
    assert not departed.any()
    np.testing.assert_allclose(nu[0], model.measured - model.fly(theta).outputs[0], rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(cov[0], np.broadcast_to(1e-6 * np.eye(5), cov[0].shape))


def test_scoring_gradient_is_the_likelihoods_derivative():
    """``g = -dJ/dtheta`` with the ``ln det B`` term, for an aerodynamic parameter, a process noise
    and a measurement noise, against central differences of ``J`` itself."""
    record = fly(seed=4, rate_hz=25.0, duration=3.0, turbulence=TURBULENCE)
    spec = _spec()
    estimator = FilterError(spec)
    model = RecordModel(record, spec)
    filters = [_RecordFilter(model, [0, 1, 2])]
    ids, theta, _, _, delta = estimator._parameters([model], _truth(spec))
    names = [str(i) for i in ids]
    nu, cov, departed, _ = estimator._innovations(np.vstack([theta[None], theta + np.diag(delta)]), filters)
    assert not departed.any()
    _, g, J = _scoring(nu, cov, delta)
    assert J == pytest.approx(_neg_log_likelihood(nu[:1], cov[:1])[0])
    for name in ("Cn: rhat", "process_noise[r]", "noise_variance[p]"):
        i = names.index(name)
        h = np.zeros_like(theta)
        h[i] = 1e-3 * max(abs(theta[i]), 0.1)
        nu_h, cov_h, _, _ = estimator._innovations(np.vstack([theta + h, theta - h]), filters)
        J_plus, J_minus = _neg_log_likelihood(nu_h, cov_h)
        assert g[i] == pytest.approx(-(J_plus - J_minus) / (2.0 * h[i]), rel=2e-3), name


def test_diverging_start_gives_a_clear_message():
    # Every integrated state is measured, so the filter holds even a divergent model on the data
    # (output-error's diverging start, Cn_beta = -3, is filtered happily); a roll damping of the
    # wrong sign and 7500 times the size overflows within one sample.
    record = fly(seed=11, rate_hz=25.0, duration=4.0)
    spec = _spec()
    with pytest.raises(EstimationError, match="filter diverges .* already at the start values"):
        FilterError(spec).fit(record, _truth(spec) | {"Cl: phat": 3000.0})


def test_process_noise_options_are_checked():
    spec = _spec()
    with pytest.raises(EstimationError, match="does not integrate"):
        FilterError(spec, process_noise={"q": 0.01})
    with pytest.raises(EstimationError, match="must be positive"):
        FilterError(spec, process_noise={"beta": 0.0})


@pytest.mark.slow
def test_json_lists_the_process_noise(turbulent):
    _, fe = turbulent
    out = json.loads(json.dumps(fe.to_json()))
    assert out["method"] == "filter-error" and out["converged"] is True
    assert set(out["other_parameters"]) >= {"process_noise[beta]", "process_noise[p]", "process_noise[r]"}
    assert out["coefficients"]["Cn"]["rhat"]["std"] == out["coefficients"]["Cn"]["rhat"]["std_plain"]
