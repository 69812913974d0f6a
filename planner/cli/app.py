"""The typer app and the error policy shared by every command.

Every command exits 0 on success and 1 with a one-paragraph message on bad input or a failed
estimate; the JSON each writes is in ``docs/outputs.md``. Commands wrap their body in :func:`user_errors`.

Only typer and the standard library are imported here and at the top of every command module: the
numerical stack (numpy, scipy, python-control, matplotlib) is imported inside the commands, so
``sidplan --help`` and a mistyped option answer at once.
"""
from __future__ import annotations

import contextlib
import json
import sys
import textwrap
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import typer
from typer.core import TyperGroup

from sid.errors import SidplanError


class _Commands(TyperGroup):
    """The command group; a usage error (an unknown option, a value not among the choices) exits
    with status 1, as every other bad input does, rather than click's 2."""

    def main(self, *args: Any, **kwargs: Any) -> Any:
        try:
            return super().main(*args, **kwargs)
        except SystemExit as done:
            if done.code == 2:
                raise SystemExit(1) from None
            raise


app = typer.Typer(
    name="sidplan",
    cls=_Commands,
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # plain help: option names with their metavars, no table of Python types (and no rich to import)
    rich_markup_mode=None,
)


def _version(shown: bool) -> None:
    if shown:
        from importlib.metadata import PackageNotFoundError, version

        try:
            typer.echo(f"sidplan {version('sidplan')}")
        except PackageNotFoundError:
            typer.echo("sidplan (not installed: run from the source tree)")
        raise typer.Exit()


@app.callback()
def _main(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    """Flight-test system identification: plan maneuvers, estimate coefficients, diagnose models.

    Angles are read and printed in degrees; files hold SI units and radians. Every command exits 0
    on success and 1 with a one-paragraph message; see `sidplan COMMAND --help` for each.
    """


def _is_maneuver_error(err: BaseException) -> bool:
    """A maneuver's error; its package is imported only when a maneuver is read, so the class is
    looked up then rather than imported here."""
    errors = sys.modules.get("maneuvers.errors")
    return errors is not None and isinstance(err, errors.ManeuverError)


def fail(message: str) -> None:
    """Print ``message`` as one wrapped paragraph on stderr and exit with status 1."""
    paragraph = " ".join(str(message).split())
    # Never at a hyphen nor inside a word: a path or a name in the message stays whole to copy.
    typer.echo(textwrap.fill(paragraph, width=100, initial_indent="sidplan: ", break_on_hyphens=False,
                             break_long_words=False), err=True)
    raise typer.Exit(code=1)


@contextlib.contextmanager
def user_errors() -> Iterator[None]:
    """Turn the errors that are the user's to fix into a message and exit status 1."""
    try:
        yield
    except SidplanError as err:
        fail(str(err))
    except FileNotFoundError as err:
        fail(f"file not found: {err.filename}")
    except OSError as err:
        # A folder given for a file, no permission, a full disk: the user's to fix, not a bug.
        fail(f"{err.filename or 'a file'}: {err.strerror or err}")
    except KeyboardInterrupt:
        typer.echo("sidplan: interrupted", err=True)
        sys.exit(130)
    except Exception as err:
        if _is_maneuver_error(err):
            fail(str(err))
        raise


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
        from sid.data.files import atomic_write

        atomic_write(path, json.dumps(payload, indent=2, allow_nan=False) + "\n")


def say(line: str) -> None:
    """A line of progress on stderr (stdout holds the results)."""
    typer.echo(line, err=True)


@contextlib.contextmanager
def progress(what: str, quiet: bool = False) -> Iterator[Callable[[str], None]]:
    """A running count of iterations on stderr, with their rate and the time spent; yields the
    estimator's ``log``, which writes each line above the count. No total is shown: an estimate
    stops when it converges, seldom at its iteration limit."""
    from tqdm import tqdm

    if quiet:
        yield lambda line: None
        return
    with tqdm(desc=what, unit=" iterations", file=sys.stderr, leave=False) as bar:
        def log(line: str) -> None:
            bar.write(line, file=sys.stderr)
            bar.update(1)

        yield log
