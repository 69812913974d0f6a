"""What a maneuver puts on each channel: length, peak, RMS, peak factor, rate and energy band;
and each signal in one line a pilot can fly."""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from maneuvers.multisine import rpf
from maneuvers.schedule import Maneuver
from maneuvers.signals import Signal
from maneuvers.spectrum import energy_band

DEG = 180.0 / math.pi


@dataclasses.dataclass(frozen=True)
class ChannelSummary:
    """The figures of one channel, taken over its span (from its first signal's start to its last's end).

    ``peak`` is the largest deflection from trim (rad), ``rms`` the RMS over the span (rad),
    ``rpf`` the relative peak factor over the span, ``peak_rate`` the largest rate (rad/s, as a
    difference quotient at the sampling rate, leaving trim included) and ``band_hz`` the
    frequencies (Hz) below which the low and high energy fractions lie. ``rpf`` and ``band_hz``
    are None for a channel that stays at trim.
    """

    channel: str
    start: float
    end: float
    peak: float
    rms: float
    rpf: float | None
    peak_rate: float
    band_hz: tuple[float, float] | None


def summarise(maneuver: Maneuver, *, rate_hz: float = 1000.0,
              fractions: tuple[float, float] = (0.05, 0.95)) -> tuple[ChannelSummary, ...]:
    """A :class:`ChannelSummary` per channel with a signal, in channel order, sampled at ``rate_hz`` (Hz)."""
    t = maneuver.times(rate_hz)
    summaries = []
    for channel in maneuver.channels:
        start, end = maneuver.span(channel)
        u = maneuver.input(channel, t)
        # a signal shorter than one sample interval may leave no sample inside its span
        inside = u[(t >= start) & (t < end)]
        silent = not np.any(inside != 0.0)
        summaries.append(ChannelSummary(
            channel=channel, start=start, end=end,
            peak=float(np.max(np.abs(inside), initial=0.0)),
            rms=0.0 if silent else float(np.sqrt(np.mean(inside**2))),
            rpf=None if silent else rpf(inside),
            peak_rate=float(np.max(np.abs(np.diff(u, prepend=0.0))) * rate_hz),
            band_hz=None if silent else energy_band(inside, rate_hz, fractions),
        ))
    return tuple(summaries)


def describe_signal(signal: Signal) -> str:
    """One line a pilot can fly: the signal's shape, amplitude (deg) and timing (s)."""
    d = signal.to_dict()
    kind = d["kind"]
    amp = f"{d['amplitude'] * DEG:+.1f} deg" if "amplitude" in d else ""
    if kind == "step":
        return f"step {amp}, held {d['duration']:.2f} s"
    if kind == "pulse":
        return f"pulse {amp} for {d['width']:.2f} s"
    if kind == "doublet":
        return f"doublet {amp} then opposite, {d['dt']:.2f} s each"
    if kind == "multistep":
        pattern = "-".join(str(k) for k in d["pattern"])
        return f"{pattern} multistep {amp} first, unit step {d['dt']:.2f} s"
    if kind == "half_sine_pulse":
        return f"half-sine pulse {amp}, {d['duration']:.2f} s"
    if kind == "sine_doublet":
        return f"sine doublet {amp} first, {d['duration']:.2f} s"
    if kind == "sine":
        return f"sine {amp} at {d['frequency']:.3g} Hz for {d['duration']:.2f} s"
    if kind == "multisine":
        harmonics = d["harmonics"]
        low, high = min(harmonics) / d["period"], max(harmonics) / d["period"]
        peak = float(np.max(np.abs(signal.sample(np.linspace(0.0, signal.duration, 2001))))) * DEG
        return f"multisine {low:.3g}-{high:.3g} Hz ({len(harmonics)} harmonics), peak {peak:.1f} deg, {signal.duration:.2f} s"
    if kind == "sweep":
        return (f"{d['law']} sweep {amp}, {d['f_start']:.3g} to {d['f_end']:.3g} Hz over {d['duration']:.2f} s")
    if kind == "tabulated":
        return f"tabulated input, peak {max(abs(u) for u in d['u']) * DEG:.1f} deg, {signal.duration:.2f} s"
    return f"{kind.replace('_', ' ')}, {signal.duration:.2f} s"
