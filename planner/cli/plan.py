"""``sidplan design`` and ``sidplan evaluate``: plan a maneuver, or predict what one will identify."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import typer

from maneuvers import load_maneuver
from planner.cli.app import app, json_target, user_errors, write_json
from planner.config import Experiment
from sid.data.files import atomic_write
from planner.evaluate import evaluate


def _say(line: str) -> None:
    typer.echo(line, err=True)


@app.command("evaluate")
def evaluate_command(
    maneuver_path: Path = typer.Argument(..., help="Maneuver file (TOML) or CSV t,de,da,dr of deviations from trim (rad)."),
    config: Path = typer.Option(..., "--config", help="Experiment file (TOML): truth, condition, model, noise."),
    json_out: Path | None = typer.Option(None, "--json", help="Write the bounds as JSON (only on success).", callback=json_target),
) -> None:
    """Fly a maneuver on the experiment's truth aircraft and report the Cramér-Rao bounds it gives."""
    with user_errors():
        experiment = Experiment.read(config)
        maneuver = load_maneuver(maneuver_path)
        result = evaluate(maneuver, experiment)
        width = max(len(n) for n in result.parameters)
        typer.echo(f"{'parameter':<{width}}  {'value':>11}  {'CRB':>10}  {'rel %':>7}  identifiable")
        for name, b in result.parameters.items():
            typer.echo(f"{name:<{width}}  {b.value:>11.5g}  {b.crb:>10.3g}  {100 * b.rel:>7.2f}  {'yes' if b.identifiable else 'NO'}")
        for weak in result.weak:
            typer.echo(f"weak direction: {weak.describe()}")
        write_json(json_out, result.to_json())


@app.command("design")
def design_command(
    config: Path = typer.Argument(..., help="Experiment file (TOML): truth, condition, model, limits, targets."),
    out: Path = typer.Option(..., "--out", help="Directory for plan.json, timings.json, maneuver.csv, maneuver.toml and the reports."),
    monte_carlo: int | None = typer.Option(None, help="Noise draws confirming the plan (default: the file's [design] monte_carlo)."),
    scheduler: str | None = typer.Option(None, help="Dask scheduler address for the Monte Carlo (default: local processes)."),
    report: str = typer.Option("html,pdf", help="Report formats to write (html, pdf; empty for none)."),
) -> None:
    """The iterative loop: design on the linear model, fly on the truth, refine until the bounds are met."""
    from planner.loop import design

    with user_errors():
        experiment = Experiment.read(config)
        plan = design(experiment, progress=_say, monte_carlo_draws=monte_carlo, scheduler=scheduler)
        out.mkdir(parents=True, exist_ok=True)
        # Everything is written beside the outputs first and moved in at the end, so a failure
        # leaves any earlier run in DIR untouched.
        with tempfile.TemporaryDirectory(dir=out, prefix=".design-") as tmp:
            staging = Path(tmp)
            write_json(staging / "plan.json", plan.to_json())
            write_json(staging / "timings.json", {"timings_s": dict(plan.timings)})
            final = plan.final.maneuver
            atomic_write(staging / "maneuver.csv", final.sample(experiment.rate_hz).csv_text())
            atomic_write(staging / "maneuver.toml", final.to_toml())
            formats = [f.strip() for f in report.split(",") if f.strip()]
            if formats:
                from planner.reporting import plan_report
                from reports import write_report

                write_report(plan_report(plan), staging, formats)
            for item in staging.iterdir():
                os.replace(item, out / item.name)
        typer.echo(plan.message)
        typer.echo(f"wrote {out}/plan.json, timings.json, maneuver.csv, maneuver.toml" + "".join(f", report.{f}" for f in formats))
        if not plan.met:
            typer.echo("sidplan: the targets are not met; plan.json holds the best plan and what binds", err=True)
