"""Newton's method on the RK4 recursion: the loop's trajectory to round-off, and its sensitivities."""
import tracemalloc

import numpy as np
import pytest

from sid.estimation.record_model import RecordModel
from sid.flight import tangent
from sid.flight.dynamics import N_STATES
from sid.flight.tangent import NotConverged
from tests.known_truth import LATERAL_MODEL, LONGITUDINAL_MODEL, VALUES, fly, model_spec


def _central_differences(model, theta, x0, delta_theta, delta_x0):
    """Output sensitivities to the parameters and the initial states by the time loop."""
    p, ns = len(theta), len(x0)
    thetas = np.vstack([theta + np.diag(delta_theta), theta - np.diag(delta_theta), np.tile(theta, (2 * ns, 1))])
    x0s = np.vstack([np.tile(x0, (2 * p, 1)), x0 + np.diag(delta_x0), x0 - np.diag(delta_x0)])
    y = model.fly(thetas, x0s).outputs
    by_theta = (y[:p] - y[p:2 * p]).transpose(1, 2, 0) / (2.0 * delta_theta)
    by_x0 = (y[2 * p:2 * p + ns] - y[2 * p + ns:]).transpose(1, 2, 0) / (2.0 * delta_x0)
    return np.concatenate([by_theta, by_x0], axis=-1)


# Alpha-dot solved from the forces it enters makes the terms depend on the parameters: their
# derivatives are then not chained through the coefficients but taken parameter by parameter.
ALPHADOT_MODEL = LONGITUDINAL_MODEL.replace('terms = ["alpha", "qhat", "de"]\n[coefficients.Cm]',
                                            'terms = ["alpha", "qhat", "alphadot_hat", "de"]\n[coefficients.Cm]')


@pytest.mark.parametrize("text, rate_hz", [(LATERAL_MODEL, 25.0), (LONGITUDINAL_MODEL, 5.0), (ALPHADOT_MODEL, 25.0)])
def test_newton_gives_the_loops_trajectory_and_its_sensitivities(text, rate_hz):
    # 5 Hz is coarser than the longest RK4 step, so the record is integrated with two sub-steps.
    record = fly(seed=3, rate_hz=rate_hz)
    spec = model_spec(text)
    model = RecordModel(record, spec)
    theta = np.array([VALUES.get(n, -20.0 if "alphadot" in n else 0.0) for n in spec.parameter_names]) * 0.9
    linearised = model.linearise(theta, model.x0)
    looped = model.fly(theta[None]).outputs[0]
    scale = np.max(np.abs(looped), axis=0)
    assert np.max(np.abs(linearised.outputs - looped) / scale) < 1e-9
    expected = _central_differences(model, theta, model.x0, 1e-5 * np.maximum(np.abs(theta), 0.1),
                                    1e-6 * np.maximum(np.abs(model.x0), 0.01))
    worst = np.max(np.abs(linearised.sensitivities - expected), axis=0) / (np.max(np.abs(expected), axis=0) + 1e-12)
    assert np.max(worst) < 1e-4


def _step_from_the_truth():
    """The lateral model at the truth's values solved by Newton, a step of 5 % of every parameter
    from there, and the loop's outputs at the stepped parameters: ``(model, stepped, first, change, looped)``."""
    spec = model_spec(LATERAL_MODEL)
    model = RecordModel(fly(seed=3, rate_hz=25.0), spec)
    theta = np.array([VALUES.get(n, 0.0) for n in spec.parameter_names])
    first = model.linearise(theta, model.x0)
    change = np.concatenate([0.05 * theta, np.zeros(len(model.x0))])
    stepped = theta + change[:len(theta)]
    return model, stepped, first, change, model.fly(stepped[None]).outputs[0]


def test_the_predicted_guess_converges_to_the_new_trajectory():
    model, stepped, first, change, looped = _step_from_the_truth()
    second = model.linearise(stepped, model.x0, first.tangent, change)
    assert np.max(np.abs(second.outputs - looped) / np.max(np.abs(looped), axis=0)) < 1e-9
    assert second.tangent.sweeps <= first.tangent.sweeps
    # Newton stops a sweep early when the next would change nothing: the sensitivities are still
    # those of the trajectory itself, as solved from the record's states.
    fresh = model.linearise(stepped, model.x0)
    scale = np.max(np.abs(fresh.sensitivities), axis=0) + 1e-12
    assert np.max(np.abs(second.sensitivities - fresh.sensitivities) / scale) < 1e-6


def test_a_departing_model_is_left_to_the_loop():
    record = fly(seed=3, rate_hz=25.0)
    spec = model_spec(LATERAL_MODEL)
    model = RecordModel(record, spec)
    theta = np.array([VALUES.get(n, 0.0) for n in spec.parameter_names])
    theta[spec.parameter_names.index("Cn: beta")] = -2.0  # strongly unstable in yaw: it departs
    assert model.fly(theta[None]).diverged[0]
    with pytest.raises(NotConverged):
        model.linearise(theta, model.x0)


def test_a_trajectory_alone_is_the_loops():
    # The line search flies its candidates this way: no time loop, no coefficient rows.
    model, stepped, first, change, looped = _step_from_the_truth()
    near = model.fly_near(stepped, model.x0, first.tangent, change)
    assert np.max(np.abs(near - looped) / np.max(np.abs(looped), axis=0)) < 1e-9


def _peak_bytes(model, theta):
    tracemalloc.start()
    try:
        model.linearise(theta, model.x0)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_memory_grows_by_the_results_alone(monkeypatch):
    # Blocks of 50 steps, so records of 12 and 24 s at 25 Hz span several: a longer record adds its
    # results (trajectory, sensitivities, outputs), not whole-record temporaries of the equations
    # over every perturbed row, which took 2 GB at 100,000 samples.
    monkeypatch.setattr(tangent, "BLOCK_STEPS", 50)
    spec = model_spec(LATERAL_MODEL)
    theta = np.array([VALUES.get(n, 0.0) for n in spec.parameter_names])
    short, long = (RecordModel(fly(seed=3, rate_hz=25.0, duration=d), spec) for d in (12.0, 24.0))
    p, nx, n_out = len(theta), len(spec.states), len(spec.outputs)
    # Per sample: the Tangent (states, Newton column and sensitivities), the guess, outputs and sensitivities.
    results = 8 * (2 * N_STATES + nx * (1 + p + nx) + n_out * (1 + p + nx))
    grown = (_peak_bytes(long, theta) - _peak_bytes(short, theta)) / (long.n - short.n)
    assert grown < 2.0 * results
