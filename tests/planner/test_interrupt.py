"""Ctrl-C or a kill in the middle of a run leaves no partial output and an earlier result untouched."""
import os
import signal
import subprocess
import sys

import pytest

from tests.known_truth import fly
from tests.planner.conftest import ROOT


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_identify_writes_nothing(tmp_path, sig):
    record = tmp_path / "run.csv"
    fly(seed=1, rate_hz=50.0, duration=16.0).write(record)
    out = tmp_path / "result.json"
    out.write_text("earlier result")
    before = sorted(p.name for p in tmp_path.iterdir())
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-c", "from planner.cli import main; main()", "identify", str(record),
                             "--model", str(ROOT / "examples/models/lateral.toml"), "--json", str(out)],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, env=env)
    # Wait for the first Gauss-Newton iteration, so the signal lands in the middle of the fit.
    for line in proc.stderr:
        if "iteration" in line:
            break
    proc.send_signal(sig)
    proc.stderr.read()
    code = proc.wait(timeout=120)
    assert code == (130 if sig == signal.SIGINT else -signal.SIGTERM)
    assert out.read_text() == "earlier result"
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no temporary file left beside it
