"""``sidplan maneuver show | plot | export`` through the real typer app."""
from __future__ import annotations

import os
import stat

import numpy as np
import pytest
from typer.testing import CliRunner

from maneuvers.schedule import Maneuver, load_maneuver
from maneuvers.signals import HalfSinePulse, SineDoublet
from planner.cli import app

DEG = np.pi / 180


@pytest.fixture()
def seed_file(tmp_path):
    maneuver = Maneuver(channels={"dr": [(0.0, HalfSinePulse(10 * DEG, 2.5))],
                                  "da": [(2.5, SineDoublet(7 * DEG, 2.5))]},
                        duration=10.0, name="lateral baseline of Hall, Gupta and Tyler")
    path = tmp_path / "seed.toml"
    path.write_text(maneuver.to_toml())
    return path


def _run(*args):
    return CliRunner().invoke(app, ["maneuver", *map(str, args)])


def _said(result):
    """The command's output with the message paragraph's line breaks undone."""
    return " ".join(result.output.split())


def test_show_summarises_each_channel(seed_file):
    result = _run("show", seed_file)
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert "'lateral baseline of Hall, Gupta and Tyler'" in lines[0] and "10 s, channels da, dr" in lines[0]
    da = next(line.split() for line in lines if line.startswith("da "))
    dr = next(line.split() for line in lines if line.startswith("dr "))
    assert [float(v) for v in da[1:4]] == pytest.approx([2.5, 2.5, 0.1222], abs=1e-4)
    assert float(da[5]) == pytest.approx(1.0, abs=1e-3)  # a whole sine period: RPF 1
    assert float(dr[5]) == pytest.approx(0.5, abs=1e-3)  # a half-sine hump: RPF 1/2
    assert float(da[4]) == pytest.approx(7 * DEG / np.sqrt(2), rel=1e-3)
    low, high = float(da[7]), float(da[9])
    assert 0.05 < low < 0.2 and 0.4 < high < 0.8  # around the doublet's 0.4 Hz


def test_show_checks_limits(seed_file):
    within = _run("show", seed_file, "--limit", "da=0.123", "--limit", "dr=0.175", "--rate-limit", "da=1.0")
    assert within.exit_code == 0, within.output
    assert "limits: every channel within |da| <= 0.123 rad, |dr| <= 0.175 rad, |dda/dt| <= 1 rad/s" in _said(within)
    beyond = _run("show", seed_file, "--limit", "da=0.122")
    assert beyond.exit_code == 1
    assert "da deflection +0.122173 rad at t = 3.125 s is 0.000173 rad" in _said(beyond)
    assert "Traceback" not in beyond.output
    malformed = _run("show", seed_file, "--limit", "da:0.1")
    assert malformed.exit_code == 1 and "write CHANNEL=VALUE" in _said(malformed)


def test_export_writes_the_sampled_maneuver(seed_file, tmp_path):
    out = tmp_path / "out" / "seed.csv"
    result = _run("export", seed_file, "--rate", "10", "--out", out)
    assert result.exit_code == 0, result.output
    assert "100 samples at 10 Hz" in result.output
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert out.read_text().splitlines()[0] == "t,de,da,dr"
    expected = load_maneuver(seed_file).sample(10.0)
    assert np.array_equal(table[:, 0], expected.t) and np.array_equal(table[:, 3], expected.dr)
    assert np.array_equal(table[:, 2], expected.da) and not table[:, 1].any()
    # the mode a new file gets under the umask, as for any other output (it was 0600)
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~umask


def test_failed_export_leaves_an_existing_file_alone(seed_file, tmp_path):
    out = tmp_path / "seed.csv"
    out.write_text("precious\n")
    result = _run("export", seed_file, "--rate", "10", "--out", out, "--limit", "da=0.1")
    assert result.exit_code == 1 and "beyond its amplitude limit" in _said(result)
    assert out.read_text() == "precious\n"
    bad_rate = _run("export", seed_file, "--rate", "-5", "--out", out)
    assert bad_rate.exit_code == 1 and "rate_hz must be a positive number of Hz" in _said(bad_rate)
    assert out.read_text() == "precious\n"
    assert set(tmp_path.iterdir()) == {seed_file, out}  # no temporary file left behind


def test_plot_writes_a_png(seed_file, tmp_path):
    out = tmp_path / "seed.png"
    result = _run("plot", seed_file, "--out", out)
    assert result.exit_code == 0, result.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20_000
    wrong = _run("plot", seed_file, "--out", tmp_path / "seed.jpeg")
    assert wrong.exit_code == 1 and "must be .png, .pdf or .svg" in _said(wrong)
    assert not (tmp_path / "seed.jpeg").exists()


def test_bad_input_csv_is_one_paragraph_and_exit_1(tmp_path):
    path = tmp_path / "inputs.csv"
    path.write_text("t,da\n0.0,0.01\n0.1,0.0x2\n")
    result = _run("show", path)
    assert result.exit_code == 1
    assert "line 3, column da: '0.0x2' is not a finite number" in _said(result)
    assert "Traceback" not in result.output
    missing = _run("show", tmp_path / "nowhere.toml")
    assert missing.exit_code == 1 and "file not found" in _said(missing)
