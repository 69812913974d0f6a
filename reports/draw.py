"""Drawing a :class:`reports.chart.Chart` with matplotlib (Agg, constrained layout), and as inline SVG."""
from __future__ import annotations

import io
import math
import re
from collections.abc import Sequence

import matplotlib
import matplotlib.ticker
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from reports.chart import STYLE, Chart, Panel, Series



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
            if s.label and s.kind != "heatmap" and s.label not in seen:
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
        if s.kind == "heatmap":
            _draw_heatmap(ax, s, len(panel.categories))
        else:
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
    if panel.ycategories:
        ax.set_yticks(range(len(panel.ycategories)), [_text(c) for c in panel.ycategories])
        ax.set_ylim(len(panel.ycategories) - 0.5, -0.5)
        ax.grid(False)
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
    elif s.kind == "interval":
        low, high = _array(s.y), _array(s.y2)
        ax.vlines(x, low, high, color=s.color, linewidth=s.width, alpha=s.alpha)
        for end in (low, high):
            ax.plot(x, end, linestyle="none", marker="_", markersize=s.size, color=s.color, alpha=s.alpha)
    elif s.kind in ("hline", "vline"):
        line = ax.axhline if s.kind == "hline" else ax.axvline
        for value in (y if s.kind == "hline" else x):
            line(value, color=s.color, linestyle=s.style, linewidth=s.width, alpha=s.alpha)
    else:
        raise ValueError(f"unknown series kind {s.kind!r} (kinds: line, points, band, hline, vline, interval, heatmap)")


HEATMAP_LABELLED = 0.5
"""Cells of a heat map at least this large in magnitude carry their value as text."""


def _draw_heatmap(ax, s: Series, cols: int) -> None:
    """The matrix of ``s.y`` (row-major, ``cols`` columns) on a red-blue scale from -1 to 1, the
    large cells labelled, with a colour bar."""
    values = _array(s.y).reshape(-1, cols)
    image = ax.imshow(values, cmap="RdBu_r", vmin=-1.0, vmax=1.0, aspect="auto", interpolation="nearest")
    if values.size <= 400:
        for (i, j), v in np.ndenumerate(values):
            if abs(v) >= HEATMAP_LABELLED and i != j:
                ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=6.5,
                        color="white" if abs(v) > 0.8 else "black")
    ax.figure.colorbar(image, ax=ax, shrink=0.9, label=_text(s.label) if s.label else None)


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
