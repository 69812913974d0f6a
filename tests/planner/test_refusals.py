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
    # progress lines on stderr may come first ("flying ... and estimating ..."); the error is the rest
    assert "Traceback" not in result.output and "sidplan: " in result.output, result.output
    error = result.output[result.output.index("sidplan: "):]
    assert error.strip().count("\n\n") == 0
    text = " ".join(error.split())  # the paragraph is wrapped at 100 columns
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
    out = tmp_path / "no" / "such-a-long-folder-name-with-hyphens-to-wrap-the-message" / "out.json"
    # The path comes back whole: the paragraph is never broken at its hyphens.
    refused(["identify", record, "--model", LATERAL, "--json", out], "does not exist", str(out.parent))
    refused(["regress", record, "--model", LATERAL, "--json", tmp_path], "directory")
    refused(["evaluate", ROOT / "examples/lateral-baseline.toml", "--config", write_experiment(tmp_path / "e.toml"),
             "--json", out], "does not exist")
    refused(["response", record, "--input", "da", "--output", "p", "--json", out], "does not exist")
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


def test_a_dask_scheduler_that_does_not_answer_is_refused_before_the_design_loop(experiment_file, tmp_path):
    pytest.importorskip("distributed")
    import dask
    # The loop's progress goes to the same output, so a refusal after the loop would not begin it.
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        refused(["design", experiment_file(), "--out", tmp_path / "plan", "--scheduler", "tcp://127.0.0.1:9"],
                "--scheduler tcp://127.0.0.1:9: no Dask scheduler answers")
    assert not (tmp_path / "plan").exists()


GARBLE = b"\x00\xff\xfe\x81 garbled, \x00\x9c\n1,2,\xff\n[x\n"


def garbled(tmp_path, name):
    path = tmp_path / name
    path.write_bytes(GARBLE)
    return path


def test_every_command_refuses_a_garbled_file_as_one_paragraph(record, tmp_path):
    """Each command, given each kind of file it reads as bytes that are no such file, says so in one
    paragraph naming the file; a command added without a line here fails the test."""
    import typer.main

    sidecar = record.with_suffix(".json")
    bad_csv = garbled(tmp_path, "run.csv")
    (tmp_path / "run.json").write_bytes(sidecar.read_bytes())
    bad_sidecar = tmp_path / "side" / "run.csv"
    bad_sidecar.parent.mkdir()
    bad_sidecar.write_bytes(record.read_bytes())
    garbled(tmp_path / "side", "run.json")
    bad_toml = garbled(tmp_path, "bad.toml")
    run_dir = tmp_path / "rundir"
    run_dir.mkdir()
    garbled(run_dir, "report.json")
    bad_global = garbled(tmp_path, "global.json")
    maneuver = ROOT / "examples/lateral-baseline.toml"
    experiment = write_experiment(tmp_path / "experiment.toml")
    out = tmp_path / "out"
    # command -> (the file the paragraph must name, the arguments)
    runs = {
        "regress": [(bad_csv, [bad_csv, "--model", LATERAL]), (bad_sidecar.with_suffix(".json"), [bad_sidecar, "--model", LATERAL]),
                    (bad_toml, [record, "--model", bad_toml])],
        "identify": [(bad_csv, [bad_csv, "--model", LATERAL]), (bad_toml, [record, "--model", bad_toml])],
        "diagnose": [(bad_csv, [bad_csv, "--model", LATERAL]), (bad_toml, [record, "--model", bad_toml])],
        "evaluate": [(bad_toml, [bad_toml, "--config", experiment]), (bad_csv, [bad_csv, "--config", experiment]),
                     (bad_toml, [maneuver, "--config", bad_toml])],
        "design": [(bad_toml, [bad_toml, "--out", out])],
        "convert": [(bad_csv, [bad_csv, "--map", ROOT / "examples/hfb320-map.toml", "--out", out / "c.csv"]),
                    (bad_toml, [bad_csv, "--map", bad_toml, "--out", out / "c.csv"])],
        "report": [(run_dir / "report.json", [run_dir])],
        "campaign": [(bad_toml, [bad_toml, "--out", out])],
        "derivatives": [(bad_global, [bad_global, "--alpha-deg", "10"])],
        "response": [(bad_csv, [bad_csv, "--input", "da", "--output", "p"]),
                     (bad_toml, [record, "--input", "da", "--output", "p", "--model", bad_toml])],
        "simulate": [(bad_toml, ["--aircraft", "table", "--maneuver", bad_toml, "--out", out / "s.csv"]),
                     (bad_csv, ["--aircraft", "table", "--maneuver", bad_csv, "--out", out / "s.csv"])],
        "maneuver show": [(bad_toml, [bad_toml]), (bad_csv, [bad_csv])],
        "maneuver plot": [(bad_toml, [bad_toml, "--out", out / "m.png"])],
        "maneuver export": [(bad_toml, [bad_toml, "--rate", "25", "--out", out / "m.csv"])],
    }

    def leaves(group, prefix=""):
        for name, command in group.commands.items():
            if hasattr(command, "commands"):
                yield from leaves(command, f"{prefix}{name} ")
            else:
                yield prefix + name
    assert set(leaves(typer.main.get_command(app))) == set(runs)
    for command, invocations in runs.items():
        for named, args in invocations:
            refused([*command.split(), *args], str(named))
    assert not out.exists()
