"""Bounds that count the noise on the channels a model reads: the sandwich against its closed form,
never below the plain bound, and the probed response linear in the noise."""
import numpy as np
import pytest

from sid.estimation.forced_noise import errors_in_variables, input_noise_responses, read_channels
from sid.estimation.output_error import OutputError
from sid.estimation.information import Information
from sid.flight.sensors import DEFAULT_NOISE, SensorModel
from tests.known_truth import LATERAL_MODEL, VALUES, fly, model_spec


def test_sandwich_matches_its_closed_form_for_a_known_linear_response():
    rng = np.random.default_rng(3)
    n, n_out, p, m = 60, 2, 3, 1
    S = rng.standard_normal((n, n_out, p))
    R = np.array([0.5, 2.0])
    # J: outputs respond to the read channel's noise through a first-order lag (coloured, as a state is).
    lag = 0.8 ** np.arange(n)
    J = np.zeros((n * n_out, n * m))
    for k in range(n):
        J[k * n_out, : k + 1] = 0.7 * lag[: k + 1][::-1]
        J[k * n_out + 1, : k + 1] = -0.3 * lag[: k + 1][::-1]
    q = 0.4
    w = np.sqrt(q) * rng.standard_normal((20000, n * m))
    responses = (w @ J.T).reshape(-1, n, n_out)
    got = errors_in_variables([S], R, [responses], ["a", "b", "c"])

    C = np.diag(np.tile(R, n)) + q * J @ J.T
    weight = 1.0 / (R + np.diag(q * J @ J.T).reshape(n, n_out).mean(axis=0))
    A = S.reshape(n * n_out, p)
    Wd = np.diag(np.tile(weight, n))
    M_inv = np.linalg.inv(A.T @ Wd @ A)
    expected = M_inv @ A.T @ Wd @ C @ Wd @ A @ M_inv
    np.testing.assert_allclose(got.crb, np.sqrt(np.diag(expected)), rtol=0.03)


def test_without_response_it_is_the_plain_bound():
    rng = np.random.default_rng(4)
    S = rng.standard_normal((50, 3, 4))
    R = np.array([1.0, 0.1, 3.0])
    got = errors_in_variables([S], R, [np.zeros((8, 50, 3))], list("abcd"))
    np.testing.assert_allclose(got.crb, Information.from_sensitivities(S, R, list("abcd")).crb, rtol=1e-9)


@pytest.fixture(scope="module")
def fitted():
    spec = model_spec(LATERAL_MODEL)
    record = fly(seed=21, duration=10.0, rate_hz=25.0)
    result = OutputError(spec).fit(record, {n: VALUES.get(n, 0.0) for n in spec.parameter_names}).result_
    return spec, record, result


def test_probed_response_is_linear_in_the_noise_and_absent_without_it(fitted):
    spec, record, result = fitted
    assert set(read_channels(spec, record, DEFAULT_NOISE)) >= {"V", "alpha", "q", "theta"}
    outputs_only = {o: DEFAULT_NOISE[o] for o in spec.outputs}
    (none,) = input_noise_responses(spec, [record], result.values, outputs_only, probes=4)
    assert np.all(none == 0.0)
    (once,) = input_noise_responses(spec, [record], result.values, DEFAULT_NOISE, probes=4, seed=5)
    twice_noise = {k: 2.0 * v for k, v in DEFAULT_NOISE.items()}
    (twice,) = input_noise_responses(spec, [record], result.values, twice_noise, probes=4, seed=5)
    assert np.max(np.abs(once)) > 0.0
    np.testing.assert_allclose(twice, 2.0 * once, atol=0.02 * np.max(np.abs(once)))


def test_read_noise_never_lowers_a_bound_and_raises_some(fitted):
    spec, record, result = fitted
    R = np.array([DEFAULT_NOISE[o] ** 2 for o in spec.outputs])
    plain = Information.from_sensitivities(np.concatenate(result.sensitivities), R, result.names)
    responses = input_noise_responses(spec, [record], result.values, DEFAULT_NOISE, seed=1)
    counted = errors_in_variables(result.sensitivities, R, responses, result.names)
    # Gauss-Markov: any weighting of outputs with more noise than R gives at least the plain covariance.
    assert np.all(counted.crb >= plain.crb * (1.0 - 1e-9))
    assert np.max(counted.crb / plain.crb) > 1.02


@pytest.mark.slow
def test_counted_bound_matches_the_scatter_where_the_plain_one_is_optimistic():
    # Airspeed noise 5x the default makes the read channels' share large: the plain bound then
    # underestimates the scatter clearly, and a wrong scale of the counted term would show.
    spec = model_spec(LATERAL_MODEL)
    noise = dict(DEFAULT_NOISE, V=1.0, alpha=0.005)
    clean = fly(seed=0, duration=10.0, rate_hz=25.0, sensors=SensorModel(noise={}))
    start = {n: VALUES.get(n, 0.0) for n in spec.parameter_names}
    estimates = []
    for seed in range(30):
        record = clean.replace(data=SensorModel(noise=noise).apply(clean.data, 100 + seed))
        estimates.append(OutputError(spec, max_iter=10).fit(record, start).result_.values)
    scatter = np.std(estimates, axis=0, ddof=1)
    record = clean.replace(data=SensorModel(noise=noise).apply(clean.data, 99))
    result = OutputError(spec).fit(record, start).result_
    R = np.array([noise[o] ** 2 for o in spec.outputs])
    plain = Information.from_sensitivities(np.concatenate(result.sensitivities), R, result.names)
    counted = errors_in_variables(result.sensitivities, R,
                                  input_noise_responses(spec, [record], result.values, noise), result.names)
    aero = slice(0, len(spec.parameter_names))
    assert np.median(scatter[aero] / plain.crb[aero]) > 1.3
    ratio = scatter[aero] / counted.crb[aero]
    assert 0.75 < np.median(ratio) < 1.25  # measured 0.84; twice the counted response fails it


def test_bounds_hold_across_decades_of_sensitivity_scale():
    # An initial state, a well-seen derivative and a hardly seen one differ in sensitivity by nine
    # decades: inverting the information's inverse unscaled gave the hardly seen one a bound 1e-15
    # times its own (a Monte Carlo scatter 2e5 times the prediction at 25 deg on the F-16).
    rng = np.random.default_rng(1)
    n = 400
    X = rng.standard_normal((n, 3))
    X[:, 2] += 0.5 * X[:, 0]
    scales = np.array([1e5, 1e3, 1e-4])
    info = errors_in_variables([(X * scales)[:, None, :]], np.array([1e-6]), [np.zeros((4, n, 1))],
                               ["CY: beta", "x0: v", "Cl: alpha^2*beta"])
    exact = np.sqrt(np.diag(np.linalg.inv(X.T @ X / 1e-6))) / scales
    assert np.allclose(info.crb, exact, rtol=1e-6)


def test_a_parameter_the_flight_does_not_excite_has_an_infinite_bound():
    # The sandwich of a pseudo-inverse is zero on such a parameter: a bound of 0, not infinity.
    rng = np.random.default_rng(7)
    S = rng.standard_normal((50, 2, 3))
    S[:, :, 2] = 0.0
    got = errors_in_variables([S], np.array([1.0, 0.1]), [0.1 * rng.standard_normal((8, 50, 2))], list("abc"))
    assert np.all(np.isfinite(got.crb[:2])) and np.all(got.crb[:2] > 0.0)
    assert np.isinf(got.crb[2])
