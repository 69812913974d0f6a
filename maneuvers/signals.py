"""Parametric input signals: the shapes a flight-test engineer designs a maneuver from.

Every signal is a frozen dataclass of physical parameters (amplitudes in rad, times in s,
frequencies in Hz unless a name ends in ``_rad_s``, phases in rad) with

- ``duration`` (s): the signal lives on ``[0, duration)`` of its own time;
- ``sample(t)``: values (rad) at times ``t`` (s) from the signal's start, zero outside its support;
- ``fourier_transform(omega)``: ``U(jw)`` (rad·s) of the finite signal at ``omega`` (rad/s), and
  ``energy_spectrum(omega)`` = ``|U(jw)|^2`` (rad²·s²), analytic for every kind except the sweep
  (see :mod:`maneuvers.spectrum`);
- ``to_dict()``: plain values that :func:`signal_from_dict` turns back into an equal signal.

Values are right-continuous: at an ideal edge the sample takes the new level, so a staircase
samples as zero at its own ``duration``. :class:`Tabulated` is the one exception: it includes its
last sample, so that a table read from a CSV gives back its last row.
"""
from __future__ import annotations

import abc
import dataclasses
import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from maneuvers import parameters as check
from maneuvers.errors import ManeuverError
from maneuvers.spectrum import piecewise_linear_transform, sine_sum_transform


class Signal(abc.ABC):
    """Interface of every input signal (see the module docstring for the conventions)."""

    kind: ClassVar[str]
    # a dataclass field in some kinds, a property in others, so the base cannot declare a property
    duration: float

    @abc.abstractmethod
    def sample(self, t: ArrayLike) -> NDArray[np.float64]:
        """Values (rad) at ``t`` (s from the signal's start); zero outside the support."""

    @abc.abstractmethod
    def fourier_transform(self, omega: ArrayLike) -> NDArray[np.complex128]:
        """``U(jw)`` (rad·s) of the finite signal at ``omega`` (rad/s)."""

    def energy_spectrum(self, omega: ArrayLike) -> NDArray[np.float64]:
        """``|U(jw)|^2`` (rad²·s²) of the finite signal at ``omega`` (rad/s)."""
        return np.abs(self.fourier_transform(omega)) ** 2

    def to_dict(self) -> dict[str, Any]:
        """``{"kind": ..., parameter: value, ...}`` with plain floats, ints, strings and lists."""
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        return {"kind": self.kind, **{k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}}


# --- piecewise-linear signals ------------------------------------------------------------------


class _PiecewiseLinear(Signal):
    """A signal given by knots ``(t, u)``; a repeated knot time is an ideal edge (a jump)."""

    _includes_end: ClassVar[bool] = False

    @abc.abstractmethod
    def knots(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Knot times (s, non-decreasing, from 0) and values (rad)."""

    def sample(self, t: ArrayLike) -> NDArray[np.float64]:
        knot_t, knot_u = self.knots()
        t = np.asarray(t, dtype=float)
        # side="right" selects the segment after a jump, which makes the signal right-continuous
        index = np.searchsorted(knot_t, t, side="right") - 1
        inside = (index >= 0) & (index < knot_t.size - 1)
        i = np.clip(index, 0, knot_t.size - 2)
        length = knot_t[i + 1] - knot_t[i]
        fraction = (t - knot_t[i]) / np.where(length > 0.0, length, 1.0)
        values = np.where(inside, knot_u[i] + (knot_u[i + 1] - knot_u[i]) * fraction, 0.0)
        if self._includes_end:
            values = np.where(t == knot_t[-1], knot_u[-1], values)
        return values

    def fourier_transform(self, omega: ArrayLike) -> NDArray[np.complex128]:
        return piecewise_linear_transform(*self.knots(), omega)


class _Staircase(_PiecewiseLinear):
    """Constant levels one after the other, each edge a linear ramp of ``rise_time`` s.

    The ramp of an edge starts at the nominal edge time, so a staircase with ramps ends
    ``rise_time`` after its last nominal edge; with ``rise_time = 0`` every edge is ideal.
    """

    rise_time: float

    @abc.abstractmethod
    def steps(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Levels (rad) and widths (s) of the steps, in order."""

    @property
    def duration(self) -> float:
        """Length (s): the steps' widths plus the ramp of the release."""
        return float(np.sum(self.steps()[1]) + self.rise_time)

    def edges(self) -> NDArray[np.float64]:
        """Nominal times (s) of every level change, the start and the release included."""
        return np.concatenate([[0.0], np.cumsum(self.steps()[1])])

    def knots(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        levels = self.steps()[0]
        edges = self.edges()
        before = np.concatenate([[0.0], levels])
        after = np.concatenate([levels, [0.0]])
        times = np.column_stack([edges, edges + self.rise_time]).ravel()
        values = np.column_stack([before, after]).ravel()
        return times, values


def _check_rise_time(owner: str, rise_time: object, shortest: float) -> float:
    rise = check.non_negative(owner, "rise_time", rise_time)
    if rise >= shortest:
        raise ManeuverError(f"{owner}: rise_time ({rise!r} s) must be shorter than the shortest step "
                            f"({shortest!r} s), or the ramps would overlap.")
    return rise


@dataclasses.dataclass(frozen=True)
class Step(_PiecewiseLinear):
    """A step to ``amplitude`` (rad) held to the end of its ``duration`` (s).

    The rise is a ramp of ``rise_time`` s (0: ideal). There is no ramp back: the step is meant to
    be held to the end of the maneuver, whose sampling stops before the step's own end.
    """

    kind: ClassVar[str] = "step"
    amplitude: float
    duration: float
    rise_time: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", check.real("step", "amplitude", self.amplitude))
        object.__setattr__(self, "duration", check.positive("step", "duration", self.duration))
        object.__setattr__(self, "rise_time", _check_rise_time("step", self.rise_time, self.duration))

    def knots(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        a = self.amplitude
        return (np.array([0.0, self.rise_time, self.duration, self.duration]), np.array([0.0, a, a, 0.0]))


@dataclasses.dataclass(frozen=True)
class Pulse(_Staircase):
    """A rectangular pulse of ``amplitude`` (rad) and ``width`` (s), edges ramped over ``rise_time`` s."""

    kind: ClassVar[str] = "pulse"
    amplitude: float
    width: float
    rise_time: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", check.real("pulse", "amplitude", self.amplitude))
        object.__setattr__(self, "width", check.positive("pulse", "width", self.width))
        object.__setattr__(self, "rise_time", _check_rise_time("pulse", self.rise_time, self.width))

    def steps(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return np.array([self.amplitude]), np.array([self.width])


@dataclasses.dataclass(frozen=True)
class Doublet(_Staircase):
    """``+amplitude`` (rad) for ``dt`` (s), then ``-amplitude`` for ``dt``; zero mean.

    Its energy peaks at ``w ~= 2.33/dt`` (rad/s), where ``tan(w dt/2) = w dt``: choose
    ``dt ~= 2.3/w`` to excite a mode of frequency ``w``.
    """

    kind: ClassVar[str] = "doublet"
    amplitude: float
    dt: float
    rise_time: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", check.real("doublet", "amplitude", self.amplitude))
        object.__setattr__(self, "dt", check.positive("doublet", "dt", self.dt))
        object.__setattr__(self, "rise_time", _check_rise_time("doublet", self.rise_time, self.dt))

    def steps(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return np.array([self.amplitude, -self.amplitude]), np.array([self.dt, self.dt])


@dataclasses.dataclass(frozen=True)
class Multistep(_Staircase):
    """Steps of ``pattern[i] * dt`` (s) each, alternately ``+amplitude`` and ``-amplitude`` (rad).

    ``pattern`` is any tuple of positive integers: ``(3, 2, 1, 1)`` (the 3-2-1-1, energy near
    ``w ~= 1.6/dt``), ``(2, 1, 1)``, ``(1, 1)`` (a doublet). The mean is
    ``amplitude * (p0 - p1 + p2 - ...) / sum(p)``: zero only when the two signs hold equal time
    (the 3-2-1-1 has mean ``amplitude/7``). A negative amplitude starts downwards.
    """

    kind: ClassVar[str] = "multistep"
    amplitude: float
    dt: float
    pattern: tuple[int, ...] = (3, 2, 1, 1)
    rise_time: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", check.real("multistep", "amplitude", self.amplitude))
        object.__setattr__(self, "dt", check.positive("multistep", "dt", self.dt))
        object.__setattr__(self, "pattern", check.integers("multistep", "pattern", self.pattern))
        object.__setattr__(self, "rise_time",
                           _check_rise_time("multistep", self.rise_time, min(self.pattern) * self.dt))

    def steps(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        signs = np.where(np.arange(len(self.pattern)) % 2 == 0, 1.0, -1.0)
        return signs * self.amplitude, np.asarray(self.pattern, dtype=float) * self.dt


@dataclasses.dataclass(frozen=True, repr=False)
class Tabulated(_PiecewiseLinear):
    """Samples ``u`` (rad) at times ``t`` (s, strictly increasing, from 0 or later), interpolated linearly.

    Zero before ``t[0]`` and after ``t[-1]``; the last sample is part of the signal. This is how an
    input read from a CSV file becomes a signal.
    """

    kind: ClassVar[str] = "tabulated"
    _includes_end: ClassVar[bool] = True
    t: tuple[float, ...]
    u: tuple[float, ...]

    def __post_init__(self) -> None:
        t = check.reals("tabulated", "t", self.t)
        u = check.reals("tabulated", "u", self.u, length=len(t))
        if len(t) < 2:
            raise ManeuverError("tabulated: needs at least two samples (t, u).")
        if t[0] < 0.0:
            raise ManeuverError(f"tabulated: t must start at 0 s or later, got t[0] = {float(t[0])!r} s.")
        steps = np.diff(t)
        if np.any(steps <= 0.0):
            i = int(np.argmax(steps <= 0.0)) + 1
            raise ManeuverError(f"tabulated: t must increase strictly, but t[{i}] = {float(t[i])!r} s follows "
                                f"t[{i - 1}] = {float(t[i - 1])!r} s.")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "u", u)

    def knots(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return np.asarray(self.t), np.asarray(self.u)

    @property
    def duration(self) -> float:
        """Time of the last sample (s)."""
        return self.t[-1]

    def __repr__(self) -> str:
        return f"Tabulated({len(self.t)} samples from {self.t[0]!r} s to {self.t[-1]!r} s)"


# --- sinusoidal signals ------------------------------------------------------------------------


class _Sinusoidal(Signal):
    """A finite sum of sines ``sum_k a_k sin(nu_k t + psi_k)`` on ``[0, duration)``."""

    @abc.abstractmethod
    def sines(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Amplitudes (rad), frequencies (rad/s) and sine phases (rad) of the terms."""

    def sample(self, t: ArrayLike) -> NDArray[np.float64]:
        t = np.asarray(t, dtype=float)
        amplitudes, frequencies, phases = self.sines()
        values = np.zeros(t.shape)
        # one pass per term keeps memory at one signal's length, whatever the number of terms
        for a, nu, psi in zip(amplitudes, frequencies, phases):
            values += a * np.sin(nu * t + psi)
        return np.where((t >= 0.0) & (t < self.duration), values, 0.0)

    def fourier_transform(self, omega: ArrayLike) -> NDArray[np.complex128]:
        return sine_sum_transform(omega, *self.sines(), self.duration)


@dataclasses.dataclass(frozen=True)
class HalfSinePulse(_Sinusoidal):
    """``amplitude * sin(pi t / duration)`` (rad) for ``duration`` (s): one smooth hump."""

    kind: ClassVar[str] = "half_sine_pulse"
    amplitude: float
    duration: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", check.real("half_sine_pulse", "amplitude", self.amplitude))
        object.__setattr__(self, "duration", check.positive("half_sine_pulse", "duration", self.duration))

    def sines(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        return np.array([self.amplitude]), np.array([math.pi / self.duration]), np.array([0.0])


@dataclasses.dataclass(frozen=True)
class SineDoublet(_Sinusoidal):
    """``amplitude * sin(2 pi t / duration)`` (rad) for ``duration`` (s): one full period, positive half first."""

    kind: ClassVar[str] = "sine_doublet"
    amplitude: float
    duration: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", check.real("sine_doublet", "amplitude", self.amplitude))
        object.__setattr__(self, "duration", check.positive("sine_doublet", "duration", self.duration))

    def sines(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        return np.array([self.amplitude]), np.array([2 * math.pi / self.duration]), np.array([0.0])


@dataclasses.dataclass(frozen=True)
class Sine(_Sinusoidal):
    """``amplitude * sin(2 pi frequency t + phase)`` (rad; Hz, rad) for ``duration`` (s).

    ``frequency * duration`` must be a whole number of periods (to a relative 1e-9), so that the
    signal has no mean and its energy sits at ``frequency``; anything else is refused.
    """

    kind: ClassVar[str] = "sine"
    amplitude: float
    frequency: float
    duration: float
    phase: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", check.real("sine", "amplitude", self.amplitude))
        object.__setattr__(self, "frequency", check.positive("sine", "frequency", self.frequency, "Hz"))
        object.__setattr__(self, "duration", check.positive("sine", "duration", self.duration))
        object.__setattr__(self, "phase", check.real("sine", "phase", self.phase))
        periods = self.frequency * self.duration
        if round(periods) < 1 or abs(periods - round(periods)) > 1e-9 * periods:
            raise ManeuverError(
                f"sine: duration ({self.duration!r} s) times frequency ({self.frequency!r} Hz) is "
                f"{periods!r} periods; it must be a whole number of periods (at least one). The nearest "
                f"whole duration is {max(1, round(periods)) / self.frequency!r} s.")

    def sines(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        return np.array([self.amplitude]), np.array([2 * math.pi * self.frequency]), np.array([self.phase])


@dataclasses.dataclass(frozen=True)
class Multisine(_Sinusoidal):
    """``sum_k amplitudes[k] cos(2 pi harmonics[k] t / period + phases[k])`` (rad) for ``periods`` periods.

    ``period`` T (s) sets the base frequency 1/T (Hz); ``harmonics`` are distinct positive
    integers. Over a whole period, multisines with disjoint harmonics are orthogonal. Design the
    harmonics, amplitudes and phases with :mod:`maneuvers.multisine`.
    """

    kind: ClassVar[str] = "multisine"
    period: float
    harmonics: tuple[int, ...]
    amplitudes: tuple[float, ...]
    phases: tuple[float, ...]
    periods: int = 1

    def __post_init__(self) -> None:
        object.__setattr__(self, "period", check.positive("multisine", "period", self.period))
        harmonics = check.integers("multisine", "harmonics", self.harmonics)
        if len(set(harmonics)) != len(harmonics):
            raise ManeuverError(f"multisine: harmonics must be distinct, got {list(harmonics)}.")
        object.__setattr__(self, "harmonics", harmonics)
        object.__setattr__(self, "amplitudes",
                           check.reals("multisine", "amplitudes", self.amplitudes, len(harmonics)))
        object.__setattr__(self, "phases", check.reals("multisine", "phases", self.phases, len(harmonics)))
        object.__setattr__(self, "periods", check.integer("multisine", "periods", self.periods))

    @property
    def duration(self) -> float:
        """``periods * period`` (s)."""
        return self.period * self.periods

    @property
    def frequencies(self) -> NDArray[np.float64]:
        """Frequencies of the harmonics (Hz)."""
        return np.asarray(self.harmonics, dtype=float) / self.period

    def sines(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        # cos(x) = sin(x + pi/2)
        return (np.asarray(self.amplitudes), 2 * math.pi * self.frequencies,
                np.asarray(self.phases) + math.pi / 2)


# --- frequency sweep ---------------------------------------------------------------------------

_SWEEP_LAWS = ("linear", "log")


@dataclasses.dataclass(frozen=True)
class Sweep(Signal):
    """A frequency sweep ``amplitude * w(t) * sin(phi(t))`` (rad) from ``f_start`` to ``f_end`` (Hz).

    ``law = "linear"``: ``f(t) = f_start + (f_end - f_start) t / duration``; ``law = "log"``:
    ``f(t) = f_start (f_end / f_start)^(t / duration)``, equal time per octave. ``phi(0) = 0`` and
    ``phi' = 2 pi f``. The envelope ``w`` is 1 except for raised-cosine fades of ``fade`` s at each end.
    It has no closed-form transform: that of a fine sampling (64 samples per period of the highest
    frequency, linear between samples) is refined by one Richardson step against every second
    sample, to about 1e-7 relative.
    """

    kind: ClassVar[str] = "sweep"
    amplitude: float
    f_start: float
    f_end: float
    duration: float
    law: str = "linear"
    fade: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", check.real("sweep", "amplitude", self.amplitude))
        object.__setattr__(self, "f_start", check.positive("sweep", "f_start", self.f_start, "Hz"))
        object.__setattr__(self, "f_end", check.positive("sweep", "f_end", self.f_end, "Hz"))
        object.__setattr__(self, "duration", check.positive("sweep", "duration", self.duration))
        object.__setattr__(self, "fade", check.non_negative("sweep", "fade", self.fade))
        if self.law not in _SWEEP_LAWS:
            raise ManeuverError(f"sweep: law must be one of {', '.join(_SWEEP_LAWS)}, got {self.law!r}.")
        if 2 * self.fade > self.duration:
            raise ManeuverError(f"sweep: the fades ({self.fade!r} s at each end) are longer than the "
                                f"sweep's duration ({self.duration!r} s) allows; fade must be at most "
                                f"{self.duration / 2!r} s.")

    def frequency(self, t: ArrayLike) -> NDArray[np.float64]:
        """Instantaneous frequency (Hz) at ``t`` (s), following the sweep's law."""
        s = np.asarray(t, dtype=float) / self.duration
        if self.law == "linear":
            return self.f_start + (self.f_end - self.f_start) * s
        return self.f_start * (self.f_end / self.f_start) ** s

    def phase(self, t: ArrayLike) -> NDArray[np.float64]:
        """Phase ``phi(t)`` (rad), the integral of ``2 pi f`` from 0 to ``t`` (s)."""
        t = np.asarray(t, dtype=float)
        if self.law == "linear":
            return 2 * math.pi * t * (self.f_start + 0.5 * (self.f_end - self.f_start) * t / self.duration)
        growth = math.log(self.f_end / self.f_start) / self.duration
        if growth == 0.0:
            return 2 * math.pi * self.f_start * t
        return 2 * math.pi * self.f_start * np.expm1(growth * t) / growth

    def envelope(self, t: ArrayLike) -> NDArray[np.float64]:
        """The fade-in/out envelope (1) at ``t`` (s): raised cosines over the first and last ``fade`` s."""
        t = np.asarray(t, dtype=float)
        if self.fade == 0.0:
            return np.ones(t.shape)
        edge = np.clip(np.minimum(t, self.duration - t) / self.fade, 0.0, 1.0)
        return 0.5 * (1.0 - np.cos(math.pi * edge))

    def sample(self, t: ArrayLike) -> NDArray[np.float64]:
        t = np.asarray(t, dtype=float)
        values = self.amplitude * self.envelope(t) * np.sin(self.phase(t))
        return np.where((t >= 0.0) & (t < self.duration), values, 0.0)

    def fourier_transform(self, omega: ArrayLike) -> NDArray[np.complex128]:
        intervals = 2 * int(math.ceil(32 * max(self.f_start, self.f_end) * self.duration))
        t = np.linspace(0.0, self.duration, intervals + 1)
        u = self.amplitude * self.envelope(t) * np.sin(self.phase(t))
        fine = piecewise_linear_transform(t, u, omega)
        coarse = piecewise_linear_transform(t[::2], u[::2], omega)
        # linear interpolation errs by O(h^2); Richardson's step cancels that term
        return (4.0 * fine - coarse) / 3.0


# --- registry ----------------------------------------------------------------------------------

SIGNAL_KINDS: Mapping[str, type[Signal]] = MappingProxyType({
    cls.kind: cls
    for cls in (Step, Pulse, Doublet, Multistep, HalfSinePulse, SineDoublet, Sine, Sweep, Multisine, Tabulated)
})
"""Every signal class by its ``kind`` name, the key that TOML files use."""


def signal_from_dict(data: Mapping[str, Any]) -> Signal:
    """The signal that ``data`` describes: ``{"kind": ..., parameter: value, ...}`` as from ``to_dict``.

    Refuses an unknown kind, an unknown or missing parameter, or an invalid value, naming it.
    """
    if not isinstance(data, Mapping):
        raise ManeuverError(f"a signal is a table of kind and parameters, got {data!r}.")
    kind = data.get("kind")
    if not isinstance(kind, str) or kind not in SIGNAL_KINDS:
        raise ManeuverError(f"signal kind {kind!r} is not known; the kinds are {', '.join(SIGNAL_KINDS)}.")
    cls = SIGNAL_KINDS[kind]
    fields = dataclasses.fields(cls)
    names = [f.name for f in fields]
    given = {k: v for k, v in data.items() if k != "kind"}
    unknown = sorted(set(given) - set(names))
    if unknown:
        raise ManeuverError(f"{kind}: unknown parameter {', '.join(map(repr, unknown))}; "
                            f"its parameters are {', '.join(names)}.")
    missing = [f.name for f in fields
               if f.name not in given and f.default is dataclasses.MISSING]
    if missing:
        raise ManeuverError(f"{kind}: missing parameter {', '.join(map(repr, missing))}; "
                            f"its parameters are {', '.join(names)}.")
    return cls(**given)
