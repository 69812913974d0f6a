"""Model structure determination: stepwise regression of every coefficient of a model file.

Hall, Gupta and Tyler's first step. For each declared coefficient, the equation-error dependent variable (the
coefficient the record implies, :mod:`sid.structure.equation_error`) is regressed by stepwise regression on
the model's ``terms`` (forced in) and ``candidates`` (offered); the selected model and its
least-squares estimates are the start of maximum likelihood.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from sid.structure.equation_error import excitation, measured_coefficients, record_variables
from sid.errors import ModelError
from sid.model.spec import ModelSpec
from sid.data.record import FlightRecord
from sid.display import Summarised
from sid.model.reference import Reference
from sid.structure.least_squares import _COLLINEAR_TOL
from sid.structure.stepwise import StepwiseResult, stepwise
from sid.model.terms import ABSOLUTE, CONSTANT, Term, regressor_matrix


EXCITATION_FLOOR = 1.0
"""Default ``least_excitation``: a variable must move at least as much as its noise (a signal-to-noise
ratio of 1) for its products to be candidates."""


@dataclasses.dataclass(frozen=True, repr=False)
class StructureResult(Summarised):
    """Structure determination of a whole model.

    Attributes
    ----------
    spec : the model with the selected terms (candidates not chosen stay candidates).
    reference : the point the terms expand about (:mod:`sid.model.reference`).
    steps : coefficient -> :class:`~sid.structure.stepwise.StepwiseResult`.
    start : start values in the order of ``spec.parameter_names``.
    std : equation-error standard errors, same order.
    unexcited : coefficient -> the candidates not offered because a variable of theirs hardly moves
        beyond its noise in the records (:func:`determine_structure`'s ``least_excitation``).
    """

    spec: ModelSpec
    steps: Mapping[str, StepwiseResult]
    start: np.ndarray
    std: np.ndarray
    reference: Reference = Reference()
    unexcited: Mapping[str, tuple[str, ...]] = dataclasses.field(default_factory=dict)

    def coefficients_json(self) -> dict[str, dict[str, dict[str, float]]]:
        """``{coef: {term: {"value", "std"}}}`` as in ``identify``'s output (``docs/outputs.md``)."""
        out: dict[str, dict[str, dict[str, float]]] = {}
        for parameter, value, std in zip(self.spec.parameters, self.start, self.std):
            out.setdefault(parameter.coefficient, {})[parameter.term.name] = {"value": float(value), "std": float(std)}
        return out

    def history_json(self) -> dict[str, list[dict[str, Any]]]:
        """Per coefficient, one entry per step: action, term, partial_f, total_f, r2 (and pse, n_params)."""
        return {coef: [dict(h) for h in result.history] for coef, result in self.steps.items()}

    def to_json(self) -> dict[str, Any]:
        """``sidplan regress``'s output without its options (``docs/outputs.md``)."""
        return {
            "coefficients": self.coefficients_json(),
            "history": self.history_json(),
            "reference": self.reference.to_json(),
            "pruned": {coef: [dict(h) for h in step.pruned] for coef, step in self.steps.items()},
            "unexcited": {coef: list(terms) for coef, terms in self.unexcited.items()},
        }

    def summary(self) -> str:
        """The selected terms, then each coefficient's stepwise history and fit."""
        head = f"structure of model '{self.spec.name}': {len(self.start)} parameters selected; {self.reference.summary()}"
        unexcited = "".join(f"\n{coef}: not offered, a variable hardly moves beyond its noise: {', '.join(terms)}"
                            for coef, terms in self.unexcited.items())
        return head + unexcited + "\n\n" + "\n\n".join(f"== {coef} ==\n{result.summary()}" for coef, result in self.steps.items())


def determine_structure(
    records: FlightRecord | Sequence[FlightRecord],
    spec: ModelSpec,
    *,
    confidence: float = 0.95,
    criterion: str = "none",
    prune: bool = False,
    multiplicity: str = "sidak",
    smooth: bool = False,
    least_excitation: float = EXCITATION_FLOOR,
) -> StructureResult:
    """Stepwise regression of every coefficient of ``spec`` on ``records``.

    Parameters
    ----------
    records : the flight record, or several flown at one condition (their sidecars' aircraft and
        air density are needed): their samples are regressed together, the nondimensional rates of
        all on one reference airspeed (the model's, else the records' mean).
    spec : the model; ``terms`` are forced in, ``candidates`` offered.
    confidence : of the partial-F thresholds (F-in and F-out), e.g. 0.95 or 0.99.
    criterion : ``"none"`` (default) keeps the final model of the F-in/F-out procedure, every
        significant term (why: :func:`sid.structure.stepwise.stepwise`); ``"total_f"`` the model at the
        global maximum of the total F-ratio (Hall, Gupta and Tyler's rule), ``"pse"`` at the minimum predicted
        square error.
    prune : then search backwards on the same criterion (:func:`sid.structure.stepwise.stepwise`'s
        ``prune``; ignored with ``"none"``). The forward path can pass a higher maximum of the total
        F-ratio: a weak candidate that entered before a later term put the maximum after it stays
        in. Pruning finds that maximum; it never removes the model's declared terms. After the
        per-test F-in of Hall, Gupta and Tyler it raises F1 on 200 randomised known truths from 0.978 to 0.992
        (``benchmarks/structure.py``), but with model error (the table aircraft at 16 deg, the
        pool of Hall, Gupta and Tyler's Fig. 3, 10 s at 20 Hz and 12 s at 25 Hz, noise seeds 0-9) it removes
        ``Cm: alpha*de`` from 16 of the 17 models that had it, so it is not the default.
    multiplicity : ``"sidak"`` (default) tests the best of the candidates offered at each step at
        ``confidence``, ``"none"`` each candidate's partial F on its own (Hall, Gupta and Tyler)
        (:func:`sid.structure.stepwise.stepwise`'s ``multiplicity``). Sidak keeps the spurious terms out
        that the per-test F-in lets in (F1 0.994 on the same benchmark) and on those 20 table
        records keeps ``Cm: alpha*de`` in 15 of the 17.
    smooth : regress on the smoothed states (:func:`sid.structure.equation_error.record_variables`):
        noise on a regressor biases the slopes on it and on everything correlated with it. Not the
        default: on the JSBSim F-16 records of ``benchmarks/structure.py`` (0.1 deg and 0.1 deg/s
        of noise) it finds more of the dominant terms, but where the states' noise is already small
        what the smoothing takes from the signal costs more than the noise it removes (on the
        known polynomial truth of ``tests/sid/test_structure.py``, 0.03 deg of alpha noise, the
        total-F rule then admits ``alpha^3``).
    least_excitation : a candidate is offered only if each of its variables moves at least this
        many times its noise over the records (:func:`sid.structure.equation_error.excitation`).
        A variable held constant under noise makes its products regressors of noise alone: a
        lateral record flown at constant alpha otherwise admits ``Cl: alpha^2*beta`` on the
        square of the alpha vane's noise. A candidate in a surface's absolute deflection
        (:data:`~sid.model.terms.ABSOLUTE`) is offered only where the surface's regressor takes both
        signs (:func:`_one_sided_copy`). Declared ``terms`` are always kept; the candidates left out are
        :attr:`StructureResult.unexcited`.
    """
    records = [records] if isinstance(records, FlightRecord) else list(records)
    if not records:
        raise ModelError(f"model '{spec.name}': structure determination needs at least one record")
    reference = spec.reference_for(records)
    variables = stacked_series([record_variables(r, reference, rate_speed=spec.rate_speed_for(reference.V), smooth=smooth)
                          for r in records])
    moving = excitation(records)
    one_sided = {v for v, surface in ABSOLUTE.items() if not np.min(variables[surface]) < 0.0 < np.max(variables[surface])}
    measured = stacked_series([measured_coefficients(r, spec.coefficients) for r in records])
    sources = ", ".join(r.source for r in records)
    steps: dict[str, StepwiseResult] = {}
    chosen, unexcited = {}, {}
    for name, coef in spec.coefficients.items():
        declared = {_one_sided_copy(t, one_sided) for t in coef.terms}
        unexcited[name] = [t for t in coef.candidates if any(moving[v] < least_excitation or v in one_sided for v in t.variables)
                           or _one_sided_copy(t, one_sided) in declared]
        pool = list(coef.terms) + [t for t in coef.candidates if t not in unexcited[name]]
        X = regressor_matrix(pool, variables)
        try:
            steps[name] = stepwise(X, measured[name], [t.name for t in pool], forced=[t.name for t in coef.terms],
                                   confidence=confidence, criterion=criterion, prune=prune and criterion != "none",
                                   multiplicity=multiplicity)
        except ModelError as err:
            raise ModelError(f"{sources}, coefficient {name}: {err}") from None
        selected = set(steps[name].selected)
        chosen[name] = [t for t in pool if t.name in selected and t not in coef.terms[:1]]
    selected_spec = spec.with_terms(chosen)
    start, std = [], []
    for name, coef in selected_spec.coefficients.items():
        fit = steps[name].fit
        index = {n: i for i, n in enumerate(fit.names)}
        for term in coef.terms:
            start.append(fit.theta[index[term.name]])
            std.append(fit.std[index[term.name]])
    return StructureResult(selected_spec, steps, np.array(start), np.array(std), reference,
                           {name: tuple(t.name for t in terms) for name, terms in unexcited.items() if terms})


def inseparable_terms(records: FlightRecord | Sequence[FlightRecord], spec: ModelSpec, free: Mapping[str, Sequence[Term]]
                      ) -> dict[str, tuple[Term, ...]]:
    """Coefficient -> those of its ``free`` terms that ``records`` (one, or several fitted together,
    their samples stacked) cannot tell from the others: the
    regressor is numerically zero (the variable does not move) or a linear combination of the
    coefficient's other terms, at the tolerance of :func:`sid.structure.least_squares.least_squares`,
    which would refuse the fit. The terms not in ``free`` are taken first, then the free ones in their
    order, each kept when it adds a dimension; only coefficients with such a term are listed. A
    surface's absolute deflection on a record whose surface keeps one sign is the surface's own
    regressor up to sign (:data:`~sid.model.terms.ABSOLUTE`)."""
    records = [records] if isinstance(records, FlightRecord) else list(records)
    reference = spec.reference_for(records)
    variables = stacked_series([record_variables(r, reference, rate_speed=spec.rate_speed_for(reference.V)) for r in records])
    out = {}
    for name, coef in spec.coefficients.items():
        own = set(free.get(name, ()))
        order = [t for t in coef.terms if t not in own] + [t for t in coef.terms if t in own]
        X = regressor_matrix(order, variables)
        norms = np.linalg.norm(X, axis=0)
        # one QR in that order: |R_jj| is what column j adds to the span of those before it (a
        # dependent column before it, declared or held, adds nothing to that span)
        R = np.linalg.qr(X / np.where(norms > 0.0, norms, 1.0), mode="r")
        held = [t for j, t in enumerate(order) if t in own and abs(R[j, j]) <= _COLLINEAR_TOL]
        if held:
            out[name] = tuple(held)
    return out


def _one_sided_copy(term: Term, one_sided: set[str]) -> Term:
    """``term`` with each absolute deflection in ``one_sided`` (those whose surface keeps one sign
    over the records) written as the surface itself: a surface that never crosses zero never visits
    the corner its absolute value stands for, and there the two terms are one regressor up to sign.
    Such a candidate is not offered, and neither is its surface's term beside a declared one in
    the absolute value (a structure carried over from a record that crossed zero)."""
    out = CONSTANT
    for v, k in term.factors:
        out = out.times(Term(((ABSOLUTE[v] if v in one_sided else v, k),)))
    return out


def stacked_series(per_record: Sequence[Mapping[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """The records' series of each name, one after the other, as the structure step regresses several
    records (their variables or measured coefficients, one mapping per record); a scalar (the reference angles that
    ride along, :data:`sid.model.terms.REFERENCE_OFFSETS`) is the records' common one."""
    first = per_record[0]
    return {name: np.concatenate([values[name] for values in per_record]) if np.ndim(first[name]) else first[name]
            for name in first}
