"""The one content model of a report, and the builders that fill it from result objects.

A :class:`Report` is a title and a list of :class:`Section`; a section is an ordered list of
blocks: :class:`Paragraph`, :class:`Table` (a header and rows of text) and :class:`Figure` (a
caption and a :class:`reports.figures.Chart`). It is plain data: :meth:`Report.to_dict` and
:meth:`Report.from_dict` round-trip it through ``report.json``, from which :mod:`reports.html` and
:mod:`reports.pdf` render the same report, so ``sidplan report RUN_DIR`` can render again without
the run's Python objects.

Builders turn result objects of ``sid``, ``maneuvers`` and ``planner`` into sections; each returns
None (or leaves a section out) when its data is missing, so a report holds only what the run made.
They format what the results hold and never estimate anything. ``planner`` objects are read by their
attributes, not imported: the planner imports the reports, not the other way round.
"""
from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from reports import figures
from reports.figures import DEG, Chart, display_unit, term_unit
from sid.errors import SidplanError
from sid.record import CHANNELS as RECORD_UNITS
from sid.terms import parse_term

if TYPE_CHECKING:
    from maneuvers import Maneuver
    from planner.plan import Plan
    from sid.diagnosis import Diagnosis
    from sid.estimation.base import EstimationResult
    from sid.record import FlightRecord
    from sid.structure import StructureResult

FORMAT = "sidplan-report"
VERSION = 1


class ReportError(SidplanError):
    """A ``report.json`` that cannot be read, or a report asked in an unknown format."""


# --- the content model -----------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Paragraph:
    """Plain text; ``style`` is ``"text"`` or ``"mono"`` (formulas, kept in a fixed-width font)."""

    text: str
    style: str = "text"


@dataclasses.dataclass(frozen=True)
class Table:
    """A table of text cells. ``align`` has one letter per column, ``l`` or ``r`` (numbers)."""

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    caption: str = ""
    align: str = ""

    def __post_init__(self) -> None:
        width = len(self.header)
        for i, row in enumerate(self.rows):
            if len(row) != width:
                raise ValueError(f"table '{self.caption}': row {i} has {len(row)} cells for {width} columns")
        if self.align and len(self.align) != width:
            raise ValueError(f"table '{self.caption}': align '{self.align}' is not one letter per column")

    @property
    def alignment(self) -> str:
        return self.align or "l" * len(self.header)


@dataclasses.dataclass(frozen=True)
class Figure:
    """A chart with its caption."""

    chart: Chart
    caption: str


Block = Paragraph | Table | Figure


@dataclasses.dataclass(frozen=True)
class Section:
    """A titled part of a report: its blocks in reading order; ``id`` is unique in a report."""

    id: str
    title: str
    blocks: tuple[Block, ...]

    @property
    def paragraphs(self) -> list[Paragraph]:
        return [b for b in self.blocks if isinstance(b, Paragraph)]

    @property
    def tables(self) -> list[Table]:
        return [b for b in self.blocks if isinstance(b, Table)]

    @property
    def figures(self) -> list[Figure]:
        return [b for b in self.blocks if isinstance(b, Figure)]


@dataclasses.dataclass(frozen=True)
class Report:
    """A report: a title, a subtitle (what was run, on what) and its sections."""

    title: str
    sections: tuple[Section, ...]
    subtitle: str = ""

    def __post_init__(self) -> None:
        ids = [s.id for s in self.sections]
        repeated = sorted({i for i in ids if ids.count(i) > 1})
        if repeated:
            raise ValueError(f"report '{self.title}': section id(s) {', '.join(repeated)} repeat")

    @classmethod
    def of(cls, title: str, sections: Iterable[Section | None], subtitle: str = "") -> Report:
        """A report of the sections that exist (builders give None where data is missing)."""
        return cls(title, tuple(s for s in sections if s is not None), subtitle)

    def section(self, id: str) -> Section:
        for s in self.sections:
            if s.id == id:
                return s
        raise KeyError(f"report '{self.title}' has no section '{id}' (sections: {', '.join(s.id for s in self.sections)})")

    def labelled(self) -> Iterator[tuple[Section, list[tuple[Block, str]]]]:
        """Each section with its blocks and their labels ("Table 2", "Figure 3", "" for text),
        numbered through the report, so both renderings number alike."""
        counts = {"Table": 0, "Figure": 0}
        for section in self.sections:
            blocks = []
            for block in section.blocks:
                kind = type(block).__name__
                if kind in counts:
                    counts[kind] += 1
                    blocks.append((block, f"{kind} {counts[kind]}"))
                else:
                    blocks.append((block, ""))
            yield section, blocks

    # -- plain data ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The ``report.json`` payload: text, tables and charts as plain values."""
        def block(b: Block) -> dict[str, Any]:
            if isinstance(b, Paragraph):
                return {"type": "paragraph", "text": b.text, "style": b.style}
            if isinstance(b, Table):
                return {"type": "table", "caption": b.caption, "header": list(b.header),
                        "rows": [list(r) for r in b.rows], "align": b.align}
            return {"type": "figure", "caption": b.caption, "chart": b.chart.to_dict()}

        return {
            "format": FORMAT, "version": VERSION, "title": self.title, "subtitle": self.subtitle,
            "sections": [{"id": s.id, "title": s.title, "blocks": [block(b) for b in s.blocks]} for s in self.sections],
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "report.json") -> Report:
        """The report of :meth:`to_dict`'s payload; a :class:`ReportError` naming what is wrong."""
        if not isinstance(data, Mapping) or data.get("format") != FORMAT:
            raise ReportError(f"{source}: not a sidplan report (no \"format\": \"{FORMAT}\")")
        if data.get("version") != VERSION:
            raise ReportError(f"{source}: report format version {data.get('version')!r}; this sidplan reads version {VERSION}")
        try:
            sections = []
            for s in data["sections"]:
                blocks: list[Block] = []
                for b in s["blocks"]:
                    if b["type"] == "paragraph":
                        blocks.append(Paragraph(b["text"], b.get("style", "text")))
                    elif b["type"] == "table":
                        blocks.append(Table(tuple(b["header"]), tuple(tuple(r) for r in b["rows"]), b.get("caption", ""),
                                            b.get("align", "")))
                    elif b["type"] == "figure":
                        blocks.append(Figure(Chart.from_dict(b["chart"]), b.get("caption", "")))
                    else:
                        raise ValueError(f"unknown block type {b['type']!r}")
                sections.append(Section(s["id"], s["title"], tuple(blocks)))
            return cls(data["title"], tuple(sections), data.get("subtitle", ""))
        except (KeyError, TypeError, ValueError) as err:
            raise ReportError(f"{source}: malformed report ({type(err).__name__}: {err})") from None


# --- formatting ------------------------------------------------------------------------------


def num(value: float | None, digits: int = 4) -> str:
    """A number in ``digits`` significant digits; ``–`` for None, ``inf`` spelled out."""
    if value is None:
        return "–"
    value = float(value)
    if math.isnan(value):
        return "–"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return f"{value:.{digits}g}"


def percent(fraction: float | None) -> str:
    """A fraction in per cent, 3 significant digits."""
    if fraction is None or math.isnan(fraction):
        return "–"
    return "inf" if math.isinf(fraction) else f"{100.0 * fraction:.3g}"


_STATE = re.compile(r"^x0\[(\w+)\]")
_BIAS = re.compile(r"^bias\((\w+)\)")


def parameter_unit(name: str) -> str:
    """Unit of an estimated parameter: ``COEF: TERM`` per unit of the term, an initial state or a
    bias in its channel's SI unit (``#k`` record suffixes ignored)."""
    if ": " in name:
        return term_unit(parse_term(name.split(": ", 1)[1].split(" #")[0]))
    match = _STATE.match(name) or _BIAS.match(name)
    return RECORD_UNITS.get(match.group(1), "–") if match else "–"


# --- builders: identification ----------------------------------------------------------------


def structure_section(structure: StructureResult | None, *, id: str = "structure") -> Section | None:
    """Model structure determination: per coefficient the selected terms, the step history and
    the seed's Fig. 3, and the start values handed to maximum likelihood."""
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
            "Stepwise regression of each coefficient the record implies (equation error) on the model's terms, "
            "which are forced in, and its candidates: a candidate enters on the largest partial F-ratio above F-in, "
            + ("set for the largest of the candidates offered (Šidák), not for one test, " if sidak else "")
            + "a term leaves when its F-ratio falls below F-out. The model kept is chosen by the criterion "
            f"'{criterion}'" + (" (the global maximum of the total F-ratio, the seed's rule: R² keeps rising as "
                                "terms enter, the total F-ratio does not)." if criterion == "total_f" else ".")
            + " Its least-squares estimates start maximum likelihood."),
        Table(("coefficient", "selected terms", "steps", "kept at step", "R²", "total F", "F-in", "F-out"),
              tuple(summary_rows), "Models selected by stepwise regression.", "llrrrrrr"),
    ]
    chart = figures.stepwise_chart(structure)
    if chart is not None:
        blocks.append(Figure(chart, "R² and total F-ratio as terms enter and leave, per coefficient (seed Fig. 3). "
                                    "The star marks the model kept; open circles are removals."))
    blocks.append(Table(("coefficient", "step", "action", "term", "partial F", "total F", "R²", "parameters"),
                        tuple(history_rows), "Step history (* the model kept). Statistics are those after the step.",
                        "lrllrrrr"))
    blocks.append(Table(
        ("parameter", "start value", "std error", "unit"),
        tuple((n, num(v), num(s), parameter_unit(n)) for n, v, s in zip(structure.spec.parameter_names, structure.start, structure.std)),
        "Equation-error estimates of the selected model: the start of maximum likelihood.", "lrrl"))
    return Section(id, "Model structure (stepwise regression)", tuple(blocks))


def estimates_section(estimate: EstimationResult | None, record: FlightRecord | None = None, *,
                      id: str = "estimates") -> Section | None:
    """The maximum-likelihood estimates with both Cramér-Rao bounds, the fit of every output and,
    given the record (for the alpha range flown), the coefficients against alpha (seed Figs. 6, 9)."""
    if estimate is None or len(estimate.names) == 0:
        return None
    state = "converged" if estimate.converged else "did NOT converge"
    rows = []
    for name, value, crb, col in zip(estimate.names, estimate.values, estimate.crb, estimate.crb_coloured):
        rel = abs(col / value) if value != 0.0 else math.inf
        rows.append((name, num(value), num(crb, 3), num(col, 3), percent(rel), parameter_unit(name)))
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
    if record is not None and "alpha" in record:
        alpha = np.asarray(record["alpha"])
        chart = figures.coefficient_alpha_chart(estimate, (float(alpha.min()), float(alpha.max())))
        if chart is not None:
            blocks.append(Figure(chart, "Identified coefficients against alpha over the range flown, with ±2σ bands "
                                        "from the parameter covariance, the inverse Fisher information (plain bounds; "
                                        "seed Figs. 6 and 9)."))
    return Section(id, "Parameter estimates", tuple(blocks))


def time_histories_section(record: FlightRecord | Sequence[FlightRecord] | None, estimate: EstimationResult | None, *,
                           id: str = "time-histories") -> Section | None:
    """Measured against model outputs with ``±2σ`` bands, one figure per record (seed Figs. 5, 8)."""
    if record is None or estimate is None or not estimate.model_outputs:
        return None
    records = [record] if hasattr(record, "data") else list(record)
    blocks: list[Block] = [Paragraph(
        "Each output as measured (solid) and as the identified model gives it (dashed), with a band of ±2σ about the "
        "model, σ² the estimated noise variance of the output (the diagonal of R). Where the band brackets the "
        "measurement's scatter, the residuals are noise; a systematic excursion is a missing effect.")]
    for k, rec in enumerate(records):
        chart = figures.time_history_chart(rec, estimate, k)
        if chart is not None:
            blocks.append(Figure(chart, f"Measured and identified-model outputs of {rec.source}, ±2σ bands "
                                        "(seed Figs. 5 and 8)."))
    return Section(id, "Time histories: measured against model", tuple(blocks)) if len(blocks) > 1 else None


def frequency_section(estimate: EstimationResult | None, responses: Sequence = (), *, id: str = "frequency") -> Section | None:
    """A frequency-domain estimate's band and resolution, and the records' frequency responses as
    Bode plots beside the identified model's (``responses``: pairs of record and model
    :class:`sid.frequency.response.FrequencyResponse`)."""
    if estimate is None or "band" not in estimate.extras.get("json", {}):
        return None
    band = estimate.extras["json"]["band"]
    resolution = ", ".join(num(r, 3) for r in band["resolution_hz"])
    blocks: list[Block] = [Paragraph(
        f"Estimated in the frequency domain over {num(band['low_hz'], 3)}-{num(band['high_hz'], 3)} Hz at a resolution "
        f"of {resolution} Hz ({', '.join(str(n) for n in band['frequencies'])} frequencies per record): the model's "
        "linear part about each record's mean, fitted to the records' finite Fourier transforms. The bounds are the "
        "frequency-domain Cramér-Rao bounds; the constants, at zero frequency, come from the equation error at the "
        "record means.")]
    if estimate.extras.get("json", {}).get("excluded_terms"):
        blocks.append(Paragraph("Left out of the linear model (degree two or more): "
                                + ", ".join(estimate.extras["json"]["excluded_terms"]) + "."))
    for measured, model in responses:
        blocks.append(Figure(figures.bode_chart(measured, model),
                             f"Frequency response {measured.output}/{measured.input} over the band: the record's "
                             f"(Welch, {num(measured.window_s, 3)} s windows overlapping by half"
                             + (f", conditioned on {', '.join(measured.conditioned_on)}" if measured.conditioned_on else "")
                             + ") beside the identified model's, and the coherence (dotted: 0.8)."))
    return Section(id, "Frequency domain", tuple(blocks))


# --- builders: maneuvers ---------------------------------------------------------------------


def maneuver_section(maneuver: Maneuver | None, condition: str | None = None, *, id: str = "maneuver",
                     title: str = "Maneuver") -> Section | None:
    """The maneuver's inputs (segments and per-channel figures), its time history and energy
    spectrum, and a pilot card; ``condition`` is the trim in words for the card."""
    if maneuver is None:
        return None
    from maneuvers.summary import summarise

    segments = []
    for channel, segs in maneuver.channels.items():
        for seg in segs:
            segments.append((channel, f"{seg.start:.2f}", f"{seg.end:.2f}", figures.describe_signal(seg.signal)))
    channel_rows = []
    for s in summarise(maneuver):
        band = "–" if s.band_hz is None else f"{s.band_hz[0]:.3g}-{s.band_hz[1]:.3g}"
        channel_rows.append((s.channel, f"{s.start:.2f}-{s.end:.2f}", num(s.peak * DEG, 3), num(s.rms * DEG, 3),
                             num(s.rpf, 3), num(s.peak_rate * DEG, 3), band))
    name = f"'{maneuver.name}'" if maneuver.name else "The maneuver"
    return Section(id, title, (
        Paragraph(f"{name} lasts {maneuver.duration:.2f} s; deflections are from trim."),
        Table(("channel", "start (s)", "end (s)", "input"), tuple(segments), "Inputs, in channel order.", "lrrl"),
        Table(("channel", "span (s)", "peak (deg)", "RMS (deg)", "RPF", "peak rate (deg/s)", "energy band (Hz)"),
              tuple(channel_rows), "Per channel over its span: relative peak factor (RPF, 1 for a sine) and the band "
                                   "holding 90 % of the input energy (5 % to 95 %).", "lrrrrrr"),
        Figure(figures.maneuver_chart(maneuver), "Deflections from trim and their energy spectra |U(jω)|²."),
        Figure(figures.pilot_card_chart(maneuver, condition), "Pilot card: the inputs in time order, to fly from trim."),
    ))


# --- builders: planning ----------------------------------------------------------------------


def _limits_text(limits) -> str:
    if limits is None:
        return "none given"
    parts = [f"duration {limits.duration:.1f} s"]
    parts += [f"{c} ±{v * DEG:.1f} deg" for c, v in limits.amplitude.items()]
    parts += [f"{c} rate {v * DEG:.0f} deg/s" for c, v in limits.rate.items()]
    parts += [f"{c} ±{v * display_unit(c)[0]:.3g} {display_unit(c)[1]}" for c, v in limits.excursion.items()]
    return ", ".join(parts)


def _bounds_table(evaluation, caption: str) -> Table:
    rows = []
    for name, b in evaluation.parameters.items():
        rows.append((name, num(b.value), num(b.crb, 3), num(b.rel, 3), num(b.target, 3),
                     "yes" if b.identifiable else "NO", parameter_unit(name)))
    return Table(("parameter", "value", "CRB", "rel. bound", "target", "identifiable", "unit"), tuple(rows),
                 caption, "lrrrrll")


def plan_sections(plan: Plan | None) -> list[Section]:
    """A design report's sections: the verdict and experiment, the iterations against the targets,
    the plan's bounds and weak directions, its maneuver and pilot card, the Monte Carlo check when
    run, and the structure, estimates and time histories of the plan's simulated flight."""
    if plan is None or not plan.iterations:
        return []
    experiment, final = plan.experiment, plan.final
    evaluation = final.evaluation
    condition = experiment.condition.describe()
    targets = ", ".join(f"{'every parameter' if n == '*' else n} {t:.3g}" for n, t in experiment.targets.items()) or "none"
    facts = [
        ("verdict", "all targets met" if plan.met else "targets NOT met"),
        ("truth aircraft", experiment.truth),
        ("trim condition", condition),
        ("identification model", f"{experiment.model.name} ({len(experiment.model.parameter_names)} parameters declared)"),
        ("limits", _limits_text(experiment.limits)),
        ("targets (relative bound)", targets),
        ("record", f"{experiment.rate_hz:g} Hz, sensor-noise seed {experiment.seed}"),
        ("iterations", f"{len(plan.iterations)}; the plan is iteration {final.index}"),
        ("plan's maneuver", f"{final.maneuver.name or 'unnamed'}, {evaluation.duration:.2f} s"),
    ]
    summary: list[Block] = [
        Paragraph(plan.message),
        Table(("item", "value"), tuple(facts), "The experiment and the verdict.", "ll"),
        Paragraph("The last three sections show structure determination, the estimates and the time histories of "
                  "the plan's maneuver flown on the truth aircraft with sensor noise: what the test flight is "
                  "predicted to give."),
    ]
    if plan.timings:
        summary.append(Table(("stage", "wall time (s)"), tuple((k, f"{v:.2f}") for k, v in plan.timings.items()),
                             "Where the design's time went.", "lr"))
    sections = [Section("plan", "Test plan", tuple(summary))]

    rows = []
    for it in plan.iterations:
        worst, ratio = it.evaluation.worst
        met = all(b.identifiable for b in it.evaluation.parameters.values())
        rows.append((f"{it.index}{' *' if it.index == final.index else ''}", it.change, f"{it.evaluation.duration:.2f}",
                     worst, num(ratio, 3), "yes" if met else "no"))
    sections.append(Section("iterations", "Design iterations", (
        Paragraph("Each iteration flies its input on the truth aircraft, determines the structure, estimates and "
                  "computes the Cramér-Rao bounds; where a bound misses its target the next input changes."),
        Table(("iteration", "change", "duration (s)", "worst parameter", "its bound / target", "all met"), tuple(rows),
              "Iterations (* the plan).", "llrlrl"),
        Figure(figures.iterations_chart(plan), "Relative Cramér-Rao bound of every parameter at every iteration "
                                               "against its target, and the worst bound over its target."),
    )))

    weak = [Paragraph(w.describe(), "mono") for w in evaluation.weak]
    blocks: list[Block] = [_bounds_table(evaluation, "Predicted bounds of the plan: CRB with the sensors' noise, "
                                                     "rel. bound = CRB / |value|.")]
    if weak:
        blocks.append(Paragraph("Weakest directions of the information (unit eigenvectors of the normalised Fisher "
                                "information, weights by parameter); a small eigenvalue is a combination the maneuver "
                                "hardly separates:"))
        blocks += weak
    sections.append(Section("bounds", "Predicted bounds of the plan", tuple(blocks)))
    sections.append(maneuver_section(final.maneuver, condition, id="plan-maneuver", title="The plan's maneuver"))

    mc = plan.monte_carlo
    if mc is not None:
        rows = tuple((n, num(m), num(s, 3), num(c, 3), num(s / c, 3)) for n, m, s, c in zip(mc.names, mc.mean, mc.std, mc.crb))
        sections.append(Section("monte-carlo", "Monte Carlo check of the bounds", (
            Paragraph(f"The plan's maneuver estimated again over {mc.draws} noise draws: maximum likelihood is efficient "
                      "when its scatter matches the Cramér-Rao bound (ratio 1); a ratio well above 1 means the "
                      "bounds are optimistic."),
            Table(("parameter", "mean", "scatter (std)", "CRB", "scatter / CRB"), rows,
                  "Monte Carlo estimates against the predicted bounds.", "lrrrr"),
            Figure(figures.monte_carlo_chart(mc), "Monte Carlo scatter of the estimates against the Cramér-Rao bounds."),
        )))
    sections += [s for s in (
        structure_section(evaluation.structure),
        estimates_section(evaluation.estimate, evaluation.record),
        time_histories_section(evaluation.record, evaluation.estimate),
    ) if s is not None]
    return sections


# --- builders: diagnosis ---------------------------------------------------------------------


def _effect_value(effect: str, value: float) -> str:
    """An added effect's value: a term's estimate with its unit, a sensor error as an engineer reads it."""
    from sid.effects.sensors import describe_value
    from sid.terms import SensorEffect, parse_effect

    parsed = parse_effect(effect)
    if isinstance(parsed, SensorEffect):
        return describe_value(parsed, value)
    unit = parameter_unit(effect)
    return num(value) if unit == "–" else f"{num(value)} {unit}"


def diagnosis_section(diagnosis: Diagnosis | None, record: FlightRecord | None = None, *,
                      id: str = "diagnosis") -> Section | None:
    """What :func:`sid.diagnosis.diagnose` found: its verdict, the effects added (value, statistic,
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
    rows = tuple((name, num(before.fits[name].nrmse, 3) if name in before.fits else "–", num(fit.nrmse, 3))
                 for name, fit in after.fits.items())
    blocks.append(Table(("output", "NRMSE before", "NRMSE after"), rows, "Fit of each output before and after.", "lrr"))
    blocks.append(Paragraph(f"Residuals before: {diagnosis.analysis_before.verdict()}. After: "
                            f"{diagnosis.analysis_after.verdict()}."))
    if record is not None:
        chart = figures.residuals_chart(record, before, after)
        if chart is not None:
            blocks.append(Figure(chart, "Residuals (measured - model) before and after adding the effects, with ±2σ "
                                        "of the final noise estimate."))
    return Section(id, "Model diagnosis", tuple(blocks))


# --- whole reports ---------------------------------------------------------------------------


def plan_report(plan: Plan, title: str | None = None) -> Report:
    """The report of ``sidplan design``."""
    name = plan.final.maneuver.name or "maneuver"
    return Report.of(title or f"Test plan: {name}", plan_sections(plan),
                     f"sidplan design on {plan.experiment.truth}, {plan.experiment.condition.describe()}")


def identification_report(record: FlightRecord, estimate: EstimationResult, structure: StructureResult | None = None, *,
                          title: str | None = None, responses: Sequence = ()) -> Report:
    """The report of ``sidplan identify``: structure, estimates, time histories (and, for a
    frequency-domain estimate, its band and the Bode plots of ``responses``)."""
    return Report.of(title or f"Identification of {record.source}", [
        structure_section(structure), estimates_section(estimate, record), frequency_section(estimate, responses),
        time_histories_section(record, estimate),
    ], f"model '{estimate.spec.name}', {estimate.method}")


def diagnosis_report(record: FlightRecord, diagnosis: Diagnosis, structure: StructureResult | None = None, *,
                     title: str | None = None) -> Report:
    """The report of ``sidplan diagnose``: the diagnosis, then the final model's structure, estimates and fit."""
    return Report.of(title or f"Diagnosis of {record.source}", [
        diagnosis_section(diagnosis, record), structure_section(structure),
        estimates_section(diagnosis.after, record), time_histories_section(record, diagnosis.after),
    ], f"model '{diagnosis.after.spec.name}', {diagnosis.after.method}")
