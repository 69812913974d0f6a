"""``sidplan regress`` and ``sidplan identify``: a flight record analysed against a model."""
from __future__ import annotations

import sys
from pathlib import Path

import typer
from tqdm import tqdm

from planner.cli.app import app, user_errors, write_json
from sid.errors import ConfigError, EstimationError
from sid.model import ModelSpec
from sid.record import FlightRecord
from sid.structure import determine_structure

RECORD = typer.Argument(..., help="Flight record RUN.csv (with its RUN.json sidecar).")
MODEL = typer.Option(..., "--model", help="Identification model file (TOML).")
JSON_OUT = typer.Option(None, "--json", help="Write the result as JSON (only on success).")
REPORT_DIR = typer.Option(None, "--report", help="Write report.html, report.pdf and report.json into this directory.")


@app.command("regress")
def regress_command(
    record_path: Path = RECORD,
    model: Path = MODEL,
    json_out: Path | None = JSON_OUT,
    confidence: float = typer.Option(0.95, help="Confidence of the partial-F thresholds (e.g. 0.95, 0.99)."),
    criterion: str = typer.Option("none", help="Model kept: none (default: the F-in/F-out procedure to its end, every significant term), total_f (Hall, Gupta and Tyler: maximum total F), or pse."),
    prune: bool = typer.Option(False, help="Then search backwards on the criterion for a higher maximum (keeps fewer, stronger terms)."),
    multiplicity: str = typer.Option("sidak", help="F-in for the best of the candidates: sidak (the best at the confidence) or none (seed: each at it)."),
) -> None:
    """Structure determination alone: stepwise regression of every coefficient (equation error)."""
    with user_errors():
        record = FlightRecord.read(record_path)
        result = determine_structure(record, ModelSpec.read(model), confidence=confidence, criterion=criterion, prune=prune,
                                     multiplicity=multiplicity)
        typer.echo(result.summary())
        write_json(json_out, {
            "coefficients": result.coefficients_json(),
            "history": result.history_json(),
            "reference": result.reference.as_json(),
            "pruned": {coef: [dict(h) for h in step.pruned] for coef, step in result.steps.items()},
            "confidence": confidence,
            "criterion": criterion,
            "prune": prune,
            "multiplicity": multiplicity,
        })


METHODS = ("output-error", "filter-error")


def estimate(record: FlightRecord, spec: ModelSpec, *, method: str, confidence: float, max_iter: int, quiet: bool = False):
    """Structure determination, then maximum likelihood from its start values; returns the estimator's result."""
    if method not in METHODS:
        raise ConfigError(f"--method '{method}' is unknown (methods: {', '.join(METHODS)})")
    structure = determine_structure(record, spec, confidence=confidence)
    start = dict(zip(structure.spec.parameter_names, structure.start))
    if method == "output-error":
        from sid.estimation.output_error import OutputError as Method
    else:
        from sid.estimation.filter_error import FilterError as Method
    with tqdm(total=max_iter, desc=f"{method}", unit="it", file=sys.stderr, disable=quiet, leave=False) as bar:
        def log(line: str) -> None:
            bar.write(line, file=sys.stderr)
            bar.update(1)

        estimator = Method(structure.spec, max_iter=max_iter, log=log).fit(record, start)
    return structure, estimator.result_


@app.command("identify")
def identify_command(
    record_path: Path = RECORD,
    model: Path = MODEL,
    json_out: Path | None = JSON_OUT,
    method: str = typer.Option("output-error", help="output-error, or filter-error (with process noise)."),
    confidence: float = typer.Option(0.95, help="Confidence of structure determination's partial-F thresholds."),
    max_iter: int = typer.Option(40, help="Gauss-Newton iterations at most."),
    report: Path | None = REPORT_DIR,
) -> None:
    """Structure determination over the candidates, then maximum likelihood with Cramér-Rao bounds."""
    with user_errors():
        record = FlightRecord.read(record_path)
        structure, result = estimate(record, ModelSpec.read(model), method=method, confidence=confidence, max_iter=max_iter)
        typer.echo(result.summary())
        if not result.converged:
            raise EstimationError(f"{record_path}: the estimate did not converge in {max_iter} iterations ({result.message}); "
                                  "raise --max-iter or check the model")
        write_json(json_out, result.to_json())
        if report is not None:
            from planner.reporting import identification_report
            from reports import write_report

            write_report(identification_report(record, result, structure), report)
