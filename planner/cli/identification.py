"""``sidplan regress`` and ``sidplan identify``: a flight record analysed against a model."""
from __future__ import annotations

import sys
from pathlib import Path

import typer
from tqdm import tqdm

from planner.cli.app import app, json_target, user_errors, write_json
from sid.errors import ConfigError, EstimationError
from sid.model.spec import ModelSpec
from sid.data.record import FlightRecord
from sid.identification import METHODS, Identification, identify
from sid.structure.determine import determine_structure

RECORD = typer.Argument(..., help="Flight record RUN.csv (with its RUN.json sidecar); several with the frequency domain.")
MODEL = typer.Option(..., "--model", help="Identification model file (TOML).")
JSON_OUT = typer.Option(None, "--json", help="Write the result as JSON (only on success).", callback=json_target)
REPORT_DIR = typer.Option(None, "--report", help="Write report.html, report.pdf and report.json into this directory.")
BAND = typer.Option(None, "--band", help="Frequency domain: the band LOW HIGH in Hz (default: the band the inputs excite).")


def _records(paths: list[Path], frequency: bool) -> list[FlightRecord]:
    """The records to fit; several are fitted together in the frequency domain only (for now)."""
    if len(paths) > 1 and not frequency:
        raise ConfigError(f"{len(paths)} records given: several records are fitted together by the frequency domain "
                          "(--method frequency, --domain frequency); the time domain takes one")
    return [FlightRecord.read(p) for p in paths]


def _band(band: tuple[float, float] | None):
    from sid.frequency.fourier import Band

    return None if band is None else Band(float(band[0]), float(band[1]))


@app.command("regress")
def regress_command(
    record_paths: list[Path] = RECORD,
    model: Path = MODEL,
    json_out: Path | None = JSON_OUT,
    confidence: float = typer.Option(0.95, help="Confidence of the partial-F thresholds (e.g. 0.95, 0.99)."),
    criterion: str = typer.Option("none", help="Model kept: none (default: the F-in/F-out procedure to its end, every significant term), total_f (Hall, Gupta and Tyler: maximum total F), or pse."),
    prune: bool = typer.Option(False, help="Then search backwards on the criterion for a higher maximum (keeps fewer, stronger terms)."),
    multiplicity: str = typer.Option("sidak", help="F-in for the best of the candidates: sidak (the best at the confidence) or none (Hall, Gupta and Tyler: each at it)."),
    domain: str = typer.Option("time", help="time, or frequency (equation error of the linear terms on the excited band)."),
    band: tuple[float, float] | None = BAND,
) -> None:
    """Structure determination alone: stepwise regression of every coefficient (equation error)."""
    with user_errors():
        if domain not in ("time", "frequency"):
            raise ConfigError(f"--domain '{domain}' is unknown (domains: time, frequency)")
        records = _records(record_paths, domain == "frequency")
        if domain == "frequency":
            from sid.frequency.equation_error import frequency_regression

            found = frequency_regression(records, ModelSpec.read(model), band=_band(band), confidence=confidence,
                                         criterion=criterion, multiplicity=multiplicity)
            typer.echo(found.summary())
            write_json(json_out, {**found.to_json(), "confidence": confidence, "criterion": criterion, "multiplicity": multiplicity})
            return
        record = records[0]
        result = determine_structure(record, ModelSpec.read(model), confidence=confidence, criterion=criterion, prune=prune,
                                     multiplicity=multiplicity)
        typer.echo(result.summary())
        write_json(json_out, {
            **result.to_json(),
            "confidence": confidence,
            "criterion": criterion,
            "prune": prune,
            "multiplicity": multiplicity,
        })


def estimate(records: list[FlightRecord], spec: ModelSpec, *, method: str, confidence: float, max_iter: int,
             quiet: bool = False, band=None) -> Identification:
    """:func:`sid.identify` with its iterations shown under a progress bar on stderr."""
    if method not in METHODS:
        raise ConfigError(f"--method '{method}' is unknown (methods: {', '.join(METHODS)})")
    with tqdm(total=max_iter, desc=f"{method}", unit="it", file=sys.stderr, disable=quiet, leave=False) as bar:
        def log(line: str) -> None:
            bar.write(line, file=sys.stderr)
            bar.update(1)

        return identify(records, spec, method=method, confidence=confidence, max_iter=max_iter, band=band, log=log)


@app.command("identify")
def identify_command(
    record_paths: list[Path] = RECORD,
    model: Path = MODEL,
    json_out: Path | None = JSON_OUT,
    method: str = typer.Option("output-error", help="output-error, filter-error (with process noise), or frequency (the linear part on the excited band)."),
    confidence: float = typer.Option(0.95, help="Confidence of structure determination's partial-F thresholds."),
    max_iter: int = typer.Option(40, help="Gauss-Newton iterations at most."),
    report: Path | None = REPORT_DIR,
    band: tuple[float, float] | None = BAND,
) -> None:
    """Structure determination over the candidates, then maximum likelihood with Cramér-Rao bounds."""
    with user_errors():
        records = _records(record_paths, method == "frequency")
        identification = estimate(records, ModelSpec.read(model), method=method, confidence=confidence, max_iter=max_iter,
                                  band=_band(band))
        result = identification.estimate
        typer.echo(identification.summary())
        if not result.converged:
            raise EstimationError(f"{', '.join(map(str, record_paths))}: the estimate did not converge in {max_iter} iterations ({result.message}); "
                                  "raise --max-iter or check the model")
        write_json(json_out, identification.to_json())
        if report is not None:
            from planner.reporting import identification_report
            from reports import write_report

            responses = ()
            if method == "frequency":
                from sid.frequency.response import identified_responses

                responses = identified_responses(result, records)
            write_report(identification_report(records[0], result, identification.structure, responses=responses), report)
