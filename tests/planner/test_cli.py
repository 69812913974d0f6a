"""The four commands of the interface through the CLI: exit codes, one-paragraph errors, JSON shapes."""
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from planner.cli import app
from tests.known_truth import fly
from tests.planner.conftest import ROOT

runner = CliRunner()


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    path = tmp_path_factory.mktemp("cli") / "run.csv"
    fly(seed=7, rate_hz=25.0).write(path)
    return path


def test_regress_json(record, tmp_path):
    out = tmp_path / "regress.json"
    result = runner.invoke(app, ["regress", str(record), "--model", str(ROOT / "examples/models/lateral.toml"), "--json", str(out),
                                 "--criterion", "total_f"])
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert {"coefficients", "history"} <= set(data) and data["criterion"] == "total_f"
    _assert_reference_is_the_records_mean(data, record)
    assert {"value", "std"} == set(data["coefficients"]["Cl"]["beta"])
    step = data["history"]["Cl"][0]
    assert step["action"] in ("enter", "remove") and {"term", "partial_f", "total_f", "r2"} <= set(step)
    assert data["prune"] is False and all(steps == [] for steps in data["pruned"].values())
    pruned = tmp_path / "pruned.json"
    result = runner.invoke(app, ["regress", str(record), "--model", str(ROOT / "examples/models/lateral.toml"), "--json", str(pruned), "--prune",
                                 "--criterion", "total_f"])
    assert result.exit_code == 0, result.output
    again = json.loads(pruned.read_text())
    assert again["prune"] is True and again["history"] == data["history"]  # the forward path is the same
    for coef, removed in again["pruned"].items():
        assert set(again["coefficients"][coef]) == set(data["coefficients"][coef]) - {h["term"] for h in removed}
    assert data["multiplicity"] == "sidak"
    per_test = tmp_path / "per_test.json"
    result = runner.invoke(app, ["regress", str(record), "--model", str(ROOT / "examples/models/lateral.toml"), "--json", str(per_test),
                                 "--multiplicity", "none"])
    assert result.exit_code == 0, result.output
    assert json.loads(per_test.read_text())["multiplicity"] == "none" and "multiplicity = none" in result.output
    result = runner.invoke(app, ["regress", str(record), "--model", str(ROOT / "examples/models/lateral.toml"), "--multiplicity", "holm"])
    assert result.exit_code == 1 and "multiplicity" in result.output and "Traceback" not in result.output


def test_identify_json(record, tmp_path, selection_criteria):
    out = tmp_path / "identify.json"
    result = runner.invoke(app, ["identify", str(record), "--model", str(ROOT / "examples/models/lateral.toml"), "--json", str(out)])
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["converged"] is True
    assert data["coefficients"]["Cn"]["beta"]["std"] > 0
    assert data["fit"]["nrmse"] < 0.2 and set(data["fit"]["outputs"]["p"]) >= {"rms", "nrmse"}
    assert "std_kind" in data
    _assert_reference_is_the_records_mean(data, record)
    assert selection_criteria and set(selection_criteria) == {"none"}  # the default rule, every significant term


def _assert_reference_is_the_records_mean(data, record):
    # Without [model] reference the terms expand about the record's mean (Hall, Gupta and Tyler's Eq. (1)).
    table = np.genfromtxt(record, delimiter=",", names=True)
    assert data["reference"] == pytest.approx({"alpha": table["alpha"].mean(), "beta": table["beta"].mean(), "V": table["V"].mean()})


def test_bad_input_is_one_paragraph_and_writes_nothing(record, tmp_path):
    out = tmp_path / "identify.json"
    out.write_text("earlier result")
    bad = tmp_path / "bad.toml"
    bad.write_text('[model]\nstates = ["beta"]\noutputs = ["beta"]\n[coefficients.CY]\nterms = ["bta"]\n')
    result = runner.invoke(app, ["identify", str(record), "--model", str(bad), "--json", str(out)])
    assert result.exit_code == 1
    assert "did you mean 'beta'" in result.output and "Traceback" not in result.output
    assert out.read_text() == "earlier result"
    result = runner.invoke(app, ["regress", str(tmp_path / "missing.csv"), "--model", str(bad)])
    assert result.exit_code == 1 and "no such flight record" in " ".join(result.output.split())


def test_evaluate_json(experiment_file, tmp_path, selection_criteria):
    out = tmp_path / "evaluate.json"
    result = runner.invoke(app, ["evaluate", str(ROOT / "examples/lateral-baseline.toml"), "--config", str(experiment_file()), "--json", str(out)])
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["duration"] == pytest.approx(10.0)
    bound = data["parameters"]["Cl: beta"]
    assert set(bound) >= {"value", "crb", "rel", "identifiable"}
    assert bound["rel"] == pytest.approx(bound["crb"] / abs(bound["value"]))
    assert set(data["reference"]) == {"alpha", "beta", "V"} and 0.0 < data["reference"]["alpha"] < 0.6
    assert selection_criteria and set(selection_criteria) == {"none"}


def test_design_writes_the_plan(experiment_file, tmp_path, selection_criteria):
    out = tmp_path / "plan"
    result = runner.invoke(app, ["design", str(experiment_file(design="rate_hz = 25.0\niterations = 2\nmonte_carlo = 0")),
                                 "--out", str(out), "--no-report"])
    assert result.exit_code == 0, result.output
    plan = json.loads((out / "plan.json").read_text())
    assert {"maneuver", "parameters", "iterations"} <= set(plan)
    assert set(plan["reference"]) == {"alpha", "beta", "V"}
    assert selection_criteria and set(selection_criteria) == {"none"}
    table = np.loadtxt(out / "maneuver.csv", delimiter=",", skiprows=1)
    assert (out / "maneuver.csv").read_text().splitlines()[0] == "t,de,da,dr"
    assert table.shape[1] == 4 and np.max(np.abs(table[:, 2])) <= 0.1 + 1e-12
    assert plan["objective"] == "targets" and plan["trade"]
    # stdout ends with the plan's bounds and the Monte Carlo verdict
    last = result.stdout.strip().splitlines()
    assert last[-1] == "Monte Carlo: not run"
    wrote = next(i for i, line in enumerate(last) if line.startswith("wrote "))
    assert any(line.startswith("parameter") and "identifiable" in line for line in last[wrote:])
