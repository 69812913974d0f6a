"""Parameter identities: the layout's objects, their display names, and per-record quantities found by them."""
import numpy as np
import pytest

from sid.diagnosis.tracing import _prediction_variance
from sid.estimation.output_error import OutputError
from sid.estimation.parameters import ParameterId, per_record
from sid.flight.sensors import DEFAULT_NOISE, SensorModel
from tests.known_truth import LATERAL_MODEL, VALUES, fly, model_spec

BIASES = {"ay": (0.08, -0.05)}
"""Per-record accelerometer offsets (m/s^2), several times the sensor's noise and of opposite signs."""


def test_display_names_are_the_json_keys():
    assert str(ParameterId("aero", "Cm: alpha")) == "Cm: alpha"
    assert str(ParameterId("x0", "q", 1)) == "x0[q] #2"
    assert str(ParameterId("bias", "ay")) == "bias(ay)"
    assert str(ParameterId("process_noise", "beta")) == "process_noise[beta]"
    assert [str(p) for p in per_record("bias", ["ay", "p"], 2)] == ["bias(ay) #1", "bias(p) #1", "bias(ay) #2", "bias(p) #2"]
    assert [p.record for p in per_record("x0", ["q"], 1)] == [None]
    assert ParameterId("x0", "q").of_record(3) and not ParameterId("x0", "q", 0).of_record(1)


@pytest.fixture(scope="module")
def two_biased():
    spec = model_spec(LATERAL_MODEL.replace("fit_initial_state = true", 'fit_initial_state = true\noutput_bias = ["ay"]'))
    records = [fly(seed=seed, rate_hz=25.0, sensors=SensorModel(noise=dict(DEFAULT_NOISE), bias={"ay": bias}))
               for seed, bias in zip((21, 22), BIASES["ay"])]
    start = {n: VALUES.get(n, 0.0) for n in spec.parameter_names}
    return records, OutputError(spec).fit(records, start).result_


def test_per_record_quantities_are_found_by_identity(two_biased):
    records, result = two_biased
    ay = result.spec.outputs.index("ay")
    assert [p.kind for p in result.parameters[result.n_aero:]] == ["x0"] * 8 + ["bias"] * 2
    for k, bias in enumerate(BIASES["ay"]):
        i = result.names.index(f"bias(ay) #{k + 1}")
        assert result.output_biases(k)[ay] == result.values[i]
        assert abs(result.values[i] - bias) < 3.0 * result.crb[i]
        x0 = result.initial_states(k, np.zeros(4))
        assert list(x0) == [result.value(f"x0[{s}] #{k + 1}") for s in result.spec.states]
    assert result.output_biases(None)[ay] == pytest.approx(np.mean([result.output_biases(k)[ay] for k in (0, 1)]))


def test_held_out_prediction_of_several_records_carries_each_records_bias(two_biased):
    # Predicting the fitted records with each record's own bias leaves the noise (about R); with the
    # biases dropped, ay's variance would gain the mean squared offset, (0.08^2 + 0.05^2) / 2, almost
    # twice the noise variance 0.05^2.
    records, result = two_biased
    ay = result.spec.outputs.index("ay")
    variance = _prediction_variance(result, records, [0, 1])
    assert variance[ay] < 1.5 * result.R[ay]
