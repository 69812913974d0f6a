"""The truth-derivative probe: a JSBSim aircraft's local aerodynamic derivatives at a trim.

The true values a local estimate is judged against. Each derivative of the six body-axis
coefficients ``CX CY CZ Cl Cm Cn`` with respect to ``alpha beta phat qhat rhat de da dr`` is a
central difference of JSBSim's own aerodynamic forces and moments (about the CG), evaluated at the
initial condition without integrating, the other variables held at the trim. A flight's coefficient
histories check the probe (:func:`flight_agreement`): near the trim the linear expansion must
reproduce what the equations of motion imply.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np

from sid.display import Summarised
from sid.flight.condition import TrimPoint
from sid.structure.equation_error import measured_coefficients, record_variables
from sid.data.record import FlightRecord
from sid.model.reference import Reference
from sid.model.terms import ABSOLUTE, aero_variables, parse_term, regressor_matrix
from sid.truth.jsbsim import JSBSimTruth

COEFFICIENTS = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")
VARIABLES = ("alpha", "beta", "phat", "qhat", "rhat", "de", "da", "dr")

STEPS: Mapping[str, float] = {
    "alpha": math.radians(0.5), "beta": math.radians(0.5), "phat": 0.002, "qhat": 0.002, "rhat": 0.002,
    "de": math.radians(0.5), "da": math.radians(0.5), "dr": math.radians(0.5),
}
"""Half the central-difference span per variable (rad, or the nondimensional rate): small against
the tables' breakpoints (the F-16's alpha grid is 5 deg), large against JSBSim's round-off."""


@dataclasses.dataclass(frozen=True, repr=False)
class TruthDerivatives(Summarised):
    """Local derivatives of a truth's coefficients at a trim.

    Attributes
    ----------
    trim : the point they hold at.
    values : coefficient -> its value at the trim.
    derivatives : coefficient -> variable -> ``dC/dx`` (per rad, or per unit nondimensional rate).
    one_sided : coefficient -> variable -> (forward, backward) differences over the same steps.
    """

    trim: TrimPoint
    values: Mapping[str, float]
    derivatives: Mapping[str, Mapping[str, float]]
    one_sided: Mapping[str, Mapping[str, tuple[float, float]]] = dataclasses.field(default_factory=dict)

    def asymmetry(self, coefficient: str, variable: str) -> float:
        """|forward - backward| / max(|forward|, |backward|) of the one-sided differences: about 0
        where the coefficient is smooth at the trim, large at a table breakpoint, where the slopes
        on either side differ and no single local derivative describes the truth."""
        forward, backward = self.one_sided[coefficient][variable]
        scale = max(abs(forward), abs(backward))
        return abs(forward - backward) / scale if scale > 0.0 else 0.0

    @property
    def reference(self) -> Reference:
        s = self.trim.state
        return Reference(float(s["alpha"]), float(s["beta"]), float(s["V"]))

    def derivative(self, coefficient: str, variable: str) -> float:
        return float(self.derivatives[coefficient][variable])

    def to_json(self) -> dict[str, object]:
        """The trim's reference point, each coefficient's value and its derivatives (per rad, per unit rate)."""
        return {"reference": self.reference.to_json(), "values": {c: float(v) for c, v in self.values.items()},
                "derivatives": {c: {x: float(d) for x, d in per.items()} for c, per in self.derivatives.items()}}

    @property
    def parameters(self) -> dict[str, float]:
        """The derivatives named as a model's first-order parameters (``"CY: phat"``), the truth values
        their estimates are judged against."""
        return {f"{c}: {v}": float(d) for c, by_variable in self.derivatives.items() for v, d in by_variable.items()}

    def predict(self, variables: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The coefficients the linear expansion gives for the grammar's base variables."""
        at_trim = self._trim_variables()
        return {c: self.values[c] + sum(d * (np.asarray(variables[v]) - at_trim[v]) for v, d in self.derivatives[c].items())
                for c in COEFFICIENTS}

    def model_derivatives(self, names: Sequence[str], theta, reference: Reference, cov=None) -> dict[str, tuple[float, float]]:
        """A fitted model's local derivatives at this probe's trim, to set beside :meth:`derivative`.

        ``names`` are the model's terms (the grammar of :mod:`sid.model.terms`), ``theta`` their
        estimates, expanded about ``reference``; ``cov`` their covariance (optional). Returns
        variable -> (``dC/dx`` at the trim, its standard error; NaN without ``cov``) for each of
        :data:`VARIABLES`. A model's linear coefficient is its derivative at the reference only:
        with ``alpha^2`` in the model and the reference at the record's mean, ``theta_alpha`` is the
        slope at that mean, not at the trim; with ``alpha*de`` (a control is no deviation) the slope
        in alpha is ``theta_alpha + theta_alpha*de * de``; with ``abs_de`` the slope in de is
        ``theta_de -+ theta_abs_de`` on the trim's side of zero (a surface's step moves its absolute
        value with it). Each term's share is a central difference of its value at the trim over
        :data:`STEPS` (exact to cubic order; across zero, the secant of the two sides, as the probe's own
        difference of the truth takes there, so that the two compare like for like; a campaign's
        slope at the trim, :func:`sid.estimation.trim_values.trim_values`, takes the trim's side)."""
        terms = [parse_term(n) for n in names]
        theta = np.asarray(theta, dtype=float)
        at = self._trim_variables()
        point = aero_variables(alpha=at["alpha"], beta=at["beta"], p=0.0, q=0.0, r=0.0, V=float(self.trim.state["V"]),
                               de=at["de"], da=at["da"], dr=at["dr"], b=1.0, cbar=1.0, reference=reference)
        absolute_of = {surface: name for name, surface in ABSOLUTE.items()}

        def stepped(v, step):
            moved = {v: point[v] + step}
            if v in absolute_of:
                moved[absolute_of[v]] = np.abs(moved[v])
            return regressor_matrix(terms, {**point, **moved})

        out = {}
        for v in VARIABLES:
            g = (stepped(v, STEPS[v]) - stepped(v, -STEPS[v])) / (2.0 * STEPS[v])
            std = float(np.sqrt(g @ np.asarray(cov) @ g)) if cov is not None else math.nan
            out[v] = (float(g @ theta), std)
        return out

    def _trim_variables(self) -> dict[str, float]:
        s, c = self.trim.state, self.trim.controls
        return {"alpha": s["alpha"], "beta": s["beta"], "phat": 0.0, "qhat": 0.0, "rhat": 0.0,
                "de": c["de"], "da": c["da"], "dr": c["dr"]}

    def summary(self) -> str:
        width = max(len(v) for v in VARIABLES)
        lines = [f"truth derivatives at alpha {math.degrees(self.trim.state['alpha']):.2f} deg, "
                 f"V {self.trim.state['V']:.1f} m/s, h {self.trim.state['h']:.0f} m",
                 f"{'':<{width}}  " + "  ".join(f"{c:>9}" for c in COEFFICIENTS)]
        for v in VARIABLES:
            lines.append(f"{v:<{width}}  " + "  ".join(f"{self.derivatives[c][v]:>9.4f}" for c in COEFFICIENTS))
        return "\n".join(lines)


def probe_derivatives(truth: JSBSimTruth, trim: TrimPoint, steps: Mapping[str, float] = STEPS) -> TruthDerivatives:
    """Central differences of ``truth``'s aerodynamic coefficients at ``trim`` (see the module docstring)."""
    s, V = trim.state, float(trim.state["V"])
    half = {"phat": truth.aircraft.b, "qhat": truth.aircraft.cbar, "rhat": truth.aircraft.b}
    rate_of = {"phat": "p", "qhat": "q", "rhat": "r"}
    n = 2 * len(VARIABLES) + 1
    states = {k: np.full(n, float(s[k])) for k in ("V", "alpha", "beta", "p", "q", "r")}
    controls = {ch: np.full(n, float(trim.controls[ch])) for ch in ("de", "da", "dr")}
    for i, var in enumerate(VARIABLES):
        for j, sign in ((1 + 2 * i, 1.0), (2 + 2 * i, -1.0)):
            if var in rate_of:  # a nondimensional rate: the body rate that gives it at the trim speed
                states[rate_of[var]][j] += sign * steps[var] * 2.0 * V / half[var]
            elif var in controls:
                controls[var][j] += sign * steps[var]
            else:
                states[var][j] += sign * steps[var]
    C = truth.aero_coefficients(trim, states, controls)
    derivatives = {c: {v: float((C[c][1 + 2 * i] - C[c][2 + 2 * i]) / (2.0 * steps[v])) for i, v in enumerate(VARIABLES)}
                   for c in COEFFICIENTS}
    one_sided = {c: {v: (float((C[c][1 + 2 * i] - C[c][0]) / steps[v]), float((C[c][0] - C[c][2 + 2 * i]) / steps[v]))
                     for i, v in enumerate(VARIABLES)} for c in COEFFICIENTS}
    return TruthDerivatives(trim, {c: float(C[c][0]) for c in COEFFICIENTS}, derivatives, one_sided)


def flight_agreement(derivatives: TruthDerivatives, record: FlightRecord) -> dict[str, float]:
    """Per coefficient, the RMS of (equation-error coefficient - the probe's linear prediction)
    over the RMS variation of the equation-error coefficient along ``record`` (flown from the
    probe's trim): near 0 where the probe and the flight agree, 1 where the probe explains nothing."""
    measured = measured_coefficients(record, COEFFICIENTS)
    predicted = derivatives.predict(record_variables(record, derivatives.reference))
    return {c: float(np.sqrt(np.mean((measured[c] - predicted[c]) ** 2)) / max(np.std(measured[c]), 1e-12))
            for c in COEFFICIENTS}
