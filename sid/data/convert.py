"""Mapped import of other data layouts into flight records (``docs/records.md``).

A *column map* (TOML) says where each channel of a flight record sits in a whitespace-separated
ASCII file or a MATLAB ``.mat`` file, which factor and offset turn it into SI units and radians,
and gives the aircraft and air density that the sidecar needs::

    [source]
    format = "ascii"          # or "mat" (then columns name variables, or a matrix + column)
    skip_rows = 0             # header lines to skip (ascii)
    # matrix = "data"         # mat: the variable holding a samples x columns matrix

    [columns]                 # channel = column number (1-based) or mat variable name
    t = 1
    de = 2
    alpha = 6

    [factors]                 # optional: SI value = factor * file value + offset
    alpha = 0.017453292519943295

    [offsets]
    az = 0.0

    [aircraft]                # the sidecar's aircraft table
    name = "HFB-320"
    mass = 7472.0
    # ...

    [sidecar]                 # other sidecar keys, e.g. rho
    rho = 0.792
"""
from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from sid.flight.aircraft import Aircraft
from sid.errors import RecordError
from sid.data.files import read_toml
from sid.data.record import FlightRecord


@dataclasses.dataclass(frozen=True)
class ColumnMap:
    """Where the channels are in a foreign file and how to convert them (see the module docstring)."""

    format: str
    columns: Mapping[str, int | str]
    factors: Mapping[str, float] = dataclasses.field(default_factory=dict)
    offsets: Mapping[str, float] = dataclasses.field(default_factory=dict)
    aircraft: Mapping[str, Any] | None = None
    sidecar: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    skip_rows: int = 0
    matrix: str | None = None
    source: str = "<map>"

    @classmethod
    def read(cls, path: str | os.PathLike[str]) -> ColumnMap:
        path = Path(path)
        data = read_toml(path, "column map", RecordError)
        for table in ("source", "columns", "factors", "offsets", "aircraft", "sidecar"):
            if table in data and not isinstance(data[table], Mapping):
                raise RecordError(f"{path}: [{table}] must be a table, got {data[table]!r}")
        source = data.get("source", {})
        fmt = source.get("format", "ascii")
        if fmt not in ("ascii", "mat"):
            raise RecordError(f"{path}: [source] format must be 'ascii' or 'mat', got '{fmt}'")
        columns = data.get("columns")
        if not isinstance(columns, Mapping) or "t" not in columns:
            raise RecordError(f"{path}: [columns] must map channels to columns and include the time channel 't'")
        for key in ("factors", "offsets"):
            for channel, value in data.get(key, {}).items():
                if channel not in columns:
                    raise RecordError(f"{path}: [{key}] names '{channel}', which [columns] does not map")
                if not isinstance(value, (int, float)):
                    raise RecordError(f"{path}: [{key}] {channel} must be a number, got {value!r}")
        return cls(
            format=fmt, columns=dict(columns), factors=dict(data.get("factors", {})), offsets=dict(data.get("offsets", {})),
            aircraft=data.get("aircraft"), sidecar=dict(data.get("sidecar", {})), skip_rows=int(source.get("skip_rows", 0)),
            matrix=source.get("matrix"), source=str(path),
        )


def convert(path: str | os.PathLike[str], column_map: ColumnMap, *, resample: bool = False) -> FlightRecord:
    """Read a foreign file with ``column_map`` and return a validated :class:`FlightRecord`."""
    path = Path(path)
    if not path.is_file():
        raise RecordError(f"{path}: no such file")
    raw = _read_ascii(path, column_map) if column_map.format == "ascii" else _read_mat(path, column_map)
    data = {
        channel: column_map.factors.get(channel, 1.0) * values + column_map.offsets.get(channel, 0.0)
        for channel, values in raw.items()
    }
    if resample:
        t = data["t"]
        uniform = np.linspace(t[0], t[-1], len(t))
        data = {k: (uniform if k == "t" else np.interp(uniform, t, v)) for k, v in data.items()}
    aircraft = Aircraft.from_dict(column_map.aircraft, source=column_map.source) if column_map.aircraft else None
    sidecar = dict(column_map.sidecar)
    rho = sidecar.pop("rho", None)
    if rho is not None and (isinstance(rho, bool) or not isinstance(rho, (int, float))):
        raise RecordError(f"{column_map.source}: [sidecar] rho must be a number (kg/m^3), got {rho!r}")
    try:
        return FlightRecord(data=data, aircraft_data=aircraft, rho=None if rho is None else float(rho), meta=sidecar, source=str(path))
    except RecordError as err:
        raise RecordError(f"{err} (converted with {column_map.source})") from None


def _read_ascii(path: Path, column_map: ColumnMap) -> dict[str, np.ndarray]:
    rows = []
    width = None
    for line_no, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), start=1):
        if line_no <= column_map.skip_rows or not line.strip():
            continue
        fields = line.replace(",", " ").split()
        try:
            values = [float(f.replace("D", "E").replace("d", "e")) for f in fields]
        except ValueError:
            bad = next(f for f in fields if not _is_number(f))
            raise RecordError(f"{path}: line {line_no}: '{bad}' is not a number") from None
        if width is None:
            width = len(values)
        elif len(values) != width:
            raise RecordError(f"{path}: line {line_no} has {len(values)} columns, the first data line has {width}")
        rows.append(values)
    if not rows:
        raise RecordError(f"{path}: no data lines")
    table = np.array(rows)
    out = {}
    for channel, column in column_map.columns.items():
        if not isinstance(column, int) or not 1 <= column <= table.shape[1]:
            raise RecordError(f"{column_map.source}: column of '{channel}' must be a number from 1 to {table.shape[1]}, got {column!r}")
        out[channel] = table[:, column - 1]
    return out


def _is_number(text: str) -> bool:
    try:
        float(text.replace("D", "E").replace("d", "e"))
    except ValueError:
        return False
    return True


def _read_mat(path: Path, column_map: ColumnMap) -> dict[str, np.ndarray]:
    from scipy.io import loadmat

    try:
        mat = loadmat(path, squeeze_me=True)
    except Exception as err:  # scipy raises several unrelated types for a bad file
        raise RecordError(f"{path}: not a readable MAT file ({err})") from None
    out = {}
    for channel, column in column_map.columns.items():
        if column_map.matrix is not None:
            if column_map.matrix not in mat:
                raise RecordError(f"{path}: no variable '{column_map.matrix}' (has {', '.join(k for k in mat if not k.startswith('__'))})")
            table = np.atleast_2d(mat[column_map.matrix])
            if not isinstance(column, int) or not 1 <= column <= table.shape[1]:
                raise RecordError(f"{column_map.source}: column of '{channel}' must be 1..{table.shape[1]}, got {column!r}")
            out[channel] = np.asarray(table[:, column - 1], dtype=float)
        else:
            if column not in mat:
                raise RecordError(f"{path}: no variable '{column}' for channel '{channel}' (has {', '.join(k for k in mat if not k.startswith('__'))})")
            out[channel] = np.asarray(mat[column], dtype=float).reshape(-1)
    return out
