"""sidplan simulate and convert: the records a new user makes first."""
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from planner.cli import app
from sid.data.record import FlightRecord
from tests.planner.conftest import ROOT

runner = CliRunner()


def test_simulate_f16_writes_a_record_of_the_interface(tmp_path):
    out = tmp_path / "f16.csv"
    result = runner.invoke(app, ["simulate", "--aircraft", "f16", "--maneuver", str(ROOT / "examples/lateral-baseline.toml"),
                                 "--out", str(out), "--seed", "3"])
    assert result.exit_code == 0, result.output
    rec = FlightRecord.read(out)
    for channel in ("t", "V", "alpha", "beta", "p", "q", "r", "phi", "theta", "psi", "ax", "ay", "az", "de", "da", "dr"):
        assert channel in rec
    assert rec.aircraft.name and rec.rho > 0 and rec.dt == pytest.approx(0.02)
    assert abs(np.mean(rec["az"][:5]) + 9.8) < 0.3  # level 1-g flight: az about -9.81
    assert np.max(rec["dr"]) - np.min(rec["dr"]) > np.radians(9.0)  # the 10 deg rudder pulse was flown


def test_simulate_a_csv_maneuver_at_its_own_rate(tmp_path):
    csv = tmp_path / "m.csv"
    t = np.arange(0.0, 3.0, 0.1)
    np.savetxt(csv, np.column_stack([t, 0 * t, 0.02 * np.sin(t), 0 * t]), delimiter=",", header="t,de,da,dr", comments="")
    out = tmp_path / "table.csv"
    result = runner.invoke(app, ["simulate", "--aircraft", "table", "--maneuver", str(csv), "--out", str(out), "--noise-free"])
    assert result.exit_code == 0, result.output
    rec = FlightRecord.read(out)
    assert rec.dt == pytest.approx(0.1) and rec.n == len(t)


def test_simulate_bad_maneuver_is_one_paragraph(tmp_path):
    csv = tmp_path / "bad.csv"
    csv.write_text("t,de,da,dr\n0,0,0,0\n0.1,0,abc,0\n")
    result = runner.invoke(app, ["simulate", "--aircraft", "table", "--maneuver", str(csv), "--out", str(tmp_path / "r.csv")])
    assert result.exit_code == 1 and "line 3" in result.output and "Traceback" not in result.output
    assert not (tmp_path / "r.csv").exists()


def test_convert_with_the_hfb320_map(tmp_path):
    rng = np.random.default_rng(0)
    n = 50
    table = np.column_stack([np.arange(n) * 0.1] + [0.01 * rng.normal(size=n) for _ in range(19)])
    table[:, 4] = 106.0 + table[:, 4]  # TASCG, m/s
    table[:, 10] = -9.8 + table[:, 10]  # AZCG
    src = tmp_path / "hfb.asc"
    np.savetxt(src, table, fmt="%.6f")
    out = tmp_path / "hfb.csv"
    result = runner.invoke(app, ["convert", str(src), "--map", str(ROOT / "examples/hfb320-map.toml"), "--out", str(out)])
    assert result.exit_code == 0, result.output
    rec = FlightRecord.read(out)
    assert rec.aircraft.mass == 7472.0 and rec.aircraft.thrust_z == -0.641 and rec.rho == 0.792
    np.testing.assert_allclose(rec["V"], table[:, 4])
    assert "qbar" in rec  # extra columns are kept


def test_simulate_help_lists_each_aircraft_default_condition():
    result = runner.invoke(app, ["simulate", "--help"])
    assert result.exit_code == 0
    text = " ".join(result.output.split())  # the help wraps at the terminal's width
    assert "c172p 1500 m 55 m/s" in text and "DHC6 1500 m 50 m/s" in text


def test_simulate_trims_a_jsbsim_aircraft_at_its_default_condition(tmp_path):
    csv = tmp_path / "m.csv"
    t = np.arange(0.0, 1.0, 0.05)
    np.savetxt(csv, np.column_stack([t, 0 * t, 0 * t, 0 * t]), delimiter=",", header="t,de,da,dr", comments="")
    out = tmp_path / "c172.csv"
    result = runner.invoke(app, ["simulate", "--aircraft", "c172p", "--maneuver", str(csv), "--out", str(out)])
    assert result.exit_code == 0, result.output
    rec = FlightRecord.read(out)
    assert rec.meta["trim"]["condition"]["airspeed_mps"] == 55.0
    assert rec.meta["trim"]["condition"]["altitude_m"] == 1500.0
    assert rec.meta["truth_default_condition"]["airspeed_mps"] == 55.0
    assert rec["V"][0] == pytest.approx(55.0, abs=0.05)


@pytest.mark.parametrize(("example", "aircraft"), [("dhc6-lateral.toml", "DHC6"), ("c172-longitudinal.toml", "c172p")])
def test_the_aircraft_examples_fly_at_their_aircraft_default(example, aircraft):
    from planner.config import Experiment
    from sid.truth.jsbsim import DEFAULT_CONDITIONS

    experiment = Experiment.read(ROOT / "examples" / example)
    altitude, airspeed, _ = DEFAULT_CONDITIONS[aircraft]
    assert experiment.truth == f"jsbsim:{aircraft}"
    assert (experiment.condition.altitude_m, experiment.condition.airspeed_mps) == (altitude, airspeed)


@pytest.mark.slow
@pytest.mark.parametrize("example", ["dhc6-lateral.toml", "c172-longitudinal.toml"])
def test_the_aircraft_examples_are_planned(example, tmp_path):
    # The Twin Otter's baseline once stopped the design: a poorly identified parameter wandered along
    # a flat direction of the cost and the fit reported failure (issue 20's examples must plan).
    result = runner.invoke(app, ["design", str(ROOT / "examples" / example), "--out", str(tmp_path), "--monte-carlo", "0",
                                 "--report", ""])
    assert result.exit_code == 0, result.output
    plan = json.loads((tmp_path / "plan.json").read_text())
    assert plan["iterations"], plan
