"""Reports: a neutral document (sections of paragraphs, tables and charts) rendered as a
self-contained HTML page and as a PDF. This package formats and renders; it computes nothing and
imports nothing of planner's.

A :class:`Report` (:mod:`reports.document`, charts in :mod:`reports.chart`) is built by the package
that owns the results (:mod:`planner.reporting`: ``plan_report(plan)``,
``identification_report(record, estimate, structure)``, ``diagnosis_report(...)``); then
:func:`write_report` it: ``report.json`` (the content as plain data), ``report.html`` and
``report.pdf``. ``sidplan report RUN_DIR`` reads ``report.json`` back (:func:`read_report`) and
renders again, without the run's Python objects.
"""
from __future__ import annotations

import contextlib
import gc
import json
import os
from collections.abc import Callable, Iterable
from pathlib import Path

from reports.chart import Chart, Panel, Series
from reports.document import Figure, Paragraph, Report, ReportError, Section, Table
from sid.data.files import atomic_write

FORMATS = ("html", "pdf")
"""Renderings :func:`write_report` can write besides ``report.json``."""

__all__ = [
    "FORMATS", "Chart", "Figure", "Panel", "Paragraph", "Report", "ReportError", "Section", "Series", "Table",
    "parse_formats", "read_report", "render_html", "render_pdf", "write_report",
]


def __getattr__(name: str):
    # the renderers import matplotlib's PDF backend (and fontTools) and Jinja2, which a run that
    # writes no report, or only one rendering, need not wait for
    if name == "render_html":
        from reports.html import render_html

        return render_html
    if name == "render_pdf":
        from reports.pdf import render_pdf

        return render_pdf
    raise AttributeError(f"module 'reports' has no attribute {name!r}")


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

    Each file is replaced only once complete, with the mode the umask gives a new file.
    Returns format -> path written (``"json"`` included).
    """
    chosen = parse_formats(formats)
    out = Path(out_dir)
    written = {"json": out / "report.json"}

    def write_json() -> None:
        payload = json.dumps(report.to_json(), indent=1, ensure_ascii=False, allow_nan=False) + "\n"
        atomic_write(written["json"], payload.encode("utf-8"))

    html, pdf = _render(report, "html" in chosen, "pdf" in chosen, write_json)
    if html is not None:
        written["html"] = out / "report.html"
        atomic_write(written["html"], html.encode("utf-8"))
    if pdf is not None:
        written["pdf"] = out / "report.pdf"
        atomic_write(written["pdf"], pdf)
    return written


def _html(report: Report) -> str:
    from reports.html import render_html

    return render_html(report)


def _pdf(report: Report) -> bytes:
    from reports.pdf import render_pdf

    return render_pdf(report)[0]


def _render(report: Report, html: bool, pdf: bool, first: Callable[[], None]) -> tuple[str | None, bytes | None]:
    """Run ``first``, then return the HTML page and the PDF asked. Both asked, the PDF is rendered
    in a forked process while this one runs ``first`` and renders the page: matplotlib draws every
    chart for each, so on two cores the report takes about the PDF's time, the longer of the two.
    What only one of them uses is imported after the fork, by it."""
    import multiprocessing

    with _uncollected():
        if html and pdf and "fork" in multiprocessing.get_all_start_methods() and (os.cpu_count() or 1) > 1:
            import concurrent.futures

            import reports.draw  # noqa: F401  (what both draw with: imported once, shared by the fork)

            with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")) as pool:
                future = pool.submit(_pdf, report)
                first()
                page = _html(report)
                return page, future.result()
        first()
        return (_html(report) if html else None), (_pdf(report) if pdf else None)


@contextlib.contextmanager
def _uncollected():
    """No garbage collection while matplotlib is imported and draws: each collection went through
    every object there is (the modules, the report) again, a tenth of a rendering's time, for the
    few megabytes of cycles a report's figures leave, collected once it is done."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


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
    return Report.from_json(data, source=str(path))
