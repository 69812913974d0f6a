"""Flight records: the CSV + JSON sidecar described in ``docs/records.md``.

A record is a set of uniformly sampled channels in SI units and radians, with the aircraft's mass,
inertia and geometry and the air density in a JSON sidecar of the same stem. Reading validates
everything a later step would trip over and names the file, channel and row at fault.
"""
from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from sid.flight.aircraft import Aircraft
from sid.display import Summarised
from sid.errors import RecordError
from sid.data.files import atomic_write

CHANNELS: dict[str, str] = {
    "t": "s", "V": "m/s", "alpha": "rad", "beta": "rad",
    "p": "rad/s", "q": "rad/s", "r": "rad/s",
    "phi": "rad", "theta": "rad", "psi": "rad",
    "ax": "m/s^2", "ay": "m/s^2", "az": "m/s^2",
    "de": "rad", "da": "rad", "dr": "rad",
    "h": "m", "rho": "kg/m^3", "thrust": "N",
    "pdot": "rad/s^2", "qdot": "rad/s^2", "rdot": "rad/s^2",
}
"""The channels of a record (``docs/records.md``), with their units. Other columns are kept and ignored."""

# Largest magnitude a channel in radians plausibly reaches in flight; beyond it the column is
# almost certainly in degrees (or deg/s), and using it as radians would silently wreck every fit.
_DEGREE_SUSPECT: dict[str, float] = {
    "alpha": math.pi / 2, "beta": math.pi / 2, "theta": math.pi / 2, "phi": math.pi + 1e-6,
    "de": 1.0, "da": 1.0, "dr": 1.0, "p": 10.0, "q": 10.0, "r": 10.0,
}

UNIFORM_TOLERANCE = 1e-3
"""Largest allowed deviation of a time step from the record's median step, as a fraction of it."""


@dataclasses.dataclass(frozen=True, repr=False)
class FlightRecord(Summarised):
    """Uniformly sampled flight data with its aircraft and air density.

    Attributes
    ----------
    data : dict of str to ndarray
        Channel name to samples, shape ``(n,)``, in file column order; SI units and radians.
    aircraft_data : Aircraft or None
        From the sidecar; ``None`` when there is none (see :attr:`aircraft`).
    rho : float or None
        Air density from the sidecar, kg/m^3 (a ``rho`` column takes precedence, see :meth:`density`).
    meta : dict
        The other sidecar keys, kept so a record round-trips.
    source : str
        Where the record came from, for messages.
    """

    data: Mapping[str, np.ndarray]
    aircraft_data: Aircraft | None = None
    rho: float | None = None
    meta: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    source: str = "<memory>"

    def __post_init__(self) -> None:
        data = {name: np.asarray(values, dtype=float) for name, values in self.data.items()}
        object.__setattr__(self, "data", data)
        _validate(data, self.source)

    def summary(self) -> str:
        return (f"{self.source}: {self.n} samples at {1.0 / self.dt:.4g} Hz ({self.duration:.2f} s), "
                f"channels {', '.join(self.channels)}")

    # -- access -------------------------------------------------------------------------------
    @property
    def channels(self) -> list[str]:
        return list(self.data)

    @property
    def t(self) -> np.ndarray:
        """Time, s."""
        return self.data["t"]

    @property
    def n(self) -> int:
        """Number of samples."""
        return len(self.t)

    @property
    def dt(self) -> float:
        """Sample interval, s."""
        return float((self.t[-1] - self.t[0]) / (self.n - 1))

    @property
    def duration(self) -> float:
        """Record length, s."""
        return float(self.t[-1] - self.t[0])

    def has(self, *channels: str) -> bool:
        return all(ch in self.data for ch in channels)

    def __contains__(self, channel: str) -> bool:
        return channel in self.data

    def __getitem__(self, channel: str) -> np.ndarray:
        try:
            return self.data[channel]
        except KeyError:
            raise RecordError(
                f"{self.source}: channel '{channel}' is missing (the record has {', '.join(self.channels)})"
            ) from None

    def require(self, channels: Iterable[str], purpose: str) -> None:
        """Raise a :class:`RecordError` naming every channel of ``channels`` that is missing."""
        missing = [ch for ch in channels if ch not in self.data]
        if missing:
            raise RecordError(
                f"{self.source}: {purpose} needs the channel(s) {', '.join(missing)}, which the record "
                f"lacks (it has {', '.join(self.channels)})"
            )

    @property
    def aircraft(self) -> Aircraft:
        """The sidecar's aircraft; a :class:`RecordError` when the record has none."""
        if self.aircraft_data is None:
            raise RecordError(
                f"{self.source}: no aircraft data; the JSON sidecar '{_sidecar_path(self.source)}' with an "
                "'aircraft' table (mass, Ixx, Iyy, Izz, Ixz, S, b, cbar) is needed"
            )
        return self.aircraft_data

    def density(self) -> np.ndarray:
        """Air density per sample, kg/m^3: the ``rho`` column, else the sidecar's ``rho``."""
        if "rho" in self.data:
            return self.data["rho"]
        if self.rho is None:
            raise RecordError(
                f"{self.source}: no air density: give a 'rho' column (kg/m^3) or 'rho' in the sidecar "
                f"'{_sidecar_path(self.source)}'"
            )
        return np.full(self.n, float(self.rho))

    # -- derived records ----------------------------------------------------------------------
    def replace(self, **changes: Any) -> FlightRecord:
        """A copy with some fields changed (see :func:`dataclasses.replace`)."""
        return dataclasses.replace(self, **changes)

    def with_channels(self, **channels: np.ndarray) -> FlightRecord:
        """A copy with channels added or replaced (each of shape ``(n,)``)."""
        data = dict(self.data)
        data.update({k: np.asarray(v, dtype=float) for k, v in channels.items()})
        return self.replace(data=data)

    def segment(self, t_start: float, t_end: float) -> FlightRecord:
        """The samples with ``t_start <= t <= t_end`` (s)."""
        keep = (self.t >= t_start) & (self.t <= t_end)
        if keep.sum() < 2:
            raise RecordError(f"{self.source}: segment {t_start}..{t_end} s holds fewer than two samples")
        return self.replace(data={k: v[keep] for k, v in self.data.items()})

    # -- files --------------------------------------------------------------------------------
    @classmethod
    def read(cls, path: str | os.PathLike[str], *, resample: bool = False) -> FlightRecord:
        """Read ``RUN.csv`` and its sidecar ``RUN.json``.

        The sidecar may be missing; :attr:`aircraft` and :meth:`density` then say so when a command
        needs them. With ``resample=True`` a record whose time is increasing but not uniform is
        interpolated linearly onto a uniform grid of its mean step instead of being refused.
        """
        path = Path(path)
        if not path.is_file():
            raise RecordError(f"{path}: no such flight record")
        data = _read_csv(path)
        if resample:
            data = _resample_uniform(data, str(path))
        aircraft, rho, meta = _read_sidecar(path.with_suffix(".json"))
        return cls(data=data, aircraft_data=aircraft, rho=rho, meta=meta, source=str(path))

    def write(self, path: str | os.PathLike[str]) -> None:
        """Write ``RUN.csv`` and its sidecar ``RUN.json``, atomically (no partial file on failure)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(self.channels)
        columns = np.column_stack([self.data[ch] for ch in self.channels])
        writer.writerows([[repr(float(v)) for v in row] for row in columns])
        sidecar: dict[str, Any] = dict(self.meta)
        if self.aircraft_data is not None:
            sidecar["aircraft"] = self.aircraft_data.to_dict()
        if self.rho is not None:
            sidecar["rho"] = self.rho
        atomic_write(path, buffer.getvalue())
        atomic_write(path.with_suffix(".json"), json.dumps(sidecar, indent=2) + "\n")


def _sidecar_path(source: str) -> str:
    return str(Path(source).with_suffix(".json")) if source != "<memory>" else "RUN.json"


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as err:
        raise RecordError(f"{path}: not a UTF-8 text file (byte {err.start}), so not a flight record's CSV") from None
    rows = [row for row in csv.reader(io.StringIO(text))]
    while rows and not any(cell.strip() for cell in rows[-1]):
        rows.pop()
    if not rows:
        raise RecordError(f"{path}: the file is empty (expected a header row of channel names, then samples)")
    header = [cell.strip() for cell in rows[0]]
    seen: dict[str, int] = {}
    for col, name in enumerate(header, start=1):
        if not name:
            raise RecordError(f"{path}: column {col} of the header has no channel name")
        if name in seen:
            raise RecordError(f"{path}: channel '{name}' appears twice in the header (columns {seen[name]} and {col})")
        seen[name] = col
    if len(rows) < 3:
        raise RecordError(f"{path}: the file holds {len(rows) - 1} sample row(s); at least two are needed")
    values = np.empty((len(rows) - 1, len(header)))
    for i, row in enumerate(rows[1:]):
        line = i + 2
        if len(row) != len(header):
            raise RecordError(f"{path}: line {line} has {len(row)} fields, the header has {len(header)}")
        for j, cell in enumerate(row):
            try:
                values[i, j] = float(cell)
            except ValueError:
                raise RecordError(
                    f"{path}: line {line}, channel '{header[j]}': '{cell.strip()}' is not a number "
                    "(use '.' as the decimal point and ',' between fields)"
                ) from None
    return {name: values[:, j] for j, name in enumerate(header)}


def _validate(data: Mapping[str, np.ndarray], source: str) -> None:
    """Refuse what no later step could use; every message names the channel and the row.

    Rows are counted as lines of the CSV file: the header is line 1, the first sample line 2.
    """
    if "t" not in data:
        raise RecordError(f"{source}: the required time channel 't' (s) is missing")
    n = len(data["t"])
    for name, values in data.items():
        if values.ndim != 1 or len(values) != n:
            raise RecordError(f"{source}: channel '{name}' has shape {values.shape}, expected ({n},)")
        bad = ~np.isfinite(values)
        if bad.any():
            row = int(np.argmax(bad))
            raise RecordError(f"{source}: channel '{name}' is not finite ({values[row]}) at line {row + 2} (t index {row})")
    if n < 2:
        raise RecordError(f"{source}: the record holds {n} sample(s); at least two are needed")
    t = data["t"]
    step = np.diff(t)
    if np.any(step <= 0.0):
        row = int(np.argmax(step <= 0.0)) + 1
        kind = "repeats" if step[row - 1] == 0.0 else "decreases"
        raise RecordError(
            f"{source}: time {kind} at line {row + 2} (t = {float(t[row])!r} s after {float(t[row - 1])!r} s); time must increase"
        )
    # The median step, not the mean: one gap shifts the mean and would blame the wrong row.
    typical = float(np.median(step))
    off = np.abs(step - typical) > UNIFORM_TOLERANCE * typical
    if off.any():
        row = int(np.argmax(off)) + 1
        raise RecordError(
            f"{source}: time is not uniform at line {row + 2} (step {step[row - 1]:.6g} s against the usual "
            f"{typical:.6g} s; a gap or jitter); resample it explicitly (sidplan convert --resample)"
        )
    for name, limit in _DEGREE_SUSPECT.items():
        if name in data:
            peak = float(np.max(np.abs(data[name])))
            if peak > limit:
                row = int(np.argmax(np.abs(data[name])))
                unit = "deg/s" if name in ("p", "q", "r") else "deg"
                raise RecordError(
                    f"{source}: channel '{name}' reaches {data[name][row]:.4g} at line {row + 2}, which is "
                    f"implausible in {CHANNELS[name]}; it looks like {unit}: convert it to {CHANNELS[name]}"
                )


def _resample_uniform(data: Mapping[str, np.ndarray], source: str) -> dict[str, np.ndarray]:
    if "t" not in data:
        raise RecordError(f"{source}: the required time channel 't' (s) is missing; it cannot be resampled")
    t = data["t"]
    step = np.diff(t)
    if np.any(step <= 0.0):
        row = int(np.argmax(step <= 0.0)) + 1
        raise RecordError(f"{source}: time does not increase at line {row + 2}; it cannot be resampled")
    uniform = np.linspace(t[0], t[-1], len(t))
    return {name: (uniform if name == "t" else np.interp(uniform, t, values)) for name, values in data.items()}


def _read_sidecar(path: Path) -> tuple[Aircraft | None, float | None, dict[str, Any]]:
    if not path.is_file():
        return None, None, {}
    try:
        sidecar = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as err:
        raise RecordError(f"{path}: not valid JSON ({err.msg} at line {err.lineno}, column {err.colno})") from None
    except UnicodeDecodeError as err:
        raise RecordError(f"{path}: not a UTF-8 text file (byte {err.start}), so not a record's JSON sidecar") from None
    if not isinstance(sidecar, dict):
        raise RecordError(f"{path}: the sidecar must be a JSON object")
    aircraft = None
    if "aircraft" in sidecar:
        if not isinstance(sidecar["aircraft"], dict):
            raise RecordError(f"{path}: 'aircraft' must be an object of mass, inertia and geometry")
        aircraft = Aircraft.from_dict(sidecar["aircraft"], source=str(path))
    rho = None
    if "rho" in sidecar:
        try:
            rho = float(sidecar["rho"])
        except (TypeError, ValueError):
            raise RecordError(f"{path}: 'rho' is not a number: {sidecar['rho']!r}") from None
        if not (0.0 < rho < 2.0):
            raise RecordError(f"{path}: 'rho' = {rho} kg/m^3 is not a plausible air density")
    meta = {k: v for k, v in sidecar.items() if k not in ("aircraft", "rho")}
    return aircraft, rho, meta
