"""The inputs the design loop flies: a request (:class:`InputRequest`: the design problem, the band,
the criterion) answered by an input designer (:data:`InputDesigner`) with a maneuver and its
predicted bounds (:class:`DesignedInput`). Two designers: the optimised multisine
(:func:`multisine_input`) and the classical sequence a pilot flies (:func:`classical_input`).
"""
from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor

from maneuvers import Maneuver
from planner.optimal import ASSIGNMENTS, GAINS, DesignProblem, design_classical, design_multisine, overdrive
from planner.parallel import spread


@dataclasses.dataclass(frozen=True)
class InputRequest:
    """What the loop asks of an input designer.

    Attributes
    ----------
    problem : the design problem: model at its prior, trim, channels, amplitude and excursion
        limits, the duration (s) and the sample interval.
    band_hz : the band of the modes to excite, Hz.
    criterion : ``"D"`` or ``"worst"`` (:data:`planner.optimal.CRITERIA`).
    targets : the parameters whose worst relative bound ``"worst"`` minimises (None: all of the problem's).
    index : the iteration the input is for (names and phase seeds follow it).
    seed : the experiment's seed plus ``index``: deterministic inputs.
    modes : the linear model's modes (:func:`planner.linear.modes`), whose periods size classical inputs.
    rate : channel -> largest surface rate, rad/s (``[limits]``; none: unlimited).
    pool : processes a designer may spread independent candidates over (:func:`planner.parallel.spread`;
        None: all in this process); the answer is the same either way, bit for bit.
    """

    problem: DesignProblem
    band_hz: tuple[float, float]
    criterion: str
    targets: tuple[str, ...] | None
    index: int
    seed: int
    modes: Sequence = ()
    rate: Mapping[str, float] = dataclasses.field(default_factory=dict)
    pool: Executor | None = dataclasses.field(default=None, compare=False, repr=False)


@dataclasses.dataclass(frozen=True)
class DesignedInput:
    """An input designer's answer.

    Attributes
    ----------
    maneuver : the input, deviations from trim (rad), ``problem.duration`` long.
    predicted : parameter -> relative bound predicted on the linear model.
    binding : the limits at their bound (``amplitude da``, ``excursion beta``).
    description : what was designed, for the iteration's line (``"worst-bound multisine over 0.1-1 Hz"``).
    """

    maneuver: Maneuver
    predicted: Mapping[str, float]
    binding: tuple[str, ...]
    description: str


InputDesigner = Callable[[InputRequest], DesignedInput]
"""Designs one input for a request; the loop's objectives are the same whatever the form."""


PHASE_DRAWS = 8
"""Phase sets tried per harmonic assignment of a designed multisine. The phases that keep the peak
factor low also set the transient from rest, which the allocation (periodic steady state) does not
see, and the power that overdriving gains: on the F-16 at 25 deg alpha eight draws of each
assignment's worst-bound design scored 16.9-23.6 % on CY: da, flown from rest on the linear model,
and the flights ranked as the linear model did (16.1-24.4 % flown, the best first). With the best
of them, overdriven up to gain 10 (:data:`planner.optimal.GAINS`), the benchmark's ratio to Hall,
Gupta and Tyler's baseline rose from 2.52x to 2.87x at 25 deg (``benchmarks/design_vs_baseline.py``)."""


D_GAIN = 4.0
"""The largest overdrive gain of a D-optimal multisine (see :func:`multisine_input`)."""


def multisine_input(request: InputRequest) -> DesignedInput:
    """The optimised multisine of :func:`planner.optimal.design_multisine`, overdriven into its
    amplitude limits where that scores better (:func:`planner.optimal.overdrive`). A worst-bound design
    is made for each harmonic assignment (:data:`planner.optimal.ASSIGNMENTS`) and :data:`PHASE_DRAWS`
    phase sets, overdriven up to :data:`planner.optimal.GAINS`' largest, and the one whose record from
    rest scores best on the linear model is flown. A D-optimal design (the loop's opening flight, whose
    structure determination sets the terms the others are designed for) stays one phase set of the
    interleaved assignment with gains up to :data:`D_GAIN`. Searched too, it took the F-16's ratio to
    Hall, Gupta and Tyler's baseline to 4.15x at 17.5 deg and 3.03x at 25 deg
    (``benchmarks/design_vs_baseline.py``), but on the table aircraft its flight selected CY: rhat,
    which the ``time`` objective's shorter candidates then missed on the model of every flight (no
    maneuver shorter than 8 s met the targets, 5.7 s otherwise), and a campaign's flights no longer
    showed the global model Cn: beta's curve in alpha (``tests/planner/test_campaign.py``)."""
    problem = request.problem
    worst = request.criterion == "worst"
    gains = GAINS if worst else tuple(g for g in GAINS if g <= D_GAIN)
    seeds = [request.seed * PHASE_DRAWS + draw for draw in range(PHASE_DRAWS)] if worst else [request.seed]
    assignments = ASSIGNMENTS if worst else ("interleave",)
    # each assignment's candidates apart (in the pool's processes where there is one: they are most of
    # a worst-bound iteration's time), the first best of each, then the first best of those: the
    # candidate the single list of them all gave
    tasks = [(problem, request.band_hz, request.criterion, request.targets, a, seeds, request.index, request.rate, gains)
             for a in assignments]
    driven, binding = max(spread(request.pool, _best_of_assignment, tasks), key=lambda c: c[0].score)
    form = ("multisine" if driven.gain == 1.0 else f"multisine, scaled x{driven.gain:.3g} to the limits" if driven.gain < 1.0
            else f"multisine, overdriven x{driven.gain:g} and clipped at the limits")
    return _designed(request, problem.parameters, driven.crb, binding, driven.maneuver, form)


def _best_of_assignment(problem, band_hz, criterion, targets, assignment, seeds, index, rate, gains):
    """The best overdriven phase set of ``assignment``'s design (:func:`multisine_input`) and the
    design's binding limits."""
    optimal = design_multisine(problem, band_hz, criterion=criterion, targets=targets, assignment=assignment)
    candidates = [overdrive(problem, optimal.maneuver(seed=seed, name=f"optimal multisine {index}"), criterion,
                            targets, rate, gains) for seed in seeds]
    return max(candidates, key=lambda c: c.score), optimal.binding


def classical_input(rules, rate: Mapping[str, float] | None = None) -> InputDesigner:
    """A designer of the classical sequences of :func:`planner.optimal.design_classical` that keep
    the pilot's ``rules`` (:class:`planner.optimal.classical.PilotRules`, None: none) and the
    channels' ``rate`` limits (rad/s)."""

    def designer(request: InputRequest) -> DesignedInput:
        optimal = design_classical(request.problem, request.band_hz, modes=request.modes, criterion=request.criterion,
                                   targets=request.targets, rules=rules, rate=rate)
        return _designed(request, optimal.parameters, optimal.crb, optimal.binding,
                         optimal.maneuver(name=f"optimal classical inputs {request.index}"),
                         f"classical sequence ({optimal.layout})")

    return designer


def _designed(request: InputRequest, parameters: Sequence[str], crb, binding: tuple[str, ...], maneuver: Maneuver,
              form: str) -> DesignedInput:
    """The answer for ``maneuver``, its predicted bounds ``crb`` of ``parameters`` made relative to the
    prior's values."""
    predicted = {n: float(c / abs(v)) for n, c, v in zip(parameters, crb, request.problem.values) if v != 0.0}
    return DesignedInput(maneuver, predicted, binding, _description(request, form))


def _description(request: InputRequest, form: str) -> str:
    band = request.band_hz
    kind = "D-optimal" if request.criterion == "D" else "worst-bound"
    return f"{kind} {form} over {band[0]:.2f}-{band[1]:.2f} Hz"
