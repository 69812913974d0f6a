"""A full polynomial aircraft with known coefficients, and records flown on it, for known-truth tests."""
from __future__ import annotations

import numpy as np

from sid.condition import Condition
from sid.model import ModelSpec
from sid.sensors import SensorModel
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


def truth_spec() -> ModelSpec:
    import tomllib

    return ModelSpec.from_dict(tomllib.loads(TRUTH_MODEL), source="<known truth>")


def polynomial_truth() -> PolynomialTruth:
    return PolynomialTruth(truth_spec(), VALUES, FIGHTER)


def maneuver(t: np.ndarray, scale: float = 1.0) -> dict[str, np.ndarray]:
    """A coupled input: elevator 3-2-1-1, aileron doublet, rudder doublet (rad, deviations)."""
    def steps(pattern, t0, dt, amp):
        u = np.zeros_like(t)
        start = t0
        for k, width in enumerate(pattern):
            sign = 1.0 if k % 2 == 0 else -1.0
            u[(t >= start) & (t < start + width * dt)] = sign * amp
            start += width * dt
        return u
    return {
        "t": t,
        "de": steps([3, 2, 1, 1], 0.5, 0.5, np.radians(2.0) * scale),
        "da": steps([1, 1], 4.5, 0.8, np.radians(5.0) * scale),
        "dr": steps([1, 1], 7.0, 0.9, np.radians(4.0) * scale),
    }


def fly(seed: int = 0, duration: float = 12.0, rate_hz: float = 50.0, sensors: SensorModel | None = None,
        alpha_deg: float = 6.0, **kwargs):
    truth = polynomial_truth()
    trim = truth.trim(Condition(4572.0, alpha_rad=np.radians(alpha_deg)))
    t = np.arange(0.0, duration + 1e-9, 1.0 / rate_hz)
    return truth.fly(maneuver(t), trim, sensors=sensors, seed=seed, **kwargs)
