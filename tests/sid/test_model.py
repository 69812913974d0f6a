"""The identification model file (TOML) of the interface."""
import numpy as np
import pytest

from sid.errors import ModelError
from sid.model.spec import ModelSpec
from sid.model.reference import Reference

LATERAL = """
[model]
name = "lateral"
states = ["beta", "p", "r", "phi"]
outputs = ["beta", "p", "r", "phi", "ay"]

[coefficients.CY]
terms = ["beta", "dr"]
candidates = ["alpha*beta", "beta^3", "phat", "rhat", "da"]

[coefficients.Cl]
terms = ["beta", "phat", "rhat", "da"]
candidates = ["alpha*beta", "alpha^2*beta", "dr", "alpha*da"]
"""


def _spec(text, tmp_path):
    path = tmp_path / "m.toml"
    path.write_text(text)
    return ModelSpec.read(path)


def test_interface_example_reads(tmp_path):
    spec = _spec(LATERAL, tmp_path)
    assert spec.states == ("beta", "p", "r", "phi")
    assert spec.parameter_names == ["CY: 1", "CY: beta", "CY: dr", "Cl: 1", "Cl: beta", "Cl: phat", "Cl: rhat", "Cl: da"]
    assert [c.name for c in spec.coefficients["Cl"].candidates] == ["alpha*beta", "alpha^2*beta", "dr", "alpha*da"]
    assert spec.reference_V is None and not spec.fit_initial_state


def test_optional_keys(tmp_path):
    text = LATERAL.replace('name = "lateral"', 'name = "lateral"\nreference = {V = 104.67}\nfit_initial_state = true\noutput_bias = ["ay"]')
    spec = _spec(text, tmp_path)
    assert spec.reference_V == 104.67 and spec.fit_initial_state and spec.output_bias == ("ay",)


def test_rates_may_divide_by_the_reference_speed(tmp_path):
    assert _spec(LATERAL, tmp_path).rate_speed == "airspeed"
    text = LATERAL.replace('name = "lateral"', 'name = "lateral"\nreference = {V = 104.67}\nrate_speed = "reference"')
    assert _spec(text, tmp_path).rate_speed == "reference"
    with pytest.raises(ModelError, match=r"m\.toml: \[model\] rate_speed must be one of airspeed, reference, got 'V0'"):
        _spec(text.replace('"reference"\n', '"V0"\n', 1), tmp_path)


@pytest.mark.parametrize(
    "change, message",
    [(('"phi"]\noutputs', '"phy"]\noutputs'), "unknown state 'phy'"),
     (('terms = ["beta", "dr"]', 'terms = ["beta", "dr", "beta"]'), "repeats"),
     (('candidates = ["alpha*beta", "beta^3"', 'candidates = ["beta", "beta^3"'), "both as a term and as a candidate"),
     (("[coefficients.Cl]", "[coefficients.Cll]"), "unknown coefficient 'Cll'"),
     (('"alpha^2*beta"', '"alfa^2*beta"'), r"\[coefficients.Cl\] candidates.*did you mean 'alpha'")],
)
def test_errors_name_the_key(tmp_path, change, message):
    with pytest.raises(ModelError, match=message):
        _spec(LATERAL.replace(*change), tmp_path)


def test_cd_cl_exclude_cx_cz(tmp_path):
    text = LATERAL + '\n[coefficients.CD]\nterms = ["alpha"]\n[coefficients.CX]\nterms = ["alpha"]\n'
    with pytest.raises(ModelError, match="either as CX/CZ"):
        _spec(text, tmp_path)


def test_with_terms_keeps_constant_first(tmp_path):
    from sid.model.terms import parse_term, AeroEffect

    spec = _spec(LATERAL, tmp_path)
    more = spec.with_effect(AeroEffect("Cl", parse_term("alpha^2*beta")))
    assert more.parameter_names[-1] == "Cl: alpha^2*beta"
    assert [t.name for t in more.coefficients["Cl"].candidates] == ["alpha*beta", "dr", "alpha*da"]
    assert more.with_effect(AeroEffect("Cl", parse_term("alpha^2*beta"))) is more


def test_candidate_pool_of_the_seed(tmp_path):
    from sid.model.candidates import polynomial_pool

    pool = [t.name for t in polynomial_pool(alpha=9, beta=2, cross=3, controls=["de"], rates=["qhat"], alpha_times=1)]
    assert pool[:3] == ["alpha", "alpha^2", "alpha^3"] and "alpha^9" in pool and "alpha^10" not in pool
    assert {"alpha*beta", "alpha^2*beta", "alpha*beta^2", "de", "alpha*de", "qhat", "alpha*qhat"} <= set(pool)
    assert len(pool) == len(set(pool)) == 9 + 2 + 3 + 4
    text = LATERAL + '\n[coefficients.Cn]\nterms = ["beta"]\npool = {beta = 5, cross = 2, controls = ["dr"]}\n'
    spec = _spec(text, tmp_path)
    names = [t.name for t in spec.coefficients["Cn"].candidates]
    assert names == ["beta^2", "beta^3", "beta^4", "beta^5", "alpha*beta", "dr"]
    with pytest.raises(ModelError, match=r"\[coefficients.Cn\].*pool has unknown key"):
        _spec(LATERAL + '\n[coefficients.Cn]\npool = {gamma = 2}\n', tmp_path)


def test_reference_point_is_read_and_completed_from_the_first_record(tmp_path):
    text = LATERAL.replace('name = "lateral"', 'name = "lateral"\nreference = {alpha = 0.21, V = 104.67}')
    spec = _spec(text, tmp_path)
    assert (spec.reference_alpha, spec.reference_beta, spec.reference_V) == (0.21, None, 104.67)
    first = {"alpha": np.full(3, 0.3), "beta": np.array([0.01, 0.02, 0.03]), "V": np.full(3, 100.0)}
    second = {"alpha": np.full(3, 0.1), "beta": np.full(3, 0.5), "V": np.full(3, 120.0)}
    assert spec.reference_for([first, second]) == Reference(alpha=0.21, beta=0.02, V=104.67)
    # Without the key: alpha and beta of the first record, V over all of them.
    assert _spec(LATERAL, tmp_path).reference_for([first, second]) == Reference(alpha=0.3, beta=0.02, V=110.0)
    assert Reference(0.21, 0.0, 104.67).to_json() == {"alpha": 0.21, "beta": 0.0, "V": 104.67}


@pytest.mark.parametrize("table, message", [
    ("{alpha = 12.0}", r"m\.toml: \[model\] reference alpha = 12.0 is beyond 90 deg; the reference angles are in rad \(write 0.2094"),
    ("{beta = -2.0}", r"reference beta = -2.0 is beyond 90 deg"),
    ('{alpha = "0.2"}', r"m\.toml: \[model\] reference alpha must be a finite number, got '0.2'"),
    ("{V = 0.0}", r"reference V must be positive, got 0.0"),
    ("{gamma = 0.1}", r"m\.toml: \[model\] reference must be a table like \{alpha = 0.21.*unknown key\(s\): gamma"),
    ("0.21", r"\[model\] reference must be a table like"),
])
def test_reference_point_errors_name_the_file_and_key(tmp_path, table, message):
    with pytest.raises(ModelError, match=message):
        _spec(LATERAL.replace('name = "lateral"', f'name = "lateral"\nreference = {table}'), tmp_path)
