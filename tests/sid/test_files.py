"""The one atomic writer: complete files only, with the mode the umask gives a new file."""
from __future__ import annotations

import os
import stat

import pytest

from sid.data.files import atomic_write


@pytest.fixture
def umask():
    """Set the process's umask for one test and restore it after."""
    saved = os.umask(0o022)
    yield os.umask
    os.umask(saved)


@pytest.mark.parametrize(("mask", "mode"), [(0o022, 0o644), (0o027, 0o640), (0o077, 0o600), (0o002, 0o664)])
def test_a_written_file_has_the_mode_the_umask_gives(tmp_path, umask, mask, mode):
    umask(mask)
    atomic_write(tmp_path / "text.csv", "t,de\n0.0,0.0\n")
    atomic_write(tmp_path / "bytes.pdf", b"%PDF")
    (tmp_path / "plain.txt").write_text("x")  # what open() gives, for comparison
    for name in ("text.csv", "bytes.pdf", "plain.txt"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == mode, name


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "run.csv"
    atomic_write(path, "old\n")

    with pytest.raises(TypeError):
        atomic_write(path, object())  # neither text nor bytes: fails while writing the temporary file
    assert path.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv"]


def test_text_is_written_as_utf8_and_parents_are_made(tmp_path):
    path = tmp_path / "deep" / "dir" / "report.json"
    atomic_write(path, "σ ± 2\n")
    assert path.read_bytes() == "σ ± 2\n".encode("utf-8")
