"""Residual analysis: whiteness statistics, the fitted trajectory, coefficient residuals."""

import numpy as np
import pytest
from statsmodels.stats.diagnostic import acorr_ljungbox

from sid.flight.condition import Condition
from sid.estimation.output_error import OutputError
from sid.diagnosis.residuals import analyse, autocorrelation, ljung_box
from sid.flight.sensors import DEFAULT_NOISE
from sid.model.terms import parse_effect, parse_term
from sid.truth.polynomial import PolynomialTruth
from tests.known_truth import LATERAL_MODEL, VALUES, fly, model_spec, polynomial_truth, truth_spec



def _fit(record):
    spec = model_spec(LATERAL_MODEL)
    return OutputError(spec).fit(record, np.array([VALUES.get(n, 0.0) for n in spec.parameter_names])).result_


@pytest.fixture(scope="module")
def clean():
    record = fly(seed=4, rate_hz=25.0)
    return record, _fit(record)


@pytest.fixture(scope="module")
def lacking():
    """A record whose truth has ``CY: beta^3``, fitted without it (an 8-deg, 4-s rudder doublet: 9 deg of sideslip)."""
    truth_model = truth_spec().with_effect(parse_effect("CY: beta^3"))
    truth = PolynomialTruth(truth_model, VALUES | {"CY: beta^3": -10.0}, polynomial_truth().aircraft)
    t = np.arange(0.0, 10.0 + 1e-9, 0.04)
    rudder = np.radians(8.0) * (((t >= 1.0) & (t < 3.0)).astype(float) - ((t >= 3.0) & (t < 5.0)))
    aileron = np.radians(5.0) * (((t >= 6.0) & (t < 6.8)).astype(float) - ((t >= 6.8) & (t < 7.6)))
    inputs = {"t": t, "de": np.zeros_like(t), "da": aileron, "dr": rudder}
    record = truth.fly(inputs, truth.trim(Condition(4572.0, alpha_rad=np.radians(6.0))), seed=4)
    return record, _fit(record)


def test_autocorrelation_of_white_and_ar1_noise():
    rng = np.random.default_rng(1)
    white = rng.standard_normal(5000)
    rho = autocorrelation(white, 20)
    assert rho[0] == 1.0 and np.all(np.abs(rho[1:]) < 4.0 / np.sqrt(5000))
    ar = np.zeros(20000)
    for k in range(1, len(ar)):
        ar[k] = 0.8 * ar[k - 1] + rng.standard_normal()
    np.testing.assert_allclose(autocorrelation(ar, 3)[1:], 0.8 ** np.arange(1, 4), atol=0.03)
    both = autocorrelation(np.column_stack([white[:4000], ar[:4000]]), 2)
    assert both.shape == (3, 2) and both[1, 1] > 0.7


def test_ljung_box_agrees_with_statsmodels():
    v = np.random.default_rng(2).standard_normal(300).cumsum() * 0.1 + np.random.default_rng(3).standard_normal(300)
    Q, p = ljung_box(v, 10)
    reference = acorr_ljungbox(v, lags=[10])
    assert Q == pytest.approx(float(reference["lb_stat"].iloc[0]), rel=1e-10)
    assert p == pytest.approx(float(reference["lb_pvalue"].iloc[0]), rel=1e-8)


def test_right_model_leaves_white_residuals(clean):
    record, result = clean
    analysis = analyse(result, record)
    assert analysis.white, analysis.summary()
    assert "consistent with noise" in analysis.verdict()
    for residual in analysis.outputs.values():
        assert residual.outside < 0.2 and abs(residual.skewness) < 0.5 and residual.normality_p > 1e-3
    assert set(analysis.coefficients) == {"CY", "Cl", "Cn"}
    # What is left of CY is the accelerometer's noise, m sigma_ay / (qbar S).
    ac = record.aircraft
    noise = ac.mass * DEFAULT_NOISE["ay"] / np.mean(0.5 * record.density() * record["V"] ** 2 * ac.S)
    assert analysis.coefficients["CY"].rms == pytest.approx(noise, rel=0.15)
    assert analysis.coefficients["CY"].p_value > 1e-3


def test_fitted_trajectory_reproduces_the_model_outputs(clean):
    record, result = clean
    (trajectory,) = analyse(result, record).trajectories
    y = trajectory.model.fly(trajectory.aero, trajectory.x0).outputs[0] + trajectory.bias
    np.testing.assert_allclose(y, result.model_outputs[0], atol=1e-12)
    np.testing.assert_allclose(trajectory.x0, [result.value(f"x0[{s}]") for s in result.spec.states])


def test_a_missing_term_shows_in_its_coefficient_residual(lacking):
    record, result = lacking
    analysis = analyse(result, record)
    assert "ay" in analysis.coloured
    dC = analysis.coefficients["CY"].residual[0]
    beta = analysis.trajectories[0].variables["beta"]
    cubic = parse_term("beta^3").evaluate({"beta": beta})
    X = np.column_stack([np.ones_like(beta), beta])
    # What the fit leaves of CY is the cubic's part that the linear terms cannot mimic.
    part = cubic - X @ np.linalg.lstsq(X, cubic, rcond=None)[0]
    assert np.corrcoef(dC, part)[0, 1] < -0.8
    assert analysis.coefficients["CY"].p_value < 1e-6
    assert analysis.to_json()["white"] is False
