"""``sidplan convert``: other data layouts into flight records."""
from __future__ import annotations

from pathlib import Path

import typer

from planner.cli.app import app, user_errors


@app.command("convert", epilog="Example: sidplan convert hfb320_1_10.asc --map examples/hfb320-map.toml --out hfb320.csv")
def convert_command(
    source: Path = typer.Argument(..., metavar="SOURCE", show_default=False, help="Whitespace-separated ASCII or MAT file."),
    map_file: Path = typer.Option(..., "--map", metavar="MAP.toml", help="Column map (TOML): columns, unit factors, aircraft, rho."),
    out: Path = typer.Option(..., "--out", metavar="RUN.csv", help="Flight record to write (RUN.csv; RUN.json beside it)."),
    resample: bool = typer.Option(False, "--resample", help="Interpolate onto a uniform time grid instead of refusing jitter."),
) -> None:
    """Convert a foreign data file into a flight record (CSV + JSON sidecar)."""
    from sid.data.convert import ColumnMap, convert

    with user_errors():
        record = convert(source, ColumnMap.read(map_file), resample=resample)
        record.write(out)
        typer.echo(f"wrote {out} ({record.n} samples at {1.0 / record.dt:.4g} Hz, {len(record.channels)} channels)")
