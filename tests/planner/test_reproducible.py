"""The same inputs and seed give byte-identical JSON, each command run twice in its own process.

The two runs get different hash seeds, so a result that depended on the order of a set or a dict
built from one (or on anything else that differs between processes) shows here.
"""
import os
import subprocess
import sys

import pytest

from tests.known_truth import fly
from tests.planner.conftest import ROOT, write_experiment

LATERAL = ROOT / "examples/models/lateral.toml"


def run_twice(tmp_path, *args):
    """The ``--json`` (or ``--out``) bytes of two runs of ``sidplan ARGS`` with different hash seeds."""
    outputs = []
    for hash_seed in ("1", "2"):
        out = tmp_path / f"out{hash_seed}"
        out.mkdir()
        command = [str(a).replace("{out}", str(out)) for a in args]
        env = dict(os.environ, PYTHONHASHSEED=hash_seed, OPENBLAS_NUM_THREADS="1")
        done = subprocess.run([sys.executable, "-c", "from planner.cli import main; main()", *command],
                              cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr
        outputs.append({p.name: p.read_bytes() for p in sorted(out.iterdir())
                        if p.suffix in (".json", ".csv", ".toml") and p.name != "timings.json"})  # wall times differ
    assert outputs[0] and outputs[0].keys() == outputs[1].keys()
    return outputs


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    path = tmp_path_factory.mktemp("reproducible") / "run.csv"
    fly(seed=5, rate_hz=25.0, duration=8.0).write(path)
    return path


@pytest.mark.parametrize("command", ["regress", "identify"])
def test_regress_and_identify_are_reproducible(tmp_path, record, command):
    first, second = run_twice(tmp_path, command, record, "--model", LATERAL, "--json", "{out}/result.json")
    assert first == second


@pytest.mark.slow
def test_diagnose_is_reproducible(tmp_path, record):
    first, second = run_twice(tmp_path, "diagnose", record, "--model", LATERAL, "--json", "{out}/result.json",
                              "--max-effects", "1")
    assert first == second


def test_evaluate_is_reproducible(tmp_path):
    experiment = write_experiment(tmp_path / "experiment.toml")
    first, second = run_twice(tmp_path, "evaluate", ROOT / "examples/lateral-baseline.toml", "--config", experiment,
                              "--json", "{out}/bounds.json")
    assert first == second


@pytest.mark.slow
def test_design_is_reproducible(tmp_path):
    experiment = write_experiment(tmp_path / "experiment.toml", design="rate_hz = 25.0\niterations = 2\nmonte_carlo = 4\nseed = 3")
    first, second = run_twice(tmp_path, "design", experiment, "--out", "{out}", "--report", "")
    assert set(first) == {"plan.json", "maneuver.csv", "maneuver.toml"}
    assert first == second
