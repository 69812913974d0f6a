"""The ``sidplan`` command line: one typer app, one module per command group.

Each module registers its commands on :data:`planner.cli.app.app` when imported here.
"""
from planner.cli import diagnose, identification, maneuver, plan, record, report, response, simulate  # noqa: F401  (register commands)
from planner.cli.app import app


def main() -> None:
    """Entry point of the ``sidplan`` console script."""
    app()
