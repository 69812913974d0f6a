"""The CLI as a new user meets it: quick help with an example per command, a version, choice lists,
usage errors as one paragraph with status 1, a --json folder that must exist, several records."""
import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from planner.cli import app
from sid.data.record import FlightRecord
from tests.known_truth import fly
from tests.planner.conftest import ROOT

runner = CliRunner()
LATERAL = str(ROOT / "examples/models/lateral.toml")
COMMANDS = [["regress"], ["identify"], ["diagnose"], ["evaluate"], ["design"], ["convert"], ["report"], ["simulate"],
            ["maneuver", "show"], ["maneuver", "plot"], ["maneuver", "export"]]


def test_the_command_line_loads_no_numerical_library_until_a_command_runs():
    code = ("import sys, planner.cli; "
            "print(sorted(m for m in ('numpy', 'scipy', 'matplotlib', 'control', 'cvxpy', 'jsbsim') if m in sys.modules))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert loaded == "[]"


def test_version_and_an_example_in_every_help():
    version = runner.invoke(app, ["--version"])
    assert version.exit_code == 0 and version.output.startswith("sidplan ")
    for command in COMMANDS:
        shown = runner.invoke(app, [*command, "--help"])
        assert shown.exit_code == 0, command
        assert f"Example: sidplan {' '.join(command)} " in " ".join(shown.output.split()), command
        # metavars, not Python types, on the options
        assert "<bool>" not in shown.output and "<list[str]>" not in shown.output and "<str>" not in shown.output
        options = [line for line in shown.output.splitlines() if line.lstrip().startswith("--")]
        assert not [line for line in options if "<list[" in line], command
        # nor on the arguments, and the usage line names them as they are typed (no braces)
        assert "<list[" not in shown.output and "<path>" not in shown.output.lower(), command
        assert "{" not in shown.output.splitlines()[0], command


@pytest.mark.parametrize("option, value, choices", [("--method", "newton", "'output-error', 'filter-error'"),
                                                     ("--format", "docx", "'html', 'pdf'")])
def test_a_value_not_among_the_choices_is_refused_with_them(option, value, choices, tmp_path):
    result = runner.invoke(app, ["identify", str(tmp_path / "r.csv"), "--model", LATERAL, option, value])
    assert result.exit_code == 1
    assert choices in result.output and "Traceback" not in result.output


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    folder = tmp_path_factory.mktemp("records")
    paths = []
    for seed in (3, 4):
        path = folder / f"run{seed}.csv"
        fly(seed=seed, duration=8.0, rate_hz=25.0).write(path)
        paths.append(path)
    return paths


def test_json_into_a_missing_folder_is_an_error_and_creates_nothing(records, tmp_path):
    target = tmp_path / "no" / "such" / "out.json"
    result = runner.invoke(app, ["regress", str(records[0]), "--model", LATERAL, "--json", str(target)])
    assert result.exit_code == 1 and "does not exist" in " ".join(result.output.split())  # wrapped at 100 columns
    assert not (tmp_path / "no").exists()


def test_several_records_are_regressed_together(records, tmp_path):
    outs = [tmp_path / name for name in ("one.json", "two.json")]
    for paths, out in ((records[:1], outs[0]), (records, outs[1])):
        result = runner.invoke(app, ["regress", *map(str, paths), "--model", LATERAL, "--json", str(out)])
        assert result.exit_code == 0, result.output
    one, two = (json.loads(p.read_text()) for p in outs)
    # twice the samples of the same flight with other noise: the equation-error bound shrinks by about sqrt(2)
    ratio = two["coefficients"]["Cl"]["beta"]["std"] / one["coefficients"]["Cl"]["beta"]["std"]
    assert 0.6 < ratio < 0.8
    from sid.model.spec import ModelSpec
    from sid.structure.determine import determine_structure

    both = [FlightRecord.read(p) for p in records]
    stacked = determine_structure(both, ModelSpec.read(LATERAL))
    first = both[0]
    doubled = first.replace(data={k: np.concatenate([v, both[1][k]]) if k != "t" else
                                  np.arange(2 * first.n) * first.dt for k, v in first.data.items()})
    # the same numbers as one record of both series one after the other (the airspeeds' mean alike)
    # about the same reference point: the stacked records' is the first record's mean alpha and beta
    ref = stacked.reference
    again = determine_structure(doubled, dataclasses.replace(ModelSpec.read(LATERAL), reference_alpha=ref.alpha,
                                                             reference_beta=ref.beta, reference_V=ref.V))
    assert np.allclose(stacked.start, again.start, rtol=1e-6, atol=1e-10)


@pytest.mark.slow
def test_several_records_are_identified_together(records, tmp_path):
    out = tmp_path / "identify.json"
    result = runner.invoke(app, ["identify", *map(str, records), "--model", LATERAL, "--json", str(out)])
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["converged"] and {"value", "std"} <= set(data["coefficients"]["Cl"]["beta"])


def test_the_command_runs_as_a_module_of_the_source_tree():
    shown = subprocess.run([sys.executable, "-m", "planner.cli", "--version"], capture_output=True, text=True, check=True)
    assert shown.stdout.startswith("sidplan ")
