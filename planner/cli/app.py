"""The typer app and the error policy shared by every command.

Every command exits 0 on success and 1 with a one-paragraph message on bad input or a failed
estimate (``shared/spec/interface.md`` section 3). Commands wrap their body in :func:`user_errors`.
"""
from __future__ import annotations

import contextlib
import json
import os
import sys
import tempfile
import textwrap
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import typer

from maneuvers.errors import ManeuverError
from sid.errors import SidplanError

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
    except KeyboardInterrupt:
        typer.echo("sidplan: interrupted", err=True)
        sys.exit(130)


def write_json(path: Path | None, payload: Any) -> None:
    """Write ``payload`` as JSON atomically: an existing file is replaced only by a complete one."""
    if path is None:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            json.dump(payload, handle, indent=2, allow_nan=False)
            handle.write("\n")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
