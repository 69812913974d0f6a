"""sid.identify: structure determination then maximum likelihood, on the known polynomial truth."""
import pytest

import sid
from sid.errors import ConfigError
from tests.known_truth import LATERAL_MODEL, VALUES, fly, fly_inputs, lateral_inputs, model_spec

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


def test_the_structure_step_regresses_every_record_so_a_term_only_the_second_excites_is_found():
    # Two maneuvers fitted together, as the command line offers: the aileron alone, then the rudder
    # alone, the rudder's terms offered as candidates. Regressed on the first record only (as it once
    # was) the rudder does not move, its terms are not offered, and the fit of both records without
    # them neither converges nor recovers the truth (Cn: rhat +3.7 against -0.36).
    spec = model_spec(LATERAL_MODEL.replace('terms = ["beta", "rhat", "da", "dr"]', 'terms = ["beta", "rhat", "da"]\ncandidates = ["dr"]')
                      .replace('"rhat", "da", "dr"]', '"rhat", "da"]\ncandidates = ["dr"]'))
    records = [fly_inputs(lateral_inputs(dr=0.0), 6.0, seed=3), fly_inputs(lateral_inputs(da=0.0), 6.0, seed=4)]
    identified = sid.identify(records, spec)
    assert identified.converged
    for coefficient in ("CY", "Cl", "Cn"):
        assert "dr" in identified.structure.steps[coefficient].selected, coefficient
    estimate = identified.estimate
    for name in estimate.names[:estimate.n_aero]:
        i = estimate.names.index(name)
        assert abs(estimate.values[i] - VALUES.get(name, 0.0)) < 3.0 * estimate.crb[i], name
