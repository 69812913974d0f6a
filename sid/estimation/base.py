"""What every maximum-likelihood estimator takes and gives.

An estimator is built with its model and options and fitted to one or more records
(``OutputError(spec).fit(records, start)``); the fitted estimator keeps its
:class:`EstimationResult` as ``result_``, which has a readable :meth:`~EstimationResult.summary`
and the JSON of docs/outputs.md (:meth:`~EstimationResult.to_json`).
"""
from __future__ import annotations

import abc
import dataclasses
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from sid.estimation.information import Information
from sid.model.spec import ModelSpec
from sid.data.record import CHANNELS, FlightRecord
from sid.display import Summarised, json_number
from sid.model.reference import Reference

if TYPE_CHECKING:
    from sid.estimation.parameters import ParameterId


@dataclasses.dataclass(frozen=True)
class OutputFit:
    """How well one output is fitted: RMS of measured - model (the output's unit) and
    ``nrmse = rms / std(measured)``."""

    rms: float
    nrmse: float


@dataclasses.dataclass(frozen=True)
class IterationLog:
    """One Gauss-Newton iteration: cost ``det(R)``, the largest step in Cramér-Rao bounds, the
    Levenberg-Marquardt damping and the parameters that moved most (by how much, in their units)."""

    iteration: int
    cost: float
    step: float
    damping: float
    moved: tuple[tuple[str, float], ...]

    def describe(self) -> str:
        moved = ", ".join(f"{name} {change:+.3g}" for name, change in self.moved)
        return f"iteration {self.iteration:2d}: det(R) = {self.cost:.4e}, step {self.step:.3g} bounds, LM {self.damping:.1e}; moved {moved}"


@dataclasses.dataclass(frozen=True, repr=False)
class EstimationResult(Summarised):
    """A maximum-likelihood estimate.

    Attributes
    ----------
    spec : the model fitted.
    parameters : every estimated quantity (:class:`~sid.estimation.parameters.ParameterId`): the
        aerodynamic ones, then each record's initial states and output biases, then the estimator's own.
    values : estimates, same order.
    information : Fisher information at the estimate (plain Cramér-Rao bounds in ``information.crb``).
    crb_coloured : bounds corrected for coloured residuals (Morelli and Klein).
    R : ``(n_outputs,)`` estimated measurement-noise variances.
    converged : bool
    iterations : list of :class:`IterationLog`.
    fits : output name -> :class:`OutputFit` (over all records).
    model_outputs : per record ``(n, n_outputs)`` model outputs at the estimate.
    residuals : per record ``(n, n_outputs)`` measured minus model.
    method : ``"output-error"`` or ``"filter-error"``.
    message : why it stopped.
    sensitivities : per record ``(n, n_outputs, n_parameters)`` output sensitivities at the estimate.
    extras : method-specific facts (reference speed, states assumed zero, ...); ``std_kind`` (str), when
        given, says what ``std`` is, and ``json`` (a dict) adds method-specific keys to :meth:`to_json`.
    """

    spec: ModelSpec
    parameters: tuple[ParameterId, ...]
    values: np.ndarray
    information: Information
    crb_coloured: np.ndarray
    R: np.ndarray
    converged: bool
    iterations: Sequence[IterationLog]
    fits: Mapping[str, OutputFit]
    model_outputs: Sequence[np.ndarray]
    residuals: Sequence[np.ndarray]
    method: str
    message: str
    sensitivities: Sequence[np.ndarray] = ()
    extras: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    @property
    def names(self) -> tuple[str, ...]:
        """The parameters' display names: ``"COEF: TERM"``, ``"x0[beta]"``, ``"bias(ay)"``, suffixed
        ``#k`` per record when several."""
        return tuple(str(p) for p in self.parameters)

    @property
    def crb(self) -> np.ndarray:
        return self.information.crb

    @property
    def cost(self) -> float:
        """``det(R)``, the likelihood cost at the estimate."""
        return float(np.prod(self.R))

    @property
    def nrmse(self) -> float:
        """Mean of the outputs' ``nrmse``."""
        return float(np.mean([f.nrmse for f in self.fits.values()]))

    @property
    def n_aero(self) -> int:
        return len(self.spec.parameter_names)

    def value(self, name: str) -> float:
        return float(self.values[self.names.index(name)])

    def initial_states(self, record: int, default: np.ndarray) -> np.ndarray:
        """The integrated states (``spec.states`` order, their units) record ``record`` (from 0) starts
        from: the estimates where the fit estimated them, else ``default``."""
        x0 = np.array(default, dtype=float)
        for p, value in zip(self.parameters, self.values):
            if p.kind == "x0" and p.of_record(record):
                x0[self.spec.states.index(p.name)] = value
        return x0

    def output_biases(self, record: int | None) -> np.ndarray:
        """The output biases (``spec.outputs`` order, their units; zero where none is estimated) of
        record ``record`` (from 0) of the fit. For a record the fit did not see (``None``), the
        mean of the fitted records' biases: the instruments' error is the same from flight to flight."""
        fitted = range(len(self.extras.get("records", ())) or 1) if record is None else [record]
        bias = np.zeros(len(self.spec.outputs))
        for k in fitted:
            for p, value in zip(self.parameters, self.values):
                if p.kind == "bias" and p.of_record(k):
                    bias[self.spec.outputs.index(p.name)] += value
        return bias / len(fitted)

    def to_json(self) -> dict[str, Any]:
        """``sidplan identify``'s output (``docs/outputs.md``; the coloured bounds and the other parameters besides)."""
        coefficients: dict[str, dict[str, dict[str, float]]] = {}
        for i, parameter in enumerate(self.spec.parameters):
            coefficients.setdefault(parameter.coefficient, {})[parameter.term.name] = {
                "value": float(self.values[i]),
                "std": json_number(self.crb_coloured[i]),
                "std_plain": json_number(self.crb[i]),
            }
        others = {
            name: {"value": float(self.values[i]), "std": json_number(self.crb_coloured[i])}
            for i, name in enumerate(self.names) if i >= self.n_aero
        }
        return {
            "converged": bool(self.converged),
            "method": self.method,
            "std_kind": self.extras.get("std_kind", "coloured-residual corrected Cramér-Rao bound (Morelli-Klein); "
                                                    "std_plain is the plain bound"),
            "coefficients": coefficients,
            "other_parameters": others,
            "fit": {
                "nrmse": self.nrmse,
                "cost_det_R": self.cost,
                "outputs": {name: {"rms": f.rms, "nrmse": f.nrmse} for name, f in self.fits.items()},
            },
            "iterations": len(self.iterations),
            "message": self.message,
            "reference": self.reference.to_json(),
            **self.extras.get("json", {}),
        }

    @property
    def reference(self) -> Reference:
        """The point the model's terms were expanded about (:mod:`sid.model.reference`)."""
        return self.extras.get("reference") or self.spec.reference_for([])

    def summary(self) -> str:
        """A table of estimates with both bounds, then the fit per output."""
        width = max(len(n) for n in self.names)
        lines = [
            f"{self.method} estimate of model '{self.spec.name}': {'converged' if self.converged else 'NOT converged'} "
            f"after {len(self.iterations)} iterations ({self.message})",
            f"{'parameter':<{width}}  {'estimate':>12}  {'CRB':>10}  {'CRB col.':>10}  {'rel %':>7}",
        ]
        for name, value, crb, col in zip(self.names, self.values, self.crb, self.crb_coloured):
            if not np.isfinite(col):  # the record's information leaves it undetermined (the message says which)
                lines.append(f"{name:<{width}}  {value:>12.5g}  {'not determined by the record':>31}")
                continue
            rel = 100.0 * col / abs(value) if value != 0.0 else np.inf
            lines.append(f"{name:<{width}}  {value:>12.5g}  {crb:>10.3g}  {col:>10.3g}  {rel:>7.2f}")
        lines.append(f"cost det(R) = {self.cost:.4e}; fit nrmse = {self.nrmse:.4f}")
        for name, fit in self.fits.items():
            scale, unit = _shown_unit(name)
            lines.append(f"  {name:>6}: rms {fit.rms * scale:.4g} {unit}, nrmse {fit.nrmse:.4f}")
        return "\n".join(lines)


def _shown_unit(channel: str) -> tuple[float, str]:
    """Scale and unit a person reads a channel's errors in: angles in degrees, the rest in SI."""
    unit = CHANNELS.get(channel, "")
    return (180.0 / np.pi, unit.replace("rad", "deg")) if unit.startswith("rad") else (1.0, unit)


class Estimator(abc.ABC):
    """A maximum-likelihood estimator of a model's parameters from flight records."""

    result_: EstimationResult

    @abc.abstractmethod
    def fit(self, records: FlightRecord | Sequence[FlightRecord], start: Mapping[str, float] | np.ndarray | None = None) -> Estimator:
        """Estimate from ``records``, starting at ``start`` (by name, or in ``spec.parameter_names`` order)."""


def limit_message(log: Sequence[IterationLog], max_iter: int) -> str:
    """Why a fit that ran out of iterations stopped, naming what still moved: the estimate is not
    final, and a bare "limit reached" did not say by how much (on a model lacking terms of the
    aircraft, the relaxation crawls along a trade between outputs, each step a bound or so)."""
    if not log:
        return f"iteration limit of {max_iter} reached"
    last = log[-1]
    most = f" ({', '.join(name for name, _ in last.moved)} most)" if last.moved else ""
    return f"iteration limit of {max_iter} reached; the last iteration still moved the parameters by up to {last.step:.2g} bounds{most}"


def output_fits(spec: ModelSpec, measured: Sequence[np.ndarray], residuals: Sequence[np.ndarray]) -> dict[str, OutputFit]:
    """RMS and nrmse per output over all records."""
    z = np.concatenate(list(measured))
    v = np.concatenate(list(residuals))
    rms = np.sqrt(np.mean(v**2, axis=0))
    spread = np.std(z, axis=0)
    return {
        name: OutputFit(float(rms[i]), float(rms[i] / spread[i]) if spread[i] > 0.0 else float("inf"))
        for i, name in enumerate(spec.outputs)
    }
