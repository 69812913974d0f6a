"""A report as a PDF: the same sections as the HTML page, on A4 pages drawn with matplotlib.

Text and tables are laid out by measuring every string in its font (so lines wrap inside the margins
and nothing overlaps), figures are the report's charts drawn as vectors within the page, as many
as fit on a page and never split; a table longer than the page continues on the next with its header
repeated. The layout is computed first (:func:`layout`), then drawn, so the contents can give every
section's page and every footer the page count. Fonts are embedded as Type 3 outlines, which keep the
text extractable (``pdftotext``) and sharp in print. Nothing beyond matplotlib is needed.
"""
from __future__ import annotations

import dataclasses
import functools
import io

import matplotlib
from matplotlib.artist import Artist
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure as MplFigure
from matplotlib.font_manager import FontProperties
from matplotlib.lines import Line2D
from matplotlib.textpath import TextToPath

from reports.chart import STYLE, Chart
from reports.document import Figure, Paragraph, Report, Table
from reports.draw import draw

PAGE_W, PAGE_H = 8.27 * 72.0, 11.69 * 72.0
"""A4, pt."""
LEFT = RIGHT = 0.88 * 72.0
TOP, BOTTOM = 0.8 * 72.0, 0.85 * 72.0
TEXT_W = PAGE_W - LEFT - RIGHT
LIMIT = PAGE_H - BOTTOM
"""Lowest point (pt from the top) anything but the footer may reach."""

SANS, MONO = "DejaVu Sans", "DejaVu Sans Mono"


@dataclasses.dataclass(frozen=True)
class Font:
    family: str = SANS
    size: float = 10.0
    weight: str = "normal"
    style: str = "normal"

    @property
    def leading(self) -> float:
        """Distance between baselines, pt."""
        return 1.32 * self.size

    @functools.cache
    def properties(self) -> FontProperties:
        # one object per font: matplotlib looks its file up by the properties' hash, once
        return FontProperties(family=self.family, size=self.size, weight=self.weight, style=self.style)


BODY = Font()
MONO_FONT = Font(MONO, 8.5)
TITLE = Font(size=20.0, weight="bold")
SUBTITLE = Font(size=11.0)
HEADING = Font(size=14.0, weight="bold")
CAPTION = Font(size=9.0, style="italic")
CELL = Font(size=8.0)
HEAD_CELL = Font(size=8.0, weight="bold")
FOOTER = Font(size=8.0)
CELL_PAD = 7.0
"""Space between table columns, pt."""


@functools.lru_cache(maxsize=65536)
def _width(text: str, font: Font) -> float:
    """Width of ``text`` in ``font``, pt."""
    return TextToPath().get_text_width_height_descent(text, font.properties(), ismath=False)[0]


def wrap(text: str, font: Font, width: float) -> list[str]:
    """Lines of ``text`` no wider than ``width`` pt (a word wider than that is cut).

    A line's width is its words' plus its spaces': each word is measured once, where measuring every
    candidate line took most of the PDF's layout."""
    space = _width(" ", font)
    lines: list[str] = []
    for paragraph in text.split("\n"):
        line, line_width = "", 0.0
        for word in paragraph.split(" "):
            word_width = _width(word, font)
            candidate = line_width + space + word_width if line else word_width
            if candidate <= width + 0.01:
                line, line_width = (f"{line} {word}" if line else word), candidate
                continue
            if line:
                lines.append(line)
            while word_width > width:
                cut = 1
                while cut < len(word) and _width(word[: cut + 1], font) <= width:
                    cut += 1
                lines.append(word[:cut])
                word = word[cut:]
                word_width = _width(word, font)
            line, line_width = word, word_width
        lines.append(line)
    return lines


def _shortened(text: str, font: Font, width: float) -> str:
    """``text``, cut with an ellipsis to fit ``width`` pt."""
    if _width(text, font) <= width:
        return text
    while text and _width(text + "…", font) > width:
        text = text[:-1]
    return text + "…"


# --- layout ----------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Text:
    x: float
    baseline: float
    text: str
    font: Font
    align: str = "left"


@dataclasses.dataclass(frozen=True)
class Rule:
    x0: float
    x1: float
    y: float
    width: float = 0.8


@dataclasses.dataclass(frozen=True)
class Drawing:
    chart: Chart
    top: float
    height: float


@dataclasses.dataclass
class Page:
    """What one page holds: placed items (pt from the page's top-left), the sections that appear
    on it and the labels of its tables and figures."""

    items: list = dataclasses.field(default_factory=list)
    sections: list[str] = dataclasses.field(default_factory=list)
    labels: list[str] = dataclasses.field(default_factory=list)

    @property
    def has_drawing(self) -> bool:
        return any(isinstance(i, Drawing) for i in self.items)


class _Flow:
    """Places lines top to bottom, starting a page when the next piece does not fit."""

    def __init__(self) -> None:
        self.pages: list[Page] = []
        self.new_page()

    def new_page(self) -> None:
        self.pages.append(Page())
        self.y = TOP

    @property
    def page(self) -> Page:
        return self.pages[-1]

    def room(self) -> float:
        return LIMIT - self.y

    def need(self, height: float) -> None:
        """Start a page unless ``height`` pt fit below (a page with nothing on it takes anything)."""
        if height > self.room() and self.y > TOP:
            self.new_page()

    def line(self, text: str, font: Font, x: float = LEFT, align: str = "left") -> None:
        self.need(font.leading)
        self.page.items.append(Text(x, self.y + 0.8 * font.size, text, font, align))
        self.y += font.leading

    def lines(self, text: str, font: Font, width: float = TEXT_W, after: float = 5.0) -> None:
        for line in wrap(text, font, width):
            self.line(line, font)
        self.y += after


def _table_columns(table: Table) -> tuple[list[float], list[list[list[str]]], list[list[str]]]:
    """Column widths (pt) fitting the text width, and every cell's (and header's) wrapped lines."""
    natural = [max([_width(h, HEAD_CELL)] + [_width(r[j], CELL) for r in table.rows]) + CELL_PAD
               for j, h in enumerate(table.header)]
    widths = natural
    if sum(natural) > TEXT_W:
        # the widest columns give way first: every column keeps min(natural, cap), cap by bisection
        low, high = 0.0, max(natural)
        for _ in range(50):
            cap = 0.5 * (low + high)
            low, high = (cap, high) if sum(min(w, cap) for w in natural) < TEXT_W else (low, cap)
        widths = [min(w, low) for w in natural]
    header = [wrap(h, HEAD_CELL, w - CELL_PAD) for h, w in zip(table.header, widths)]
    rows = [[wrap(c, CELL, w - CELL_PAD) for c, w in zip(r, widths)] for r in table.rows]
    return widths, rows, header


def _place_table(flow: _Flow, table: Table, label: str) -> None:
    widths, rows, header = _table_columns(table)
    head_height = max(len(h) for h in header) * HEAD_CELL.leading + 3.0
    caption = wrap(f"{label}. {table.caption}", CAPTION, TEXT_W)
    first_row = max(len(c) for c in rows[0]) * CELL.leading if rows else 0.0
    flow.need(len(caption) * CAPTION.leading + head_height + first_row + 6.0)
    flow.page.labels.append(label)
    for line in caption:
        flow.line(line, CAPTION)

    def place_header() -> None:
        flow.page.items.append(Rule(LEFT, LEFT + sum(widths), flow.y, 1.0))
        x = LEFT
        for lines, w, a in zip(header, widths, table.alignment):
            for k, line in enumerate(lines):
                flow.page.items.append(_cell(line, HEAD_CELL, x, w, a, flow.y + 2.0 + k * HEAD_CELL.leading))
            x += w
        flow.y += head_height
        flow.page.items.append(Rule(LEFT, LEFT + sum(widths), flow.y - 1.0, 0.6))

    place_header()
    for cells in rows:
        height = max(len(c) for c in cells) * CELL.leading + 1.5
        if height > flow.room():
            flow.page.items.append(Rule(LEFT, LEFT + sum(widths), flow.y, 1.0))
            flow.new_page()
            flow.page.labels.append(label)
            flow.line(f"{label} (continued)", CAPTION)
            place_header()
        x = LEFT
        for lines, w, a in zip(cells, widths, table.alignment):
            for k, line in enumerate(lines):
                flow.page.items.append(_cell(line, CELL, x, w, a, flow.y + k * CELL.leading))
            x += w
        flow.y += height
    flow.page.items.append(Rule(LEFT, LEFT + sum(widths), flow.y + 1.0, 1.0))
    flow.y += 12.0


def _cell(text: str, font: Font, x: float, width: float, align: str, top: float) -> Text:
    if align == "r":
        return Text(x + width - CELL_PAD / 2, top + 0.8 * font.size, text, font, "right")
    return Text(x + CELL_PAD / 2, top + 0.8 * font.size, text, font)


def _figure_height(chart: Chart) -> float:
    return chart.height_in * 72.0 * min(1.0, TEXT_W / (chart.width_in * 72.0))


SHRINK = 0.75
"""Least share of its height a figure is drawn at to end a page, rather than start the next page with it."""


def _place_figure(flow: _Flow, figure: Figure, label: str) -> None:
    caption = wrap(f"{label}. {figure.caption}", CAPTION, TEXT_W)
    caption_height = len(caption) * CAPTION.leading + 4.0
    full = LIMIT - TOP
    # a chart taller than a page is drawn shorter; its panels then share less height
    # (the caption's lines each need their leading below the figure; a little slack keeps the last one
    # from spilling onto a page of its own)
    height = min(_figure_height(figure.chart), full - caption_height - 2.0 * CAPTION.leading)
    room = flow.room() - caption_height - CAPTION.leading
    if height > room:
        if flow.y > TOP and room >= SHRINK * height:
            height = room  # finish this page with the figure a little shorter rather than leave it part empty
        else:
            flow.new_page()
    flow.page.items.append(Drawing(figure.chart, flow.y, height))
    flow.page.labels.append(label)
    flow.y += height + 4.0
    for line in caption:
        flow.line(line, CAPTION)
    flow.y += 8.0


def _lead_height(blocks) -> float:
    """Height that should follow a heading on its page: the opening paragraphs (a few lines of a
    long one) and the start of what they introduce (all of a figure, a table's first rows)."""
    height = 0.0
    for block in blocks:
        if isinstance(block, Paragraph):
            font = MONO_FONT if block.style == "mono" else BODY
            height += min(len(wrap(block.text, font, TEXT_W)), 4) * font.leading + 5.0
            continue
        if isinstance(block, Figure):
            height += SHRINK * _figure_height(block.chart) + 3 * CAPTION.leading
        else:
            height += 2 * CAPTION.leading + 3 * HEAD_CELL.leading
        break
    return height


def layout(report: Report) -> list[Page]:
    """Every page's placed items: the title and contents, then the sections in order."""
    flow = _Flow()
    flow.lines(report.title, TITLE, after=2.0)
    if report.subtitle:
        flow.lines(report.subtitle, SUBTITLE, after=8.0)
    flow.y += 6.0
    flow.line("Contents", HEADING)
    contents: list[tuple[str, Page, Text]] = []
    for section in report.sections:
        # the page number goes on the entry's last line, once the section is placed (below)
        for line in wrap(section.title, BODY, TEXT_W - 60.0):
            flow.line(line, BODY, LEFT + 12.0)
        contents.append((section.id, flow.page, flow.page.items[-1]))
    flow.y += 12.0
    starts: dict[str, int] = {}
    for section, blocks in report.labelled():
        first = _lead_height([b for b, _ in blocks])
        gap = 10.0 if flow.y > TOP else 0.0
        flow.need(gap + HEADING.leading + 6.0 + min(first, LIMIT - TOP - HEADING.leading - 6.0))
        if flow.y > TOP:
            flow.y += gap
        for line in wrap(section.title, HEADING, TEXT_W):
            flow.line(line, HEADING)
        flow.page.items.append(Rule(LEFT, LEFT + TEXT_W, flow.y - 2.0, 1.2))
        flow.y += 6.0
        starts[section.id] = len(flow.pages)
        flow.page.sections.append(section.id)
        for block, label in blocks:
            if isinstance(block, Paragraph):
                font = MONO_FONT if block.style == "mono" else BODY
                flow.lines(block.text, font)
            elif isinstance(block, Table):
                _place_table(flow, block, label)
            else:
                _place_figure(flow, block, label)
            if flow.page.sections[-1:] != [section.id]:
                flow.page.sections.append(section.id)
    # contents entries: the page each section starts on
    for id, page, entry in contents:
        page.items.append(Text(LEFT + TEXT_W, entry.baseline, str(starts[id]), BODY, "right"))
    total = len(flow.pages)
    footer = _shortened(report.title, FOOTER, TEXT_W - _width(f"page {total} of {total}", FOOTER) - 24.0)
    for n, page in enumerate(flow.pages, 1):
        page.items.append(Text(LEFT, PAGE_H - 0.45 * 72.0, footer, FOOTER))
        page.items.append(Text(LEFT + TEXT_W, PAGE_H - 0.45 * 72.0, f"page {n} of {total}", FOOTER, "right"))
    return flow.pages


# --- drawing ---------------------------------------------------------------------------------


class _Lines(Artist):
    """The page's text lines, each drawn where the layout put its baseline, right-aligned ones by
    their measured width.

    A matplotlib ``Text`` per line measured every line again (through the PDF backend, glyph by
    glyph) to align what :func:`layout` had already placed: a sixth of the PDF's time."""

    def __init__(self, lines: list[Text]) -> None:
        super().__init__()
        self.lines = lines

    def draw(self, renderer) -> None:
        gc = renderer.new_gc()
        gc.set_foreground("black")
        scale = renderer.points_to_pixels(1.0)
        for line in self.lines:
            x = line.x - (_width(line.text, line.font) if line.align == "right" else 0.0)
            renderer.draw_text(gc, x * scale, (PAGE_H - line.baseline) * scale, line.text, line.font.properties(), 0.0)
        gc.restore()


def _draw_page(page: Page) -> MplFigure:
    fig = MplFigure(figsize=(PAGE_W / 72.0, PAGE_H / 72.0))
    FigureCanvasAgg(fig)
    fig.add_artist(_Lines([item for item in page.items if isinstance(item, Text)]))
    for item in page.items:
        if isinstance(item, Text):
            continue
        if isinstance(item, Rule):
            fig.add_artist(Line2D([item.x0 / PAGE_W, item.x1 / PAGE_W], [1.0 - item.y / PAGE_H] * 2,
                                  transform=fig.transFigure, linewidth=item.width, color="black"))
        else:
            bottom = 1.0 - (item.top + item.height) / PAGE_H
            draw(item.chart, fig, rect=(LEFT / PAGE_W, bottom, TEXT_W / PAGE_W, item.height / PAGE_H))
    return fig


def render_pdf(report: Report) -> tuple[bytes, list[Page]]:
    """The PDF's bytes and its pages' layout. Deterministic: no creation date is written."""
    pages = layout(report)
    buffer = io.BytesIO()
    metadata = {"Title": report.title, "Subject": report.subtitle, "Creator": "sidplan", "CreationDate": None}
    with matplotlib.rc_context(STYLE), PdfPages(buffer, metadata=metadata) as pdf:
        for page in pages:
            pdf.savefig(_draw_page(page))
    return buffer.getvalue(), pages
