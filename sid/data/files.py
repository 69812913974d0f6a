"""Reading and writing the project's files: TOML read with a clear error, the one atomic writer."""
from __future__ import annotations

import os
import secrets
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


def atomic_write(path: str | os.PathLike[str], content: str | bytes) -> None:
    """Write ``content`` (text as UTF-8, or bytes) to ``path`` through a temporary file beside it:
    an existing file is replaced only by a complete one, and nothing is left behind on failure.

    The file gets the mode the process's umask gives a new file (0644 under the usual 022), as
    ``open(path, "w")`` would: the temporary file is created with mode 0666 for the kernel to mask,
    where :func:`tempfile.mkstemp` would make it private (0600). This is the project's one writer;
    ``maneuvers`` returns its files as text for it to write.
    """
    path = Path(path)
    data = content.encode("utf-8") if isinstance(content, str) else content
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:
        tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            break
        except FileExistsError:  # a name another writer drew; draw again
            continue
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
