"""sid.identify: structure determination then maximum likelihood, on the known polynomial truth."""
import pytest

import sid
from sid.errors import ConfigError
from tests.known_truth import LATERAL_MODEL, VALUES, fly, model_spec

# The declared lateral model with two candidates the truth lacks: the structure step must leave them out.
MODEL = LATERAL_MODEL.replace('terms = ["beta", "phat", "rhat", "da", "dr"]',
                              'terms = ["beta", "phat", "rhat", "da", "dr"]\ncandidates = ["beta^2", "alpha*da"]')


@pytest.fixture(scope="module")
def identified():
    return sid.identify(fly(seed=11, rate_hz=25.0), model_spec(MODEL))


def test_identification_holds_both_steps_and_recovers_the_truth(identified):
    structure, estimate = identified.structure, identified.estimate
    assert identified.method == "output-error" and identified.converged
    assert set(structure.steps["Cn"].selected) == {"1", "beta", "phat", "rhat", "da", "dr"}
    assert estimate.spec.parameter_names == structure.spec.parameter_names
    for name in structure.spec.parameter_names:
        i = estimate.names.index(name)
        assert abs(estimate.values[i] - VALUES.get(name, 0.0)) < 3.0 * estimate.crb[i], name
    assert identified.reference == estimate.reference == structure.reference
    assert identified.parameters == estimate.parameters
    assert [p.kind for p in identified.parameters] == ["aero"] * estimate.n_aero + ["x0"] * 4
    assert identified.to_json() == estimate.to_json()
    assert repr(identified).startswith("<Identification: output-error estimate of model 'lateral'")


def test_unknown_method_and_misplaced_initial_states_are_refused():
    record, spec = fly(seed=11, rate_hz=25.0, duration=2.0), model_spec(MODEL)
    with pytest.raises(ConfigError, match="method 'least-squares' is unknown"):
        sid.identify(record, spec, method="least-squares")
    with pytest.raises(ConfigError, match="output error only"):
        sid.identify(record, spec, method="filter-error", initial_states=[{"beta": 0.0}])
