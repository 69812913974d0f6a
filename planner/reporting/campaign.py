"""The document of ``sidplan campaign``: the points flown, what became of each, and every parameter
of the global model against alpha with the local estimates (±2σ), the cell slopes from the values at
neighbouring trims (±2σ), its curve and band and, where the truth is JSBSim, the truth's own
derivatives at the trims (:mod:`sid.truth.probe`)."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from planner.reporting.common import DEG, parameter_unit
from reports.chart import BLACK, BLUE, VERMILLION, Chart, Panel, Series, floats
from reports.document import Figure, Paragraph, Report, Section, Table, num

if TYPE_CHECKING:
    from planner.campaign import Campaign, CampaignPoint

PROBED = ("alpha", "beta", "phat", "qhat", "rhat", "de", "da", "dr")
"""Terms the truth-derivative probe differentiates by (a parameter of degree one in one of them)."""


def probe_value(point: CampaignPoint, name: str) -> float | None:
    """The truth's derivative matching parameter ``name`` (``"Cl: beta"``) at ``point``, or None."""
    coef, term = name.split(": ", 1)
    if point.probe is None or term not in PROBED or coef not in point.probe:
        return None
    return float(point.probe[coef][term])


def _points_section(campaign: Campaign) -> Section:
    rows = []
    for p in campaign.points:
        trimmed = "–" if p.trim is None else f"{p.trim.state['V']:.1f}"
        rows.append((f"{p.alpha_deg:.1f}", p.status, trimmed, "yes" if p.pitch_hold else "no",
                     f"{p.duration:.1f}" if p.maneuver else "–", str(len(p.estimates)) if p.estimates else "–", p.reason or "–"))
    experiment = campaign.config.experiment
    lead = (f"{len(campaign.identified)} of {len(campaign.points)} trim points identified on {experiment.truth} at "
            f"{experiment.condition.altitude_m:.0f} m with model '{experiment.model.name}', in {campaign.wall_time_s:.1f} s "
            f"({campaign.workers or 'no'} parallel workers).")
    blocks = [Paragraph(lead)]
    if campaign.reported:
        blocks.append(Paragraph("Points not identified do not enter the global model: "
                                + "; ".join(f"{p.alpha_deg:.1f} deg ({p.status})" for p in campaign.reported) + "."))
    blocks.append(Table(("alpha (deg)", "status", "V trim (m/s)", "pitch hold", "maneuver (s)", "parameters", "reason"),
                        tuple(rows), "Every trim point of the campaign.", "rlrlrrl"))
    return Section("points", "Trim points", tuple(blocks))


def _orders(fit) -> str:
    """The curve's polynomial order, or the orders it averages with their weights."""
    if fit.weights:
        return f"0-{fit.order} weighted " + "/".join(f"{w:.2f}" for w in fit.weights)
    return str(fit.order)


def _term_panel(campaign: Campaign, name: str) -> Panel:
    fit = campaign.global_model.terms[name]
    grid = np.linspace(*fit.alpha_range, 61)  # not beyond the parameter's own points: the curve is not extrapolated
    value, std = fit.evaluate(grid)
    bars_x, bars_y = [], []
    for a, v, s in zip(fit.alpha, fit.value, fit.std):
        bars_x += [a * DEG, a * DEG, None]
        bars_y += [v - 2.0 * s, v + 2.0 * s, None]
    structure = f"order{'s' if fit.weights else ''} {_orders(fit)}" + (f", steps at {', '.join(f'{k * DEG:.1f}' for k in fit.knots)} deg" if fit.knots else "")
    series = [
        Series("band", floats(grid * DEG), floats(value - 2.0 * std), floats(value + 2.0 * std),
               label="global model ± 2σ", color=BLUE, alpha=0.22),
        Series("line", floats(grid * DEG), floats(value), label=f"global model ({structure})", color=BLUE),
        Series("line", tuple(bars_x), tuple(bars_y), color=BLACK, width=1.0),
        Series("points", floats(fit.alpha * DEG), floats(fit.value), label="local estimate ± 2σ", color=BLACK, marker="o"),
    ]
    if fit.cells:
        spans_x, spans_y = [], []
        for low, high, v, s in fit.cells:
            middle = 0.5 * (low + high) * DEG
            spans_x += [low * DEG, high * DEG, None, middle, middle, None]
            spans_y += [v, v, None, v - 2.0 * s, v + 2.0 * s, None]
        series.append(Series("line", tuple(spans_x), tuple(spans_y), label="cell slope from the values ± 2σ",
                             color=BLACK, width=2.0))
    truth = [(p.alpha * DEG, probe_value(p, name)) for p in campaign.identified]
    truth = [(a, v) for a, v in truth if v is not None]
    if truth:
        series.append(Series("points", tuple(a for a, _ in truth), tuple(v for _, v in truth), label="truth (JSBSim probe)",
                             color=VERMILLION, marker="x", size=6.0))
    return Panel(tuple(series), title=name, xlabel="alpha (deg)", ylabel=f"{name} ({parameter_unit(name)})")


def _coefficient_sections(campaign: Campaign) -> list[Section]:
    if campaign.global_model is None:
        return [Section("global", "Global model", (Paragraph("No point was identified: there is no global model."),))]
    by_coefficient: dict[str, list[str]] = {}
    for name, fit in campaign.global_model.terms.items():
        if len(fit.alpha) >= 2:  # a single point is no curve
            by_coefficient.setdefault(name.split(": ", 1)[0], []).append(name)
    sections = []
    for coef, names in by_coefficient.items():
        panels = tuple(_term_panel(campaign, n) for n in names)
        cols = min(len(panels), 2)
        rows = math.ceil(len(panels) / cols)
        fits = campaign.global_model.terms
        table = Table(("parameter", "points", "cells", "order", "steps at (deg)", "scatter beyond bounds", "value at middle"),
                      tuple((n, str(len(fits[n].alpha)), str(len(fits[n].cells)), _orders(fits[n]),
                             ", ".join(f"{k * DEG:.1f}" for k in fits[n].knots) or "–", num(fits[n].scatter, 3),
                             num(float(fits[n].evaluate(fits[n].center)[0][0]))) for n in names),
                      "Polynomial order: each from 0 to the highest the points allow, weighted by its approximate "
                      "posterior probability (Schwarz's criterion), the curve and its band their mixture's (where a "
                      "parameter's structure is selected instead, and for a derivative by alpha with cell slopes: "
                      "the lowest order that no higher power of alpha improves significantly, by the partial "
                      "F-ratio). The points are weighted by their bounds and the scatter beyond them (the standard "
                      "deviation the points show besides their bounds), which the band includes. A derivative by "
                      "alpha is fitted to the cell slopes besides, each the mean of the derivative between two "
                      "neighbouring trims from the coefficient's values there; steps: the flown alphas where the "
                      "derivative changes at once (a kink of the coefficient), kept where significant.", "lrrrrrr")
        sections.append(Section(f"global-{coef}", f"{coef} against alpha", (
            Figure(Chart(panels, rows=rows, cols=cols, height_in=2.3 * rows + 0.4),
                   f"{coef}: the local estimates with ±2σ (their Cramér-Rao bounds), the cell slopes from the values "
                   "at the trims with ±2σ, the global curve with its ±2σ band, and the truth's derivatives where "
                   "the truth is JSBSim."),
            table,
        )))
    return sections


def campaign_report(campaign: Campaign) -> Report:
    """The report of ``sidplan campaign``."""
    experiment = campaign.config.experiment
    return Report.of(f"Campaign on {experiment.truth}: model '{experiment.model.name}'",
                     [_points_section(campaign), *_coefficient_sections(campaign)],
                     f"trim alphas {', '.join(f'{a:g}' for a in campaign.config.alpha_deg)} deg")
