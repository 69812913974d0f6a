"""Amplitudes and places of a schedule of classical signals, refined on the linear model.

The rounding of :mod:`planner.optimal.classical` gives each signal a slot of its own, at the
largest amplitude its own response allows. Played together, responses still ringing when the next
signal starts add up, in information and in excursion. Here the signals' amplitudes (signed: a
doublet may start either way) are optimised under the amplitude and excursion limits, and their
starts moved on the pilot's grid, each move kept where it raises the criterion; the two in turn
until neither gains.

Both work on the unit responses of the placed signals: the information of amplitudes ``a`` is
``M(a) = M_prior + sum_ij a_i a_j C_ij`` with ``C_ij = sum_t S_i(t)^T R^-1 S_j(t)`` (the cross
terms are the overlap), and the excursions ``|sum_i a_i y_i(t)| <= L`` are linear in ``a``.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
from scipy.optimize import minimize

from maneuvers import Signal
from maneuvers.flyable import PilotRules
from planner.optimal.allocation import score
from planner.optimal.problem import DesignProblem

_GAIN = 1e-6  # relative improvement of the criterion below which a move is not worth making
_MOVES = (1, 2, 4, 8)  # grid steps a start is tried earlier and later by
_ROUNDS = 4


@dataclasses.dataclass(frozen=True)
class Placed:
    """A signal at unit amplitude on ``channel`` from ``start`` (s), with its largest |amplitude| (rad)."""

    start: float
    channel: str
    unit: Signal
    limit: float


def refine(problem: DesignProblem, placed: Sequence[Placed], amplitudes: np.ndarray, rules: PilotRules,
           criterion: str, index: list[int]) -> tuple[list[Placed], np.ndarray]:
    """The schedule with its amplitudes optimised and its starts moved (see the module docstring)."""
    placed = list(placed)
    amplitudes = np.asarray(amplitudes, dtype=float)
    Y, S = _responses(problem, placed)
    value = _value(problem, _information(problem, amplitudes, S), criterion, index)
    best = -np.inf
    for _ in range(_ROUNDS):
        # a schedule that leaves a parameter unseen has an infinite criterion, whose differences the
        # optimiser cannot take: only moves (a doublet started a little later than the other
        # channel's) can make it see them
        if np.isfinite(value):
            amplitudes = _amplitudes(problem, placed, amplitudes, Y, S, criterion, index)
            value = _value(problem, _information(problem, amplitudes, S), criterion, index)
        while (move := _best_move(problem, placed, amplitudes, Y, S, rules, criterion, index, value)) is not None:
            i, start, Yi, Si, scale, value = move
            placed[i] = dataclasses.replace(placed[i], start=start)
            Y[i], S[i] = Yi, Si
            amplitudes = amplitudes * scale
        if not _better(value, best):
            break
        best = value
    return placed, amplitudes


def _better(new: float, old: float) -> bool:
    """Whether criterion value ``new`` is worth a change from ``old`` (any finite value is, from ``-inf``)."""
    return bool(new > old) if np.isinf(old) else bool(new > old + _GAIN * max(abs(old), 1.0))


def _value(problem: DesignProblem, M: np.ndarray, criterion: str, index: list[int]) -> np.ndarray:
    """The criterion as a number to maximise on a log scale (scale-free, for the optimiser's tolerances)."""
    s = score(problem, M, criterion, index)
    return s if criterion == "D" else -np.log(np.maximum(-s, 1e-300))


def _responses(problem: DesignProblem, placed: Sequence[Placed]) -> tuple[np.ndarray, np.ndarray]:
    """Unit responses of the placed signals: excursion outputs ``(n, n_t, n_e)`` and sensitivities
    of the fitted outputs ``(n, n_t, n_out, q)``."""
    rate = 1.0 / problem.dt
    # the instants Maneuver.times gives, to the last bit: an edge on a sample flips with the rounding
    t = np.arange(max(math.ceil(problem.duration * rate * (1 - 1e-9)), 1)) / rate
    u = np.zeros((len(placed), len(t), len(problem.channels)))
    for j, p in enumerate(placed):
        u[j, :, problem.channels.index(p.channel)] = p.unit.sample(t - p.start)
    y, ds = problem.linear.simulate(u, problem.dt)
    return y[..., problem.excursion_index()], ds[..., : len(problem.outputs), :]


def _information(problem: DesignProblem, amplitudes: np.ndarray, S: np.ndarray) -> np.ndarray:
    """Information (prior included) of the unit sensitivities ``S`` (``(..., n, n_t, n_out, q)``) at ``amplitudes``."""
    total = np.einsum("...itop,i->...top", S, amplitudes)
    return problem.prior + np.einsum("...top,o,...toq->...pq", total, 1.0 / problem.variances, total)


def _excursion_rows(problem: DesignProblem, Y: np.ndarray) -> np.ndarray:
    """``G`` with ``|G a| <= 1`` the excursion limits: ``(n_t * n_e, n)``."""
    limits = np.array([problem.excursion[y] for y in problem.excursion])
    return (Y / limits).reshape(len(Y), -1).T


def _amplitudes(problem: DesignProblem, placed: Sequence[Placed], start: np.ndarray, Y: np.ndarray, S: np.ndarray,
                criterion: str, index: list[int]) -> np.ndarray:
    """Signed amplitudes maximising the criterion within the amplitude and excursion limits (SLSQP from ``start``)."""
    bound = np.array([p.limit for p in placed])
    G = _excursion_rows(problem, Y)
    C = np.einsum("itop,o,jtoq->ijpq", S, 1.0 / problem.variances, S)
    # SLSQP works on amplitudes relative to their limits, all near one
    C = C * np.outer(bound, bound)[:, :, None, None]
    G = G * bound

    def negative(x: np.ndarray) -> float:
        return -float(_value(problem, problem.prior + np.einsum("i,j,ijpq->pq", x, x, C), criterion, index))

    x0 = np.clip(start / bound, -1.0, 1.0)
    peak = np.max(np.abs(G @ x0), initial=0.0)
    x0 = x0 / max(peak, 1.0)
    constraints = [{"type": "ineq", "fun": lambda x: 1.0 - G @ x, "jac": lambda x: -G},
                   {"type": "ineq", "fun": lambda x: 1.0 + G @ x, "jac": lambda x: G}] if G.size else []
    result = minimize(negative, x0, method="SLSQP", bounds=[(-1.0, 1.0)] * len(x0), constraints=constraints,
                      options={"maxiter": 200, "ftol": 1e-9})
    x = np.clip(result.x, -1.0, 1.0)
    peak = np.max(np.abs(G @ x), initial=0.0)
    x = x / max(peak, 1.0)  # SLSQP's constraints hold to its tolerance; the limits hold exactly
    return x * bound if negative(x) <= negative(x0) else x0 * bound


def _best_move(problem: DesignProblem, placed: Sequence[Placed], amplitudes: np.ndarray, Y: np.ndarray,
               S: np.ndarray, rules: PilotRules, criterion: str, index: list[int], value: float):
    """The start move (signal, new start) that raises the criterion most, with the unit responses of
    the moved signal, the scale the amplitudes need to keep the excursions, and the new value; or None."""
    trials = [(i, start) for i, p in enumerate(placed) for step in _MOVES for sign in (-1, 1)
              if _free(placed, i, start := rules.snap(p.start + sign * step * rules.grid_s), problem.duration)]
    if not trials:
        return None
    Yt, St = _responses(problem, [dataclasses.replace(placed[i], start=s) for i, s in trials])
    moved = np.array([i for i, _ in trials])
    # each trial replaces its signal's unit responses by the moved ones
    Yall = np.repeat(Y[None], len(trials), axis=0)
    Sall = np.repeat(S[None], len(trials), axis=0)
    Yall[np.arange(len(trials)), moved], Sall[np.arange(len(trials)), moved] = Yt, St
    peaks = np.max(np.abs(np.einsum("kite,i->kte", Yall, amplitudes) / np.array(list(problem.excursion.values()))),
                   axis=(1, 2), initial=0.0) if problem.excursion else np.zeros(len(trials))
    scale = 1.0 / np.maximum(peaks, 1.0)
    values = _value(problem, _information(problem, amplitudes, Sall * scale[:, None, None, None, None]), criterion, index)
    k = int(np.argmax(values))
    if not _better(values[k], value):
        return None
    return moved[k], trials[k][1], Yt[k], St[k], scale[k], float(values[k])


def _free(placed: Sequence[Placed], i: int, start: float, duration: float) -> bool:
    """Whether signal ``i`` fits the maneuver from ``start`` without overlapping another signal on its channel."""
    end = start + placed[i].unit.duration
    if start < 0.0 or end > duration * (1.0 + 1e-9):
        return False
    return all(end <= q.start + 1e-9 or start >= q.start + q.unit.duration - 1e-9
               for j, q in enumerate(placed) if j != i and q.channel == placed[i].channel)
