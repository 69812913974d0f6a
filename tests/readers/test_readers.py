"""Property tests of every reader: any input gives a parsed object or one user error, never a traceback."""
from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from maneuvers import ManeuverError
from maneuvers.schedule import Maneuver, load_maneuver
from planner.config import Experiment
from sid.data.convert import ColumnMap, convert
from sid.errors import SidplanError
from sid.model.spec import ModelSpec
from sid.data.record import FlightRecord
from tests.readers.strategies import (FAST, ROOT, csv_text, json_values, load_toml, names, numbers, spoilt,
                                      toml_text)

MODEL = load_toml(ROOT / "examples/models/lateral.toml")
EXPERIMENT = load_toml(ROOT / "examples/f16-lateral.toml")
MANEUVER = load_toml(ROOT / "examples/coupled.toml")
COLUMN_MAP = load_toml(ROOT / "examples/hfb320-map.toml")
SIDECAR = {"aircraft": {"name": "x", "mass": 9000.0, "S": 27.9, "b": 9.1, "cbar": 3.45, "Ixx": 1.2e4,
                        "Iyy": 7.5e4, "Izz": 8.5e4, "Ixz": 1.3e3}, "rho": 0.77}


def one_paragraph(err: Exception) -> None:
    # The CLI folds the message's whitespace into one paragraph; it must say something of its own.
    text = " ".join(str(err).split())
    assert len(text) > 20 and "Traceback" not in text


def parsed_or_refused(read, errors=(SidplanError,)):
    """``read()``'s object, or None after checking that it raised one of ``errors`` as one paragraph."""
    try:
        return read()
    except errors as err:
        one_paragraph(err)
        return None


def write(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@FAST
@given(text=csv_text(), sidecar=st.one_of(st.none(), st.text(max_size=20), json_values.map(json.dumps),
                                         spoilt(SIDECAR, json_values).map(json.dumps)))
def test_a_record_is_read_or_refused(tmp_path_factory, text, sidecar):
    tmp_path = tmp_path_factory.mktemp("record")
    csv_path = write(tmp_path, "run.csv", text)
    if sidecar is not None:
        write(tmp_path, "run.json", sidecar)
    for resample in (False, True):
        record = parsed_or_refused(lambda: FlightRecord.read(csv_path, resample=resample))
        if record is not None:
            assert record.n >= 2 and np.all(np.diff(record.t) > 0.0)
            parsed_or_refused(lambda: record.aircraft)
            parsed_or_refused(record.density)


@FAST
@given(rows=st.lists(st.lists(numbers, min_size=3, max_size=3), min_size=0, max_size=5),
       sidecar=spoilt(SIDECAR, json_values))
def test_a_record_of_numbers_is_read_or_refused(tmp_path_factory, rows, sidecar):
    """Well-formed CSV of any numbers (nan, inf, huge, repeats) with a spoilt sidecar."""
    tmp_path = tmp_path_factory.mktemp("numbers")
    csv_path = write(tmp_path, "run.csv", "\n".join(["t,p,alpha"] + [",".join(map(repr, r)) for r in rows]) + "\n")
    write(tmp_path, "run.json", json.dumps(sidecar))
    record = parsed_or_refused(lambda: FlightRecord.read(csv_path))
    if record is not None:
        parsed_or_refused(lambda: record.aircraft)
        parsed_or_refused(record.density)


@FAST
@given(data=spoilt(MODEL))
def test_a_model_is_read_or_refused(tmp_path_factory, data):
    parsed_or_refused(lambda: ModelSpec.from_dict(data, source="m.toml"))
    text = toml_text(data)
    assume(text is not None)
    path = write(tmp_path_factory.mktemp("model"), "m.toml", text)
    spec = parsed_or_refused(lambda: ModelSpec.read(path))
    if spec is not None:
        assert spec.outputs and spec.parameter_names


@FAST
@given(text=st.text(max_size=200))
def test_any_text_as_a_model_or_experiment_or_map_is_refused_or_read(tmp_path_factory, text):
    tmp_path = tmp_path_factory.mktemp("text")
    path = write(tmp_path, "f.toml", text)
    parsed_or_refused(lambda: ModelSpec.read(path))
    parsed_or_refused(lambda: Experiment.read(path))
    parsed_or_refused(lambda: ColumnMap.read(path))
    parsed_or_refused(lambda: load_maneuver(path), (ManeuverError,))


@FAST
@given(data=spoilt(EXPERIMENT))
def test_an_experiment_is_read_or_refused(data):
    experiment = parsed_or_refused(lambda: Experiment.from_dict(data, source="e.toml", base=ROOT / "examples"))
    if experiment is not None:
        assert experiment.truth and experiment.model.outputs


@FAST
@given(data=spoilt(MANEUVER))
def test_a_maneuver_is_read_or_refused(data):
    text = toml_text(data)
    assume(text is not None)
    maneuver = parsed_or_refused(lambda: Maneuver.from_toml(text + "\n"), (ManeuverError,))
    if maneuver is not None:
        samples = parsed_or_refused(lambda: maneuver.sample(50.0), (ManeuverError,))
        if samples is not None:
            assert np.all(np.isfinite(samples.de)) and np.all(np.isfinite(samples.da)) and np.all(np.isfinite(samples.dr))


@FAST
@given(text=csv_text(st.sampled_from(["t", "de", "da", "dr", "x", ""])))
def test_a_csv_maneuver_is_read_or_refused(tmp_path_factory, text):
    path = write(tmp_path_factory.mktemp("maneuver"), "m.csv", text)
    maneuver = parsed_or_refused(lambda: load_maneuver(path), (ManeuverError,))
    if maneuver is not None:
        parsed_or_refused(lambda: maneuver.sample(50.0), (ManeuverError,))


@FAST
@given(data=spoilt(COLUMN_MAP), rows=st.lists(st.lists(numbers, min_size=20, max_size=20), min_size=0, max_size=4))
def test_a_column_map_is_read_or_refused(tmp_path_factory, data, rows):
    text = toml_text(data)
    assume(text is not None)
    tmp_path = tmp_path_factory.mktemp("map")
    path = write(tmp_path, "map.toml", text)
    column_map = parsed_or_refused(lambda: ColumnMap.read(path))
    if column_map is not None:
        ascii_file = write(tmp_path, "run.asc", "\n".join(" ".join(map(repr, r)) for r in rows) + "\n")
        parsed_or_refused(lambda: convert(ascii_file, column_map))
        parsed_or_refused(lambda: convert(ascii_file, column_map, resample=True))
