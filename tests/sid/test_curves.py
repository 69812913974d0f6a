"""Coefficient curves against alpha: the polynomial of a term group and its band from the covariance."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from sid.estimation.curves import coefficient_curves
from sid.model.spec import ModelSpec
from sid.model.reference import Reference

REFERENCE = 0.1  # rad: terms of degree two or more expand about it (Eq. (1))


def _estimate(values, covariance):
    spec = ModelSpec.from_dict({"model": {"name": "m", "states": ["alpha", "q"], "outputs": ["alpha", "q"]},
                                "coefficients": {"Cm": {"terms": ["alpha", "alpha^2", "qhat", "alpha*qhat"]}}})
    return SimpleNamespace(spec=spec, names=tuple(spec.parameter_names), values=np.asarray(values),
                           information=SimpleNamespace(covariance=np.asarray(covariance)),
                           reference=Reference(alpha=REFERENCE))


def test_curves_are_the_groups_polynomials_with_the_propagated_variance():
    rng = np.random.default_rng(3)
    estimate = _estimate(rng.normal(size=5), (lambda a: a @ a.T)(rng.normal(size=(5, 5))))
    names = list(estimate.names)
    curves = {c.rest.name: c for c in coefficient_curves(estimate, (0.0, 0.4), points=9)}
    assert set(curves) == {"1", "qhat"}  # the static group and the one that multiplies qhat
    static, damping = curves["1"], curves["qhat"]
    assert static.static and not damping.static and static.coefficient == "Cm"
    for k, a in enumerate(static.alpha):
        index = [names.index(n) for n in ("Cm: 1", "Cm: alpha", "Cm: alpha^2")]
        basis = np.array([1.0, a, (a - REFERENCE) ** 2])
        assert math.isclose(static.value[k], basis @ estimate.values[index], rel_tol=1e-12, abs_tol=1e-12)
        P = estimate.information.covariance[np.ix_(index, index)]
        assert math.isclose(static.std[k], math.sqrt(basis @ P @ basis), rel_tol=1e-10)
        index = [names.index(n) for n in ("Cm: qhat", "Cm: alpha*qhat")]
        basis = np.array([1.0, a - REFERENCE])
        assert math.isclose(damping.value[k], basis @ estimate.values[index], rel_tol=1e-12, abs_tol=1e-12)
        P = estimate.information.covariance[np.ix_(index, index)]
        assert math.isclose(damping.std[k], math.sqrt(basis @ P @ basis), rel_tol=1e-10)


def test_a_range_narrower_than_half_a_degree_is_widened_about_its_middle():
    estimate = _estimate(np.ones(5), np.eye(5))
    (curve, *_) = coefficient_curves(estimate, (0.1, 0.1), points=5)
    assert np.isclose(curve.alpha[-1] - curve.alpha[0], math.radians(0.5))
    assert np.isclose(curve.alpha.mean(), 0.1)
