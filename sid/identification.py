"""Identification: structure determination, then maximum likelihood from its start values.

Hall, Gupta and Tyler's two steps in one call. Stepwise regression of every coefficient (equation
error, :mod:`sid.structure.determine`; in the frequency domain :mod:`sid.frequency.equation_error`)
selects the model's terms and gives their least-squares estimates; a maximum-likelihood estimator
(output error, filter error or frequency-domain output error) starts from them. The command line,
the planner's evaluation, the diagnosis and the benchmarks all identify through :func:`identify`,
so the chain, the reference point and the rate-speed rule are decided here and in the model.
Re-testing the candidates the regression left out against the output-error fit
(:func:`sid.diagnosis.retest.retest`, ``sidplan identify --retest``) follows this chain when asked;
its module docstring says why it is not part of it by default.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from sid.data.record import FlightRecord
from sid.display import Summarised
from sid.errors import ConfigError
from sid.estimation.base import EstimationResult
from sid.estimation.parameters import ParameterId
from sid.model.reference import Reference
from sid.model.spec import ModelSpec
from sid.structure.determine import StructureResult, determine_structure

METHODS = ("output-error", "filter-error", "frequency")
"""The maximum-likelihood estimators :func:`identify` runs."""


@dataclasses.dataclass(frozen=True, repr=False)
class Identification(Summarised):
    """A model identified from flight records.

    Attributes
    ----------
    structure : the structure step: the terms selected and their equation-error estimates.
    estimate : the maximum-likelihood estimate from the structure's start values.
    reference : the point (alpha, beta in rad, V in m/s) the terms expand about, shared by both steps.
    parameters : the estimated quantities, in the estimate's order (aerodynamic parameters, then each
        record's initial states and output biases, then the estimator's own).
    method : the estimator (:data:`METHODS`).
    band : the frequency band (a :class:`sid.frequency.fourier.Band`) with ``method="frequency"``, else None.
    """

    structure: StructureResult
    estimate: EstimationResult
    reference: Reference
    parameters: tuple[ParameterId, ...]
    method: str
    band: Any = None

    @property
    def converged(self) -> bool:
        return self.estimate.converged

    def summary(self) -> str:
        return self.estimate.summary()

    def to_json(self) -> dict[str, Any]:
        """``sidplan identify``'s output (``docs/outputs.md``)."""
        return self.estimate.to_json()


def identify(
    records: FlightRecord | Sequence[FlightRecord],
    model: ModelSpec,
    *,
    method: str = "output-error",
    confidence: float = 0.95,
    max_iter: int = 40,
    band: Any = None,
    initial_states: Sequence[Mapping[str, float]] | None = None,
    log: Callable[[str], None] | None = None,
) -> Identification:
    """Structure determination of ``model`` on ``records``, then maximum likelihood from its start values.

    Parameters
    ----------
    records : one record or several, flown at one condition: the structure step regresses all of
        them together and the estimator fits them together, so a term that only a later record
        excites (a rudder flown in the second maneuver alone) is found and fitted.
    model : the model; ``terms`` are forced in, ``candidates`` offered.
    method : ``"output-error"`` (default), ``"filter-error"`` (with process noise) or ``"frequency"``
        (the linear part, on ``band``: a :class:`sid.frequency.fourier.Band`, default the excited one).
    confidence : of the structure step's partial-F thresholds.
    max_iter : Gauss-Newton iterations at most.
    initial_states : per record, integrated states to start from instead of its first sample
        (output error only).
    log : called with one line per iteration.

    Raises :class:`~sid.errors.ConfigError` for an unknown method, and what the steps raise.
    """
    if method not in METHODS:
        raise ConfigError(f"method '{method}' is unknown (methods: {', '.join(METHODS)})")
    records = [records] if isinstance(records, FlightRecord) else list(records)
    if not records:
        raise ConfigError("no flight record to identify from")
    if initial_states is not None and method != "output-error":
        raise ConfigError(f"initial states are given to output error only, not to {method}")
    options: dict[str, Any] = {}
    fit_options: dict[str, Any] = {} if initial_states is None else {"initial_states": initial_states}
    if method == "frequency":
        from sid.frequency.equation_error import frequency_regression
        from sid.frequency.output_error import FrequencyOutputError as Method

        found = frequency_regression(records, model, band=band, confidence=confidence)
        structure, band = found.structure, found.band
        options["band"] = band
    else:
        structure = determine_structure(records, model, confidence=confidence)
        if method == "output-error":
            from sid.estimation.output_error import OutputError as Method
        else:
            from sid.estimation.filter_error import FilterError as Method
    start = dict(zip(structure.spec.parameter_names, structure.start))
    estimate = Method(structure.spec, max_iter=max_iter, log=log, **options).fit(records, start, **fit_options).result_
    return Identification(structure, estimate, estimate.reference, estimate.parameters, method,
                          band if method == "frequency" else None)
