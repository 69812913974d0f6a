"""The ``sidplan`` command line: one typer app, one module per command group.

Each module registers its commands on :data:`planner.cli.app.app` when imported here.
"""
import gc

from planner.cli import campaign, diagnose, identification, maneuver, plan, record, report, response, simulate  # noqa: F401  (register commands)
from planner.cli.app import app


def main() -> None:
    """Entry point of the ``sidplan`` console script."""
    try:
        app()
    finally:
        # the process ends with the command: what it built (a report's figures and data, the
        # estimator's arrays) is left to the operating system rather than to the interpreter's last
        # collection, which went through all of it and took a sixth of `sidplan report`
        gc.freeze()
