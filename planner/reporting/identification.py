"""The document of an identification: structure determination, the estimates, the time histories.

Each builder returns None when its data is missing, so a report holds only what the run made.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from planner.reporting.common import (DEG, CONTROL_NAMES, axis_label, display_unit, flight_condition, none_nan,
                                      parameter_unit, stride, term_unit)
from planner.reporting.figures import (controls_used, convergence_chart, correlation_chart, input_spectra_chart,
                                       parameters_chart, weak_directions_chart, whiteness_chart)
from planner.reporting.frequency import frequency_section
from reports.chart import BLUE, GREEN, INPUTS, MEASURED, MODEL, VERMILLION, Chart, Panel, Series, floats
from reports.document import Block, Figure, Paragraph, Report, Section, Table, num, percent
from sid.estimation.curves import coefficient_curves

if TYPE_CHECKING:
    from sid.estimation.base import EstimationResult
    from sid.data.record import FlightRecord
    from sid.diagnosis.retest import Retested
    from sid.structure.determine import StructureResult


def structure_section(structure: StructureResult | None, *, id: str = "structure") -> Section | None:
    """Model structure determination: per coefficient the selected terms, the step history and
    Hall, Gupta and Tyler's Fig. 3, and the start values handed to maximum likelihood."""
    if structure is None or not structure.steps:
        return None
    summary_rows, history_rows = [], []
    for coef, result in structure.steps.items():
        fit = result.fit
        summary_rows.append((coef, ", ".join(result.selected), str(len(result.history)), str(result.best_step),
                             num(fit.r2, 6), num(fit.total_f), num(result.f_in, 3), num(result.f_out, 3)))
        path = [{"action": "start", "term": "(forced terms)", "partial_f": None, **result.start}, *result.history]
        for step, h in enumerate(path):
            kept = " *" if step == result.best_step else ""
            history_rows.append((coef, f"{step}{kept}", h["action"], h["term"], num(h["partial_f"]), num(h["total_f"]),
                                 num(h["r2"], 6), str(h["n_params"])))
        for h in result.pruned:
            history_rows.append((coef, "", "prune", h["term"], num(h["partial_f"]), num(h["total_f"]),
                                 num(h["r2"], 6), str(h["n_params"])))
    criterion = next(iter(structure.steps.values())).criterion
    sidak = next(iter(structure.steps.values())).multiplicity == "sidak"
    blocks: list[Block] = [
        Paragraph(
            "Stepwise regression of each coefficient the records imply (equation error) on the model's terms, "
            "which are forced in, and its candidates: a candidate enters on the largest partial F-ratio above F-in, "
            + ("set for the largest of the candidates offered (Šidák), not for one test, " if sidak else "")
            + "a term leaves when its F-ratio falls below F-out. The model kept is chosen by the criterion "
            f"'{criterion}'" + (" (the global maximum of the total F-ratio, Hall, Gupta and Tyler's rule: R² keeps "
                                "rising as terms enter, the total F-ratio does not)." if criterion == "total_f" else ".")
            + " Its least-squares estimates start maximum likelihood."),
        Table(("coefficient", "selected terms", "steps", "kept at step", "R²", "total F", "F-in", "F-out"),
              tuple(summary_rows), "Models selected by stepwise regression.", "llrrrrrr"),
    ]
    chart = stepwise_chart(structure)
    if chart is not None:
        blocks.append(Figure(chart, "R² and total F-ratio as terms enter and leave, per coefficient (Hall, Gupta and "
                                    "Tyler, Fig. 3). The star marks the model kept; open circles are removals."))
    blocks.append(Table(("coefficient", "step", "action", "term", "partial F", "total F", "R²", "parameters"),
                        tuple(history_rows), "Step history (* the model kept). Statistics are those after the step.",
                        "lrllrrrr"))
    blocks.append(Table(
        ("parameter", "start value", "std error", "unit"),
        tuple((n, num(v), num(s), parameter_unit(n)) for n, v, s in zip(structure.spec.parameter_names, structure.start, structure.std)),
        "Equation-error estimates of the selected model: the start of maximum likelihood.", "lrrl"))
    return Section(id, "Model structure (stepwise regression)", tuple(blocks))


def retest_section(retested: Retested | None, *, id: str = "retest") -> Section | None:
    """The re-test of the candidates the regression left out, after output error (``identify
    --retest``): the terms it entered with their statistic and bar, and the best of those left out."""
    if retested is None:
        return None
    blocks: list[Block] = [Paragraph(
        "The candidates stepwise regression left out were tested again against the output-error fit: each round the "
        "best of them all, by the score statistic (corrected for the noise of the channels read from the record and "
        "for residual colour), entered if it passed the Šidák F-in for the best of the candidates scored, and the "
        f"model was fitted again. {len(retested.entered)} entered in {retested.rounds} rounds ({retested.message}). "
        "The estimates are those of the model with these terms; the structure section shows the regression's "
        "selection without them.")]
    if retested.entered:
        blocks.append(Table(("round", "term entered", "statistic", "F-in", "candidates scored"),
                            tuple((str(e.round), e.effect, num(e.statistic, 3), num(e.threshold, 3), str(e.tested))
                                  for e in retested.entered),
                            "Terms the re-test entered.", "rlrrr"))
    if retested.best:
        blocks.append(Table(("coefficient", "best left out", "statistic", "F-in"),
                            tuple((coef, term, num(stat, 3), num(bar, 3)) for coef, (term, stat, bar) in retested.best.items()),
                            "The best candidate of each coefficient still left out in the last round.", "llrr"))
    return Section(id, "Re-test of the left-out candidates (after output error)", tuple(blocks))


def estimates_section(estimate: EstimationResult | None, record: FlightRecord | Sequence[FlightRecord] | None = None, *,
                      id: str = "estimates", targets: Mapping[str, float | None] | None = None) -> Section | None:
    """The maximum-likelihood estimates with both Cramér-Rao bounds, the fit of every output and,
    given the record (for the alpha range flown), the coefficients against alpha (Hall, Gupta and Tyler, Figs. 6, 9)."""
    if estimate is None or len(estimate.names) == 0:
        return None
    state = "converged" if estimate.converged else "did NOT converge"
    rows = []
    for parameter, value, crb, col in zip(estimate.parameters, estimate.values, estimate.crb, estimate.crb_coloured):
        rel = abs(col / value) if value != 0.0 else math.inf
        rows.append((str(parameter), num(value), num(crb, 3), num(col, 3), percent(rel), parameter_unit(parameter)))
    sigma = np.sqrt(np.asarray(estimate.R, dtype=float))
    fit_rows = []
    for name, fit in estimate.fits.items():
        scale, unit = display_unit(name)
        noise = sigma[estimate.spec.outputs.index(name)]
        fit_rows.append((name, unit, num(fit.rms * scale, 3), num(fit.nrmse, 3), num(noise * scale, 3)))
    blocks: list[Block] = [
        Paragraph(f"{estimate.method} maximum-likelihood estimate of model '{estimate.spec.name}': {state} after "
                  f"{len(estimate.iterations)} iterations ({estimate.message}). Cost det(R) = {estimate.cost:.4e}; "
                  f"mean normalised RMS fit error {estimate.nrmse:.4f}."),
        Table(("parameter", "estimate", "CRB", "CRB coloured", "rel. %", "unit"), tuple(rows),
              "Estimates with their Cramér-Rao bounds (standard deviations): plain (inverse Fisher information) and "
              "corrected for coloured residuals (Morelli and Klein), the one sidplan reports as std; rel. % is the "
              "corrected bound over |estimate|.", "lrrrrl"),
        Table(("output", "unit", "RMS error", "NRMSE", "σ = sqrt(R)"), tuple(fit_rows),
              "Fit of each output: RMS of measured - model, NRMSE = RMS / std(measured), and the estimated noise "
              "standard deviation.", "llrrr"),
    ]
    n = estimate.n_aero
    chart = parameters_chart(estimate.names[:n], estimate.values[:n], estimate.crb_coloured[:n], targets)
    if chart is not None:
        blocks.append(Figure(chart, "Every aerodynamic parameter with its ±2σ bar (the corrected bound), relative to "
                                    "its magnitude: the point is the sign of the estimate, a bar that crosses zero a "
                                    "parameter the data do not tell from zero"
                                    + ("; grey, the ±2 × relative bound the target allows." if targets else ".")))
    blocks += information_blocks(estimate.information, n)
    chart = convergence_chart(estimate)
    if chart is not None:
        blocks.append(Figure(chart, "Convergence: the cost det(R) and the largest parameter step, in Cramér-Rao "
                                    "bounds, at every Gauss-Newton iteration."))
    records = [] if record is None else [record] if hasattr(record, "data") else list(record)
    if records and all("alpha" in r for r in records):
        alpha = np.concatenate([r["alpha"] for r in records])
        chart = coefficient_alpha_chart(estimate, (float(alpha.min()), float(alpha.max())))
        if chart is not None:
            blocks.append(Figure(chart, "Identified coefficients against alpha over the range flown, the other variables at zero, with ±2σ bands "
                                        "from the parameter covariance, the inverse Fisher information (plain bounds; "
                                        "Hall, Gupta and Tyler, Figs. 6 and 9)."))
    return Section(id, "Parameter estimates", tuple(blocks))


def information_blocks(information, count: int) -> list[Block]:
    """The correlation heat map and the weakest directions of the first ``count`` parameters."""
    blocks: list[Block] = []
    chart = correlation_chart(information, count)
    if chart is not None:
        blocks.append(Figure(chart, "Correlations of the aerodynamic parameters (inverse Fisher information); "
                                    "cells of |r| ≥ 0.5 carry their value. Near ±1, a pair the maneuver hardly "
                                    "separates."))
    chart = weak_directions_chart(information, count)
    if chart is not None:
        blocks.append(Figure(chart, "The weakest directions of the normalised information: each the weights of a "
                                    "unit eigenvector by parameter. An eigenvalue near 0 is a combination the data "
                                    "cannot separate; 1 an independent, well-excited parameter."))
    return blocks


def residuals_section(records: Sequence[FlightRecord], estimate: EstimationResult | None, *,
                      id: str = "residuals") -> Section | None:
    """Whether the residuals are white (autocorrelation and spectrum, per output) and the band the
    inputs excite."""
    if estimate is None or not estimate.residuals or not records:
        return None
    blocks: list[Block] = [Paragraph(
        "Residuals of a model that lacks nothing are white: their autocorrelation stays within ±1.96/√n at every "
        "lag but zero, and their spectrum is flat at the level of their variance. A peak in the spectrum, or an "
        "autocorrelation that decays slowly, is dynamics the model misses.")]
    chart = whiteness_chart(estimate, records[0].dt)
    if chart is not None:
        blocks.append(Figure(chart, f"Whiteness of the residuals of {records[0].source}: autocorrelation against lag "
                                    "with the bounds of white noise, and power spectral density with white noise of "
                                    "the same variance."))
    chart = input_spectra_chart(records, controls_used(estimate.spec))
    if chart is not None:
        blocks.append(Figure(chart, "Power spectral density of the controls the model uses (deviations from trim): "
                                    "the band the maneuvers excite."))
    return Section(id, "Residuals and inputs", tuple(blocks)) if len(blocks) > 1 else None


def time_histories_section(record: FlightRecord | Sequence[FlightRecord] | None, estimate: EstimationResult | None, *,
                           id: str = "time-histories") -> Section | None:
    """Measured against model outputs with ``±2σ`` bands, one figure per record (Hall, Gupta and Tyler,
    Figs. 5, 8)."""
    if record is None or estimate is None or not estimate.model_outputs:
        return None
    records = [record] if hasattr(record, "data") else list(record)
    blocks: list[Block] = [Paragraph(
        "Each output as measured (solid) and as the identified model gives it (dashed), with a band of ±2σ about the "
        "model, σ² the estimated noise variance of the output (the diagonal of R). Where the band brackets the "
        "measurement's scatter, the residuals are noise; a systematic excursion is a missing effect.")]
    for k, rec in enumerate(records):
        chart = time_history_chart(rec, estimate, k)
        if chart is not None:
            blocks.append(Figure(chart, f"Measured and identified-model outputs of {rec.source}, ±2σ bands "
                                        "(Hall, Gupta and Tyler, Figs. 5 and 8)."))
    return Section(id, "Time histories: measured against model", tuple(blocks)) if len(blocks) > 1 else None


def stepwise_chart(structure) -> Chart | None:
    """R² and the total F-ratio against the number of parameters, per coefficient (Hall, Gupta and Tyler, Fig. 3).

    The line follows the steps in order from the forced terms; the star is the model kept (for
    Hall, Gupta and Tyler's criterion, the global maximum of the total F-ratio); open markers are removals and
    a dotted line the deletions made after selection (``pruned``). None when nothing was regressed.
    """
    steps = list(structure.steps.items())
    if not steps:
        return None
    cols = min(len(steps), 3)
    groups = math.ceil(len(steps) / cols)
    grid: list[list[Panel]] = [[Panel() for _ in range(cols)] for _ in range(2 * groups)]
    for i, (coef, result) in enumerate(steps):
        g, c = divmod(i, cols)
        path = [{"action": "start", **result.start}, *result.history]
        best = path[result.best_step]
        pruned = [best, *result.pruned]
        for row, key, label in ((2 * g, "r2", "R² (–)"), (2 * g + 1, "total_f", "total F-ratio (–)")):
            values = [h[key] for h in path]
            finite = [v for v in values if v is not None and v > 0]
            series = [Series("line", floats(h["n_params"] for h in path), floats(none_nan(values)),
                             label="stepwise path", color=BLUE, marker="o", size=4.5)]
            removed = [h for h in path if h["action"] == "remove"]
            if removed:
                series.append(Series("points", floats(h["n_params"] for h in removed),
                                     floats(none_nan(h[key] for h in removed)), label="term removed",
                                     color=BLUE, marker="o", filled=False, size=7))
            if result.pruned:
                series.append(Series("line", floats(h["n_params"] for h in pruned),
                                     floats(none_nan(h[key] for h in pruned)), label="pruned after selection",
                                     color=GREEN, style=":", marker="v", size=4.5))
            series.append(Series("points", floats([best["n_params"]]), floats(none_nan([best[key]])),
                                 label=f"model kept ({result.criterion})", color=VERMILLION, marker="*", size=12))
            log = key == "total_f" and len(finite) > 1 and max(finite) / min(finite) > 30.0
            grid[row][c] = Panel(
                tuple(series), title=coef if row == 2 * g else "", ylabel=label if c == 0 else "",
                xlabel="number of parameters (–)" if row == 2 * g + 1 else "", integer_x=True,
                yscale="log" if log else "linear")
    rows = 2 * groups
    return Chart(tuple(p for row in grid for p in row), rows=rows, cols=cols, height_in=2.0 * rows + 0.3)


def time_history_chart(record, estimate, index: int = 0) -> Chart | None:
    """Measured and model outputs of record ``index`` with ``model ± 2σ`` bands (Hall, Gupta and Tyler, Figs. 5, 8).

    ``σ = sqrt(R_i)``, the estimate's noise standard deviation of output i; "measured" is the model
    output plus the residual, exactly what the fit compared. The controls of the record that move
    are drawn below. None when the estimate kept no model outputs.
    """
    if len(estimate.model_outputs) <= index:
        return None
    model = np.asarray(estimate.model_outputs[index])
    measured = model + np.asarray(estimate.residuals[index])
    t = np.asarray(record.t)[: len(model)]
    step = stride(len(t))
    sigma = np.sqrt(np.asarray(estimate.R, dtype=float))
    panels = []
    for i, name in enumerate(estimate.spec.outputs):
        scale, _ = display_unit(name)
        series = (
            Series("line", floats(t[::step]), floats(measured[::step, i] * scale), label="measured", color=MEASURED,
                   width=0.8),
            Series("line", floats(t[::step]), floats(model[::step, i] * scale), label="identified model",
                   color=MODEL, style="--", width=1.5),
            Series("band", floats(t[::step]), floats((model[::step, i] - 2 * sigma[i]) * scale),
                   floats((model[::step, i] + 2 * sigma[i]) * scale), label="model ± 2σ", color=MODEL, alpha=0.22),
        )
        panels.append(Panel(series, ylabel=axis_label(name)))
    controls = [c for c in controls_used(estimate.spec) if c in record and np.ptp(record[c][: len(t)]) > 0.0]
    if controls:
        series = tuple(Series("line", floats(t[::step]), floats((record[c][: len(t)][::step] - record[c][0]) * DEG),
                              label=f"{c} ({CONTROL_NAMES[c]})", color=INPUTS[c], style=("-", "-.", ":")[k])
                       for k, c in enumerate(controls))
        panels.append(Panel(series, ylabel="control from trim (deg)"))
    last = panels[-1]
    panels[-1] = dataclasses.replace(last, xlabel="time (s)")
    return Chart(tuple(panels), rows=len(panels), sharex=True, height_in=1.3 * len(panels) + 0.5)


def coefficient_alpha_chart(estimate, alpha_range: tuple[float, float]) -> Chart | None:
    """Identified coefficients against alpha over ``alpha_range`` (rad), with ``±2σ`` bands.

    A panel per curve of :func:`sid.estimation.curves.coefficient_curves`: each group of terms that varies
    with alpha, and the sideslip derivative of each lateral coefficient (Hall, Gupta and Tyler's
    Fig. 9) even where it is constant. None when the model has no such group.
    """
    curves = coefficient_curves(estimate, alpha_range)
    if not curves:
        return None
    panels = []
    for curve in curves:
        coef, rest = curve.coefficient, curve.rest
        spread = 2.0 * curve.std
        ylabel = f"{coef} (–)" if curve.static else f"{coef} per {rest.name} ({term_unit(rest)})"
        panels.append(Panel((
            Series("line", floats(curve.alpha * DEG), floats(curve.value), label="identified", color=BLUE),
            Series("band", floats(curve.alpha * DEG), floats(curve.value - spread), floats(curve.value + spread),
                   label="± 2σ (parameter covariance)", color=BLUE, alpha=0.22),
        ), title=f"{coef}(alpha)" if curve.static else f"{coef}: {rest.name}",
            xlabel="alpha (deg)", ylabel=ylabel))
    # three to a row: a flight condition's longitudinal or lateral curves take one row of the page
    cols = min(len(panels), 3)
    rows = math.ceil(len(panels) / cols)
    return Chart(tuple(panels), rows=rows, cols=cols, height_in=2.2 * rows + 0.3)


def identification_report(records: FlightRecord | Sequence[FlightRecord], estimate: EstimationResult,
                          structure: StructureResult | None = None, *, title: str | None = None,
                          responses: Sequence = (), retested: Retested | None = None) -> Report:
    """The report of ``sidplan identify``: structure, the re-test of ``retested`` if one was run,
    estimates, time histories (one figure per record), residuals (and, for a frequency-domain
    estimate, its band and the Bode plots of ``responses``)."""
    records = [records] if hasattr(records, "data") else list(records)
    return Report.of(title or f"Identification of {', '.join(r.source for r in records)}", [
        structure_section(structure), retest_section(retested), estimates_section(estimate, records), frequency_section(estimate, responses),
        time_histories_section(records, estimate), residuals_section(records, estimate),
    ], f"{flight_condition(records)}. Model '{estimate.spec.name}', {estimate.method}.")
