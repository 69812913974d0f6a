"""The document of ``sidplan design``: the verdict, the iterations, the plan's bounds, maneuver,
Monte Carlo check, and the identification of its simulated flight."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from maneuvers.flyable import sequence
from planner.evaluate import is_constant
from planner.plan import CONFIDENCE, CONSISTENT
from planner.reporting.common import CONTROL_NAMES, DEG, display_unit, parameter_unit
from planner.reporting.figures import parameters_chart
from planner.reporting.identification import estimates_section, structure_section, time_histories_section
from planner.reporting.maneuver import maneuver_section
from reports.chart import BLACK, BLUE, CYCLE, MARKERS, VERMILLION, Chart, Panel, Series, floats
from reports.document import Block, Figure, Paragraph, Report, Section, Table, num

if TYPE_CHECKING:
    from planner.plan import Plan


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
    the trade of flight time against the worst bound, the plan's bounds and weak directions, its
    maneuver and pilot card (and, for classical inputs, the sequence card), the Monte Carlo check when
    run, and the structure, estimates and time histories of the plan's simulated flight."""
    if plan is None or not plan.iterations:
        return []
    final = plan.final
    evaluation = final.evaluation
    sections = [
        _summary_section(plan), _iterations_section(plan), _trade_section(plan), _bounds_section(evaluation),
        maneuver_section(final.maneuver, plan.experiment.condition.describe(), id="plan-maneuver",
                         title="The plan's maneuver"),
        sequence_section(final.maneuver) if plan.experiment.inputs == "classical" else None,
        _monte_carlo_section(plan.monte_carlo),
        structure_section(evaluation.structure),
        estimates_section(evaluation.estimate, evaluation.record),
        time_histories_section(evaluation.record, evaluation.estimate),
    ]
    return [s for s in sections if s is not None]


def _summary_section(plan: Plan) -> Section:
    experiment, final = plan.experiment, plan.final
    targets = ", ".join(f"{'every parameter' if n == '*' else n} {t:.3g}" for n, t in experiment.targets.items()) or "none"
    facts = [
        ("verdict", "all targets met" if plan.met else "targets NOT met"),
        ("objective", {"targets": "meet every target", "bounds": "the smallest worst bound within the duration",
                       "time": "the shortest maneuver that meets every target"}[plan.objective]),
        ("truth aircraft", experiment.truth),
        ("trim condition", experiment.condition.describe()),
        ("identification model", f"{experiment.model.name} ({len(experiment.model.parameter_names)} parameters declared)"),
        ("limits", _limits_text(experiment.limits)),
        ("targets (relative bound)", targets),
        ("record", f"{experiment.rate_hz:g} Hz, sensor-noise draw {experiment.seed}"),
        ("iterations", f"{len(plan.iterations)}; the plan is iteration {final.index}"),
        ("plan's maneuver", f"{final.maneuver.name or 'unnamed'}, {final.evaluation.duration:.2f} s"),
    ]
    summary: list[Block] = [
        Paragraph(plan.message),
        Table(("item", "value"), tuple(facts), "The experiment and the verdict.", "ll"),
        Paragraph("The last three sections show structure determination, the estimates and the time histories of "
                  "the plan's maneuver flown on the truth aircraft with sensor noise: what the test flight is "
                  "predicted to give."),
    ]
    if plan.weak:
        summary.append(Table(
            ("parameter", "rel. bound", "identified from (s)", "by iteration"),
            tuple((w.parameter, num(w.rel, 3), "none" if w.identified_at is None else f"{w.identified_at:.2f}",
                   "–" if w.iteration is None else str(w.iteration)) for w in plan.weak),
            f"Terms the plan's fit estimates but does not identify (over {100 * plan.weak[0].limit:.0f} %): another "
            "flight's structure selected them, neither the model file nor the plan's did, and no target covers "
            "them. They count in the other bounds; the flight named identifies them.", "lrrl"))
    if plan.timings:
        summary.append(Table(("stage", "wall time (s)"), tuple((k, f"{v:.2f}") for k, v in plan.timings.items()),
                             "Where the design's time went.", "lr"))
    return Section("plan", "Test plan", tuple(summary))


def _iterations_section(plan: Plan) -> Section:
    rows = []
    for it in plan.iterations:
        worst, ratio = it.evaluation.worst
        met = all(b.identifiable for b in it.evaluation.parameters.values())
        rows.append((f"{it.index}{' *' if it.index == plan.final.index else ''}", it.change,
                     f"{it.evaluation.duration:.2f}", worst, num(ratio, 3), "yes" if met else "no"))
    return Section("iterations", "Design iterations", (
        Paragraph("Each iteration flies its input on the truth aircraft, determines the structure, estimates and "
                  "computes the Cramér-Rao bounds; where a bound misses its target the next input changes."),
        Table(("iteration", "change", "duration (s)", "worst parameter", "its bound / target", "all met"), tuple(rows),
              "Iterations (* the plan).", "llrlrl"),
        Figure(iterations_chart(plan), "Relative Cramér-Rao bound of every parameter at every iteration "
                                       "against its target, and the worst bound over its target."),
    ))


def _trade_section(plan: Plan) -> Section | None:
    if not plan.trade:
        return None
    rows = tuple((f"{p.duration:.2f}", num(p.worst_rel, 3), p.worst_parameter, "yes" if p.met else "no",
                  f"{p.iteration}{' *' if p.iteration == plan.final.index else ''}") for p in plan.trade)
    return Section("trade", "Flight time against the bounds", (
        Paragraph("How long the maneuver must fly for the bounds wanted: designs of several durations, each flown "
                  "on the truth aircraft. A row is kept only where it gives a smaller worst bound than every "
                  "shorter one; a longer maneuver that is no better buys nothing."),
        Table(("duration (s)", "worst rel. bound", "its parameter", "all targets met", "iteration"), rows,
              "Trade table: duration against the worst relative Cramér-Rao bound flown (* the plan).", "rrlll"),
        Figure(trade_chart(plan), "Worst relative Cramér-Rao bound against the maneuver's duration."),
    ))


def trade_chart(plan: Plan) -> Chart:
    """The trade table drawn: worst relative bound against duration, the plan starred and, where
    every parameter has one target, that target as a line."""
    trade = plan.trade
    series = [Series("line", floats(p.duration for p in trade), floats(p.worst_rel for p in trade),
                     label="worst relative bound flown", color=BLUE, marker="o")]
    targets = {b.target for b in plan.final.evaluation.parameters.values() if b.target is not None}
    if len(targets) == 1:
        series.append(Series("hline", y=(targets.pop(),), label="target", color=VERMILLION, style="--", width=1.0))
    final = plan.final.evaluation
    series.append(Series("points", floats([final.duration]), floats([final.worst_bound[1]]), label="the plan",
                         color=VERMILLION, marker="*", size=12))
    return Chart((Panel(tuple(series), xlabel="duration (s)", ylabel="worst relative bound (–)"),), rows=1,
                 height_in=3.2)


def _bounds_section(evaluation) -> Section:
    weak = [Paragraph(w.describe(), "mono") for w in evaluation.weak]
    blocks: list[Block] = [_bounds_table(evaluation, "Predicted bounds of the plan: CRB with the sensors' noise, "
                                                     "rel. bound = CRB / |value|.")]
    names = list(evaluation.parameters)
    chart = parameters_chart(names, [b.value for b in evaluation.parameters.values()],
                             [b.crb for b in evaluation.parameters.values()],
                             {n: b.target for n, b in evaluation.parameters.items()})
    if chart is not None:
        blocks.append(Figure(chart, "Every parameter's estimate from the plan's simulated flight with its predicted ±2σ "
                                    "bar, relative to its magnitude, against the ±2 × relative bound its target allows "
                                    "(grey); vermillion, a target missed."))
    if weak:
        blocks.append(Paragraph("Weakest directions of the information (unit eigenvectors of the normalised Fisher "
                                "information, weights by parameter); a small eigenvalue is a combination the maneuver "
                                "hardly separates:"))
        blocks += weak
    return Section("bounds", "Predicted bounds of the plan", tuple(blocks))


def sequence_section(maneuver) -> Section:
    """The sequence card of a classical maneuver: each signal in time order with its channel, shape,
    amplitude (deg, the sense of the first deflection), start and the step width a pilot times."""
    rows = tuple((str(n), f"{e.channel} ({CONTROL_NAMES[e.channel]})", e.shape, f"{e.amplitude * DEG:+.1f}",
                  f"{e.start_s:.1f}", f"{e.width_s:.1f}", f"{e.start_s + e.duration_s:.1f}")
                 for n, e in enumerate(sequence(maneuver), 1))
    return Section("sequence", "Sequence card", (
        Paragraph("The plan's inputs as a pilot flies them, from trim: the width is a pulse's length, a doublet's "
                  "or a multistep's unit step, a half-sine pulse's length, half a period of a sine doublet or a sine."),
        Table(("#", "channel", "shape", "amplitude (deg)", "start (s)", "width (s)", "end (s)"), rows,
              "Sequence card: the classical inputs in time order.", "lllrrrr"),
    ))


def _band(mc) -> tuple[float, float]:
    """The band each judged parameter's ratio is held to in ``MonteCarlo.verdict``."""
    return mc.band(len(mc.judged()))


def _judged(name: str, ratio: float, band: tuple[float, float]) -> str:
    """A parameter's flag against ``band`` (:func:`_band`), as ``MonteCarlo.verdict`` judges it."""
    if is_constant(name):
        return "not judged"
    low, high = band
    return "in band" if low <= ratio <= high else "OUTSIDE"


def _monte_carlo_section(mc) -> Section | None:
    if mc is None:
        return None
    band = _band(mc)
    low, high = band
    ratios = np.asarray(mc.std) / np.asarray(mc.crb)
    rows = tuple((n, num(m), num(s, 3), num(c, 3), num(r, 3), _judged(n, r, band))
                 for n, m, s, c, r in zip(mc.names, mc.mean, mc.std, mc.crb, ratios))
    outside = [f"{n} ({num(r, 3)})" for n, r in zip(mc.names, ratios) if _judged(n, r, band) == "OUTSIDE"]
    detail = ("; above the band the predicted bound is optimistic, below it pessimistic: " + ", ".join(outside)
              if outside else "")
    return Section("monte-carlo", "Monte Carlo check of the bounds", (
        Paragraph(f"The plan's maneuver estimated again over {mc.draws} noise draws: maximum likelihood is efficient "
                  "when its scatter matches the Cramér-Rao bound (ratio 1); a ratio well above 1 means the "
                  f"bounds are optimistic. The bounds are confirmed when the median ratio lies within "
                  f"{CONSISTENT[0]:g}-{CONSISTENT[1]:g} and each parameter's within {low:.2f}-{high:.2f}: the "
                  f"range {mc.draws} draws' standard deviations spread over when every bound is right (chi-square, "
                  f"{100 * CONFIDENCE:g} % for all {len(mc.judged())} together), never narrower than "
                  f"{CONSISTENT[0]:g}-{CONSISTENT[1]:g}. The constants, often zero at trim by symmetry, are not judged."),
        Paragraph(f"{mc.verdict()}{detail}."),
        Table(("parameter", "mean", "scatter (std)", "CRB", "scatter / CRB", f"{low:.2f}-{high:.2f}"), rows,
              "Monte Carlo estimates against the predicted bounds; OUTSIDE flags a ratio outside the band.", "lrrrrl"),
        Figure(monte_carlo_chart(mc), "Monte Carlo scatter of the estimates against the Cramér-Rao bounds."),
    ))


def monte_carlo_chart(mc) -> Chart:
    """Scatter of the Monte Carlo estimates against the predicted Cramér-Rao bounds.

    Top: both relative to ``|mean|`` (log scale). Bottom: their ratio, 1 for an efficient
    estimator, with the band each parameter's ratio is held to (``MonteCarlo.band``).
    """
    names = tuple(mc.names)
    x = np.arange(len(names), dtype=float)
    mean = np.abs(np.asarray(mc.mean, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        rel_std = np.where(mean > 0, np.asarray(mc.std) / mean, np.nan)
        rel_crb = np.where(mean > 0, np.asarray(mc.crb) / mean, np.nan)
        ratio = np.asarray(mc.std) / np.asarray(mc.crb)
    band = _band(mc)
    low, high = band
    out = np.array([_judged(n, r, band) == "OUTSIDE" for n, r in zip(names, ratio)], dtype=bool)
    top = Panel((
        Series("points", floats(x - 0.12), floats(rel_std), label=f"Monte Carlo scatter ({mc.draws} draws)",
               color=BLUE, marker="o"),
        Series("points", floats(x + 0.12), floats(rel_crb), label="Cramér-Rao bound", color=VERMILLION,
               marker="D", filled=False),
    ), ylabel="std / |mean| (–)", yscale="log", categories=names)
    bottom = Panel((
        Series("band", floats([-0.6, len(names) - 0.4]), floats([low] * 2), floats([high] * 2),
               label=f"bound confirmed ({low:.2f}-{high:.2f})", color="#999999", alpha=0.25),
        Series("hline", y=(1.0,), label="efficient (scatter = bound)", color=BLACK, style="--", width=1.0),
        Series("points", floats(x[~out]), floats(ratio[~out]), label="scatter / bound", color=BLACK, marker="s",
               size=4.5),
        Series("points", floats(x[out]), floats(ratio[out]), label="outside the band", color=VERMILLION, marker="X",
               size=7),
    ), ylabel="scatter / bound (–)", categories=names)
    return Chart((top, bottom), rows=2, height_in=6.2, height_ratios=(1.0, 1.0))


def iterations_chart(plan) -> Chart:
    """Every design iteration's relative bounds against the targets, and the worst one per iteration.

    Top: per parameter (union over the iterations, as structure determination may choose other
    terms each time) the relative Cramér-Rao bound of each iteration, the targets as bars, and the
    linear design's prediction for the plan where it gave one. Bottom: the worst bound over its
    target against the iteration, the plan's iteration starred.
    """
    names: list[str] = []
    for it in plan.iterations:
        names += [n for n in it.evaluation.parameters if n not in names]
    k = len(plan.iterations)
    series = []
    for j, it in enumerate(plan.iterations):
        shift = (j - (k - 1) / 2) * min(0.6 / max(k, 1), 0.14)
        xs = [names.index(n) + shift for n in it.evaluation.parameters]
        mark = "final plan, " if it.index == plan.final.index else ""
        series.append(Series("points", floats(xs), floats(b.rel for b in it.evaluation.parameters.values()),
                             label=f"{mark}iteration {it.index}", color=CYCLE[j % len(CYCLE)],
                             marker=MARKERS[j % len(MARKERS)], size=5.5 if mark else 4.5))
    final = plan.final
    if final.predicted:
        shown = [n for n in final.predicted if n in names]
        series.append(Series("points", floats(names.index(n) for n in shown), floats(final.predicted[n] for n in shown),
                             label="linear design's prediction (plan)", color=BLACK, marker="o", filled=False, size=7))
    targets = [(names.index(n), b.target) for n, b in final.evaluation.parameters.items() if b.target is not None]
    if targets:
        series.append(Series("points", floats(x for x, _ in targets), floats(t for _, t in targets),
                             label="target", color=VERMILLION, marker="_", size=16, width=2.0))
    top = Panel(tuple(series), ylabel="relative Cramér-Rao bound (–)", yscale="log",
                categories=tuple(names))
    worst = [it.evaluation.worst[1] for it in plan.iterations]
    index = [it.index for it in plan.iterations]
    finite = [w for w in worst if math.isfinite(w) and w > 0] + [1.0]
    bottom = Panel((
        Series("hline", y=(1.0,), label="worst bound = its target", color=VERMILLION, style="--", width=1.0),
        Series("line", floats(index), floats(worst), label="worst bound / its target", color=BLUE, marker="o"),
        Series("points", floats([final.index]), floats([final.evaluation.worst[1]]), label="the plan's iteration",
               color=VERMILLION, marker="*", size=12),
    ), xlabel="iteration (–)", ylabel="worst bound / target (–)",
        yscale="log" if max(finite) / min(finite) > 10.0 else "linear", integer_x=True)
    return Chart((top, bottom), rows=2, height_in=6.6, height_ratios=(1.7, 1.0))


def plan_report(plan: Plan, title: str | None = None) -> Report:
    """The report of ``sidplan design``."""
    name = plan.final.maneuver.name or "maneuver"
    return Report.of(title or f"Test plan: {name}", plan_sections(plan),
                     f"sidplan design on {plan.experiment.truth}, {plan.experiment.condition.describe()}")
