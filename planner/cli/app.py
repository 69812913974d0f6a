"""The typer app and the error policy shared by every command.

Every command exits 0 on success and 1 with a one-paragraph message on bad input or a failed
estimate; the JSON each writes is in ``docs/outputs.md``. Commands wrap their body in :func:`user_errors`.
"""
from __future__ import annotations

import contextlib
import json
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import typer

from maneuvers.errors import ManeuverError
from sid.errors import SidplanError
from sid.data.files import atomic_write

app = typer.Typer(
    name="sidplan",
    help="Flight-test system identification: plan maneuvers, estimate coefficients, diagnose models.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def fail(message: str) -> None:
    """Print ``message`` as one wrapped paragraph on stderr and exit with status 1."""
    paragraph = " ".join(str(message).split())
    typer.echo(textwrap.fill(f"sidplan: {paragraph}", width=100), err=True)
    raise typer.Exit(code=1)


@contextlib.contextmanager
def user_errors() -> Iterator[None]:
    """Turn the errors that are the user's to fix into a message and exit status 1."""
    try:
        yield
    except (SidplanError, ManeuverError) as err:
        fail(str(err))
    except FileNotFoundError as err:
        fail(f"file not found: {err.filename}")
    except OSError as err:
        # A folder given for a file, no permission, a full disk: the user's to fix, not a bug.
        fail(f"{err.filename or 'a file'}: {err.strerror or err}")
    except KeyboardInterrupt:
        typer.echo("sidplan: interrupted", err=True)
        sys.exit(130)


def json_target(path: Path | None) -> Path | None:
    """Check a ``--json`` path before the command runs (a typer callback): its folder must exist, since
    a typing mistake in it should not become a new folder tree found after a long run."""
    if path is not None:
        if path.is_dir():
            fail(f"--json {path}: that is a directory; give the name of the JSON file to write")
        if not path.parent.is_dir():
            fail(f"--json {path}: the folder {path.parent} does not exist; create it first or give another path")
    return path


def write_json(path: Path | None, payload: Any) -> None:
    """Write ``payload`` as JSON atomically: an existing file is replaced only by a complete one."""
    if path is not None:
        atomic_write(path, json.dumps(payload, indent=2, allow_nan=False) + "\n")
