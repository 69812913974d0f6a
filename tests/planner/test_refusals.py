"""Bad input the commands used to let through, refused as one paragraph naming what to fix (issue 17)."""
import pytest
from typer.testing import CliRunner

from planner.cli import app
from tests.known_truth import fly
from tests.planner.conftest import ROOT, write_experiment

runner = CliRunner()
LATERAL = ROOT / "examples/models/lateral.toml"


def refused(args, *words):
    """Run the CLI, which must exit 1 with one paragraph holding every word and no traceback."""
    result = runner.invoke(app, [str(a) for a in args])
    assert result.exit_code == 1, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(result.exception)
    assert "Traceback" not in result.output and result.output.startswith("sidplan: ")
    assert result.output.strip().count("\n\n") == 0
    text = " ".join(result.output.split())  # the paragraph is wrapped at 100 columns
    for word in words:
        assert word in text, result.output
    return text


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    path = tmp_path_factory.mktemp("refusals") / "run.csv"
    fly(seed=3, rate_hz=25.0, duration=6.0).write(path)
    return path


def test_a_model_without_outputs_is_refused(record, tmp_path):
    model = tmp_path / "silent.toml"
    model.write_text(LATERAL.read_text().replace('outputs = ["beta", "p", "r", "phi", "ay"]', "outputs = []"))
    assert "outputs = []" in model.read_text()
    for command in ("identify", "regress", "diagnose"):
        refused([command, record, "--model", model], str(model), "outputs")


def test_an_experiment_without_an_aircraft_is_refused(tmp_path):
    path = write_experiment(tmp_path / "experiment.toml")
    path.write_text(path.read_text().replace('aircraft = "table"', ""))
    refused(["evaluate", ROOT / "examples/lateral-baseline.toml", "--config", path], str(path), "[truth] aircraft")
    path.write_text(path.read_text().replace("[truth]", '[truth]\nairplane = "table"'))
    refused(["evaluate", ROOT / "examples/lateral-baseline.toml", "--config", path], "airplane")


def test_an_all_zero_maneuver_is_refused(experiment_file, tmp_path):
    maneuver = tmp_path / "still.csv"
    maneuver.write_text("t,de,da,dr\n" + "".join(f"{0.04 * i:.2f},0,0,0\n" for i in range(100)))
    out = tmp_path / "bounds.json"
    refused(["evaluate", maneuver, "--config", experiment_file(), "--json", out], "deflects no control surface")
    assert not out.exists()


def test_json_into_a_missing_folder_is_refused_before_the_run(record, tmp_path):
    out = tmp_path / "no" / "such" / "out.json"
    refused(["identify", record, "--model", LATERAL, "--json", out], "does not exist", str(out.parent))
    refused(["regress", record, "--model", LATERAL, "--json", tmp_path], "directory")
    refused(["evaluate", ROOT / "examples/lateral-baseline.toml", "--config", write_experiment(tmp_path / "e.toml"),
             "--json", out], "does not exist")
    assert not (tmp_path / "no").exists()


@pytest.mark.parametrize("condition, words", [
    (["--alpha-deg", "30"], ["alpha 30.00 deg", "de", "outside its tables"]),
    (["--alpha-deg", "-30"], ["cannot trim", "alpha -30.00 deg"]),
    (["--airspeed", "5"], ["cannot trim", "V 5.0 m/s"]),
])
def test_a_truth_that_cannot_trim_names_the_condition(tmp_path, condition, words):
    out = tmp_path / "run.csv"
    refused(["simulate", "--aircraft", "table", "--maneuver", ROOT / "examples/lateral-baseline.toml", "--out", out, *condition], *words)
    assert not out.exists()


@pytest.mark.slow
def test_jsbsim_that_cannot_trim_names_the_condition(tmp_path):
    refused(["simulate", "--maneuver", ROOT / "examples/lateral-baseline.toml", "--out", tmp_path / "r.csv", "--airspeed", "10"],
            "cannot be trimmed at V 10.0 m/s", "at its limit")
