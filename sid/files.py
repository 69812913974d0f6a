"""Reading and writing the project's files: TOML read with a clear error, atomic writes."""
from __future__ import annotations

import os
import tempfile
import tomllib
from pathlib import Path
from typing import Any

from sid.errors import SidplanError


def read_toml(path: str | os.PathLike[str], what: str, error: type[SidplanError]) -> dict[str, Any]:
    """The TOML file at ``path``; ``error`` (naming the file and ``what`` it should be) when it is
    missing or not valid TOML."""
    path = Path(path)
    if not path.is_file():
        raise error(f"{path}: no such {what}")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as err:
        raise error(f"{path}: not valid TOML ({err})") from None


def atomic_write(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file beside it: an existing file is replaced
    only by a complete one, and nothing is left behind on failure."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.chmod(tmp, 0o644)  # mkstemp makes it private (0600); an output file is as readable as any other
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
