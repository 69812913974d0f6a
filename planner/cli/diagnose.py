"""``sidplan diagnose``: fit the declared model, trace its residuals to the effects it lacks, add them."""
from __future__ import annotations

from pathlib import Path

import typer

from planner.cli.app import app, user_errors, write_json
from planner.cli.identification import JSON_OUT, MODEL, RECORD, REPORT_DIR
from sid.diagnosis.tracing import diagnose
from sid.diagnosis.effects.plausibility import Plausibility
from sid.errors import EstimationError, ModelError
from sid.data.files import read_toml
from sid.model.spec import ModelSpec
from sid.data.record import FlightRecord


@app.command("diagnose")
def diagnose_command(
    record_path: Path = RECORD,
    model: Path = MODEL,
    json_out: Path | None = JSON_OUT,
    confidence: float = typer.Option(0.99, help="Confidence of the tests that add an effect (and of structure determination)."),
    holdout: Path | None = typer.Option(None, "--holdout", help="A second record (segment or maneuver) that must confirm each addition."),
    max_effects: int = typer.Option(3, help="Most effects added."),
    max_iter: int = typer.Option(40, help="Gauss-Newton iterations at most per fit."),
    report: Path | None = REPORT_DIR,
) -> None:
    """Fit the model, analyse the residuals, trace them to missing effects, add them, fit again."""
    with user_errors():
        record = FlightRecord.read(record_path)
        held = [FlightRecord.read(holdout)] if holdout is not None else []
        spec = ModelSpec.read(model)
        plausible = Plausibility.from_model_file(read_toml(model, "model file", ModelError), str(model))
        result = diagnose(record, spec, confidence=confidence, holdout=held, plausible=plausible,
                          max_effects=max_effects, max_iter=max_iter, log=lambda line: typer.echo(line, err=True))
        typer.echo(result.summary())
        for label, fit in (("declared", result.before), ("augmented", result.after)):
            if not fit.converged:
                raise EstimationError(f"{record_path}: the fit of the {label} model did not converge in {max_iter} iterations "
                                      f"({fit.message}); raise --max-iter or check the model")
        write_json(json_out, result.to_json())
        if report is not None:
            from planner.reporting import diagnosis_report
            from reports import write_report

            write_report(diagnosis_report(record, result, result.structure), report)
