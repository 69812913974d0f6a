"""``sidplan report RUN_DIR``: render a run's report again from the ``report.json`` it wrote."""
from __future__ import annotations

from pathlib import Path

import typer

from planner.cli.app import app, say, user_errors
from planner.cli.choices import ReportFormat, values


@app.command("report", epilog="Example: sidplan report plan/ --format pdf")
def report_command(
    run_dir: Path = typer.Argument(..., metavar="RUN_DIR", show_default=False,
                                   help="Directory a run wrote its report.json into (design --out, identify --report)."),
    formats: list[ReportFormat] = typer.Option([ReportFormat.html, ReportFormat.pdf], "--format", metavar="html|pdf",
                                               help="Rendering: html or pdf; repeat for both (the default)."),
    out: Path | None = typer.Option(None, "--out", metavar="DIR", help="Directory to write into (default: RUN_DIR)."),
) -> None:
    """Render report.html and report.pdf from RUN_DIR/report.json (the report's content as plain data)."""
    from reports import read_report, write_report

    with user_errors():
        chosen = values(formats)
        if not run_dir.is_dir():
            raise FileNotFoundError(2, "no such run directory", str(run_dir))
        report = read_report(run_dir / "report.json")
        say(f"rendering {' and '.join(chosen)} ...")
        written = write_report(report, out or run_dir, chosen)
        typer.echo(f"{report.title}: wrote " + ", ".join(str(written[f]) for f in chosen))
