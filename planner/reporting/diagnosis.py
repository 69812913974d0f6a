"""The document of a diagnosis: what was added, the fit before and after, the residuals."""
from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from planner.reporting.common import display_unit, flight_condition, parameter_unit, stride
from planner.reporting.identification import estimates_section, structure_section, time_histories_section
from reports.chart import BLUE, Chart, Panel, Series, floats
from reports.document import Block, Figure, Paragraph, Report, Section, Table, num, percent

if TYPE_CHECKING:
    from sid.diagnosis.result import Diagnosis
    from sid.data.record import FlightRecord
    from sid.structure.determine import StructureResult


def _effect_value(effect: str, value: float) -> str:
    """An added effect's value: a term's estimate with its unit, a sensor error as an engineer reads it."""
    from sid.diagnosis.effects.sensors import describe_value
    from sid.model.terms import SensorEffect, parse_effect

    parsed = parse_effect(effect)
    if isinstance(parsed, SensorEffect):
        return describe_value(parsed, value)
    unit = parameter_unit(effect)
    return num(value) if unit == "–" else f"{num(value)} {unit}"


def diagnosis_section(diagnosis: Diagnosis | None, record: FlightRecord | None = None, *,
                      id: str = "diagnosis") -> Section | None:
    """What :func:`sid.diagnosis.tracing.diagnose` found: its verdict, the effects added (value, statistic,
    gain, evidence), the sensor corrections, the fit of every output and the residuals' whiteness
    before and after, and (given the record) the residuals before and after."""
    if diagnosis is None:
        return None
    before, after = diagnosis.before, diagnosis.after
    blocks: list[Block] = [
        Paragraph(diagnosis.message),
        Paragraph(f"Mean NRMSE {before.nrmse:.4f} before and {after.nrmse:.4f} after, an improvement of "
                  f"{100.0 * diagnosis.improvement:.1f} %; tests at {100.0 * diagnosis.confidence:g} % confidence."),
    ]
    if diagnosis.added:
        rows = tuple((str(k), a.effect, _effect_value(a.effect, a.value), f"{a.statistic:.1f} ({a.likelihood})",
                      percent(a.gain), a.evidence) for k, a in enumerate(diagnosis.added, 1))
        blocks.append(Table(("#", "effect", "value", "statistic", "gain %", "evidence"), rows,
                            "Effects added, in the order found: the likelihood-ratio (or reconstruction) statistic "
                            "each was added on, and its gain, the drop in mean NRMSE relative to before it.", "lllrrl"))
    if diagnosis.corrections:
        blocks.append(Table(("sensor error", "total correction"),
                            tuple((e, _effect_value(e, v)) for e, v in diagnosis.corrections.items()),
                            "Corrections applied to the records.", "ll"))
    if diagnosis.findings:
        blocks.append(Table(("finding", "value", "statistic", "note", "evidence"),
                            tuple((f.effect, _effect_value(f.effect, f.value), f"{f.statistic:.1f} ({f.likelihood})", f.note or "–",
                                   f.evidence) for f in diagnosis.findings),
                            "Findings, not added to the model: instrument errors on channels the model neither reads nor "
                            "fits, and effects too small a share of the model error to be told from it (the note says which).", "llrll"))
    rows = tuple((name, num(before.fits[name].nrmse, 3) if name in before.fits else "–", num(fit.nrmse, 3))
                 for name, fit in after.fits.items())
    blocks.append(Table(("output", "NRMSE before", "NRMSE after"), rows, "Fit of each output before and after.", "lrr"))
    blocks.append(Paragraph(f"Residuals before: {diagnosis.analysis_before.verdict()}. After: "
                            f"{diagnosis.analysis_after.verdict()}."))
    if record is not None:
        chart = residuals_chart(record, before, after)
        if chart is not None:
            blocks.append(Figure(chart, "Residuals (measured - model) before and after adding the effects, with ±2σ "
                                        "of the final noise estimate."))
    return Section(id, "Model diagnosis", tuple(blocks))


def residuals_chart(record, before, after, index: int = 0) -> Chart | None:
    """Residuals (measured - model) of each output before and after a diagnosis, with ``±2σ`` of after."""
    if len(before.residuals) <= index or len(after.residuals) <= index:
        return None
    v0, v1 = np.asarray(before.residuals[index]), np.asarray(after.residuals[index])
    t = np.asarray(record.t)[: len(v1)]
    step = stride(len(t))
    sigma = np.sqrt(np.asarray(after.R, dtype=float))
    panels = []
    common = [o for o in after.spec.outputs if o in before.spec.outputs]
    for k, name in enumerate(common):
        i0, i1 = before.spec.outputs.index(name), after.spec.outputs.index(name)
        scale, _ = display_unit(name)
        zero = np.zeros(len(t[::step]))
        panels.append(Panel((
            Series("line", floats(t[::step]), floats(v0[::step, i0] * scale), label="before", color="#777777", width=0.9),
            Series("line", floats(t[::step]), floats(v1[::step, i1] * scale), label="after", color=BLUE, width=0.9),
            Series("band", floats(t[::step]), floats(zero - 2 * sigma[i1] * scale), floats(zero + 2 * sigma[i1] * scale),
                   label="± 2σ after", color=BLUE, alpha=0.18),
        ), ylabel=f"{name} residual ({display_unit(name)[1]})"))
    if not panels:
        return None
    panels[-1] = dataclasses.replace(panels[-1], xlabel="time (s)")
    return Chart(tuple(panels), rows=len(panels), sharex=True, height_in=1.2 * len(panels) + 0.5)


def diagnosis_report(records: FlightRecord | Sequence[FlightRecord], diagnosis: Diagnosis,
                     structure: StructureResult | None = None, *, title: str | None = None) -> Report:
    """The report of ``sidplan diagnose``: the diagnosis, then the final model's structure, estimates and fit."""
    records = [records] if hasattr(records, "data") else list(records)
    return Report.of(title or f"Diagnosis of {', '.join(r.source for r in records)}", [
        diagnosis_section(diagnosis, records[0]), structure_section(structure),
        estimates_section(diagnosis.after, records), time_histories_section(records, diagnosis.after),
    ], f"{flight_condition(records)}. Model '{diagnosis.after.spec.name}', {diagnosis.after.method}.")
