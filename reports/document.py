"""The neutral document a report is: sections of paragraphs, tables and figures, as plain data.

A :class:`Report` is a title and a list of :class:`Section`; a section is an ordered list of
blocks: :class:`Paragraph`, :class:`Table` (a header and rows of text) and :class:`Figure` (a
caption and a :class:`reports.chart.Chart`). :meth:`Report.to_json` and :meth:`Report.from_json`
round-trip it through ``report.json``, from which :mod:`reports.html` and :mod:`reports.pdf`
render the same report, so ``sidplan report RUN_DIR`` can render again without the run's Python
objects.

The package that owns a result builds its document (``planner.reporting`` for plans,
identifications and diagnoses); this module only holds the content and formats numbers as text.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Iterator, Mapping
from typing import Any

from reports.chart import Chart
from sid.errors import SidplanError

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
    def to_json(self) -> dict[str, Any]:
        """The ``report.json`` payload: text, tables and charts as plain values."""
        def block(b: Block) -> dict[str, Any]:
            if isinstance(b, Paragraph):
                return {"type": "paragraph", "text": b.text, "style": b.style}
            if isinstance(b, Table):
                return {"type": "table", "caption": b.caption, "header": list(b.header),
                        "rows": [list(r) for r in b.rows], "align": b.align}
            return {"type": "figure", "caption": b.caption, "chart": b.chart.to_json()}

        return {
            "format": FORMAT, "version": VERSION, "title": self.title, "subtitle": self.subtitle,
            "sections": [{"id": s.id, "title": s.title, "blocks": [block(b) for b in s.blocks]} for s in self.sections],
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any], source: str = "report.json") -> Report:
        """The report of :meth:`to_json`'s payload; a :class:`ReportError` naming what is wrong."""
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
                        blocks.append(Figure(Chart.from_json(b["chart"]), b.get("caption", "")))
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
