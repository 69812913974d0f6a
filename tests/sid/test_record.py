"""Flight records: round trip and every class of bad input named by file, channel and row."""
import json

import numpy as np
import pytest

from sid.flight.aircraft import Aircraft
from sid.errors import RecordError
from sid.data.record import FlightRecord

AIRCRAFT = Aircraft(name="F-16", mass=9295.0, Ixx=12875.0, Iyy=75674.0, Izz=85552.0, Ixz=1331.0, S=27.87, b=9.144, cbar=3.45)


def _record(n=50, **extra):
    t = np.arange(n) * 0.02
    data = {"t": t, "alpha": 0.1 + 0.01 * np.sin(t), "q": 0.02 * np.cos(t), "de": np.full(n, -0.02)}
    data.update(extra)
    return FlightRecord(data=data, aircraft_data=AIRCRAFT, rho=0.7708, meta={"note": "kept"})


def _write_csv(path, header, rows):
    path.write_text(",".join(header) + "\n" + "".join(",".join(str(v) for v in row) + "\n" for row in rows))


def test_round_trip_is_exact(tmp_path):
    rec = _record().with_channels(custom=np.linspace(0, 1, 50))
    rec.write(tmp_path / "run.csv")
    back = FlightRecord.read(tmp_path / "run.csv")
    assert back.channels == rec.channels
    for ch in rec.channels:
        np.testing.assert_array_equal(back[ch], rec[ch])
    assert back.aircraft == rec.aircraft
    assert back.rho == rec.rho and back.meta["note"] == "kept"
    assert back.dt == pytest.approx(0.02)


def test_rho_from_column_takes_precedence(tmp_path):
    rec = _record(rho=np.full(50, 0.9))
    np.testing.assert_array_equal(rec.density(), 0.9)
    assert _record().density()[0] == 0.7708


@pytest.mark.parametrize(
    "times, message",
    [
        ([0.0, 0.1, 0.2, 0.2, 0.4], "time repeats at line 5"),
        ([0.0, 0.1, 0.2, 0.15, 0.4], "time decreases at line 5"),
        ([0.0, 0.1, 0.2, 0.3, 0.5, 0.6], "not uniform at line 6"),
    ],
)
def test_bad_time_is_refused_with_its_row(tmp_path, times, message):
    path = tmp_path / "bad.csv"
    _write_csv(path, ["t", "q"], [[t, 0.0] for t in times])
    with pytest.raises(RecordError, match=message) as err:
        FlightRecord.read(path)
    assert "bad.csv" in str(err.value)


def test_resampling_only_when_asked(tmp_path):
    path = tmp_path / "jitter.csv"
    _write_csv(path, ["t", "q"], [[0.0, 0.0], [0.1, 1.0], [0.25, 2.5], [0.3, 3.0], [0.4, 4.0]])
    with pytest.raises(RecordError, match="not uniform"):
        FlightRecord.read(path)
    rec = FlightRecord.read(path, resample=True)
    np.testing.assert_allclose(rec.t, [0.0, 0.1, 0.2, 0.3, 0.4])
    np.testing.assert_allclose(rec["q"], 10 * rec.t)


def test_nan_and_text_cells_are_named(tmp_path):
    path = tmp_path / "nan.csv"
    _write_csv(path, ["t", "p"], [[0.0, 0.0], [0.1, "nan"], [0.2, 0.0]])
    with pytest.raises(RecordError, match=r"channel 'p' is not finite .* line 3"):
        FlightRecord.read(path)
    _write_csv(path, ["t", "p"], [[0.0, 0.0], [0.1, "abc"], [0.2, 0.0]])
    with pytest.raises(RecordError, match=r"line 3, channel 'p': 'abc' is not a number"):
        FlightRecord.read(path)


def test_duplicated_column_empty_file_and_missing_time(tmp_path):
    path = tmp_path / "dup.csv"
    _write_csv(path, ["t", "q", "q"], [[0.0, 0, 0], [0.1, 0, 0]])
    with pytest.raises(RecordError, match="'q' appears twice"):
        FlightRecord.read(path)
    path.write_text("")
    with pytest.raises(RecordError, match="empty"):
        FlightRecord.read(path)
    _write_csv(path, ["time", "q"], [[0.0, 0], [0.1, 0]])
    with pytest.raises(RecordError, match="time channel 't'"):
        FlightRecord.read(path)


def test_angles_in_degrees_are_recognised(tmp_path):
    path = tmp_path / "deg.csv"
    _write_csv(path, ["t", "alpha"], [[0.0, 12.0], [0.1, 12.5], [0.2, 13.0]])
    with pytest.raises(RecordError, match="'alpha' reaches 13 at line 4.*looks like deg"):
        FlightRecord.read(path)


def test_missing_sidecar_is_reported_when_needed(tmp_path):
    path = tmp_path / "nosidecar.csv"
    _write_csv(path, ["t", "q"], [[0.0, 0], [0.1, 0], [0.2, 0]])
    rec = FlightRecord.read(path)
    with pytest.raises(RecordError, match="nosidecar.json"):
        rec.aircraft
    with pytest.raises(RecordError, match="no air density"):
        rec.density()


def test_sidecar_missing_keys_and_bad_values(tmp_path):
    path = tmp_path / "run.csv"
    _write_csv(path, ["t", "q"], [[0.0, 0], [0.1, 0], [0.2, 0]])
    (tmp_path / "run.json").write_text(json.dumps({"aircraft": {"name": "x", "mass": 1000.0}}))
    with pytest.raises(RecordError, match="lacks 'Ixx'.*'cbar'"):
        FlightRecord.read(path)
    (tmp_path / "run.json").write_text("{not json")
    with pytest.raises(RecordError, match="not valid JSON"):
        FlightRecord.read(path)


def test_missing_channel_names_what_needs_it():
    rec = _record()
    with pytest.raises(RecordError, match="regression needs the channel\\(s\\) p, r"):
        rec.require(["q", "p", "r"], "regression")
    with pytest.raises(RecordError, match="channel 'beta' is missing"):
        rec["beta"]


def test_write_failure_leaves_existing_file(tmp_path, monkeypatch):
    rec = _record()
    rec.write(tmp_path / "run.csv")
    before = (tmp_path / "run.csv").read_text()

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr("sid.data.files.os.replace", boom)
    with pytest.raises(OSError):
        _record(n=60).write(tmp_path / "run.csv")
    assert (tmp_path / "run.csv").read_text() == before
    assert not list(tmp_path.glob(".*tmp"))
