"""The classical form of input design: pulses, doublets, multisteps and sines weighed by the relaxed
optimum, rounded to a schedule a pilot can fly, and refined in amplitude and place."""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import cvxpy as cp
import numpy as np

from maneuvers import Doublet, HalfSinePulse, Maneuver, Multistep, Pulse, Signal, Sine, SineDoublet
from maneuvers.flyable import PilotRules, sequence
from planner.linear import CHANNEL_AXES, SLOW_MODES, Mode
from planner.optimal.allocation import allocate, score, target_index
from planner.optimal.placement import Placed, refine
from planner.optimal.problem import DesignProblem, record_information, record_peaks
from sid.display import Summarised, json_number
from sid.errors import ConfigError
from sid.estimation.information import Information

KIND_FACTORS: Mapping[str, float] = {
    "pulse": math.pi, "half_sine_pulse": math.pi, "doublet": 2.3, "sine_doublet": 2.6,
    "3211": 1.6, "211": 2.05, "sine": math.pi,
}
"""Classical candidates: the step width ``factor / w`` (s) that puts a signal's energy near ``w``
(rad/s). A doublet's half (its energy peaks at ``2.33/dt``), a 3-2-1-1's and a 2-1-1's unit step
(the doublet is the 1-1), half a sine doublet (``2.63/half``), half a period of a sine of two
periods; for a pulse and a half-sine pulse, whose energy peaks at zero, half a period of ``w``."""

LAYOUTS: tuple[str, ...] = ("sequence", "overlap")
"""``sequence``: every signal in a slot of its own, one channel after the other. ``overlap``: each
channel's signals in sequence, the channels at the same time."""

_STAIRCASES = ("pulse", "doublet", "3211", "211")
_SUPPORT = 1e-3  # share of the duration below which the rounding ignores a candidate
_FLYABLE = 0.1  # share of its amplitude limit below which a refined signal is left out: too small to fly


@dataclasses.dataclass(frozen=True)
class Candidate:
    """A candidate signal of the classical form.

    Attributes
    ----------
    channel : ``de``, ``da`` or ``dr``.
    kind : a key of :data:`KIND_FACTORS`.
    width_s : the step width of :data:`KIND_FACTORS` (s), on the pilot's grid.
    signal : the signal at the largest amplitude its channel's amplitude and excursion limits allow.
    slot_s : the time it takes in a schedule: its duration and the settling time after it, s.
    limited_by : the limit that set its amplitude (``amplitude dr``, ``excursion beta``, ``rate da``).
    amplitude_limit : the largest amplitude its channel's amplitude and rate limits allow it, rad.
    """

    channel: str
    kind: str
    width_s: float
    signal: Signal
    slot_s: float
    limited_by: str
    amplitude_limit: float


@dataclasses.dataclass(frozen=True, repr=False)
class ClassicalDesign(Summarised):
    """A schedule of classical signals chosen by the relaxed D-/A-/worst-optimal weights.

    Attributes
    ----------
    schedule : ``(start_s, channel, signal)`` in time order.
    duration : the maneuver's length, s.
    layout : the :data:`LAYOUTS` entry the schedule was rounded to.
    candidates : every candidate considered, and ``plays`` their relaxed optimal number of plays.
    parameters : the parameters designed for.
    information : Fisher information of the schedule flown on the linear model (prior included).
    crb : Cramér-Rao bounds from ``information``.
    binding : constraints at their limit: ``duration`` (``duration da``) for the relaxed problem,
        and the amplitude and excursion limits the refined schedule reaches.
    criterion : the criterion optimised.
    rules : the pilot's rules the schedule keeps.
    program : the solved relaxed cvxpy problem.
    """

    schedule: tuple[tuple[float, str, Signal], ...]
    duration: float
    layout: str
    candidates: tuple[Candidate, ...]
    plays: np.ndarray
    parameters: tuple[str, ...]
    information: np.ndarray
    crb: np.ndarray
    binding: tuple[str, ...]
    criterion: str
    rules: PilotRules
    program: cp.Problem = dataclasses.field(repr=False, compare=False)

    def log_det(self) -> float:
        return float(np.linalg.slogdet(self.information)[1])

    def to_json(self) -> dict[str, Any]:
        """The schedule as plain data (signals as in a maneuver file), predicted bounds, binding limits."""
        return {"criterion": self.criterion, "duration": self.duration, "layout": self.layout, "log_det": self.log_det(),
                "schedule": [{"start": s, "channel": c, "signal": signal.to_dict()} for s, c, signal in self.schedule],
                "crb": dict(zip(self.parameters, map(json_number, self.crb))), "binding": list(self.binding)}

    def summary(self) -> str:
        lines = [f"{self.criterion}-optimal schedule of {len(self.schedule)} classical signals ({self.layout}) over "
                 f"{self.duration:g} s, log det M = {self.log_det():.4g}; binding: {', '.join(self.binding) or 'none'}"]
        lines += [f"  {e.start_s:5.1f} s  {e.channel}  {e.shape}, {np.degrees(e.amplitude):+.1f} deg, width {e.width_s:.1f} s"
                  for e in sequence(self.maneuver())]
        lines += [f"  CRB {n}: {b:.3g}" for n, b in zip(self.parameters, self.crb)]
        return "\n".join(lines)

    def maneuver(self, name: str = "optimal classical inputs") -> Maneuver:
        return _scheduled(self.schedule, self.duration, name)


def design_classical(
    problem: DesignProblem,
    band_hz: tuple[float, float],
    *,
    modes: Sequence[Mode] = (),
    kinds: Sequence[str] = tuple(KIND_FACTORS),
    n_widths: int = 8,
    settle: float = 1.0,
    criterion: str = "D",
    targets: Sequence[str] | None = None,
    rules: PilotRules | None = PilotRules(),
    layouts: Sequence[str] = LAYOUTS,
    rate: Mapping[str, float] | None = None,
) -> ClassicalDesign:
    """One classical input for the problem's limits and duration, optimal for ``criterion``.

    Candidates: for each channel and kind, step widths ``KIND_FACTORS[kind] / w`` for ``w`` at the
    natural frequencies of the ``modes`` on the channels' axes (slow modes aside, as for the band)
    and at ``n_widths`` frequencies spaced geometrically over ``band_hz`` (as rad/s), on the grid
    of ``rules`` and no narrower than its shortest step; each at
    the largest amplitude that keeps its channel's amplitude limit and every excursion limit (peaks
    of its simulated linear response over its slot). A candidate's information ``M_j`` is that of
    one play, its response over its slot (duration plus ``settle`` s) simulated on the linearised
    sensitivities.

    Relaxation, per layout of :data:`LAYOUTS`: weights ``v_j >= 0``, the fractions of the duration
    ``T`` given to each candidate, ``sum v_j <= 1`` over all candidates (``sequence``) or over each
    channel's (``overlap``); ``M = M_prior + sum_j v_j (T / slot_j) M_j`` is linear in ``v``, so
    the criterion is convex. Rounding (:func:`_round`): a greedy fill from the relaxed support,
    then Fedorov exchanges, at most ``rules.max_signals`` per channel. Then the schedule's
    amplitudes and starts are refined on the linear model (:mod:`planner.optimal.placement`), the
    overlap of responses from one signal to the next included; a signal refined to below 10 % of its
    amplitude limit is left out (too small to fly). The better layout is returned.
    ``rules=None`` lifts the pilot's rules: steps on the sample grid, any number of signals.

    ``rate`` (channel -> rad/s) limits the surfaces' rates: a staircase's edges become ramps of
    ``2 A / rate`` (``A`` the channel's amplitude limit, a full swing), rounded up to the grid, so
    that only steps wider than the ramp are candidates; a sine shape of step width ``w`` peaks at
    the rate ``a pi / w``, which caps its amplitude ``a``.
    """
    unknown = [kind for kind in kinds if kind not in KIND_FACTORS]
    if unknown:
        raise ConfigError(f"unknown candidate kind(s) {', '.join(unknown)} (kinds: {', '.join(KIND_FACTORS)})")
    bad = [layout for layout in layouts if layout not in LAYOUTS]
    if bad or not layouts:
        raise ConfigError(f"unknown layout(s) {', '.join(bad) or 'none given'} (layouts: {', '.join(LAYOUTS)})")
    if rules is None:
        rules = PilotRules(min_width_s=problem.dt, grid_s=problem.dt, max_signals=10**6)
    index = target_index(problem, targets) if criterion != "D" else []
    axes = {CHANNEL_AXES[c] for c in problem.channels}
    omega = [m.omega_rad_s for m in modes if m.axis in axes and m.name not in SLOW_MODES]
    candidates, slots, per_play = _candidates(problem, band_hz, omega, kinds, n_widths, settle, rules, rate or {})
    designs = [_layout(problem, layout, candidates, slots, per_play, criterion, targets, index, rules)
               for layout in (layouts if len(problem.channels) > 1 else layouts[:1])]
    return max(designs, key=lambda d: float(score(problem, d.information, criterion, index)))


def _layout(problem: DesignProblem, layout: str, candidates: tuple[Candidate, ...], slots: np.ndarray,
            per_play: np.ndarray, criterion: str, targets: Sequence[str] | None, index: list[int],
            rules: PilotRules) -> ClassicalDesign:
    """The relaxed design, rounding, placement and refinement of one layout."""
    T = problem.duration
    channel = np.array([problem.channels.index(c.channel) for c in candidates])
    group = channel if layout == "overlap" else np.zeros(len(candidates), dtype=int)
    names = [f"duration {c}" for c in problem.channels] if layout == "overlap" else ["duration"]
    limits = {name: (group == g).astype(float) for g, name in enumerate(names)}
    allocation = allocate(problem, per_play * (T / slots)[:, None, None], limits, criterion, targets)
    relaxed = np.einsum("j,jpq->pq", allocation.weights * T / slots, per_play)
    picks = _round(problem, per_play, slots, group, channel, T, allocation.weights >= _SUPPORT, criterion, index,
                   problem.prior + _SUPPORT * relaxed, rules.max_signals)
    # in the order the rounding chose them, each group's slots one after the other from the start
    order = [picks[k] for k in sorted(range(len(picks)), key=lambda k: (group[picks[k]], k))]
    used = np.zeros(group.max() + 1)
    placed = []
    for j in order:
        c = candidates[j]
        placed.append(Placed(rules.snap(used[group[j]]), c.channel, dataclasses.replace(c.signal, amplitude=1.0),
                             c.amplitude_limit))
        used[group[j]] += slots[j]
    placed, amplitudes = refine(problem, placed, np.array([candidates[j].signal.amplitude for j in order]), rules,
                                criterion, index)
    # the largest signal stays, whatever its size: a maneuver needs one
    keep = (np.abs(amplitudes) >= _FLYABLE * np.array([p.limit for p in placed])) | (
        np.arange(len(placed)) == np.argmax(np.abs(amplitudes)))
    schedule = sorted(((p.start, p.channel, dataclasses.replace(p.unit, amplitude=float(a)))
                      for p, a, kept in zip(placed, amplitudes, keep) if kept), key=lambda s: (s[0], s[1]))
    schedule, scaled = _within_excursions(problem, schedule)
    M = record_information(problem, _scheduled(schedule, T))
    return ClassicalDesign(
        schedule=tuple(schedule), duration=T, layout=layout, candidates=candidates,
        plays=allocation.weights * T / slots, parameters=problem.parameters, information=M,
        crb=Information.from_matrix(M, problem.parameters).crb,
        binding=allocation.binding + _reached(problem, schedule) + scaled, criterion=criterion, rules=rules,
        program=allocation.program,
    )


def _candidates(problem: DesignProblem, band_hz: tuple[float, float], modes_rad_s: Sequence[float],
                kinds: Sequence[str], n_widths: int, settle: float, rules: PilotRules,
                rate: Mapping[str, float]) -> tuple[tuple[Candidate, ...], np.ndarray, np.ndarray]:
    """The candidates that fit the maneuver, their slots (s) and the information of one play of each
    (``(n, q, q)``), from their responses simulated on the linearised sensitivities."""
    T, dt = problem.duration, problem.dt
    omega = np.concatenate([np.asarray(modes_rad_s, dtype=float),
                            2.0 * np.pi * np.geomspace(band_hz[0], band_hz[1], n_widths)])
    shortest = math.ceil(rules.min_width_s / rules.grid_s - 1e-9) * rules.grid_s
    widths = {kind: sorted({rules.snap(max(KIND_FACTORS[kind] / w, shortest)) for w in omega if w > 0.0})
              for kind in kinds}
    grid = rules.grid_s
    rise = {c: math.ceil(2.0 * problem.amplitude[c] / rate[c] / grid - 1e-9) * grid if c in rate else 0.0
            for c in problem.channels}
    shapes = [(c, kind, width, rise[c] if kind in _STAIRCASES else 0.0) for c in problem.channels for kind in kinds
              for width in widths[kind] if kind not in _STAIRCASES or width > rise[c] + 1e-9]
    if not shapes:
        raise ConfigError(f"rate limits: no step is wider than the ramps the rate limits ask of "
                          f"{', '.join(c for c in rise if rise[c])}; raise the rate limits or allow wider signals")
    slots = np.array([rules.snap(_signal(*shape[1:]).duration + settle) for shape in shapes])
    if not np.any(slots <= T):
        raise ConfigError(f"duration: no candidate signal with its {settle} s to settle fits the maneuver's "
                          f"{T} s; lengthen the maneuver or narrow the band to higher frequencies")
    shapes = [s for s, slot in zip(shapes, slots) if slot <= T]
    slots = slots[slots <= T]
    t = np.arange(int(np.ceil(slots.max() / dt))) * dt
    u = np.zeros((len(shapes), len(t), len(problem.channels)))
    for j, (channel, kind, width, ramp) in enumerate(shapes):
        u[j, :, problem.channels.index(channel)] = _signal(kind, width, ramp).sample(t)
    y, ds = problem.linear.simulate(u, dt)
    inside = t[None, :] < slots[:, None]  # (n, n_t): each candidate seen over its own slot
    ds = ds[..., : len(problem.outputs), :] * inside[:, :, None, None]
    unit = np.einsum("jtip,i,jtiq->jpq", ds, 1.0 / problem.variances, ds)
    candidates = tuple(_candidate(problem, shape, slot, y[j, inside[j]], rate)
                       for j, (shape, slot) in enumerate(zip(shapes, slots)))
    per_play = unit * np.array([c.signal.amplitude for c in candidates])[:, None, None] ** 2
    return candidates, slots, per_play


def _reached(problem: DesignProblem, schedule: list) -> tuple[str, ...]:
    """The amplitude and excursion limits the schedule flies at (to a relative 1e-3)."""
    reached = sorted({f"amplitude {c}" for _, c, signal in schedule
                      if abs(signal.amplitude) >= (1.0 - 1e-3) * problem.amplitude[c]})
    peaks = record_peaks(problem, _scheduled(schedule, problem.duration))
    return tuple(reached) + tuple(f"excursion {y}" for y in peaks if peaks[y] >= (1.0 - 1e-3) * problem.excursion[y])


def _within_excursions(problem: DesignProblem, schedule: list) -> tuple[list, tuple[str, ...]]:
    """The schedule scaled down to its excursion limits, and the limit that bound it (if it did).

    The refinement keeps the limits on its own samples; this makes sure of them on the maneuver's."""
    peaks = record_peaks(problem, _scheduled(schedule, problem.duration))
    excess = {output: peaks[output] / problem.excursion[output] for output in peaks}
    if not (excess and max(excess.values()) > 1.0):
        return schedule, ()
    worst = max(excess, key=excess.get)
    scaled = [(start, channel, dataclasses.replace(signal, amplitude=signal.amplitude / excess[worst]))
              for start, channel, signal in schedule]
    return scaled, (f"excursion {worst} (schedule)",)


def _candidate(problem: DesignProblem, shape: tuple[str, str, float, float], slot: float, response: np.ndarray,
               rate: Mapping[str, float]) -> Candidate:
    """A candidate at the largest amplitude its limits allow, from its unit-amplitude ``response`` (``(n_t, n_y)``)."""
    channel, kind, width, ramp = shape
    allowed = {f"amplitude {channel}": problem.amplitude[channel]}
    if channel in rate and kind not in _STAIRCASES:
        allowed[f"rate {channel}"] = rate[channel] * width / math.pi
    amplitude_limit = min(allowed.values())
    for output, i in zip(problem.excursion, problem.excursion_index()):
        peak = np.max(np.abs(response[:, i]))
        if peak > 0.0:
            allowed[f"excursion {output}"] = problem.excursion[output] / peak
    limit = min(allowed, key=allowed.get)
    return Candidate(channel, kind, float(width), _signal(kind, width, ramp, allowed[limit]), float(slot), limit,
                     float(amplitude_limit))


def _signal(kind: str, width: float, ramp: float = 0.0, amplitude: float = 1.0) -> Signal:
    """The signal of ``kind`` whose step width (:data:`KIND_FACTORS`) is ``width`` (s), a staircase's
    edges ramped over ``ramp`` s."""
    if kind == "doublet":
        return Doublet(amplitude, width, ramp)
    if kind in ("3211", "211"):
        return Multistep(amplitude, width, tuple(int(k) for k in kind), ramp)
    if kind == "half_sine_pulse":
        return HalfSinePulse(amplitude, width)
    if kind == "sine_doublet":
        return SineDoublet(amplitude, 2.0 * width)
    if kind == "sine":
        return Sine(amplitude, 0.5 / width, round(4.0 * width, 9))
    return Pulse(amplitude, width, ramp)


def _round(problem: DesignProblem, per_play: np.ndarray, slots: np.ndarray, group: np.ndarray, channel: np.ndarray,
           duration: float, support: np.ndarray, criterion: str, index: list[int], base: np.ndarray,
           max_signals: int) -> list[int]:
    """Candidates to play within ``duration`` per ``group`` of slots: greedy fill, then Fedorov exchanges.

    Greedy: the candidate with the largest gain in the criterion per second of its slot that still
    fits (its group's time, its channel's ``max_signals``, and the time its group must keep for the
    shortest signal of each channel it has not flown yet: a channel without one leaves its
    derivatives unseen), from the relaxed ``support`` first and then from all. Exchange: replace
    one scheduled signal by the candidate that improves the criterion most and still fits, until
    none does. Information adds over plays (tails are not shared); ``base`` (the prior plus a
    little of the relaxed optimum) keeps the criterion of a schedule that alone is singular
    finite, for ranking.
    """
    shortest = np.full((group.max() + 1, channel.max() + 1), np.inf)
    np.minimum.at(shortest, (group, channel), slots)
    shortest[~np.isfinite(shortest)] = 0.0
    # a group too short for one signal of each of its channels keeps no time for them
    shortest[shortest.sum(axis=1) > duration + 1e-9] = 0.0

    def value(chosen: list[int]) -> float:
        return float(score(problem, base + per_play[chosen].sum(axis=0), criterion, index))

    def fits(chosen: list[int]) -> np.ndarray:
        """Which candidates still fit beside ``chosen``."""
        time = np.bincount(group[chosen], weights=slots[chosen], minlength=group.max() + 1)
        count = np.bincount(channel[chosen], minlength=channel.max() + 1)
        unflown = shortest * (count == 0)
        keep = unflown[group].sum(axis=1) - unflown[group, channel]
        return (slots <= duration - time[group] - keep + 1e-9) & (count[channel] < max_signals)

    picks: list[int] = []
    for pool in (support, np.ones_like(support)):
        while np.any(free := pool & fits(picks)):
            M = base + per_play[picks].sum(axis=0)
            gain = (score(problem, M + per_play, criterion, index) - score(problem, M, criterion, index)) / slots
            picks.append(int(np.argmax(np.where(free, gain, -np.inf))))
    best = value(picks)
    for _ in range(4 * len(slots)):
        trials = [(value(rest[:i] + [j] + rest[i:]), i, j) for i in range(len(picks))
                  for rest in [picks[:i] + picks[i + 1:]] for j in np.flatnonzero(fits(rest)) if j != picks[i]]
        if not trials or max(trials)[0] <= best + 1e-9:
            break
        best, i, j = max(trials)
        picks[i] = int(j)
    return picks


def _scheduled(schedule: Sequence[tuple[float, str, Signal]], duration: float, name: str = "") -> Maneuver:
    channels: dict[str, list[tuple[float, Signal]]] = {}
    for start, channel, signal in schedule:
        channels.setdefault(channel, []).append((start, signal))
    return Maneuver(channels=channels, duration=duration, name=name)
