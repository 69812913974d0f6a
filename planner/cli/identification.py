"""``sidplan regress`` (and the other commands that analyse a flight record against a model)."""
from __future__ import annotations

from pathlib import Path

import typer

from planner.cli.app import app, user_errors, write_json
from sid.model import ModelSpec
from sid.record import FlightRecord
from sid.structure import determine_structure

RECORD = typer.Argument(..., help="Flight record RUN.csv (with its RUN.json sidecar).")
MODEL = typer.Option(..., "--model", help="Identification model file (TOML).")
JSON_OUT = typer.Option(None, "--json", help="Write the result as JSON (only on success).")


@app.command("regress")
def regress_command(
    record_path: Path = RECORD,
    model: Path = MODEL,
    json_out: Path | None = JSON_OUT,
    confidence: float = typer.Option(0.95, help="Confidence of the partial-F thresholds (e.g. 0.95, 0.99)."),
    criterion: str = typer.Option("total_f", help="Model kept: total_f (seed: maximum total F), pse, or none."),
) -> None:
    """Structure determination alone: stepwise regression of every coefficient (equation error)."""
    with user_errors():
        record = FlightRecord.read(record_path)
        result = determine_structure(record, ModelSpec.read(model), confidence=confidence, criterion=criterion)
        typer.echo(result.summary())
        write_json(json_out, {
            "coefficients": result.coefficients_json(),
            "history": result.history_json(),
            "confidence": confidence,
            "criterion": criterion,
        })
