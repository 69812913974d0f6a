"""The size of the Cramér-Rao bounds against the scatter of the estimates over noise draws.

Every other output-error test judges an estimate by its own bound, so bounds all 1.5 times too wide
passed them. Here the record is flown again with new sensor noise, and the estimates' errors in
their own bounds must have unit RMS: the bound is the standard deviation of an efficient
estimator, which maximum likelihood is to first order. Noise only on the fitted outputs (noise on
the states read from the record would rightly add scatter the bound does not hold).
"""
import numpy as np

from sid.estimation.output_error import OutputError
from sid.flight.sensors import DEFAULT_NOISE, SensorModel
from tests.known_truth import LATERAL_MODEL, VALUES, fly, model_spec

DRAWS = 12


def test_output_error_bounds_match_the_scatter_over_noise_draws():
    spec = model_spec(LATERAL_MODEL)
    truth = np.array([VALUES.get(n, 0.0) for n in spec.parameter_names])
    # Three times the default noise: the bounds are large against the fit's linearisation error.
    sensors = SensorModel(noise={o: 3.0 * DEFAULT_NOISE[o] for o in spec.outputs})
    z = []
    for draw in range(DRAWS):
        record = fly(seed=100 + draw, rate_hz=25.0, duration=8.0, sensors=sensors)
        result = OutputError(spec).fit(record, dict(zip(spec.parameter_names, truth))).result_
        assert result.converged
        p = result.n_aero
        z.append((result.values[:p] - truth) / result.crb[:p])
    z = np.array(z)
    # 12 draws of 18 parameters: the RMS of 216 unit normals is 1 within about 0.05 (correlated
    # parameters widen that); bounds 1.5 times too wide give 0.67, 1.5 times too narrow 1.5.
    rms = float(np.sqrt(np.mean(z**2)))
    assert 0.8 < rms < 1.3, rms
