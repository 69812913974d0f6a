"""Residual analysis after a maximum-likelihood fit: is what is left noise, and if not, where is it?

For every fitted output the residual ``v = z - y`` (measured minus model) is tested for whiteness,
normality and spectral content; for every declared force and moment coefficient the residual is
mapped back to the coefficient the model fails to explain.

- Autocorrelation ``rho(k) = sum_t v_t v_(t+k) / sum_t v_t^2`` (biased estimate, mean removed), lags
  ``k = 1..L`` with ``L = min(20, n / 5)``. White noise keeps ``|rho(k)| < 1.96 / sqrt(n)`` for 95 %
  of the lags; :attr:`OutputResidual.outside` is the fraction that does not.
- Ljung-Box ``Q = n (n + 2) sum_k rho(k)^2 / (n - k)``, chi-square with ``L`` degrees of freedom for
  white residuals (summed over records, ``L`` per record).
- Normality: D'Agostino and Pearson's ``K^2`` of skewness and kurtosis (:func:`scipy.stats.normaltest`).
- Spectrum: Welch's power spectral density (unit^2/Hz), and the frequency of its largest peak.
- Coefficient residual ``dC = C_record - C_model``: ``C_record`` the equation-error coefficient the
  record implies (:func:`sid.structure.equation_error.measured_coefficients`: accelerometers, angular
  accelerations, mass and inertia), ``C_model`` the model's polynomial evaluated along the fitted
  trajectory (integrated states from the model, the others and the controls from the record).
  ``dC`` is the force or moment the model does not account for, per axis; its fraction
  ``rms(dC) / std(C_record)`` is :attr:`CoefficientResidual.unexplained`.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from sid.display import Summarised, json_number
from sid.data.differentiate import savgol
from sid.structure.equation_error import measured_coefficients
from sid.estimation.base import EstimationResult
from sid.errors import RecordError
from sid.estimation.record_model import RecordModel
from sid.model.spec import STATES
from sid.data.record import FlightRecord
from sid.model.terms import aero_variables, regressor_matrix

MAX_LAG = 20
"""Most autocorrelation lags tested (fewer for short records: n / 5)."""


@dataclasses.dataclass(frozen=True)
class FittedTrajectory:
    """The fitted model flown along one record.

    Attributes
    ----------
    record : the record.
    model : the :class:`~sid.estimation.record_model.RecordModel` (model bound to the record).
    aero : aerodynamic parameters, ``spec.parameter_names`` order.
    x0 : initial values of the integrated states (fitted, or the record's first sample).
    bias : ``(n_outputs,)`` fitted output biases (zero where none is estimated).
    states : ``(n, N_STATES)`` state history (:data:`sid.model.spec.STATES` order).
    variables : the grammar's base variables along the trajectory (:func:`sid.model.terms.aero_variables`).
    """

    record: FlightRecord
    model: RecordModel
    aero: np.ndarray
    x0: np.ndarray
    bias: np.ndarray
    states: np.ndarray
    variables: Mapping[str, np.ndarray]


def fitted_trajectories(result: EstimationResult, records: Sequence[FlightRecord]) -> list[FittedTrajectory]:
    """Fly the estimate of ``result`` along each of the ``records`` it was fitted to, each from its
    own estimated initial states and with its own output biases."""
    spec = result.spec
    reference = result.extras.get("reference") or spec.reference_for(records)
    aero = np.asarray(result.values[: result.n_aero], dtype=float)
    out = []
    for k, record in enumerate(records):
        model = RecordModel(record, spec, reference=reference)
        x0 = result.initial_states(k, model.x0)
        bias = result.output_biases(k)
        states = model.fly(aero, x0).states[0]
        out.append(FittedTrajectory(record, model, aero, x0, bias, states, _variables(states, model, record)))
    return out


def _variables(states: np.ndarray, model: RecordModel, record: FlightRecord) -> dict[str, np.ndarray]:
    s = {name: states[:, i] for i, name in enumerate(STATES)}
    # The model's alpha is smooth when integrated; when read from the record the smoother matters.
    alphadot = savgol(s["alpha"], record.dt).derivative
    ac = record.aircraft
    return aero_variables(alpha=s["alpha"], beta=s["beta"], p=s["p"], q=s["q"], r=s["r"], V=s["V"],
                          de=model.controls["de"], da=model.controls["da"], dr=model.controls["dr"],
                          b=ac.b, cbar=ac.cbar, reference=model.reference, alphadot=alphadot,
                          rate_speed=model.spec.rate_speed_for(model.reference.V))


def autocorrelation(v: np.ndarray, max_lag: int) -> np.ndarray:
    """Biased autocorrelation ``rho(0..max_lag)`` of each column of ``v`` (``(n,)`` or ``(n, m)``), mean removed."""
    v = np.asarray(v, dtype=float)
    x = (v - v.mean(axis=0)).reshape(v.shape[0], -1)
    n = x.shape[0]
    size = 1 << int(np.ceil(np.log2(2 * n)))
    spectrum = np.fft.rfft(x, n=size, axis=0)
    acov = np.fft.irfft(np.abs(spectrum) ** 2, n=size, axis=0)[: max_lag + 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = np.where(acov[:1] > 0.0, acov / acov[:1], 0.0)
    return rho[:, 0] if v.ndim == 1 else rho


def ljung_box(v: np.ndarray, max_lag: int) -> tuple[float, float]:
    """Ljung-Box ``Q`` over lags ``1..max_lag`` of the series ``v`` and its p-value (chi-square, ``max_lag`` dof)."""
    import scipy.stats  # here, not at the top: it costs a second of every command that only reads results

    n = len(v)
    rho = autocorrelation(v, max_lag)[1:]
    Q = float(n * (n + 2) * np.sum(rho**2 / (n - np.arange(1, max_lag + 1))))
    return Q, float(scipy.stats.chi2.sf(Q, max_lag))


@dataclasses.dataclass(frozen=True)
class OutputResidual:
    """Residual statistics of one output (over all records).

    Attributes
    ----------
    name : the output.
    rms : RMS residual, the output's unit.
    ljung_box : Ljung-Box ``Q`` summed over records.
    dof : its degrees of freedom (lags times records).
    p_value : probability of a ``Q`` this large from white noise.
    outside : fraction of the autocorrelations (lags 1..L, all records) outside ``+-1.96/sqrt(n)``.
    skewness, kurtosis : of the residual (excess kurtosis: 0 for a normal distribution).
    normality_p : p-value of D'Agostino-Pearson's test of normality.
    peak_hz : frequency of the largest peak of the residual spectrum, Hz.
    autocorrelation : ``rho(0..L)`` of the first record.
    frequency, spectrum : Welch's power spectral density (unit^2/Hz), averaged over records.
    """

    name: str
    rms: float
    ljung_box: float
    dof: int
    p_value: float
    outside: float
    skewness: float
    kurtosis: float
    normality_p: float
    peak_hz: float
    autocorrelation: np.ndarray
    frequency: np.ndarray
    spectrum: np.ndarray

    def to_json(self) -> dict[str, Any]:
        values = {"rms": self.rms, "ljung_box": self.ljung_box, "dof": self.dof, "p_value": self.p_value,
                  "outside_95": self.outside, "skewness": self.skewness, "kurtosis": self.kurtosis,
                  "normality_p": self.normality_p, "peak_hz": self.peak_hz}
        # the degrees of freedom stay an integer
        return {k: v if k == "dof" else json_number(v) for k, v in values.items()}


@dataclasses.dataclass(frozen=True)
class CoefficientResidual:
    """The part of one force or moment coefficient the model does not explain.

    Attributes
    ----------
    name : the coefficient (``Cl``, ``CD``, ...).
    residual : per record, ``dC = C_record - C_model`` along the fitted trajectory (dimensionless).
    measured : per record, ``C_record``, the coefficient the record implies (dimensionless).
    rms : RMS of ``dC`` over all records.
    unexplained : ``rms(dC) / std(C_record)``.
    p_value : Ljung-Box p-value of ``dC`` (small: ``dC`` is structured, not noise).
    """

    name: str
    residual: tuple[np.ndarray, ...]
    measured: tuple[np.ndarray, ...]
    rms: float
    unexplained: float
    p_value: float

    def to_json(self) -> dict[str, Any]:
        return {k: json_number(v) for k, v in
                {"rms": self.rms, "unexplained": self.unexplained, "p_value": self.p_value}.items()}


@dataclasses.dataclass(frozen=True, repr=False)
class ResidualAnalysis(Summarised):
    """Residual analysis of one fit.

    Attributes
    ----------
    outputs : output name -> :class:`OutputResidual`.
    coefficients : coefficient name -> :class:`CoefficientResidual` (declared coefficients the record can imply).
    trajectories : per record, the :class:`FittedTrajectory`.
    confidence : of the whiteness verdict.
    max_lag : lags tested.
    """

    outputs: Mapping[str, OutputResidual]
    coefficients: Mapping[str, CoefficientResidual]
    trajectories: Sequence[FittedTrajectory]
    confidence: float
    max_lag: int

    @property
    def coloured(self) -> list[str]:
        """Outputs whose residual fails the Ljung-Box test at ``confidence`` (Bonferroni over the outputs)."""
        level = (1.0 - self.confidence) / max(len(self.outputs), 1)
        return [name for name, o in self.outputs.items() if o.p_value < level]

    @property
    def white(self) -> bool:
        """Every output's residual is consistent with white noise."""
        return not self.coloured

    def verdict(self) -> str:
        if self.white:
            worst = min(self.outputs.values(), key=lambda o: o.p_value)
            return (f"the residuals are consistent with noise (Ljung-Box over {self.max_lag} lags: smallest p = "
                    f"{worst.p_value:.3g}, in {worst.name})")
        parts = ", ".join(f"{n} (p = {self.outputs[n].p_value:.2g}, peak at {self.outputs[n].peak_hz:.2f} Hz)"
                          for n in self.coloured)
        return f"the residuals are not white in {parts}"

    def summary(self) -> str:
        lines = [f"residual analysis: {self.verdict()}",
                 f"{'output':>8} {'rms':>10} {'LB Q':>8} {'p':>8} {'outside':>8} {'skew':>6} {'kurt':>6} {'peak Hz':>8}"]
        for o in self.outputs.values():
            lines.append(f"{o.name:>8} {o.rms:>10.4g} {o.ljung_box:>8.1f} {o.p_value:>8.2g} {o.outside:>8.2f} "
                         f"{o.skewness:>6.2f} {o.kurtosis:>6.2f} {o.peak_hz:>8.2f}")
        for c in self.coefficients.values():
            lines.append(f"  {c.name}: unexplained rms {c.rms:.3g} ({100.0 * c.unexplained:.1f} % of its spread), "
                         f"Ljung-Box p = {c.p_value:.2g}")
        return "\n".join(lines)

    def to_json(self) -> dict[str, Any]:
        return {"white": self.white, "verdict": self.verdict(), "max_lag": self.max_lag,
                "outputs": {n: o.to_json() for n, o in self.outputs.items()},
                "coefficients": {n: c.to_json() for n, c in self.coefficients.items()}}


def analyse(result: EstimationResult, records: FlightRecord | Sequence[FlightRecord], *, confidence: float = 0.99) -> ResidualAnalysis:
    """Residual analysis of ``result`` fitted to ``records`` (see the module docstring)."""
    import scipy.stats  # as in ljung_box

    records = [records] if isinstance(records, FlightRecord) else list(records)
    spec = result.spec
    residuals = [np.asarray(v) for v in result.residuals]
    n_min = min(len(v) for v in residuals)
    max_lag = int(max(1, min(MAX_LAG, n_min // 5)))
    outputs = {}
    for j, name in enumerate(spec.outputs):
        columns = [v[:, j] for v in residuals]
        outputs[name] = _output_residual(name, columns, [r.dt for r in records], max_lag)
    trajectories = fitted_trajectories(result, records)
    coefficients = {}
    names = list(spec.coefficients)
    for coef in names:
        try:
            implied = [measured_coefficients(r, [coef])[coef] for r in records]
        except RecordError:  # a coefficient the record cannot imply (a channel is missing) is not analysed
            continue
        terms = spec.coefficients[coef].terms
        theta = np.array([result.value(f"{coef}: {t.name}") for t in terms])
        dC = tuple(c - regressor_matrix(terms, tr.variables) @ theta for c, tr in zip(implied, trajectories))
        allC, alld = np.concatenate(implied), np.concatenate(dC)
        spread = float(np.std(allC))
        Q = sum(ljung_box(d, max_lag)[0] for d in dC)
        coefficients[coef] = CoefficientResidual(
            coef, dC, tuple(implied), float(np.sqrt(np.mean(alld**2))), float(np.sqrt(np.mean(alld**2)) / spread) if spread > 0 else float("inf"),
            float(scipy.stats.chi2.sf(Q, max_lag * len(dC))))
    return ResidualAnalysis(outputs, coefficients, trajectories, confidence, max_lag)


def _output_residual(name: str, columns: Sequence[np.ndarray], dts: Sequence[float], max_lag: int) -> OutputResidual:
    import scipy.signal  # as in ljung_box
    import scipy.stats

    everything = np.concatenate(columns)
    Q = sum(ljung_box(c, max_lag)[0] for c in columns)
    dof = max_lag * len(columns)
    rhos = [autocorrelation(c, max_lag) for c in columns]
    outside = np.concatenate([np.abs(rho[1:]) > 1.96 / np.sqrt(len(c)) for rho, c in zip(rhos, columns)])
    spectra = [scipy.signal.welch(c - c.mean(), fs=1.0 / dt, nperseg=min(len(c), 128)) for c, dt in zip(columns, dts)]
    frequency = spectra[0][0]
    spectrum = np.mean([s for f, s in spectra if len(f) == len(frequency)], axis=0)
    normal = scipy.stats.normaltest(everything) if len(everything) >= 20 else (np.nan, np.nan)
    return OutputResidual(
        name=name, rms=float(np.sqrt(np.mean(everything**2))), ljung_box=float(Q), dof=dof,
        p_value=float(scipy.stats.chi2.sf(Q, dof)), outside=float(np.mean(outside)),
        skewness=float(scipy.stats.skew(everything)), kurtosis=float(scipy.stats.kurtosis(everything)),
        normality_p=float(normal[1]), peak_hz=float(frequency[1:][np.argmax(spectrum[1:])]) if len(frequency) > 1 else 0.0,
        autocorrelation=rhos[0], frequency=frequency, spectrum=spectrum,
    )
