"""A truth that flies the identification model's own polynomials: for known-truth checks.

Hall, Gupta and Tyler warn that identifying the same functional form that generated the data flatters an
algorithm; this truth is for exactly the tests where that is the point (an estimator must recover
known coefficients within their bounds). Experiments that judge a design fly :mod:`sid.truth.tables`
or :mod:`sid.truth.jsbsim` instead.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from sid.model.aero import BODY_COEFFICIENTS, PolynomialAero
from sid.flight.aircraft import Aircraft
from sid.errors import ModelError
from sid.model.spec import ModelSpec
from sid.truth.own_dynamics import OwnDynamicsTruth


class PolynomialTruth(OwnDynamicsTruth):
    """Our own dynamics with a :class:`~sid.model.aero.PolynomialAero` of known values.

    Parameters
    ----------
    spec : a model declaring all six body coefficients (or CD/CL for CX/CZ).
    values : ``"COEF: TERM"`` -> value; parameters not named are zero.
    aircraft : mass, inertia and geometry.
    """

    name = "polynomial"

    def __init__(self, spec: ModelSpec, values: Mapping[str, float], aircraft: Aircraft, *, max_step: float = 0.02) -> None:
        unknown = set(values) - set(spec.parameter_names)
        if unknown:
            raise ModelError(f"{spec.source}: values given for parameters the model lacks: {', '.join(sorted(unknown))}")
        declared = set(spec.coefficients) | ({"CX"} if "CD" in spec.coefficients else set()) | ({"CZ"} if "CL" in spec.coefficients else set())
        missing = [c for c in BODY_COEFFICIENTS if c not in declared]
        if missing:
            raise ModelError(f"{spec.source}: a polynomial truth needs every coefficient; {', '.join(missing)} missing")
        theta = np.array([float(values.get(name, 0.0)) for name in spec.parameter_names])
        super().__init__(PolynomialAero(spec, theta), aircraft, max_step=max_step)
        self.values = dict(values)
