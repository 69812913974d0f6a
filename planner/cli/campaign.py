"""``sidplan campaign`` and ``sidplan derivatives``: trim points across the envelope joined into a global model."""
from __future__ import annotations

import json
from pathlib import Path

import typer

from planner.cli.app import app, user_errors, write_json
from sid.errors import ConfigError, SimulationError


def _say(line: str) -> None:
    typer.echo(line, err=True)


@app.command("campaign")
def campaign_command(
    config: Path = typer.Argument(..., help="Experiment file (TOML) as for design, plus [campaign] alpha_deg = [...]."),
    out: Path = typer.Option(..., "--out", help="Directory for campaign.json, global.json and the reports."),
    scheduler: str | None = typer.Option(None, help="Dask scheduler address (default: a local cluster)."),
    workers: int | None = typer.Option(None, help="Local Dask workers (default: one per core); 0 flies the points in this process."),
    report: str = typer.Option("html,pdf", help="Report formats to write (html, pdf; empty for none)."),
) -> None:
    """Design, fly and identify a maneuver at every trim point, then join them into a global model in alpha."""
    from planner.campaign import CampaignConfig, run_campaign, write_outputs

    with user_errors():
        if workers is not None and workers < 0:
            raise ConfigError(f"--workers must be 0 or more, got {workers}")
        campaign = run_campaign(CampaignConfig.read(config), scheduler=scheduler, workers=workers, progress=_say)
        if campaign.global_model is None:
            # Nothing is written, so that DIR keeps an earlier run whole; the points' reasons are printed.
            typer.echo(campaign.summary())
            raise SimulationError(f"{config}: no point of the campaign was identified (the reasons are listed above), so there "
                                  f"is no global model; nothing was written to {out}")
        formats = [f.strip() for f in report.split(",") if f.strip()]
        write_outputs(campaign, out, formats)
        typer.echo(campaign.summary())
        typer.echo(f"wrote {out}/campaign.json, global.json" + "".join(f", report.{f}" for f in formats))
        if campaign.reported:
            typer.echo(f"sidplan: {len(campaign.reported)} point(s) not identified, listed in campaign.json (not_identified)", err=True)


@app.command("derivatives")
def derivatives_command(
    global_json: Path = typer.Argument(..., help="global.json written by sidplan campaign."),
    alpha_deg: float = typer.Option(..., "--alpha-deg", help="Angle of attack to evaluate the global model at, deg."),
    json_out: Path | None = typer.Option(None, "--json", help="Write the derivatives as JSON."),
) -> None:
    """The global model's local derivatives (with std from the global fit) at one angle of attack."""
    from planner.campaign import derivatives_at

    with user_errors():
        try:
            data = json.loads(global_json.read_text())
            result = derivatives_at(data, alpha_deg)
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as err:
            raise ConfigError(f"{global_json}: not a global model written by sidplan campaign ({err})") from None
        flag = " (extrapolated: outside the flown alphas " + "-".join(f"{a:.1f}" for a in result["flown_alpha_deg"]) + " deg)"
        typer.echo(f"global model at alpha {alpha_deg:.2f} deg" + (flag if result["extrapolated"] else ""))
        for coef, terms in result["coefficients"].items():
            for term, entry in terms.items():
                typer.echo(f"  {coef}: {term:<14} {entry['value']:>11.5g} ± {entry['std']:.3g}" + ("  extrapolated" if entry["extrapolated"] else ""))
        write_json(json_out, result)
