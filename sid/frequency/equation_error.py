"""Equation error in the frequency domain: stepwise regression of the transformed coefficients.

Morelli's frequency-domain equation error: the coefficient each record implies
(:func:`sid.structure.equation_error.measured_coefficients`) and the regressors of the model's linear part
(the terms of degree one, which about the reference point keep their meaning whatever it is) are
taken as deviations from their record means and transformed on the band's frequencies
(:mod:`sid.frequency.fourier`). ``C~ = X~ theta`` is complex; least squares on its real and
imaginary parts stacked is ``theta = Re(X~^H X~)^-1 Re(X~^H C~)``, so the project's stepwise
regression (:func:`sid.structure.stepwise.stepwise`) runs on the stacked rows unchanged, with the partial
F-ratios, history and standard errors ``s^2 [(X^T X)^-1]_ii`` it gives in the time domain. The
constant terms lie at zero frequency, outside every band: each is the mean equation error at the
estimate, ``C0 = mean(C - X theta)`` over all samples, with its standard error from the
time-domain residual variance and the slopes' covariance.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from sid.display import Summarised
from sid.structure.equation_error import measured_coefficients, record_variables
from sid.errors import ModelError
from sid.frequency.fourier import Band, checked_band, fourier
from sid.model.spec import ModelSpec
from sid.data.record import FlightRecord
from sid.structure.stepwise import StepwiseResult, stepwise
from sid.structure.determine import StructureResult
from sid.model.terms import CONSTANT, Term, regressor_matrix

CONTROLS = ("de", "da", "dr")


def linear_terms(terms: Sequence[Term]) -> tuple[Term, ...]:
    """The terms of degree one: the linear part about the reference point."""
    return tuple(t for t in terms if t.degree == 1)


def model_inputs(spec: ModelSpec) -> list[str]:
    """The control surfaces the model's terms use, whose spectra set the band (all three if none)."""
    used = {v for c in spec.coefficients.values() for t in c.terms + c.candidates for v in t.variables}
    return [ch for ch in CONTROLS if ch in used] or list(CONTROLS)


@dataclasses.dataclass(frozen=True, repr=False)
class FrequencyStructure(Summarised):
    """Structure determination in the frequency domain.

    Attributes
    ----------
    structure : the selected model and its estimates, as the time domain's :class:`~sid.structure.determine.StructureResult`.
    band : the frequencies used.
    records : the records fitted.
    excluded : coefficient -> terms of degree two or more left out (not part of the linear model).
    """

    structure: StructureResult
    band: Band
    records: Sequence[FlightRecord]
    excluded: Mapping[str, tuple[str, ...]]

    def to_json(self) -> dict[str, Any]:
        return {
            "domain": "frequency",
            "coefficients": self.structure.coefficients_json(),
            "history": self.structure.history_json(),
            "band": self.band.to_json(self.records),
            "reference": self.structure.reference.to_json(),
            "excluded_terms": {c: list(t) for c, t in self.excluded.items() if t},
            "constants": "mean equation error at the record means (zero frequency lies outside the band)",
        }

    def summary(self) -> str:
        lines = [f"frequency-domain equation error over {self.band.describe(self.records)}"]
        for coef, terms in self.excluded.items():
            if terms:
                lines.append(f"  {coef}: left out of the linear model: {', '.join(terms)}")
        return "\n".join(lines) + "\n\n" + self.structure.summary()


def _series(records: Sequence[FlightRecord], spec: ModelSpec) -> list[tuple[dict[str, np.ndarray], dict[str, np.ndarray]]]:
    reference = spec.reference_for(records)
    return [(record_variables(r, reference, rate_speed=spec.rate_speed_for(reference.V)), measured_coefficients(r, spec.coefficients))
            for r in records]


def frequency_regression(records: FlightRecord | Sequence[FlightRecord], spec: ModelSpec, *, band: Band | None = None,
                         confidence: float = 0.95, criterion: str = "none", multiplicity: str = "sidak") -> FrequencyStructure:
    """Stepwise regression of every coefficient of ``spec``'s linear part in the frequency domain.

    ``band`` defaults to the band the records' control inputs excite and their states respond in
    (:func:`~sid.frequency.fourier.excited_band`);
    the other options are :func:`sid.structure.determine.determine_structure`'s.
    """
    records = [records] if isinstance(records, FlightRecord) else list(records)
    band = checked_band(records, model_inputs(spec), band, spec.states)
    series = _series(records, spec)
    steps: dict[str, StepwiseResult] = {}
    chosen, excluded = {}, {}
    for name, coef in spec.coefficients.items():
        pool = linear_terms(coef.terms[1:] + coef.candidates)
        forced = linear_terms(coef.terms[1:])
        excluded[name] = tuple(t.name for t in coef.terms[1:] + coef.candidates if t.degree > 1)
        if not pool:
            raise ModelError(f"{spec.source}, coefficient {name}: no term of degree one to estimate in the frequency domain")
        rows_X, rows_y = [], []
        for record, (variables, measured) in zip(records, series):
            X = regressor_matrix(pool, variables)
            Xf = fourier(X - X.mean(axis=0), record.dt, band.omega(record))
            yf = fourier(measured[name] - measured[name].mean(), record.dt, band.omega(record))
            rows_X += [Xf.real, Xf.imag]
            rows_y += [yf.real, yf.imag]
        try:
            steps[name] = stepwise(np.vstack(rows_X), np.concatenate(rows_y), [t.name for t in pool],
                                   forced=[t.name for t in forced], confidence=confidence, criterion=criterion,
                                   multiplicity=multiplicity)
        except ModelError as err:
            raise ModelError(f"{', '.join(r.source for r in records)}, coefficient {name} (frequency domain): {err}") from None
        selected = set(steps[name].selected)
        chosen[name] = [t for t in pool if t.name in selected]
    selected_spec = spec.with_terms(chosen)
    start, std = [], []
    for name, coef in selected_spec.coefficients.items():
        fit = steps[name].fit
        index = {n: i for i, n in enumerate(fit.names)}
        slopes = np.array([fit.theta[index[t.name]] for t in coef.terms[1:]])
        cov = fit.cov[np.ix_([index[t.name] for t in coef.terms[1:]], [index[t.name] for t in coef.terms[1:]])]
        value, sd = constant_at_means(records, series, name, coef.terms[1:], slopes, cov)
        start += [value] + list(slopes)
        std += [sd] + list(np.sqrt(np.diag(cov)))
    structure = StructureResult(selected_spec, steps, np.array(start), np.array(std), spec.reference_for(records))
    return FrequencyStructure(structure, band, records, excluded)


def constant_at_means(records: Sequence[FlightRecord], series, coefficient: str, terms: Sequence[Term], slopes: np.ndarray,
                      covariance: np.ndarray) -> tuple[float, float]:
    """The constant term of ``coefficient`` given the ``slopes`` of ``terms`` (covariance ``covariance``):
    the mean equation error over all samples, and its standard error (residual variance over the
    samples, plus the slopes' share through the regressors' means)."""
    X = np.vstack([regressor_matrix(list(terms), v) if terms else np.zeros((r.n, 0)) for r, (v, _) in zip(records, series)])
    y = np.concatenate([m[coefficient] for _, m in series])
    e = y - X @ slopes
    value = float(np.mean(e))
    means = X.mean(axis=0)
    variance = float(np.var(e)) / len(e) + float(means @ covariance @ means)
    return value, float(np.sqrt(variance))


def constants(records: Sequence[FlightRecord], spec: ModelSpec, values: Mapping[str, float],
              covariance: Mapping[str, Mapping[str, float]],
              variables: Sequence[Mapping[str, np.ndarray]] | None = None) -> dict[str, tuple[float, float]]:
    """``"COEF: 1"`` -> (value, std) of every coefficient's constant for the slopes ``values`` (by
    parameter name) with ``covariance`` (by name, the slopes of each coefficient), as
    :func:`frequency_regression` finds them; ``variables``, each record's base variables about
    ``spec``'s reference point where the caller has them already."""
    series = (_series(records, spec) if variables is None
              else [(v, measured_coefficients(r, spec.coefficients)) for r, v in zip(records, variables)])
    out = {}
    for name, coef in spec.coefficients.items():
        terms = [t for t in coef.terms if t != CONSTANT]
        names = [f"{name}: {t.name}" for t in terms]
        slopes = np.array([values[n] for n in names])
        cov = np.array([[covariance[a][b] for b in names] for a in names]).reshape(len(names), len(names))
        out[f"{name}: {CONSTANT.name}"] = constant_at_means(records, series, name, terms, slopes, cov)
    return out
