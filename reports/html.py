"""A report as one self-contained HTML page (Jinja2, ``templates/report.html.j2``).

Figures are inline SVG, the style sheet is in the page, there is no script and no link to anything
outside it: the file can be mailed, archived or opened offline and shows the same.
"""
from __future__ import annotations

import jinja2

from reports.document import Figure, Paragraph, Report
from reports.draw import to_svg

_ENVIRONMENT = jinja2.Environment(
    loader=jinja2.PackageLoader("reports", "templates"),
    autoescape=True,
    trim_blocks=True,
    lstrip_blocks=True,
    undefined=jinja2.StrictUndefined,
)


def render_html(report: Report) -> str:
    """The page's text. Deterministic: the same report gives the same bytes."""
    sections = []
    figure_number = 0
    for section, blocks in report.labelled():
        rows = []
        for block, label in blocks:
            if isinstance(block, Figure):
                figure_number += 1
                rows.append(("figure", block, label, to_svg(block.chart, prefix=f"fig{figure_number}")))
            else:
                rows.append(("paragraph" if isinstance(block, Paragraph) else "table", block, label, ""))
        sections.append((section, rows))
    return _ENVIRONMENT.get_template("report.html.j2").render(report=report, sections=sections)
