"""The finite Fourier transform of records at chosen frequencies, batch and recursive, and the band.

Morelli's finite Fourier transform of a sampled signal at angular frequency ``w`` is
``x~(w) = dt * sum_k x_k exp(-j w t_k)`` (``t_k = k dt`` from the record's start), here with the
trapezoidal rule's half weights on the first and last samples, so it is the integral over the
record's span ``T = (N - 1) dt`` to second order in ``dt``: then ``xdot``'s transform is
``j w x~ + x(T) - x(0)`` at the harmonics to the same order, where the plain sum leaves an error of
``j w dt (x(T) - x(0)) / 2`` (on a known linear system 10 % of ``j w x~`` of the airspeed at 1 Hz,
against 0.2 % with the half weights). Taken on the harmonics ``f_l = l / T`` (the default
resolution), a constant transforms to exactly zero, so the reference values and the output biases drop out, and white noise
gives uncorrelated transforms at distinct harmonics, which the frequency-domain Cramér-Rao bounds
assume. The band is chosen where the record's control inputs put their power and, below them, where its
states respond to the transient the record starts and ends in (:func:`excited_band`).

:class:`RecursiveFourier` updates the same sums one sample at a time (one complex multiply-add per
frequency and channel), as an on-board estimator does while the maneuver is flown.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from sid.errors import RecordError
from sid.data.record import FlightRecord

POWER_SHARE = 0.99
"""The band holds this share of the control inputs' power above zero frequency."""

LOWEST_SHARE = 1e-3
"""Harmonics below the one where the inputs' cumulative power first passes this share are left out
(the slow drift below the maneuver)."""

BAND_CEILING = 0.05
"""The band stops at this fraction of the sample rate at most (2.5 Hz at 50 Hz, above the rigid-body
modes): the model relates the sampled sums as the continuous transforms, and an input held or
interpolated between samples differs from its sampled sum by ``sinc^2(w dt / 2)``, 1 % at
``w dt = 0.35``, 6 % at ``w dt = 0.9``."""

EXCITED_SHARE = 0.05
"""A record excites the band when its inputs put at least this share of their power in it."""

RESPONSE_DB = 10.0
"""Below the inputs' band, a harmonic joins the band while some state's power there stands this far
(dB) above that state's noise floor (its median power over the harmonics above :data:`BAND_CEILING`
of the sample rate, where the rigid-body response has died out and the sensors' noise remains)."""


@dataclasses.dataclass(frozen=True)
class Band:
    """The frequencies the frequency-domain estimators use: each record's harmonics between the edges.

    Attributes
    ----------
    low_hz, high_hz : the band's edges, Hz.
    resolution_hz : the spacing of the analysis frequencies, Hz; ``None`` means each record's own
        harmonics ``l / T``, the finest spacing at which noise transforms are uncorrelated.
    """

    low_hz: float
    high_hz: float
    resolution_hz: float | None = None

    def frequencies_hz(self, record: FlightRecord) -> np.ndarray:
        """The analysis frequencies of ``record``, Hz."""
        return harmonics(record, self.low_hz, self.high_hz, self.resolution_hz)

    def omega(self, record: FlightRecord) -> np.ndarray:
        """The analysis frequencies of ``record``, rad/s."""
        return 2.0 * np.pi * self.frequencies_hz(record)

    def resolution(self, record: FlightRecord) -> float:
        """The spacing of ``record``'s analysis frequencies, Hz."""
        return self.resolution_hz or 1.0 / ((record.n - 1) * record.dt)

    def describe(self, records: Sequence[FlightRecord]) -> str:
        counts = sum(len(self.frequencies_hz(r)) for r in records)
        spacing = ", ".join(sorted({f"{self.resolution(r):.3g}" for r in records}))
        return f"{self.low_hz:.3g}-{self.high_hz:.3g} Hz at {spacing} Hz resolution ({counts} frequencies)"

    def to_json(self, records: Sequence[FlightRecord]) -> dict[str, object]:
        """The band's edges, and per record its resolution and number of frequencies."""
        return {"low_hz": self.low_hz, "high_hz": self.high_hz,
                "resolution_hz": [self.resolution(r) for r in records],
                "frequencies": [int(len(self.frequencies_hz(r))) for r in records]}


def fourier(x: np.ndarray, dt: float, omega: np.ndarray) -> np.ndarray:
    """Finite Fourier transform ``dt sum_k c_k x_k exp(-j w t_k)`` of ``x`` (``(n, ...)``, time first)
    at ``omega`` (rad/s), ``c_k`` the trapezoidal weights (1/2 at both ends, else 1): ``(n_omega, ...)``.

    On the record's harmonics ``2 pi l / ((n - 1) dt)`` the kernel is 1 at both ends, so the sum is
    the FFT of the ``n - 1`` samples with the first replaced by the ends' mean; elsewhere the direct
    sum (one matrix product), whose ``n_omega x n`` exponentials cost 0.7 s for the 600 harmonics to
    10 Hz of a 60 s record at 50 Hz."""
    x = np.asarray(x, dtype=float)
    omega = np.asarray(omega, dtype=float)
    n = x.shape[0]
    bins = omega * (n - 1) * dt / (2.0 * np.pi)
    index = np.rint(bins).astype(int)
    if n > 2 and omega.size and np.all(np.abs(bins - index) < 1e-9 * max(1.0, float(np.max(np.abs(bins))))) \
            and np.all((index >= 0) & (index <= (n - 1) // 2)):
        folded = x[:-1].copy()
        folded[0] = 0.5 * (x[0] + x[-1])
        return dt * np.fft.rfft(folded, axis=0)[index]
    kernel = np.exp(-1j * np.outer(omega, np.arange(n) * dt))
    kernel[:, [0, -1]] *= 0.5
    return dt * np.tensordot(kernel, x, axes=(1, 0))


class RecursiveFourier:
    """The finite Fourier transform updated per sample.

    ``update(x_k)`` adds sample ``k`` (``(n_channels,)``) to every frequency's sum: the kernel
    ``exp(-j w t_k)`` is advanced by one multiplication with ``exp(-j w dt)``, so a sample costs
    ``n_omega * n_channels`` complex multiply-adds and no trigonometric function. ``transform``
    is then what :func:`fourier` gives for the samples so far (the trapezoid's half weights on the
    first and the latest sample applied when it is read).
    """

    def __init__(self, omega: np.ndarray, dt: float, n_channels: int) -> None:
        self.dt = float(dt)
        self.omega = np.asarray(omega, dtype=float)
        self._step = np.exp(-1j * self.omega * self.dt)
        self._kernel = np.ones(len(self._step), dtype=complex)
        self._sums = np.zeros((len(self._step), n_channels), dtype=complex)
        self._first = np.zeros(n_channels)
        self._latest = np.zeros((len(self._step), n_channels), dtype=complex)
        self.samples = 0

    def update(self, x: np.ndarray) -> None:
        x = np.asarray(x, dtype=float)
        if self.samples == 0:
            self._first = x.copy()
        self._latest = self._kernel[:, None] * x[None, :]
        self._sums += self._latest
        self._kernel *= self._step
        self.samples += 1

    @property
    def transform(self) -> np.ndarray:
        """``(n_omega, n_channels)`` the transform of the samples added so far."""
        return self.dt * (self._sums - 0.5 * (self._first[None, :] + self._latest))


def harmonics(record: FlightRecord, low_hz: float, high_hz: float, resolution_hz: float | None = None) -> np.ndarray:
    """The record's harmonics ``l / T``, ``T = (n - 1) dt`` its span (or multiples of ``resolution_hz``),
    from ``low_hz`` to ``high_hz``."""
    step = resolution_hz or 1.0 / ((record.n - 1) * record.dt)
    first = max(1, int(np.ceil(low_hz / step - 1e-9)))
    last = int(np.floor(high_hz / step + 1e-9))
    return step * np.arange(first, last + 1)


def excited_band(records: Sequence[FlightRecord], inputs: Sequence[str], *, states: Sequence[str] = (),
                 band_hz: tuple[float, float] | None = None, resolution_hz: float | None = None) -> Band:
    """The band the ``inputs`` of ``records`` excite (or ``band_hz``), on the first record's harmonics.

    The inputs (mean removed, each scaled to unit variance so none dominates by its unit) are
    transformed on their harmonics up to :data:`BAND_CEILING` of the sample rate; the band runs from
    where their cumulative power passes :data:`LOWEST_SHARE` to where it passes :data:`POWER_SHARE`.
    Its low edge then moves down, harmonic by harmonic to the record's first, while some of the
    ``states`` responds there :data:`RESPONSE_DB` above its noise floor in every record
    (:func:`_response_edge`): the frequency-domain models carry the transient each record starts and
    ends in (the integrated states' change over the record), so where the states respond to it the
    harmonics hold the slow mode's response, driven or not, as the time domain sees it. A multisine
    has no power below its lowest harmonic, yet the phugoid its start sets off rings there: on the
    JSBSim F-16's 20 s longitudinal multisine (harmonics from 0.1 Hz) the states stand 15-38 dB above
    their noise at the first harmonic (0.05 Hz), and with it in the band the largest difference from
    time-domain output error fell from 4.7 time-domain bounds (Cm: alpha, the near-neutral static
    stability the slow mode tells) to 0.85, its lateral 60 s multisine's stayed 0.8 (0.83 to 0.81);
    the 3-2-1-1 records and the HFB-320's already began at their first harmonic by their inputs
    (``benchmarks/frequency.py``). An explicit ``band_hz`` is used as given.
    A record whose inputs are constant, or put less than :data:`EXCITED_SHARE` of their power in the
    band, is refused: there is nothing to estimate from there.
    """
    if not records:
        raise RecordError("no flight record to transform")
    spectra = []
    for record in records:
        present = [ch for ch in inputs if ch in record and np.ptp(record[ch]) > 0.0]
        if not present:
            raise RecordError(f"{record.source}: the inputs {', '.join(inputs)} are constant (or absent); the record "
                              "excites nothing, so no frequency-domain estimate can be made from it")
        u = np.column_stack([record[ch] - np.mean(record[ch]) for ch in present])
        u = u / np.std(u, axis=0)
        f = harmonics(record, 0.0, BAND_CEILING / record.dt)
        power = np.sum(np.abs(fourier(u, record.dt, 2.0 * np.pi * f)) ** 2, axis=1)
        spectra.append((record, present, f, power))
    if band_hz is None:
        _, _, f, power = spectra[0]
        share = np.cumsum(sum(np.interp(f, ff, pp) for _, _, ff, pp in spectra))
        share /= share[-1]
        low = float(f[np.searchsorted(share, LOWEST_SHARE)])
        band_hz = (max(_response_edge(record, states, low) for record in records),
                   float(f[min(np.searchsorted(share, POWER_SHARE), len(f) - 1)]))
    low, high = band_hz
    if not 0.0 <= low < high:
        raise RecordError(f"the band {low:g}-{high:g} Hz is empty; give the low edge below the high edge, both in Hz")
    for record, present, f, power in spectra:
        inside = np.sum(power[(f >= low) & (f <= high)]) / np.sum(power)
        if inside < EXCITED_SHARE:
            raise RecordError(f"{record.source}: the inputs {', '.join(present)} put {100 * inside:.2g}% of their power "
                              f"between {low:g} and {high:g} Hz; the record excites nothing in that band (choose the "
                              "band the maneuver excites, or fly one that excites it)")
    band = Band(float(low), float(high), resolution_hz)
    for record in records:
        if len(band.frequencies_hz(record)) < 2:
            raise RecordError(f"{record.source}: the band {low:g}-{high:g} Hz holds fewer than two analysis frequencies "
                              f"of the record's {record.duration:.3g} s; widen the band or use a longer record")
    return band


def _response_edge(record: FlightRecord, states: Sequence[str], low_hz: float) -> float:
    """The lowest of ``record``'s harmonics from which up to ``low_hz`` (Hz) some of the ``states`` has
    power :data:`RESPONSE_DB` above its noise floor at every harmonic (``low_hz`` itself if the one
    below it has none)."""
    f = harmonics(record, 0.0, 0.5 / record.dt)
    below = f < low_hz - 1e-9 * low_hz
    present = [s for s in states if s in record]
    if not present or not np.any(below):
        return low_hz
    x = np.column_stack([record[s] - np.mean(record[s]) for s in present])
    power = np.abs(fourier(x, record.dt, 2.0 * np.pi * f)) ** 2
    floor = np.median(power[f > BAND_CEILING / record.dt], axis=0)
    responds = np.any(power[below] > 10.0 ** (RESPONSE_DB / 10.0) * floor, axis=1)
    silent = np.flatnonzero(~responds)
    return min(low_hz, float(f[silent[-1] + 1])) if silent.size else float(f[0])


def checked_band(records: Sequence[FlightRecord], inputs: Sequence[str], band: Band | None,
                 states: Sequence[str] = ()) -> Band:
    """``band`` when the records excite it (else refused as :func:`excited_band` refuses), or the band
    the records' ``inputs`` excite and their ``states`` respond in."""
    if band is None:
        return excited_band(records, inputs, states=states)
    return excited_band(records, inputs, band_hz=(band.low_hz, band.high_hz), resolution_hz=band.resolution_hz)
