"""A full polynomial aircraft with known coefficients, and records flown on it, for known-truth tests."""
from __future__ import annotations

import numpy as np

from sid.flight.condition import Condition
from sid.model.spec import ModelSpec
from sid.flight.sensors import SensorModel
from sid.model.terms import parse_effect
from sid.truth.polynomial import PolynomialTruth
from sid.truth.tables import FIGHTER

TRUTH_MODEL = """
[model]
name = "known-truth"
states = ["V", "alpha", "beta", "p", "q", "r", "phi", "theta"]
outputs = ["V", "alpha", "beta", "p", "q", "r", "phi", "theta", "ax", "ay", "az"]
[coefficients.CX]
terms = ["alpha", "alpha^2", "de"]
[coefficients.CY]
terms = ["beta", "rhat", "da", "dr"]
[coefficients.CZ]
terms = ["alpha", "qhat", "de"]
[coefficients.Cl]
terms = ["beta", "alpha*beta", "phat", "rhat", "da", "dr"]
[coefficients.Cm]
terms = ["alpha", "qhat", "de"]
[coefficients.Cn]
terms = ["beta", "phat", "rhat", "da", "dr"]
"""

VALUES = {
    "CX: 1": -0.02, "CX: alpha": 0.15, "CX: alpha^2": 1.5, "CX: de": -0.02,
    "CY: beta": -0.95, "CY: rhat": 0.5, "CY: da": 0.02, "CY: dr": 0.09,
    "CZ: 1": -0.10, "CZ: alpha": -3.8, "CZ: qhat": -6.0, "CZ: de": -0.6,
    "Cl: beta": -0.08, "Cl: alpha*beta": -0.20, "Cl: phat": -0.40, "Cl: rhat": 0.10, "Cl: da": 0.075, "Cl: dr": 0.012,
    "Cm: 1": 0.01, "Cm: alpha": -0.55, "Cm: qhat": -6.5, "Cm: de": -0.95,
    "Cn: beta": 0.09, "Cn: phat": -0.05, "Cn: rhat": -0.36, "Cn: da": -0.01, "Cn: dr": -0.055,
}


def local_derivative(coefficient: str, variable: str, alpha: float) -> float:
    """The known truth's derivative of ``coefficient`` in ``variable`` at the angle of attack ``alpha``
    (rad): its value of degree one plus the share of its ``alpha*variable`` and ``alpha^2`` terms there."""
    value = VALUES.get(f"{coefficient}: {variable}", 0.0) + VALUES.get(f"{coefficient}: alpha*{variable}", 0.0) * alpha
    return value + (2.0 * VALUES.get(f"{coefficient}: alpha^2", 0.0) * alpha if variable == "alpha" else 0.0)


LATERAL_MODEL = """
[model]
name = "lateral"
states = ["beta", "p", "r", "phi"]
reference = {alpha = 0.0, beta = 0.0}
outputs = ["beta", "p", "r", "phi", "ay"]
fit_initial_state = true
[coefficients.CY]
terms = ["beta", "rhat", "da", "dr"]
[coefficients.Cl]
terms = ["beta", "alpha*beta", "phat", "rhat", "da", "dr"]
[coefficients.Cn]
terms = ["beta", "phat", "rhat", "da", "dr"]
"""
"""The truth's lateral-directional terms, with the other states read from the record, expanded
about the truth's own reference point (zero), so that their values are :data:`VALUES`."""

LONGITUDINAL_MODEL = """
[model]
name = "longitudinal"
states = ["V", "alpha", "q", "theta"]
reference = {alpha = 0.0, beta = 0.0}
outputs = ["V", "alpha", "q", "theta", "ax", "az"]
fit_initial_state = true
[coefficients.CX]
terms = ["alpha", "alpha^2", "de"]
[coefficients.CZ]
terms = ["alpha", "qhat", "de"]
[coefficients.Cm]
terms = ["alpha", "qhat", "de"]
"""
"""The truth's longitudinal terms, with the other states read from the record, about the truth's reference (zero)."""

LINEAR_LONGITUDINAL = """
[model]
name = "linear longitudinal"
states = ["V", "alpha", "q", "theta"]
outputs = ["V", "alpha", "q", "theta", "ax", "az"]
fit_initial_state = true
[coefficients.CX]
terms = ["alpha", "qhat", "de"]
[coefficients.CZ]
terms = ["alpha", "qhat", "de"]
[coefficients.Cm]
terms = ["alpha", "qhat", "de"]
"""

LINEAR_LATERAL = """
[model]
name = "linear lateral"
states = ["beta", "p", "r", "phi"]
outputs = ["beta", "p", "r", "phi", "ay"]
fit_initial_state = true
[coefficients.CY]
terms = ["beta", "phat", "rhat", "da", "dr"]
[coefficients.Cl]
terms = ["beta", "phat", "rhat", "da", "dr"]
[coefficients.Cn]
terms = ["beta", "phat", "rhat", "da", "dr"]
"""
"""Linear models of a third-party aircraft (the JSBSim F-16): each coefficient's derivatives in
alpha (beta), the rate and the controls, the initial state fitted."""


def model_spec(text: str) -> ModelSpec:
    """A model file's text as a :class:`ModelSpec`."""
    import tomllib

    return ModelSpec.from_dict(tomllib.loads(text), source="<test>")


def truth_spec() -> ModelSpec:
    import tomllib

    return ModelSpec.from_dict(tomllib.loads(TRUTH_MODEL), source="<known truth>")


def polynomial_truth() -> PolynomialTruth:
    return PolynomialTruth(truth_spec(), VALUES, FIGHTER)


def multistep(t: np.ndarray, pattern, start: float, unit: float, amplitude: float) -> np.ndarray:
    """Alternating steps of widths ``pattern`` times ``unit`` s from ``start`` s, ``amplitude`` rad, first positive."""
    u = np.zeros_like(t)
    for k, width in enumerate(pattern):
        u[(t >= start) & (t < start + width * unit)] = (-1.0) ** k * amplitude
        start += width * unit
    return u


def maneuver(t: np.ndarray, scale: float = 1.0) -> dict[str, np.ndarray]:
    """A coupled input: elevator 3-2-1-1, aileron doublet, rudder doublet (rad, deviations)."""
    return {
        "t": t,
        "de": multistep(t, [3, 2, 1, 1], 0.5, 0.5, np.radians(2.0) * scale),
        "da": multistep(t, [1, 1], 4.5, 0.8, np.radians(5.0) * scale),
        "dr": multistep(t, [1, 1], 7.0, 0.9, np.radians(4.0) * scale),
    }


# Maneuvers of the diagnosis tests, each making its missing effect observable (tests/sid/test_diagnosis.py).
DT = 0.04
T = np.arange(0.0, 10.0 + 1e-9, DT)


def lateral_inputs(de: float = 0.0, dr: float = 6.0, da: float = 5.0, t: np.ndarray = T) -> dict[str, np.ndarray]:
    """Elevator 3-2-1-1 during a long rudder doublet, then an aileron doublet (amplitudes in deg)."""
    return {"t": t, "de": multistep(t, [3, 2, 1, 1], 0.5, 0.7, np.radians(de)), "dr": multistep(t, [1, 1], 1.0, 2.0, np.radians(dr)),
            "da": multistep(t, [1, 1], 6.0, 0.8, np.radians(da))}


def longitudinal_inputs(de: float = 3.0, t: np.ndarray = T) -> dict[str, np.ndarray]:
    """An elevator 3-2-1-1 of ``de`` deg."""
    return {"t": t, "de": multistep(t, [3, 2, 1, 1], 1.0, 0.6, np.radians(de))}


def banked_pitch_inputs() -> dict[str, np.ndarray]:
    """A roll to about 50 deg of bank held while the elevator pulses."""
    t = np.arange(0.0, 12.0 + 1e-9, DT)
    return {"t": t, "da": multistep(t, [1, 1, 1], 0.5, 1.5, np.radians(8.0)), "de": multistep(t, [1] * 6, 4.0, 1.0, np.radians(3.0))}


def fly_inputs(inputs: dict[str, np.ndarray], alpha_deg: float, *, extra: dict[str, float] | None = None,
               sensors: SensorModel | None = None, seed: int = 1):
    """A record of ``inputs`` flown on the known truth trimmed at ``alpha_deg`` at 4572 m, with ``extra``
    terms the truth has and the models lack (``{"COEF: TERM": value}``)."""
    truth_model, values = truth_spec(), dict(VALUES)
    for name, value in (extra or {}).items():
        truth_model = truth_model.with_effect(parse_effect(name))
        values[name] = value
    truth = PolynomialTruth(truth_model, values, FIGHTER)
    trim = truth.trim(Condition(4572.0, alpha_rad=np.radians(alpha_deg)))
    return truth.fly(inputs, trim, sensors=sensors, seed=seed)


def fly(seed: int = 0, duration: float = 12.0, rate_hz: float = 50.0, sensors: SensorModel | None = None,
        alpha_deg: float = 6.0, **kwargs):
    truth = polynomial_truth()
    trim = truth.trim(Condition(4572.0, alpha_rad=np.radians(alpha_deg)))
    t = np.arange(0.0, duration + 1e-9, 1.0 / rate_hz)
    return truth.fly(maneuver(t), trim, sensors=sensors, seed=seed, **kwargs)


FIGHTER_LATERAL_DERIVATIVES = {
    "CY: beta": lambda a: -1.0 + 0.3 * a,
    "CY: phat": lambda a: 0.1 - 0.4 * a,
    "CY: rhat": lambda a: 0.5 + 0.0 * a,
    "CY: dr": lambda a: 0.09 * np.cos(a),
    "Cl: rhat": lambda a: 0.06 + 0.45 * a,
    "Cl: dr": lambda a: 0.012 + 0.01 * a,
    "Cn: beta": lambda a: 0.10 - 0.45 * a**2,
    "Cn: phat": lambda a: -0.03 - 0.25 * a,
    "Cn: rhat": lambda a: -0.35 - 0.1 * a,
    "Cn: da": lambda a: -0.005 - 0.05 * a,
    "Cn: dr": lambda a: -0.055 * np.cos(a),
}
"""The table aircraft's lateral derivatives at zero sideslip and deflection, as functions of alpha
(rad), written from the documented functions of :mod:`sid.truth.tables` (not from its code): the
ones that do not involve its stall separation, so they hold at every alpha; polynomials in alpha but
for two cosines."""
