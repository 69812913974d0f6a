"""Reports: one content model of a run, rendered as a self-contained HTML page and as a PDF.

Build a :class:`Report` from result objects with the builders of :mod:`reports.content`
(``plan_report(plan)``, ``identification_report(record, estimate, structure)``, or sections one by
one), then :func:`write_report` it: ``report.json`` (the content as plain data), ``report.html`` and
``report.pdf``. ``sidplan report RUN_DIR`` reads ``report.json`` back (:func:`read_report`) and
renders again, without the run's Python objects.
"""
from __future__ import annotations

import json
import os
from collections.abc import Iterable
from pathlib import Path

from maneuvers.schedule import write_atomically
from reports.content import (
    Figure,
    Paragraph,
    Report,
    ReportError,
    Section,
    Table,
    diagnosis_report,
    diagnosis_section,
    estimates_section,
    identification_report,
    maneuver_section,
    plan_report,
    plan_sections,
    structure_section,
    time_histories_section,
)
from reports.html import render_html
from reports.pdf import render_pdf

FORMATS = ("html", "pdf")
"""Renderings :func:`write_report` can write besides ``report.json``."""

__all__ = [
    "FORMATS", "Figure", "Paragraph", "Report", "ReportError", "Section", "Table", "diagnosis_report",
    "diagnosis_section", "estimates_section", "identification_report", "maneuver_section", "parse_formats",
    "plan_report", "plan_sections", "read_report", "render_html", "render_pdf", "structure_section",
    "time_histories_section", "write_report",
]


def parse_formats(formats: str | Iterable[str]) -> tuple[str, ...]:
    """``"html,pdf"`` or ``["pdf"]`` as a tuple of known formats; a :class:`ReportError` otherwise."""
    items = formats.split(",") if isinstance(formats, str) else list(formats)
    chosen = tuple(dict.fromkeys(f.strip().lower() for f in items if f.strip()))
    unknown = [f for f in chosen if f not in FORMATS]
    if unknown or not chosen:
        raise ReportError(f"report format(s) {', '.join(unknown) or '(none)'} unknown; the formats are {', '.join(FORMATS)}")
    return chosen


def write_report(report: Report, out_dir: str | os.PathLike[str], formats: str | Iterable[str] = FORMATS) -> dict[str, Path]:
    """Write ``report.json`` and the asked renderings (``report.html``, ``report.pdf``) into ``out_dir``.

    Each file is replaced only once complete and is left readable by all (a report is for sharing).
    Returns format -> path written (``"json"`` included).
    """
    chosen = parse_formats(formats)
    out = Path(out_dir)
    written = {"json": out / "report.json"}
    payload = json.dumps(report.to_dict(), indent=1, ensure_ascii=False, allow_nan=False) + "\n"
    write_atomically(written["json"], payload.encode("utf-8"))
    if "html" in chosen:
        written["html"] = out / "report.html"
        write_atomically(written["html"], render_html(report).encode("utf-8"))
    if "pdf" in chosen:
        written["pdf"] = out / "report.pdf"
        write_atomically(written["pdf"], render_pdf(report)[0])
    for path in written.values():
        # the temporary file behind an atomic write is private (mode 600)
        path.chmod(0o644)
    return written


def read_report(path: str | os.PathLike[str]) -> Report:
    """The report in a ``report.json`` written by :func:`write_report`."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ReportError(f"{path}: no such file; sidplan design and identify write report.json into their output "
                          "directory, from which sidplan report renders again") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ReportError(f"{path}: not valid JSON ({err})") from None
    return Report.from_dict(data, source=str(path))
