"""The classical form of input design: doublets, 3-2-1-1s and pulses weighed by the relaxed optimum and
rounded to a schedule in sequence."""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import cvxpy as cp
import numpy as np

from maneuvers import Doublet, Maneuver, Multistep, Pulse, Signal
from planner.optimal.allocation import allocate, score, target_index
from planner.optimal.problem import DesignProblem, record_information, record_peaks
from sid.display import Summarised
from sid.errors import ConfigError
from sid.estimation.information import Information

KIND_FACTORS: Mapping[str, float] = {"doublet": 2.3, "3211": 1.6, "pulse": np.pi}
"""Classical candidates: the width ``factor / w`` (s) that puts a signal's energy at ``w`` (rad/s):
a doublet's pulse width, a 3-2-1-1's unit step, and for a pulse half a period."""

_SUPPORT = 1e-3  # share of the duration below which the rounding ignores a candidate


@dataclasses.dataclass(frozen=True)
class Candidate:
    """A candidate signal of the classical form.

    Attributes
    ----------
    channel : ``de``, ``da`` or ``dr``.
    kind : a key of :data:`KIND_FACTORS`.
    width_s : the doublet's pulse width, the 3-2-1-1's unit step, the pulse's width (s).
    signal : the signal at the largest amplitude its channel's amplitude and excursion limits allow.
    slot_s : the time it takes in a schedule: its duration and the settling time after it, s.
    limited_by : the limit that set its amplitude (``amplitude dr``, ``excursion beta``).
    """

    channel: str
    kind: str
    width_s: float
    signal: Signal
    slot_s: float
    limited_by: str


@dataclasses.dataclass(frozen=True, repr=False)
class ClassicalDesign(Summarised):
    """A schedule of classical signals in sequence, chosen by the relaxed D-/A-optimal weights.

    Attributes
    ----------
    schedule : ``(start_s, channel, signal)`` in time order; each signal has its slot to itself.
    duration : the maneuver's length, s.
    candidates : every candidate considered, and ``plays`` their relaxed optimal number of plays.
    parameters : the parameters designed for.
    information : Fisher information of the schedule flown on the linear model (prior included).
    crb : Cramér-Rao bounds from ``information``.
    binding : constraints at their limit: ``duration`` for the relaxed problem, the limits that
        set the scheduled signals' amplitudes, and ``excursion y (schedule)`` where the responses of
        successive signals overlapped beyond a limit and the whole schedule was scaled down to it.
    criterion : the criterion optimised.
    program : the solved relaxed cvxpy problem.
    """

    schedule: tuple[tuple[float, str, Signal], ...]
    duration: float
    candidates: tuple[Candidate, ...]
    plays: np.ndarray
    parameters: tuple[str, ...]
    information: np.ndarray
    crb: np.ndarray
    binding: tuple[str, ...]
    criterion: str
    program: cp.Problem = dataclasses.field(repr=False, compare=False)

    def log_det(self) -> float:
        return float(np.linalg.slogdet(self.information)[1])

    def to_json(self) -> dict[str, Any]:
        """The schedule as plain data (signals as in a maneuver file), predicted bounds, binding limits."""
        return {"criterion": self.criterion, "duration": self.duration, "log_det": self.log_det(),
                "schedule": [{"start": s, "channel": c, "signal": signal.to_dict()} for s, c, signal in self.schedule],
                "crb": dict(zip(self.parameters, map(float, self.crb))), "binding": list(self.binding)}

    def summary(self) -> str:
        lines = [f"{self.criterion}-optimal schedule of {len(self.schedule)} classical signals over {self.duration:g} s, "
                 f"log det M = {self.log_det():.4g}; binding: {', '.join(self.binding) or 'none'}"]
        lines += [f"  {s:6.2f} s  {c}  {signal.to_dict()['kind']}" for s, c, signal in self.schedule]
        lines += [f"  CRB {n}: {b:.3g}" for n, b in zip(self.parameters, self.crb)]
        return "\n".join(lines)

    def maneuver(self, name: str = "optimal classical inputs") -> Maneuver:
        return _scheduled(self.schedule, self.duration, name)


def design_classical(
    problem: DesignProblem,
    band_hz: tuple[float, float],
    *,
    kinds: Sequence[str] = ("doublet", "3211", "pulse"),
    n_widths: int = 8,
    settle: float = 2.0,
    criterion: str = "D",
    targets: Sequence[str] | None = None,
) -> ClassicalDesign:
    """Choose and weigh doublets, 3-2-1-1s and pulses on the problem's channels; round to a schedule.

    Candidates: for each channel and kind, ``n_widths`` widths ``KIND_FACTORS[kind] / w`` for ``w``
    spaced geometrically over ``band_hz`` (as rad/s), each at the largest amplitude that keeps its
    channel's amplitude limit and every excursion limit (peaks of its simulated linear response
    over its slot). A candidate's information ``M_j`` is that of one play, its response over its
    slot (duration plus ``settle`` s) simulated on the linearised sensitivities.

    Relaxation: weights ``v_j >= 0``, the fractions of the maneuver's duration ``T`` given to each
    candidate, ``sum v_j <= 1`` (``duration``), information ``M = M_prior + sum_j v_j (T / slot_j) M_j``:
    linear in ``v``, so the criterion is convex. Rounding to a schedule in sequence (:func:`_round`):
    a greedy fill from the relaxed support, then Fedorov exchanges. Where the schedule's responses,
    overlapping from one signal to the next, pass an excursion limit, the whole schedule is scaled
    down to meet it. Its information is that of the whole maneuver flown on the linear model
    (:func:`record_information`), overlapping tails included.
    """
    unknown = [kind for kind in kinds if kind not in KIND_FACTORS]
    if unknown:
        raise ConfigError(f"unknown candidate kind(s) {', '.join(unknown)} (kinds: {', '.join(KIND_FACTORS)})")
    T = problem.duration
    candidates, slots, per_play = _candidates(problem, band_hz, kinds, n_widths, settle)
    allocation = allocate(problem, per_play * (T / slots)[:, None, None], {"duration": np.ones(len(slots))},
                          criterion, targets)
    index = target_index(problem, targets) if criterion != "D" else []
    relaxed = np.einsum("j,jpq->pq", allocation.weights * T / slots, per_play)
    picks = _round(problem, per_play, slots, T, allocation.weights >= _SUPPORT, criterion, index,
                   problem.prior + _SUPPORT * relaxed)
    schedule = [(float(np.sum(slots[picks[:i]])), candidates[j].channel, candidates[j].signal) for i, j in enumerate(picks)]
    binding = allocation.binding + tuple(sorted({candidates[j].limited_by for j in picks}))
    schedule, scaled = _within_excursions(problem, schedule)
    binding += scaled
    M = record_information(problem, _scheduled(schedule, T))
    return ClassicalDesign(
        schedule=tuple(schedule), duration=T, candidates=candidates, plays=allocation.weights * T / slots,
        parameters=problem.parameters, information=M, crb=Information.from_matrix(M, problem.parameters).crb,
        binding=binding, criterion=criterion, program=allocation.program,
    )


def _candidates(problem: DesignProblem, band_hz: tuple[float, float], kinds: Sequence[str], n_widths: int,
                settle: float) -> tuple[tuple[Candidate, ...], np.ndarray, np.ndarray]:
    """The candidates that fit the maneuver, their slots (s) and the information of one play of each
    (``(n, q, q)``), from their responses simulated on the linearised sensitivities."""
    T, dt = problem.duration, problem.dt
    omega = 2.0 * np.pi * np.geomspace(band_hz[0], band_hz[1], n_widths)
    shapes = [(c, kind, KIND_FACTORS[kind] / w) for c in problem.channels for kind in kinds for w in omega]
    slots = np.array([_signal(kind, width).duration + settle for _, kind, width in shapes])
    if not np.any(slots <= T):
        raise ConfigError(f"duration: no candidate signal with its {settle} s to settle fits the maneuver's "
                          f"{T} s; lengthen the maneuver or narrow the band to higher frequencies")
    shapes = [s for s, slot in zip(shapes, slots) if slot <= T]
    slots = slots[slots <= T]
    t = np.arange(int(np.ceil(slots.max() / dt))) * dt
    u = np.zeros((len(shapes), len(t), len(problem.channels)))
    for j, (channel, kind, width) in enumerate(shapes):
        u[j, :, problem.channels.index(channel)] = _signal(kind, width).sample(t)
    y, ds = problem.linear.simulate(u, dt)
    inside = t[None, :] < slots[:, None]  # (n, n_t): each candidate seen over its own slot
    ds = ds[..., : len(problem.outputs), :] * inside[:, :, None, None]
    unit = np.einsum("jtip,i,jtiq->jpq", ds, 1.0 / problem.variances, ds)
    candidates = tuple(_candidate(problem, shape, slot, y[j, inside[j]]) for j, (shape, slot) in enumerate(zip(shapes, slots)))
    per_play = unit * np.array([c.signal.amplitude for c in candidates])[:, None, None] ** 2
    return candidates, slots, per_play


def _within_excursions(problem: DesignProblem, schedule: list) -> tuple[list, tuple[str, ...]]:
    """The schedule scaled down to its excursion limits, and the limit that bound it (if it did).

    Responses still ringing when the next signal starts add up, which the candidates' own
    amplitudes could not see."""
    peaks = record_peaks(problem, _scheduled(schedule, problem.duration))
    excess = {output: peaks[output] / problem.excursion[output] for output in peaks}
    if not (excess and max(excess.values()) > 1.0):
        return schedule, ()
    worst = max(excess, key=excess.get)
    scaled = [(start, channel, dataclasses.replace(signal, amplitude=signal.amplitude / excess[worst]))
              for start, channel, signal in schedule]
    return scaled, (f"excursion {worst} (schedule)",)


def _candidate(problem: DesignProblem, shape: tuple[str, str, float], slot: float, response: np.ndarray) -> Candidate:
    """A candidate at the largest amplitude its limits allow, from its unit-amplitude ``response`` (``(n_t, n_y)``)."""
    channel, kind, width = shape
    allowed = {f"amplitude {channel}": problem.amplitude[channel]}
    for output, i in zip(problem.excursion, problem.excursion_index()):
        peak = np.max(np.abs(response[:, i]))
        if peak > 0.0:
            allowed[f"excursion {output}"] = problem.excursion[output] / peak
    limit = min(allowed, key=allowed.get)
    return Candidate(channel, kind, float(width), _signal(kind, width, allowed[limit]), float(slot), limit)


def _signal(kind: str, width: float, amplitude: float = 1.0) -> Signal:
    if kind == "doublet":
        return Doublet(amplitude, width)
    if kind == "3211":
        return Multistep(amplitude, width, (3, 2, 1, 1))
    return Pulse(amplitude, width)


def _round(problem: DesignProblem, per_play: np.ndarray, slots: np.ndarray, duration: float, support: np.ndarray,
           criterion: str, index: list[int], base: np.ndarray) -> list[int]:
    """Candidates to play in sequence within ``duration``: greedy fill, then Fedorov exchanges.

    Greedy: the candidate with the largest gain in the criterion per second of its slot that still
    fits, from the relaxed ``support`` first and then from all. Exchange: replace one scheduled
    signal by the candidate that improves the criterion most and still fits, until none does.
    Information adds over plays (tails are not shared); ``base`` (the prior plus a little of the
    relaxed optimum) keeps the criterion of a schedule that alone is singular finite, for ranking.
    """
    def value(chosen: list[int]) -> float:
        return float(score(problem, base + per_play[chosen].sum(axis=0), criterion, index))

    picks: list[int] = []
    for pool in (support, np.ones_like(support)):
        while np.any(fits := pool & (slots <= duration - slots[picks].sum() + 1e-9)):
            M = base + per_play[picks].sum(axis=0)
            gain = (score(problem, M + per_play, criterion, index) - score(problem, M, criterion, index)) / slots
            picks.append(int(np.argmax(np.where(fits, gain, -np.inf))))
    best = value(picks)
    for _ in range(4 * len(slots)):
        trials = [(value(picks[:i] + [j] + picks[i + 1:]), i, j) for i in range(len(picks)) for j in range(len(slots))
                  if j != picks[i] and slots[picks].sum() - slots[picks[i]] + slots[j] <= duration + 1e-9]
        if not trials or max(trials)[0] <= best + 1e-9:
            break
        best, i, j = max(trials)
        picks[i] = j
    return picks


def _scheduled(schedule: Sequence[tuple[float, str, Signal]], duration: float, name: str = "") -> Maneuver:
    channels: dict[str, list[tuple[float, Signal]]] = {}
    for start, channel, signal in schedule:
        channels.setdefault(channel, []).append((start, signal))
    return Maneuver(channels=channels, duration=duration, name=name)
