"""What a maneuver puts on each channel: length, peak, RMS, peak factor, rate and energy band."""
from __future__ import annotations

import dataclasses

import numpy as np

from maneuvers.multisine import rpf
from maneuvers.schedule import Maneuver
from maneuvers.spectrum import energy_band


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
