"""``sidplan diagnose``: fit the declared model, trace its residuals to the effects it lacks, add them."""
from __future__ import annotations

from pathlib import Path

import typer

from planner.cli.app import app, say, user_errors, write_json
from planner.cli.choices import ReportFormat
from planner.cli.identification import (CONFIDENCE_HELP, FORMATS, JSON_OUT, MAX_ITER, MODEL, RECORDS, REPORT_DIR,
                                        read_records, write_report_files)


@app.command("diagnose", epilog="Example: sidplan diagnose run1.csv run2.csv --model lateral.toml --holdout run3.csv "
                                "--json diagnosis.json --report out/")
def diagnose_command(
    record_paths: list[Path] = RECORDS,
    model: Path = MODEL,
    json_out: Path | None = JSON_OUT,
    confidence: float = typer.Option(
        0.99, "--confidence", metavar="LEVEL",
        help=CONFIDENCE_HELP + " Here also of the tests that add an effect: 0.99 by default, stricter than identify's "
                               "0.95, since each effect is chosen from many examined."),
    holdout: list[Path] = typer.Option([], "--holdout", metavar="RECORD.csv",
                                       help="A record kept out of the fit (a segment or another maneuver) that must "
                                            "confirm each addition; repeatable."),
    max_effects: int = typer.Option(3, "--max-effects", metavar="N", help="Most effects added."),
    max_iter: int = MAX_ITER,
    report: Path | None = REPORT_DIR,
    formats: list[ReportFormat] = FORMATS,
) -> None:
    """Fit the model, analyse the residuals, trace them to missing effects, add them, fit again."""
    from sid.data.files import read_toml
    from sid.diagnosis.effects.plausibility import Plausibility
    from sid.diagnosis.tracing import diagnose
    from sid.errors import EstimationError, ModelError
    from sid.model.spec import ModelSpec

    with user_errors():
        records = read_records(record_paths)
        held = read_records(holdout)
        spec = ModelSpec.read(model)
        plausible = Plausibility.from_model_file(read_toml(model, "model file", ModelError), str(model))
        say("structure determination (stepwise regression), then the fits ...")
        result = diagnose(records, spec, confidence=confidence, holdout=held, plausible=plausible,
                          max_effects=max_effects, max_iter=max_iter, log=say)
        typer.echo(result.summary())
        for label, fit in (("declared", result.before), ("augmented", result.after)):
            if not fit.converged:
                raise EstimationError(f"{', '.join(map(str, record_paths))}: the fit of the {label} model did not "
                                      f"converge in {max_iter} iterations ({fit.message}); raise --max-iter or check "
                                      "the model")
        write_json(json_out, result.to_json())
        if report is not None:
            from planner.reporting import diagnosis_report

            write_report_files(diagnosis_report(records, result, result.structure), report, formats)
