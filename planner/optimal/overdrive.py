"""More power within the same amplitude limits: a designed input scaled up and clipped at them.

A multisine designed for a relative peak factor of 1.1 carries a mean square of ``(A / 1.1)^2 / 2``,
0.41 ``A^2``; a signal that stays within ``|u| <= A`` can carry up to ``A^2`` (at ``+-A`` throughout).
Scaling the designed input by a gain ``g > 1`` and clipping it at ``A`` moves it towards that: the
power rises, the spectrum keeps the designed harmonics (clipping adds their intermodulation products,
which add information too). On the F-16 at 12 deg alpha (10 s, aileron 7 deg, rudder 10 deg) the
worst-bound multisine's worst relative bound on the linear model went from 19.6 % to 15.0 % at
``g = 1.6`` and 13.6 % at 3, and flown on JSBSim from 22.0 % to 15.4 % and 13.4 %: bounds that shrink
nearly as ``1 / sqrt(power)``. The gain is chosen on the linear model by the design's own criterion,
from the information of the clipped record simulated over its length (not Parseval's periodic form:
the clipped signal is no longer a sum of the designed sines), among the gains whose linear responses
keep the excursion limits and whose slopes keep the rate limits.

The gain does not drive the airframe out of the linear model's reach: on the F-16 at 25 deg alpha a
worst-bound design for CY: da flown at gains 1, 1.6, 2.5 and 4 had its bound on the terms of degree
one within 2 % of the linear prediction at every gain, and the peaks of beta and p within 8 %; the
flown bound (33 % down to 26 % as the gain rises) is 1.23-1.26 times the prediction at every gain,
the unknowns the linear model left out then (:func:`planner.compare.bound_losses`), not the gain; its
prediction now counts them (:func:`planner.optimal.problem.flown_information`).
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np

from maneuvers import Maneuver, Tabulated
from planner.optimal.allocation import score, target_index
from planner.optimal.problem import DesignProblem, flown_information
from sid.estimation.information import Information

GAINS = (1.0, 1.25, 1.6, 2.0, 2.5, 3.2, 4.0, 6.3, 10.0)
"""Gains tried (1: the design as it is). Beyond about 4 the input is nearly a square wave of the
designed one's zero crossings; on the F-16 at 12 deg the bounds gained 1.05x from 3 to 4. 6.3 and 10
take it the rest of the way to its limits: at 25 deg, where the worst-bound design keeps two or
three harmonics per channel, they lowered the linear worst bound of the best phase sets from 19.1 to
17.9 % (CY: da), and the flown ratio to Hall, Gupta and Tyler's baseline rose by about a tenth
(2.67x to 2.92x in one configuration of the loop, ``benchmarks/design_vs_baseline.py``)."""

HELD_GAIN = 4.0
"""The largest gain where a control law flies with a channel (the pitch hold on de): its closed loop
is linear only near the trim (:data:`planner.loop.COMMAND_STEP`), and a command at its limits
throughout drives it far from there. On the F-16 at 20 deg alpha (de 4 deg, 10 s) gains up to 10
left the longitudinal design 1.96x better than the loop's baseline on one model, up to 4 2.57x."""


@dataclasses.dataclass(frozen=True)
class Overdriven:
    """A designed input scaled by ``gain`` and clipped at the amplitude limits.

    Attributes
    ----------
    maneuver : the input flown (the design itself where ``gain`` is 1, else tabulated at the record's rate).
    gain : the factor applied before clipping (dimensionless; below 1 where the design as it is passes
        an excursion or rate limit, scaled down to it).
    crb : predicted Cramér-Rao bounds of the problem's parameters (their units), on the linear model.
    score : the criterion's score of that input on the linear model, flown from rest (larger is
        better; :func:`planner.optimal.allocation.score`).
    """

    maneuver: Maneuver
    gain: float
    crb: np.ndarray
    score: float


def overdrive(problem: DesignProblem, maneuver: Maneuver, criterion: str, targets: Sequence[str] | None = None,
              rate: Mapping[str, float] | None = None, gains: Sequence[float] = GAINS) -> Overdriven:
    """The gain of :data:`GAINS` whose clipped ``maneuver`` scores best for ``criterion`` (on
    ``targets``) on the problem's linear model, within its excursion limits and the channels'
    ``rate`` limits (rad/s), at most :data:`HELD_GAIN` where a control law flies with a channel.

    Where none keeps them, not even the design as it is, the gain is the largest below 1 that does:
    a multisine's excursion limits assume a response peak factor
    (:func:`planner.optimal.design_multisine`'s ``response_rpf``) that another phase set can pass. On
    the table aircraft's lateral case one phase set of a worst-bound design peaked at beta 0.0539 rad
    against a limit of 0.0524, and was flown so, where its information scored best."""
    if problem.feedback:
        gains = [g for g in gains if g <= HELD_GAIN]
    samples = maneuver.sample(1.0 / problem.dt)
    t = samples.t
    u = np.stack([getattr(samples, c) for c in problem.channels], axis=-1)
    limit = np.array([problem.amplitude[c] for c in problem.channels])
    clipped = np.clip(np.asarray(gains, dtype=float)[:, None, None] * u[None], -limit, limit)
    outputs, informations = flown_information(problem, clipped)
    keep = _limit_use(problem, outputs, clipped, rate) <= 1.0
    if not np.any(keep):
        # below 1 nothing clips, so the responses and slopes scale with the gain; the margin covers
        # the simulation's round-off
        at_one = _limit_use(problem, flown_information(problem, u[None])[0], u[None], rate)[0]
        gains = [(1.0 - 1e-9) / float(at_one)]
        clipped = gains[0] * u[None]
        outputs, informations = flown_information(problem, clipped)
        keep = np.ones(1, dtype=bool)
    index = target_index(problem, targets) if criterion != "D" else []
    scores = np.where(keep, score(problem, informations, criterion, index), -np.inf)
    best = int(np.argmax(scores))
    if gains[best] == 1.0:
        chosen = maneuver
    else:
        chosen = Maneuver(channels={c: [(0.0, Tabulated(t=tuple(t), u=tuple(clipped[best, :, j])))]
                                    for j, c in enumerate(problem.channels)},
                          duration=maneuver.duration, name=maneuver.name)
    return Overdriven(chosen, float(gains[best]), Information.from_matrix(informations[best], problem.parameters).crb,
                      float(scores[best]))


def _limit_use(problem: DesignProblem, outputs: np.ndarray, inputs: np.ndarray, rate: Mapping[str, float] | None) -> np.ndarray:
    """The largest use of an excursion or rate limit (1: at it) of each of the records ``inputs``
    ``(n, n_t, n_ch)``, whose linear responses are ``outputs``."""
    use = np.zeros(len(inputs))
    for output, bound in problem.excursion.items():
        use = np.maximum(use, np.max(np.abs(outputs[..., problem.linear.outputs.index(output)]), axis=-1) / bound)
    for j, channel in enumerate(problem.channels):
        if channel in (rate or {}):
            use = np.maximum(use, np.max(np.abs(np.diff(inputs[..., j], axis=-1)), axis=-1) / problem.dt / rate[channel])
    return use
