"""What a pilot can fly by hand: classical signals with steps wide enough to hit, on a coarse time
grid, a few per channel; and the sequence card that lists them (channel, shape, amplitude, start, width).

A signal's *steps* are the intervals between its edges: the level changes of a staircase (pulse,
doublet, multistep, step), the zero crossings of a sine shape (half-sine pulse, sine doublet,
sine). Its *width* on the card is the step a pilot times: a pulse's width, a doublet's or a
multistep's unit step, a half-sine pulse's length, and half a period of a sine doublet or a sine.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from maneuvers import parameters as check
from maneuvers.errors import ManeuverError
from maneuvers.schedule import Maneuver
from maneuvers.signals import Doublet, HalfSinePulse, Multistep, Pulse, Signal, Sine, SineDoublet, Step

CLASSICAL_KINDS: tuple[str, ...] = ("step", "pulse", "half_sine_pulse", "doublet", "sine_doublet", "multistep", "sine")
"""The kinds a pilot can fly by hand or a simple excitation system can play."""

_ON_GRID = 1e-6  # relative to the grid: a time this close to a multiple lies on it


@dataclasses.dataclass(frozen=True)
class SequenceEntry:
    """One line of the sequence card: ``shape`` in words, ``amplitude`` (rad, signed: the first
    deflection's sense), ``start_s`` from the maneuver's start, ``width_s`` the step a pilot times,
    ``duration_s`` the whole signal."""

    channel: str
    shape: str
    amplitude: float
    start_s: float
    width_s: float
    duration_s: float


def edges(signal: Signal) -> np.ndarray:
    """Times (s, from the signal's start) of the signal's level changes or zero crossings, start and end included.

    Refuses a kind that is not classical (:data:`CLASSICAL_KINDS`): a multisine or a sweep has no steps to time.
    """
    if isinstance(signal, (Step, Pulse, Doublet, Multistep)):
        return signal.edges() if not isinstance(signal, Step) else np.array([0.0, signal.duration])
    if isinstance(signal, HalfSinePulse):
        return np.array([0.0, signal.duration])
    if isinstance(signal, SineDoublet):
        return np.array([0.0, signal.duration / 2.0, signal.duration])
    if isinstance(signal, Sine):
        half = 0.5 / signal.frequency
        # zero crossings of sin(2 pi f t + phase), and the ends the signal is cut at
        first = (-signal.phase / (2.0 * math.pi * signal.frequency)) % half
        crossings = np.arange(first, signal.duration, half)
        return np.unique(np.concatenate([[0.0], crossings, [signal.duration]]))
    raise ManeuverError(f"a {signal.kind} is not a classical signal a pilot can fly; the kinds are "
                        f"{', '.join(CLASSICAL_KINDS)}.")


def width(signal: Signal) -> float:
    """The step a pilot times (s): see the module docstring."""
    if isinstance(signal, Pulse):
        return signal.width
    if isinstance(signal, (Doublet, Multistep)):
        return signal.dt
    if isinstance(signal, (Step, HalfSinePulse)):
        return signal.duration
    if isinstance(signal, SineDoublet):
        return signal.duration / 2.0
    if isinstance(signal, Sine):
        return 0.5 / signal.frequency
    edges(signal)  # refuses the kind, naming it
    raise AssertionError(signal.kind)


def shape(signal: Signal) -> str:
    """The signal's shape in words: ``doublet``, ``3-2-1-1 multistep``, ``sine (2 periods)``."""
    if isinstance(signal, Multistep):
        return f"{'-'.join(map(str, signal.pattern))} multistep"
    if isinstance(signal, Sine):
        periods = round(signal.frequency * signal.duration)
        return f"sine ({periods} period{'' if periods == 1 else 's'})"
    return signal.kind.replace("_", " ")


def sequence(maneuver: Maneuver) -> tuple[SequenceEntry, ...]:
    """The maneuver's signals in time order (then channel order), as the sequence card lists them."""
    entries = [SequenceEntry(channel, shape(seg.signal), float(getattr(seg.signal, "amplitude", 0.0)), seg.start,
                             width(seg.signal), seg.signal.duration)
               for channel, segments in maneuver.channels.items() for seg in segments]
    return tuple(sorted(entries, key=lambda e: (e.start_s, e.channel)))


@dataclasses.dataclass(frozen=True)
class PilotRules:
    """What makes a maneuver flyable by hand.

    Attributes
    ----------
    min_width_s : shortest step (interval between edges) a signal may have, s.
    grid_s : every start and edge falls on a multiple of this, s.
    max_signals : most signals on one channel.
    """

    min_width_s: float = 0.3
    grid_s: float = 0.1
    max_signals: int = 3

    def __post_init__(self) -> None:
        object.__setattr__(self, "min_width_s", check.positive("pilot rules", "min_width_s", self.min_width_s))
        object.__setattr__(self, "grid_s", check.positive("pilot rules", "grid_s", self.grid_s))
        object.__setattr__(self, "max_signals", check.integer("pilot rules", "max_signals", self.max_signals))

    def on_grid(self, t: float | np.ndarray) -> np.ndarray:
        steps = np.asarray(t, dtype=float) / self.grid_s
        return np.abs(steps - np.round(steps)) <= _ON_GRID * np.maximum(1.0, np.abs(steps))

    def snap(self, t: float) -> float:
        """``t`` (s) rounded to the grid, as the shortest decimal of the multiple (files read back equal)."""
        return round(round(t / self.grid_s) * self.grid_s, 9)

    def violations(self, maneuver: Maneuver) -> list[str]:
        """Each way ``maneuver`` breaks the rules, in words naming the channel and signal; empty when flyable."""
        found = []
        for channel, segments in maneuver.channels.items():
            if len(segments) > self.max_signals:
                found.append(f"channel {channel} has {len(segments)} signals, more than {self.max_signals}")
            for i, seg in enumerate(segments):
                where = f"channel {channel}, signal {i} ({seg.signal.kind} at {seg.start:.6g} s)"
                try:
                    times = seg.start + edges(seg.signal)
                except ManeuverError as err:
                    found.append(f"{where}: {err}")
                    continue
                off = times[~self.on_grid(times)]
                if off.size:
                    found.append(f"{where}: edge at {off[0]:.6g} s is off the {self.grid_s:g} s grid")
                shortest = float(np.min(np.diff(times)))
                if shortest < self.min_width_s * (1.0 - _ON_GRID):
                    found.append(f"{where}: a step of {shortest:.3g} s is shorter than {self.min_width_s:g} s")
            ordered = sorted(segments, key=lambda s: s.start)
            for first, second in zip(ordered, ordered[1:]):
                if second.start < first.end * (1.0 - _ON_GRID):
                    found.append(f"channel {channel}: the {second.signal.kind} at {second.start:.6g} s starts before "
                                 f"the {first.signal.kind} at {first.start:.6g} s ends ({first.end:.6g} s)")
        return found

    def check(self, maneuver: Maneuver) -> None:
        """Refuse (:class:`ManeuverError`) a maneuver a pilot cannot fly by these rules, saying every reason."""
        found = self.violations(maneuver)
        if found:
            raise ManeuverError("the maneuver is not flyable by hand: " + "; ".join(found) + ".")
