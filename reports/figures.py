"""The reports' figures: plain-data charts built from result objects, drawn with matplotlib (Agg).

A :class:`Chart` holds what a figure shows as numbers and labels only (panels of series, axis labels
with units, legends), so it goes into ``report.json`` and comes back unchanged; :func:`draw` turns it
into a matplotlib figure (Agg, constrained layout), :func:`to_svg` into the SVG the HTML page
inlines, and :mod:`reports.pdf` draws the same chart onto a PDF page. Both renderings therefore
come from one description and look the same.

The builders read results and never estimate anything; the only arithmetic is plot geometry:
unit conversion for display (rad to deg), decimation of long records, the ``±2σ`` bands from a
given noise variance or parameter covariance, and spectra of given inputs.

- :func:`stepwise_chart`: the seed's Fig. 3, R² and total F-ratio against the number of parameters;
- :func:`time_history_chart`: Figs. 5 and 8, measured and model outputs with ``±2σ`` bands;
- :func:`coefficient_alpha_chart`: Figs. 6 and 9, identified coefficients against alpha with bands;
- :func:`residuals_chart`: residuals before and after a diagnosis;
- :func:`monte_carlo_chart`: Monte Carlo scatter of the estimates against the Cramér-Rao bounds;
- :func:`iterations_chart`: every design iteration's bounds against the targets;
- :func:`maneuver_chart`: input time history and energy spectrum;
- :func:`pilot_card_chart`: a kneeboard card of the maneuver.
"""
from __future__ import annotations

import dataclasses
import io
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import matplotlib
import matplotlib.ticker
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from sid.record import CHANNELS as RECORD_UNITS
from sid.terms import Term

WIDTH_IN = 6.5
"""Width of every chart, in: the text width of an A4 page with 0.88 in margins, so the HTML and the
PDF show figures at the same scale and their 8-9 pt text stays readable in print."""

DEG = 180.0 / math.pi

# Okabe-Ito colours: distinguishable with colour-blindness and, with the line styles, in grey print.
BLACK, ORANGE, SKY, GREEN, YELLOW, BLUE, VERMILLION, PURPLE = (
    "#000000", "#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7")
CYCLE = (BLUE, VERMILLION, GREEN, ORANGE, PURPLE, SKY, BLACK)
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")

STYLE: Mapping[str, Any] = {
    "font.family": "DejaVu Sans",
    "font.size": 9.0,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "legend.fontsize": 8.0,
    "legend.framealpha": 0.9,
    "axes.grid": True,
    "grid.color": "0.87",
    "grid.linewidth": 0.6,
    "axes.linewidth": 0.8,
    "lines.linewidth": 1.3,
    # an offset or multiplier text sits where a panel title is; only tiny numbers get one
    "axes.formatter.useoffset": False,
    "axes.formatter.limits": (-6, 7),
    # glyphs as paths: the SVG needs no font and looks the same in every browser
    "svg.fonttype": "path",
    "svg.hashsalt": "sidplan",
    # TrueType in the PDF keeps its text extractable and sharp in print
    "pdf.fonttype": 42,
}

CONTROL_NAMES = {"de": "elevator", "da": "aileron", "dr": "rudder"}
CONTROL_SENSE = {"de": "+ = trailing edge down, nose down", "da": "+ = right wing down",
                 "dr": "+ = nose left"}
"""Sign conventions of the record contract, for the pilot card."""

MAX_POINTS = 2000
"""Longest series a time-history panel draws; longer records are decimated for display."""


# --- the chart description -------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Series:
    """One thing drawn on a panel.

    ``kind`` is ``line`` (x, y), ``points`` (markers only), ``band`` (filled between y and y2),
    ``hline`` (a horizontal line at each y) or ``vline`` (a vertical line at each x). Missing values are None (drawn as gaps). ``style`` is
    a matplotlib line style, ``marker`` a matplotlib marker, ``alpha`` the opacity.
    """

    kind: str
    x: tuple[float | None, ...] = ()
    y: tuple[float | None, ...] = ()
    y2: tuple[float | None, ...] = ()
    label: str = ""
    color: str = BLACK
    style: str = "-"
    marker: str = ""
    width: float = 1.3
    alpha: float = 1.0
    filled: bool = True
    size: float = 5.0


@dataclasses.dataclass(frozen=True)
class Panel:
    """One axes of a chart.

    Labels carry their units. ``categories`` makes x categorical (labels at x = 0, 1, ...). A panel
    with ``text`` lines is a card of monospace text in a frame; one with neither series nor text is
    left blank.
    """

    series: tuple[Series, ...] = ()
    title: str = ""
    xlabel: str = ""
    ylabel: str = ""
    xscale: str = "linear"
    yscale: str = "linear"
    categories: tuple[str, ...] = ()
    integer_x: bool = False
    xlim: tuple[float, ...] = ()
    ylim: tuple[float, ...] = ()
    text: tuple[str, ...] = ()


@dataclasses.dataclass(frozen=True)
class Chart:
    """A figure: ``rows`` x ``cols`` panels (row-major), ``width_in`` x ``height_in`` inches.

    Every labelled series appears once in one legend across the top of the figure, in a row of its
    own: a legend inside a panel would hide data, and one above a panel would meet its title.
    """

    panels: tuple[Panel, ...]
    rows: int
    cols: int = 1
    width_in: float = WIDTH_IN
    height_in: float = 4.0
    sharex: bool = False
    height_ratios: tuple[float, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Chart:
        """The chart of :meth:`to_dict`'s plain data; unknown keys raise ``ValueError``."""
        return _build(cls, data)


_NESTED = {"panels": Panel, "series": Series}


def _build(cls, data: Mapping[str, Any]):
    if not isinstance(data, Mapping):
        raise ValueError(f"{cls.__name__}: expected an object, got {type(data).__name__}")
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = set(data) - known
    if unknown:
        raise ValueError(f"{cls.__name__}: unknown key(s) {', '.join(sorted(unknown))}")
    values = {}
    for key, value in data.items():
        if key in _NESTED:
            value = tuple(_build(_NESTED[key], item) for item in value)
        elif isinstance(value, list):
            value = tuple(value)
        values[key] = value
    return cls(**values)


def floats(values: Iterable[float]) -> tuple[float | None, ...]:
    """Plain floats rounded to 7 significant digits (display precision, a compact ``report.json``
    that reads back equal), non-finite values as None."""
    out = []
    for v in np.asarray(list(values), dtype=float).ravel():
        out.append(float(f"{v:.7g}") if math.isfinite(v) else None)
    return tuple(out)


# --- drawing ---------------------------------------------------------------------------------


def draw(chart: Chart, figure: Figure | None = None, rect: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 1.0)) -> Figure:
    """Draw ``chart`` on a new figure of its size, or within ``rect`` (figure fraction) of ``figure``.

    Call it inside ``matplotlib.rc_context(STYLE)`` (as :func:`to_svg` and :mod:`reports.pdf` do).
    """
    if figure is None:
        fig = Figure(figsize=(chart.width_in, chart.height_in))
        # an Agg canvas of its own: no pyplot, so the process's backend and windows are left alone
        FigureCanvasAgg(fig)
    else:
        fig = figure
    fig.set_layout_engine(ConstrainedLayoutEngine(rect=rect, h_pad=0.03, w_pad=0.03, hspace=0.03, wspace=0.03))
    entries = _legend_entries(chart)
    ncols = _legend_columns(entries, chart.width_in)
    legend_in = 0.2 * math.ceil(len(entries) / ncols) + 0.1 if entries else 0.0
    ratios = list(chart.height_ratios) or [1.0] * chart.rows
    # rows in inches, so the legend row keeps its height whatever the panels' ratios
    ratios = [r * (chart.height_in - legend_in) / sum(ratios) for r in ratios]
    offset = 1 if entries else 0
    grid = fig.add_gridspec(chart.rows + offset, chart.cols, height_ratios=([legend_in] if entries else []) + ratios)
    if entries:
        legend_axes = fig.add_subplot(grid[0, :])
        legend_axes.set_axis_off()
        legend_axes.legend(handles=[_handle(s) for s in entries], loc="center", ncols=ncols, frameon=False,
                           borderaxespad=0.0, handlelength=2.4, columnspacing=1.6)
    first = None
    for n, panel in enumerate(chart.panels):
        row, col = divmod(n, chart.cols)
        ax = fig.add_subplot(grid[row + offset, col], sharex=first if chart.sharex else None)
        first = first or ax
        _draw_panel(ax, panel, X_BINS.get(chart.cols, 3))
        if chart.sharex and row < chart.rows - 1:
            ax.tick_params(labelbottom=False)
    return fig


def _legend_entries(chart: Chart) -> list[Series]:
    seen: dict[str, Series] = {}
    for panel in chart.panels:
        for s in panel.series:
            if s.label and s.label not in seen:
                seen[s.label] = s
    return list(seen.values())


def _legend_columns(entries: Sequence[Series], width_in: float) -> int:
    """As many columns as the longest label allows across the width (8 pt text, about 4.8 pt a
    character, plus the handle and spacing)."""
    if not entries:
        return 1
    entry_pt = 4.8 * max(len(s.label) for s in entries) + 48.0
    return max(1, min(len(entries), 4, int(width_in * 72.0 // entry_pt)))


def _handle(s: Series):
    face = s.color if s.filled else "white"
    if s.kind == "band":
        return Patch(facecolor=s.color, alpha=s.alpha, linewidth=0.0, label=_text(s.label))
    if s.kind == "points":
        return Line2D([], [], linestyle="none", color=s.color, marker=s.marker or "o", markersize=s.size,
                      markerfacecolor=face, markeredgewidth=s.width, label=_text(s.label))
    return Line2D([], [], color=s.color, linestyle=s.style, linewidth=s.width, marker=s.marker or None,
                  markersize=s.size, markerfacecolor=face, label=_text(s.label))


def _text(s: str) -> str:
    # our labels are plain text; a '$' would start matplotlib's mathtext
    return s.replace("$", r"\$")


def _array(values: Sequence[float | None]) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in values], dtype=float)


X_BINS = {1: "auto", 2: 5, 3: 4}
"""Most x intervals by columns of panels: matplotlib's own count assumes narrow tick labels, which
values like 10.25 or -0.0922 in a third of the page's width are not."""


def _draw_panel(ax, panel: Panel, x_bins: int | str) -> None:
    if panel.text:
        ax.set_xticks([])
        ax.set_yticks([])
        ax.grid(False)
        ax.text(0.02, 0.97, _text("\n".join(panel.text)), family="DejaVu Sans Mono", fontsize=8.0,
                va="top", ha="left", transform=ax.transAxes, linespacing=1.35)
        return
    if not panel.series:
        ax.set_axis_off()
        return
    for s in panel.series:
        _draw_series(ax, s)
    ax.set_xscale(panel.xscale)
    ax.set_yscale(panel.yscale)
    if panel.title:
        ax.set_title(_text(panel.title))
    if panel.xlabel:
        ax.set_xlabel(_text(panel.xlabel))
    if panel.ylabel:
        ax.set_ylabel(_text(panel.ylabel))
    if panel.categories:
        ax.set_xticks(range(len(panel.categories)), [_text(c) for c in panel.categories],
                      rotation=55, ha="right", rotation_mode="anchor")
        ax.set_xlim(-0.6, len(panel.categories) - 0.4)
        ax.grid(False, axis="x")
    if not panel.categories and panel.xscale == "linear":
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(nbins=x_bins, integer=panel.integer_x,
                                                                 steps=[1, 2, 2.5, 5, 10]))
    if panel.xlim:
        ax.set_xlim(*panel.xlim)
    if panel.ylim:
        ax.set_ylim(*panel.ylim)


def _draw_series(ax, s: Series) -> None:
    x, y = _array(s.x), _array(s.y)
    face = s.color if s.filled else "white"
    if s.kind == "line":
        ax.plot(x, y, color=s.color, linestyle=s.style, linewidth=s.width, marker=s.marker or None,
                markersize=s.size, markerfacecolor=face, alpha=s.alpha)
    elif s.kind == "points":
        ax.plot(x, y, linestyle="none", color=s.color, marker=s.marker or "o", markersize=s.size,
                markerfacecolor=face, markeredgewidth=s.width, alpha=s.alpha)
    elif s.kind == "band":
        # under the lines, over the grid, whatever the order of the series
        ax.fill_between(x, y, _array(s.y2), color=s.color, alpha=s.alpha, linewidth=0.0, zorder=1.6)
    elif s.kind in ("hline", "vline"):
        line = ax.axhline if s.kind == "hline" else ax.axvline
        for value in (y if s.kind == "hline" else x):
            line(value, color=s.color, linestyle=s.style, linewidth=s.width, alpha=s.alpha)
    else:
        raise ValueError(f"unknown series kind {s.kind!r} (kinds: line, points, band, hline, vline)")


_ID = re.compile(r'(id="|href="#|url\(#)([^")]+)')


def to_svg(chart: Chart, prefix: str) -> str:
    """The chart as an ``<svg>`` element to inline in HTML, its ids ``prefix-0``, ``prefix-1``, ...

    Several matplotlib SVGs in one page would repeat ids (glyphs, clip paths) and the browser
    would resolve every reference to the first; the prefix keeps each figure's ids its own. The
    numbers, in order of appearance, replace matplotlib's names, some of which hash object
    addresses and would change from one run to the next.
    """
    with matplotlib.rc_context(STYLE):
        fig = draw(chart)
        buffer = io.StringIO()
        # no metadata block: a date would change every run, and the rest says nothing to a reader
        fig.savefig(buffer, format="svg", metadata={"Date": None, "Creator": None, "Format": None, "Type": None})
    text = buffer.getvalue()
    text = text[text.index("<svg"):]
    names: dict[str, str] = {}
    return _ID.sub(lambda m: m.group(1) + names.setdefault(m.group(2), f"{prefix}-{len(names)}"), text)


# --- display units and text ------------------------------------------------------------------


def display_unit(channel: str) -> tuple[float, str]:
    """Scale and unit a channel is shown in: angles in deg (deg/s, deg/s²), the rest in SI."""
    unit = RECORD_UNITS.get(channel, "")
    return {"rad": (DEG, "deg"), "rad/s": (DEG, "deg/s"), "rad/s^2": (DEG, "deg/s²"),
            "m/s^2": (1.0, "m/s²"), "kg/m^3": (1.0, "kg/m³")}.get(unit, (1.0, unit or "–"))


def axis_label(channel: str) -> str:
    return f"{channel} ({display_unit(channel)[1]})"


def term_unit(term: Term) -> str:
    """Unit of a parameter multiplying ``term``: 1/rad per power of an angle, ``–`` when dimensionless."""
    power = sum(k for v, k in term.factors if v in ("alpha", "beta", "de", "da", "dr"))
    return "–" if power == 0 else "1/rad" if power == 1 else f"1/rad{'²³⁴⁵⁶⁷⁸⁹'[power - 2] if power <= 9 else f'^{power}'}"


def describe_signal(signal) -> str:
    """One line a pilot can fly: the signal's shape, amplitude (deg) and timing (s)."""
    d = signal.to_dict()
    kind = d["kind"]
    amp = f"{d['amplitude'] * DEG:+.1f} deg" if "amplitude" in d else ""
    if kind == "step":
        return f"step {amp}, held {d['duration']:.2f} s"
    if kind == "pulse":
        return f"pulse {amp} for {d['width']:.2f} s"
    if kind == "doublet":
        return f"doublet {amp} then opposite, {d['dt']:.2f} s each"
    if kind == "multistep":
        pattern = "-".join(str(k) for k in d["pattern"])
        return f"{pattern} multistep {amp} first, unit step {d['dt']:.2f} s"
    if kind == "half_sine_pulse":
        return f"half-sine pulse {amp}, {d['duration']:.2f} s"
    if kind == "sine_doublet":
        return f"sine doublet {amp} first, {d['duration']:.2f} s"
    if kind == "sine":
        return f"sine {amp} at {d['frequency']:.3g} Hz for {d['duration']:.2f} s"
    if kind == "multisine":
        harmonics = d["harmonics"]
        low, high = min(harmonics) / d["period"], max(harmonics) / d["period"]
        peak = float(np.max(np.abs(signal.sample(np.linspace(0.0, signal.duration, 2001))))) * DEG
        return f"multisine {low:.3g}-{high:.3g} Hz ({len(harmonics)} harmonics), peak {peak:.1f} deg, {signal.duration:.2f} s"
    if kind == "sweep":
        return (f"{d['law']} sweep {amp}, {d['f_start']:.3g} to {d['f_end']:.3g} Hz over {d['duration']:.2f} s")
    if kind == "tabulated":
        return f"tabulated input, peak {max(abs(u) for u in d['u']) * DEG:.1f} deg, {signal.duration:.2f} s"
    return f"{kind.replace('_', ' ')}, {signal.duration:.2f} s"


# --- builders: structure determination (seed Fig. 3) -----------------------------------------


def stepwise_chart(structure) -> Chart | None:
    """R² and the total F-ratio against the number of parameters, per coefficient (seed Fig. 3).

    The line follows the steps in order from the forced terms; the star is the model kept (for
    the seed's criterion, the global maximum of the total F-ratio); open markers are removals and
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
            series = [Series("line", floats(h["n_params"] for h in path), floats(_none_nan(values)),
                             label="stepwise path", color=BLUE, marker="o", size=4.5)]
            removed = [h for h in path if h["action"] == "remove"]
            if removed:
                series.append(Series("points", floats(h["n_params"] for h in removed),
                                     floats(_none_nan(h[key] for h in removed)), label="term removed",
                                     color=BLUE, marker="o", filled=False, size=7))
            if result.pruned:
                series.append(Series("line", floats(h["n_params"] for h in pruned),
                                     floats(_none_nan(h[key] for h in pruned)), label="pruned after selection",
                                     color=GREEN, style=":", marker="v", size=4.5))
            series.append(Series("points", floats([best["n_params"]]), floats(_none_nan([best[key]])),
                                 label=f"model kept ({result.criterion})", color=VERMILLION, marker="*", size=12))
            log = key == "total_f" and len(finite) > 1 and max(finite) / min(finite) > 30.0
            grid[row][c] = Panel(
                tuple(series), title=coef if row == 2 * g else "", ylabel=label if c == 0 else "",
                xlabel="number of parameters" if row == 2 * g + 1 else "", integer_x=True,
                yscale="log" if log else "linear")
    rows = 2 * groups
    return Chart(tuple(p for row in grid for p in row), rows=rows, cols=cols, height_in=2.0 * rows + 0.3)


def _none_nan(values: Iterable[float | None]) -> list[float]:
    return [np.nan if v is None else v for v in values]


# --- builders: time histories (seed Figs. 5 and 8) -------------------------------------------


def _stride(n: int) -> int:
    return max(1, math.ceil(n / MAX_POINTS))


def time_history_chart(record, estimate, index: int = 0) -> Chart | None:
    """Measured and model outputs of record ``index`` with ``model ± 2σ`` bands (seed Figs. 5, 8).

    ``σ = sqrt(R_i)``, the estimate's noise standard deviation of output i; "measured" is the model
    output plus the residual, exactly what the fit compared. The controls of the record that move
    are drawn below. None when the estimate kept no model outputs.
    """
    if len(estimate.model_outputs) <= index:
        return None
    model = np.asarray(estimate.model_outputs[index])
    measured = model + np.asarray(estimate.residuals[index])
    t = np.asarray(record.t)[: len(model)]
    step = _stride(len(t))
    sigma = np.sqrt(np.asarray(estimate.R, dtype=float))
    panels = []
    for i, name in enumerate(estimate.spec.outputs):
        scale, _ = display_unit(name)
        series = (
            Series("line", floats(t[::step]), floats(measured[::step, i] * scale), label="measured", color=BLACK, width=0.8),
            Series("line", floats(t[::step]), floats(model[::step, i] * scale), label="identified model",
                   color=VERMILLION, style="--", width=1.5),
            Series("band", floats(t[::step]), floats((model[::step, i] - 2 * sigma[i]) * scale),
                   floats((model[::step, i] + 2 * sigma[i]) * scale), label="model ± 2σ", color=VERMILLION, alpha=0.22),
        )
        panels.append(Panel(series, ylabel=axis_label(name)))
    controls = [c for c in ("de", "da", "dr") if c in record and np.ptp(record[c][: len(t)]) > 0.0]
    if controls:
        series = tuple(Series("line", floats(t[::step]), floats(record[c][: len(t)][::step] * DEG),
                              label=f"{c} ({CONTROL_NAMES[c]})", color=CYCLE[k], style=("-", "--", "-.")[k])
                       for k, c in enumerate(controls))
        panels.append(Panel(series, ylabel="control (deg)"))
    last = panels[-1]
    panels[-1] = dataclasses.replace(last, xlabel="time (s)")
    return Chart(tuple(panels), rows=len(panels), sharex=True, height_in=1.3 * len(panels) + 0.5)


def residuals_chart(record, before, after, index: int = 0) -> Chart | None:
    """Residuals (measured - model) of each output before and after a diagnosis, with ``±2σ`` of after."""
    if len(before.residuals) <= index or len(after.residuals) <= index:
        return None
    v0, v1 = np.asarray(before.residuals[index]), np.asarray(after.residuals[index])
    t = np.asarray(record.t)[: len(v1)]
    step = _stride(len(t))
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


# --- builders: coefficients against alpha (seed Figs. 6 and 9) -------------------------------

LATERAL_COEFFICIENTS = ("CY", "Cl", "Cn")


def coefficient_groups(spec) -> dict[tuple[str, Term], list[tuple[int, str]]]:
    """Terms of each coefficient grouped by what multiplies the powers of alpha.

    ``(coefficient, rest) -> [(k, parameter name)]`` for terms ``alpha^k * rest``; the group's
    curve ``sum theta alpha^k`` is the coefficient of ``rest`` as a function of alpha (``rest = 1``:
    the static coefficient at zero of every other variable).
    """
    groups: dict[tuple[str, Term], list[tuple[int, str]]] = {}
    for coef, c in spec.coefficients.items():
        for term in c.terms:
            rest = Term(tuple(f for f in term.factors if f[0] != "alpha"))
            groups.setdefault((coef, rest), []).append((term.power("alpha"), f"{coef}: {term.name}"))
    return groups


def coefficient_alpha_chart(estimate, alpha_range: tuple[float, float]) -> Chart | None:
    """Identified coefficients against alpha over ``alpha_range`` (rad), with ``±2σ`` bands.

    A panel per group of :func:`coefficient_groups` that varies with alpha, and the sideslip
    derivative of each lateral coefficient (the seed's Fig. 9) even where it is constant. The band
    is ``2 sqrt(a^T P a)``, ``a = (alpha^k)`` and ``P`` the estimate's parameter covariance (the
    inverse Fisher information). None when the model has no such group.
    """
    groups = coefficient_groups(estimate.spec)
    chosen = [(key, members) for key, members in groups.items()
              if any(k > 0 for k, _ in members) or (key[1].name == "beta" and key[0] in LATERAL_COEFFICIENTS)]
    if not chosen:
        return None
    low, high = alpha_range
    if high - low < math.radians(0.5):
        middle = 0.5 * (low + high)
        low, high = middle - math.radians(0.25), middle + math.radians(0.25)
    alpha = np.linspace(low, high, 61)
    names = list(estimate.names)
    covariance = np.asarray(estimate.information.covariance)
    panels = []
    for n, ((coef, rest), members) in enumerate(chosen):
        index = [names.index(name) for _, name in members]
        A = np.stack([alpha**k for k, _ in members], axis=1)
        curve = A @ np.asarray(estimate.values)[index]
        spread = 2.0 * np.sqrt(np.maximum(np.einsum("ni,ij,nj->n", A, covariance[np.ix_(index, index)], A), 0.0))
        static = not rest.factors
        ylabel = f"{coef} (–)" if static else f"{coef} per {rest.name} ({term_unit(rest)})"
        panels.append(Panel((
            Series("line", floats(alpha * DEG), floats(curve), label="identified", color=BLUE),
            Series("band", floats(alpha * DEG), floats(curve - spread), floats(curve + spread),
                   label="± 2σ (parameter covariance)", color=BLUE, alpha=0.22),
        ), title=f"{coef}(alpha), other variables zero" if static else f"{coef}: {rest.name}",
            xlabel="alpha (deg)", ylabel=ylabel))
    cols = min(len(panels), 2)
    rows = math.ceil(len(panels) / cols)
    return Chart(tuple(panels), rows=rows, cols=cols, height_in=2.3 * rows + 0.3)


# --- builders: planning ----------------------------------------------------------------------


def monte_carlo_chart(mc) -> Chart:
    """Scatter of the Monte Carlo estimates against the predicted Cramér-Rao bounds.

    Top: both relative to ``|mean|`` (log scale). Bottom: their ratio, 1 for an efficient
    estimator, with the band ``1 ± 2 / sqrt(2 (N - 1))`` a standard deviation of N draws wanders in.
    """
    names = tuple(mc.names)
    x = np.arange(len(names), dtype=float)
    mean = np.abs(np.asarray(mc.mean, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        rel_std = np.where(mean > 0, np.asarray(mc.std) / mean, np.nan)
        rel_crb = np.where(mean > 0, np.asarray(mc.crb) / mean, np.nan)
        ratio = np.asarray(mc.std) / np.asarray(mc.crb)
    spread = 2.0 / math.sqrt(2.0 * max(mc.draws - 1, 1))
    top = Panel((
        Series("points", floats(x - 0.12), floats(rel_std), label=f"Monte Carlo scatter ({mc.draws} draws)",
               color=BLUE, marker="o"),
        Series("points", floats(x + 0.12), floats(rel_crb), label="Cramér-Rao bound", color=VERMILLION,
               marker="D", filled=False),
    ), ylabel="std / |mean| (–)", yscale="log", categories=names)
    bottom = Panel((
        Series("band", floats([-0.6, len(names) - 0.4]), floats([1 - spread] * 2), floats([1 + spread] * 2),
               label=f"sampling spread of {mc.draws} draws (±2σ)", color="#999999", alpha=0.25),
        Series("hline", y=(1.0,), label="efficient (scatter = bound)", color=BLACK, style="--", width=1.0),
        Series("points", floats(x), floats(ratio), label="scatter / bound", color=BLACK, marker="s", size=4.5),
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
    ), xlabel="iteration", ylabel="worst bound / target (–)",
        yscale="log" if max(finite) / min(finite) > 10.0 else "linear", integer_x=True)
    return Chart((top, bottom), rows=2, height_in=6.6, height_ratios=(1.7, 1.0))


# --- builders: maneuvers ---------------------------------------------------------------------

PLOT_RATE_HZ = 100.0
"""Rate at which inputs are sampled for plotting, Hz: edges of 10 ms are sharp enough on paper."""


def maneuver_chart(maneuver) -> Chart:
    """The maneuver's deflections against time (deg) and each channel's energy spectrum.

    The spectrum ``|U(jω)|²`` is shown in (deg·s)² against frequency in Hz, on a log scale floored
    at 10⁻⁴ of its peak (the nulls of a doublet would otherwise be minus infinity).
    """
    from maneuvers.summary import summarise

    t = maneuver.times(PLOT_RATE_HZ)
    channels = list(maneuver.channels)
    summaries = {s.channel: s for s in summarise(maneuver)}
    high = max([2.0] + [3.0 * s.band_hz[1] for s in summaries.values() if s.band_hz is not None])
    f = np.linspace(0.0, high, 400)
    inputs, spectra = [], []
    for k, c in enumerate(channels):
        style = dict(label=f"{c} ({CONTROL_NAMES[c]})", color=CYCLE[k], style=("-", "--", "-.")[k])
        inputs.append(Series("line", floats(t), floats(maneuver.input(c, t) * DEG), **style))
        energy = maneuver.energy_spectrum(c, 2 * np.pi * f) * DEG**2
        floor = max(float(np.max(energy)), 1e-300) * 1e-4
        spectra.append(Series("line", floats(f), floats(np.maximum(energy, floor)), **style))
    return Chart((
        Panel(tuple(inputs), xlabel="time (s)", ylabel="deflection from trim (deg)", xlim=(0.0, float(maneuver.duration))),
        Panel(tuple(spectra), xlabel="frequency (Hz)", ylabel="energy |U(jω)|² ((deg·s)²)", yscale="log", xlim=(0.0, high)),
    ), rows=2, height_in=5.4)


CARD_WIDTH = 80
"""Characters per line of the pilot card's text: 8 pt monospace (4.8 pt a character) across the
card's frame, the width of the strip charts."""
CARD_LINE_IN = 8.0 * 1.35 / 72.0
"""Height of a line of the card, in."""


def pilot_card_lines(maneuver, condition: str | None = None) -> tuple[str, ...]:
    """The pilot card's text: trim, then each input in time order with its sense and timing."""
    import textwrap

    lines = [f"PILOT CARD  {maneuver.name or 'maneuver'}".upper()[:CARD_WIDTH]]
    if condition:
        lines.append(f"Trim: {condition}, wings level, controls at trim")
    lines.append(f"Total {maneuver.duration:.1f} s from the call 'now'; hold trim outside the inputs.")
    lines.append("")
    lines.append(f"{'#':>2}  {'t (s)':>6}  {'control':<8}  input")
    events = sorted(((seg.start, c, seg) for c, segs in maneuver.channels.items() for seg in segs),
                    key=lambda e: (e[0], e[1]))
    for n, (start, c, seg) in enumerate(events, 1):
        text = textwrap.wrap(describe_signal(seg.signal), CARD_WIDTH - 23)
        lines.append(f"{n:>2}  {start:6.2f}  {CONTROL_NAMES[c]:<8}  {text[0]}")
        lines += [" " * 22 + more for more in text[1:]]
    lines.append(f"{'':>2}  {maneuver.duration:6.2f}  {'all':<8}  end: release to trim, hands off")
    lines.append("")
    lines.append("Senses: " + "; ".join(f"{c} {CONTROL_SENSE[c]}" for c in maneuver.channels))
    return tuple(line[:CARD_WIDTH] for line in lines)


def pilot_card_chart(maneuver, condition: str | None = None) -> Chart:
    """A kneeboard card: the input sequence as text, then a strip chart per control (deg against s)
    with a line at every input's start."""
    text = pilot_card_lines(maneuver, condition)
    t = maneuver.times(PLOT_RATE_HZ)
    panels = [Panel(text=text)]
    channels = list(maneuver.channels)
    for k, c in enumerate(channels):
        starts = sorted({seg.start for seg in maneuver.channels[c]})
        panels.append(Panel((
            Series("vline", x=floats(starts), color="#888888", style=":", width=1.0),
            Series("line", floats(t), floats(maneuver.input(c, t) * DEG), color=CYCLE[k], width=1.6),
        ), ylabel=f"{CONTROL_NAMES[c]} (deg)", xlabel="time (s)" if k == len(channels) - 1 else "",
            xlim=(0.0, float(maneuver.duration))))
    # constrained layout takes the strips' tick labels out of the total first; the rows' inches are
    # shares of what is left, so the card gets room to spare rather than too little
    text_height = CARD_LINE_IN * len(text) + 0.35
    strip = 1.25
    return Chart(tuple(panels), rows=len(panels), height_in=text_height + (strip + 0.35) * len(channels) + 0.3,
                 height_ratios=(text_height,) + (strip,) * len(channels))


def bode_chart(measured, model=None) -> Chart:
    """Bode plot of a record's frequency response (magnitude, phase, and coherence below) beside a
    model's, both :class:`sid.frequency.response.FrequencyResponse` over the same frequencies."""
    f = floats(measured.frequency_hz)
    name = f"{measured.output}/{measured.input}"
    panels = []
    for values, label, model_values in ((measured.magnitude_db, "magnitude (dB)", None if model is None else model.magnitude_db),
                                        (measured.phase_deg, "phase (deg)", None if model is None else model.phase_deg)):
        series = [Series("points", f, floats(values), label="from the record (Welch)", color=BLUE, marker="o", size=4.0)]
        if model_values is not None:
            series.append(Series("line", floats(model.frequency_hz), floats(model_values), label="identified model",
                                 color=VERMILLION))
        panels.append(Panel(tuple(series), title=name if not panels else "", ylabel=label, xscale="log"))
    panels.append(Panel((Series("line", f, floats(measured.coherence), label="coherence", color=GREEN, marker="o", size=3.0),
                         Series("hline", y=(0.8,), color=BLACK, style=":")),
                        ylabel="coherence (–)", xlabel="frequency (Hz)", xscale="log", ylim=(0.0, 1.05)))
    return Chart(tuple(panels), rows=3, height_in=5.2, sharex=True, height_ratios=(2.0, 2.0, 1.2))

