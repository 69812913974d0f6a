"""``sidplan response``: a record's frequency response, beside a model's when one is given."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import typer

from planner.cli.app import app, user_errors, write_json
from sid.data.record import FlightRecord

CONTROLS = ("de", "da", "dr")


@app.command("response")
def response_command(
    record_path: Path = typer.Argument(..., help="Flight record RUN.csv (with its RUN.json sidecar)."),
    input: str = typer.Option(..., "--input", help="Input channel, e.g. da."),
    output: str = typer.Option(..., "--output", help="Output channel, e.g. p."),
    window: float | None = typer.Option(None, help="Welch window length, s (default a quarter of the record)."),
    condition: bool = typer.Option(True, help="Condition the spectra on the record's other moving controls (partial coherence)."),
    model: Path | None = typer.Option(None, "--model", help="Also the response of this model's linear part, identified "
                                                            "on the record in the frequency domain."),
    json_out: Path | None = typer.Option(None, "--json", help="Write the responses as JSON (only on success)."),
) -> None:
    """Magnitude, phase and coherence of OUTPUT to INPUT from spectral estimates (overlapping windows)."""
    with user_errors():
        from sid.frequency.response import model_response, record_response

        record = FlightRecord.read(record_path)
        others = [ch for ch in CONTROLS if condition and ch != input and ch in record and np.ptp(record[ch]) > 0.0]
        measured = record_response(record, input, output, others=others, window_s=window)
        payload = {"record": measured.to_json()}
        typer.echo(measured.summary())
        if model is not None:
            from planner.cli.identification import estimate
            from sid.model.spec import ModelSpec

            result = estimate([record], ModelSpec.read(model), method="frequency", confidence=0.95, max_iter=40, quiet=True).estimate
            linear = result.extras["linear_models"][0]
            A, B, C, D = linear.arrays(result.values[: result.n_aero])
            fitted = model_response(A, B, C, D, linear.inputs, list(result.spec.outputs), input, output, measured.frequency_hz)
            typer.echo(fitted.summary())
            payload["model"] = {**fitted.to_json(), "band": result.extras["json"]["band"]}
        write_json(json_out, payload)
