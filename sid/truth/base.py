"""The interface every truth simulator implements.

A truth simulator is the "real aircraft" of a simulated experiment: of higher order than the
identification model (tables, not the polynomials being fitted), trimmed at a flight condition and
flown with a maneuver given as deviations from trim. Implementations provide :meth:`trim` and
:meth:`fly_clean`; :meth:`fly` adds the sensors and packs a :class:`~sid.data.record.FlightRecord`.
"""
from __future__ import annotations

import abc
from collections.abc import Mapping
from typing import Any

import numpy as np

from sid.flight.aircraft import Aircraft
from sid.errors import ConfigError
from sid.flight.condition import Condition, TrimPoint
from sid.data.record import FlightRecord
from sid.flight.sensors import SensorModel

CONTROL_CHANNELS = ("de", "da", "dr")


class TruthSimulator(abc.ABC):
    """A nonlinear aircraft to fly maneuvers on.

    Attributes
    ----------
    name : str
        How the experiment file names it (``"jsbsim:f16"``, ``"table"``).
    aircraft : Aircraft
        Mass, inertia and geometry, written into every record's sidecar.
    """

    name: str
    aircraft: Aircraft

    @abc.abstractmethod
    def trim(self, condition: Condition) -> TrimPoint:
        """Trim for steady wings-level flight at ``condition``."""

    @abc.abstractmethod
    def fly_clean(
        self,
        inputs: Mapping[str, np.ndarray],
        trim: TrimPoint,
        *,
        turbulence: Any = None,
        rng: np.random.Generator | None = None,
    ) -> dict[str, np.ndarray]:
        """Fly ``inputs`` from ``trim`` and return the true channels.

        Parameters
        ----------
        inputs : ``t`` (s, uniform, starting anywhere) and any of ``de``, ``da``, ``dr`` as
            deviations from the trim deflections (rad); a missing channel stays at trim.
        trim : where the flight starts.
        turbulence : a turbulence model (:class:`sid.flight.turbulence.Dryden`) or ``None``.
        rng : the generator for turbulence draws.

        Returns
        -------
        Every channel of a flight record at the times of ``inputs["t"]``: the states, the
        absolute surface deflections actually flown, ``ax ay az`` (specific force, m/s^2),
        ``pdot qdot rdot``, ``thrust`` (N) and ``rho`` (kg/m^3).
        """

    def record_meta(self) -> dict[str, Any]:
        """What a record's sidecar tells of this truth besides its name (nothing here)."""
        return {}

    def fly(
        self,
        inputs: Mapping[str, np.ndarray],
        trim: TrimPoint,
        *,
        sensors: SensorModel | None = None,
        turbulence: Any = None,
        seed: int | None = None,
    ) -> FlightRecord:
        """Fly ``inputs`` from ``trim`` and return the record the instruments would give.

        ``seed`` fixes both the turbulence and the sensor-noise draws.
        """
        rng = np.random.default_rng(seed)
        clean = self.fly_clean(inputs, trim, turbulence=turbulence, rng=rng)
        sensors = SensorModel() if sensors is None else sensors
        measured = sensors.apply(clean, rng)
        rho_column = measured.pop("rho", None)
        meta = {"truth": self.name, "trim": trim.to_dict(), "seed": seed, **self.record_meta()}
        if rho_column is not None and np.ptp(rho_column) > 1e-6 * rho_column.mean():
            measured["rho"] = rho_column
        return FlightRecord(
            data=measured, aircraft_data=self.aircraft, rho=float(trim.rho), meta=meta, source=f"<{self.name} simulation>"
        )


def deviation_inputs(inputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Validate a ``t,de,da,dr`` deviation table: time (s) and each control (rad), zeros where missing."""
    if "t" not in inputs:
        raise ConfigError("the maneuver table has no time column 't'")
    t = np.asarray(inputs["t"], dtype=float)
    if t.ndim != 1 or len(t) < 2 or np.any(np.diff(t) <= 0.0):
        raise ConfigError("the maneuver's time column must increase, with at least two samples")
    unknown = set(inputs) - {"t", *CONTROL_CHANNELS}
    if unknown:
        raise ConfigError(f"the maneuver table has unknown channel(s) {', '.join(sorted(unknown))} (known: t, de, da, dr)")
    controls = {}
    for ch in CONTROL_CHANNELS:
        u = np.asarray(inputs.get(ch, np.zeros_like(t)), dtype=float)
        if u.shape != t.shape or not np.all(np.isfinite(u)):
            raise ConfigError(f"the maneuver's channel '{ch}' must be finite with one value per time sample")
        controls[ch] = u
    return t, controls
