"""The term grammar of the interface: parse, canonical order, evaluate, effects."""
import numpy as np
import pytest

from sid.errors import ModelError
from sid.model.reference import Reference
from sid.model.terms import AeroEffect, SensorEffect, aero_variables, canonical, parse_effect, parse_term, regressor_matrix


@pytest.mark.parametrize(
    "given, expected",
    [("beta", "beta"), ("beta*alpha^2", "alpha^2*beta"), ("alpha*alpha*beta", "alpha^2*beta"),
     ("qhat*alpha", "alpha*qhat"), ("dr*beta", "beta*dr"), ("1", "1"), ("vhat*alphadot_hat", "alphadot_hat*vhat"),
     (" alpha ^2 * beta ", "alpha^2*beta"), ("abs_de*alpha", "alpha*abs_de"), ("abs_de*de", "de*abs_de")],
)
def test_canonical_order(given, expected):
    assert canonical(given) == expected


def test_unknown_variable_suggests_the_nearest():
    with pytest.raises(ModelError, match="unknown variable 'alfa'.*did you mean 'alpha'"):
        parse_term("alfa^2*beta")
    with pytest.raises(ModelError, match="did you mean 'qhat'"):
        parse_term("qhta")


@pytest.mark.parametrize("bad", ["", "alpha^0", "alpha^-1", "alpha+beta", "alpha^x"])
def test_malformed_terms(bad):
    with pytest.raises(ModelError):
        parse_term(bad)


def test_evaluate_and_regressor_matrix():
    v = {"alpha": np.array([0.1, 0.2]), "beta": np.array([0.5, -1.0])}
    np.testing.assert_allclose(parse_term("alpha^2*beta").evaluate(v), [0.005, -0.04])
    X = regressor_matrix([parse_term("1"), parse_term("beta"), parse_term("alpha*beta")], v)
    np.testing.assert_allclose(X, [[1.0, 0.5, 0.05], [1.0, -1.0, -0.2]])
    assert X.shape == (2, 3)


def test_nondimensional_rates():
    v = aero_variables(alpha=0.1, beta=0.0, p=0.2, q=0.1, r=-0.1, V=100.0, de=0.0, da=0.0, dr=0.0,
                       b=10.0, cbar=2.0, reference=Reference(V=50.0), alphadot=0.5)
    assert v["phat"] == pytest.approx(0.2 * 10.0 / 200.0)
    assert v["qhat"] == pytest.approx(0.1 * 2.0 / 200.0)
    assert v["rhat"] == pytest.approx(-0.1 * 10.0 / 200.0)
    assert v["alphadot_hat"] == pytest.approx(0.5 * 2.0 / 200.0)
    assert v["vhat"] == pytest.approx(2.0)
    by_reference = aero_variables(alpha=0.1, beta=0.0, p=0.2, q=0.1, r=-0.1, V=100.0, de=0.0, da=0.0, dr=0.0,
                                  b=10.0, cbar=2.0, reference=Reference(V=50.0), alphadot=0.5, rate_speed=50.0)
    assert by_reference["qhat"] == pytest.approx(0.1 * 2.0 / 100.0)
    assert by_reference["alphadot_hat"] == pytest.approx(0.5 * 2.0 / 100.0)
    assert by_reference["vhat"] == pytest.approx(2.0)


def test_effects():
    assert parse_effect("Cl: alpha^2*beta") == AeroEffect("Cl", parse_term("alpha^2*beta"))
    assert parse_effect("Cl:beta*alpha^2").name == "Cl: alpha^2*beta"
    assert parse_effect("bias(alpha)") == SensorEffect("bias", "alpha")
    assert parse_effect("delay( da )").name == "delay(da)"
    with pytest.raises(ModelError, match="did you mean 'Cl'"):
        parse_effect("Cll: beta")
    with pytest.raises(ModelError, match="unknown kind 'offset'"):
        parse_effect("offset(alpha)")


def test_terms_of_degree_two_or_more_expand_about_the_reference():
    # Hall, Gupta and Tyler's Eq. (1): alpha*da is (alpha - alpha_ref)*da; alpha and da alone are unchanged.
    v = aero_variables(alpha=np.array([0.20, 0.25]), beta=np.array([0.01, -0.02]), p=0.0, q=0.0, r=0.0, V=100.0,
                       de=0.0, da=np.array([0.1, -0.1]), dr=0.0, b=10.0, cbar=2.0,
                       reference=Reference(alpha=0.2, beta=0.01, V=100.0))
    X = regressor_matrix([parse_term(t) for t in ("alpha", "beta", "da", "alpha*da", "alpha^2", "alpha*beta", "beta^3")], v)
    np.testing.assert_allclose(X[:, :3], [[0.20, 0.01, 0.1], [0.25, -0.02, -0.1]])
    np.testing.assert_allclose(X[:, 3:], [[0.0, 0.0, 0.0, 0.0], [-0.005, 0.0025, -0.0015, -2.7e-5]], atol=1e-15)


def test_a_surfaces_absolute_deflection_is_a_variable_with_its_corner_at_zero():
    # The linear spline at zero deflection: de and abs_de together give a slope on each side of zero.
    de = np.array([-0.05, -0.01, 0.0, 0.02])
    v = aero_variables(alpha=0.3, beta=0.0, p=0.0, q=0.0, r=0.0, V=100.0, de=de, da=-de, dr=0.0, b=10.0, cbar=2.0,
                       reference=Reference(alpha=0.2, V=100.0))
    X = regressor_matrix([parse_term(t) for t in ("abs_de", "abs_da", "abs_dr", "alpha*abs_de")], v)
    np.testing.assert_allclose(X, np.column_stack([np.abs(de), np.abs(de), np.zeros(4), 0.1 * np.abs(de)]), atol=1e-15)
    slopes = np.diff(np.array([0.08, -0.0875]) @ regressor_matrix([parse_term("de"), parse_term("abs_de")], v).T) / np.diff(de)
    np.testing.assert_allclose(slopes, [0.08 + 0.0875, 0.08 + 0.0875, 0.08 - 0.0875])
