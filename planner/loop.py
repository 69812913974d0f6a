"""The iterative input design of Hall, Gupta and Tyler: design on a simple model, verify on the complex one, refine.

1. A baseline of doublets (one per channel, in sequence) is flown on the truth; structure
   determination and maximum likelihood on that record give the identification model's structure
   and prior values.
2. Each iteration linearises the identification model at those values about the trim (python-
   control, with the pitch hold's feedback where it flies), takes the band of its modes, and asks an
   input designer (:data:`planner.inputs.InputDesigner`: the optimised multisine by default; with ``[design] inputs =
   "classical"`` a schedule of pulses, doublets, multisteps and sines a pilot can fly) for an input of a
   given duration under the limits. The input flies on the nonlinear truth with the sensors' noise;
   its bounds are recomputed there and the estimate becomes the next prior (re-linearising about
   the region flown). Where the nonlinear flight overshoots an excursion limit the amplitudes are
   scaled down.
3. The objective (``[design] objective``) decides what is asked and when to stop:

   - ``targets``: D-optimal first, then the worst relative bound of the parameters that miss their
     targets, until every target is met or the budget is spent;
   - ``bounds``: the flights of ``targets``, then the worst relative bound of every parameter,
     refined past the targets until :data:`PATIENCE` iterations no longer lower it by :data:`IMPROVEMENT`;
   - ``time``: the targets met at the longest duration, then a search for the shortest duration
     that still meets them, each candidate designed for the worst bound and verified on the truth.

   A trade table (duration against the worst bound flown, :func:`trade_table`) comes with every
   plan: the search's candidates and a worst-bound design of the full duration for ``time``, and
   otherwise (or where ``time`` found no maneuver that meets the targets) worst-bound designs of
   :data:`TRADE_FRACTIONS` of the duration. Its bounds are taken on one model, as the ranking's.
   The plan ends with the best admissible flight for the objective and, when a target is out of
   reach, the parameters that miss and the limits that bind. Flights are ranked (and ``bounds``
   stops) on one model holding every term their structures selected (:meth:`planner.loop._Session.rank`): each
   on its own terms, a flight that selects fewer looks tighter; for the same reason a term one
   flight's record cannot separate, held out of its fit there, counts at an infinite bound. The
   plan's verdict (``met``) is taken on the same model as its trade-table row, so that it never
   contradicts the ranking. A flight is judged there on the targets; a term only other flights
   selected, which neither the model file declares nor a target covers, is estimated in its fit (so
   it counts in the targeted bounds) but not held to the rule for a term without a target
   (:meth:`planner.loop._Session.excused`); the plan names each such term it leaves unidentified and the flight
   that identifies it.

The objectives never look inside a designer: the multisine and the classical sequence are two
:data:`planner.inputs.InputDesigner`, and another form of input plugs in as a third.
"""
from __future__ import annotations

import concurrent.futures
import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from maneuvers import Doublet, Maneuver
from planner.config import Experiment
from planner.compare import SharedFit, common_values, fit_on_model, shared_model, worst_relative
from planner.evaluate import Evaluation, evaluate, is_constant
from planner.linear import excitation_band, linearise_model, modes
from planner.optimal import DesignProblem, Reach, reach
from planner.inputs import InputDesigner, InputRequest, classical_input, multisine_input
from planner.parallel import design_pool, monte_carlo, spread
from planner.plan import Iteration, Plan
from planner.verdict import chosen, judge, on_one_model, trade_table, verdict
from sid.flight.condition import TrimPoint
from sid.model.spec import ModelSpec
from sid.model.terms import AeroEffect
from sid.errors import ConfigError, EstimationError
from sid.truth import make_truth
from sid.truth.base import TruthSimulator

BASELINE_AMPLITUDE = 0.5
"""Baseline doublets use this fraction of each channel's amplitude limit."""

IMPROVEMENT = 0.03
"""Objective ``bounds``: an iteration that lowers the best worst relative bound by less than this
share has not improved it."""

PATIENCE = 2
"""Objective ``bounds``: iterations in a row without improvement that end the refinement. One is
too few: structure determination on a new flight may admit a candidate term with a wide bound,
which the next design, with that term in its prior, then narrows (the F-16 at 17.5 deg: Cn: da)."""

TRADE_FRACTIONS = (0.5, 0.75)
"""Objectives ``targets`` and ``bounds`` (and ``time`` without a search): the trade table's shorter durations, as fractions of the
plan's duration, each designed once from the plan's estimate and flown."""

BAND_ABOVE = 4.0
"""The band's upper edge over the fastest mode's frequency: the convex allocation puts the power
where the information is, so more harmonics can only help the linear design. Twice the fastest mode
left the F-16's Cl: rhat at 7.9 % (10 s, 17.5 deg alpha); four times gave 4.6 %."""

MIN_HARMONICS = 3
"""Harmonics per channel the excitation band must hold at any duration (see :meth:`planner.loop._Session.fly`)."""

SEARCH_STEPS = 4
"""Objective ``time``: candidate durations flown after the longest one."""

SEARCH_CRITERIA = ("worst", "D")
"""Objective ``time``: the designs tried at a candidate duration, in turn. A short maneuver's bounds
scatter with the design (its few harmonics, their phases, the structure its flight admits): on the
F-16 at 25 deg and 8 s the D-optimal design met the targets, the worst-bound one missed them."""

SEARCH_TOLERANCE = 0.1
"""Objective ``time``: the search stops when the shortest duration that meets the targets is within
this share of the longest that does not."""


COMMAND_MARGIN = 0.9
"""Where a control law flies with a channel (the pitch hold on de), the user's amplitude limit is
the deflection flown, command plus feedback, which the loop fights: on the F-16 at 20 deg the
elevator flew a fifth of its limit with the command at it. After each flight the command's limit
is rescaled so that the same design would fly this share of the deflection's limit."""

COMMAND_STEP = 2.0
"""Largest factor by which one flight rescales a command's limit (the closed loop is linear only
near the trim)."""


def peak_excursions(evaluation: Evaluation, trim: TrimPoint, channels) -> dict[str, float]:
    """Largest |channel - trim value| of the flown record, for the channels with an excursion limit."""
    return record_excursions([evaluation.record], trim, channels)


def record_excursions(records, trim: TrimPoint, channels) -> dict[str, float]:
    """Largest |channel - trim value| over ``records`` (flight records from ``trim``), for the
    channels with an excursion limit."""
    return {c: max(float(np.max(np.abs(r[c] - trim.state.get(c, 0.0)))) for r in records)
            for c in channels if c in records[0]}


def baseline(experiment: Experiment) -> Maneuver:
    """Doublets on each allowed channel in sequence, filling the duration, at half the amplitude limit."""
    limits = experiment.limits
    channels = limits.channels
    slot = limits.duration / len(channels)
    width = min(1.0, slot / 3.0)
    return Maneuver(
        channels={c: [(i * slot + 0.5, Doublet(amplitude=BASELINE_AMPLITUDE * limits.amplitude[c], dt=width))]
                  for i, c in enumerate(channels)},
        duration=limits.duration, name="baseline doublets",
    )


@dataclasses.dataclass
class _Session:
    """One design run's truth, trim and flights so far: what every objective works with."""

    experiment: Experiment
    truth: TruthSimulator
    trim: TrimPoint
    designer: InputDesigner
    say: Callable[[str], None]
    feedback: Mapping[str, Mapping[str, float]]
    iterations: list[Iteration] = dataclasses.field(default_factory=list)
    scale: float = 1.0  # of the amplitude limits, after the nonlinear flights' overshoots
    bindings: dict[int, tuple[str, ...]] = dataclasses.field(default_factory=dict)  # iteration -> limits at their bound
    command: dict[str, float] = dataclasses.field(default_factory=dict)  # see :data:`COMMAND_MARGIN`
    refits: dict[tuple, SharedFit | None] = dataclasses.field(default_factory=dict)  # (index, model) -> fit on it
    shared: dict[int, Evaluation] = dataclasses.field(default_factory=dict)  # index -> its fit in the latest ranking
    held_of: dict[int, Mapping[str, float | None]] = dataclasses.field(default_factory=dict)  # index -> held in it
    values: dict[str, float] = dataclasses.field(default_factory=dict)  # what the latest ranking's bounds are relative to
    held: set[tuple[int, str]] = dataclasses.field(default_factory=set)  # (index, parameter) held out of a fit, said once
    pool: concurrent.futures.Executor | None = None  # spreads independent fits and designs (:func:`planner.parallel.spread`)

    def rank(self, iterations: Sequence[Iteration], objective: str) -> dict[int, tuple]:
        """Iteration index -> what ranks it among ``iterations`` (smallest first) on one model
        (:meth:`on_one_model`). ``bounds`` ranks by the worst relative bound of the first-order
        terms; the other objectives by whether every target is met on that model, then by the worst
        relative bound over its target. A term a flight cannot separate, held out of its fit
        (:func:`_fit_or_none`), counts at an infinite bound (its target missed): on the terms it does
        estimate such a flight would look tighter than one that estimates them all. Flights tied
        there follow by the worst bound on the terms they estimate."""
        worst = self.on_one_model(iterations, over_target=objective != "bounds")
        rest = self.on_one_model(iterations, over_target=objective != "bounds", held=False)
        return {i: (rel, rest[i][1]) if objective == "bounds" else (rel > 1.0, rel, rest[i][1])
                for i, (_, rel) in worst.items()}

    def on_one_model(self, iterations: Sequence[Iteration], *, over_target: bool = False,
                     held: bool = True) -> dict[int, tuple[str, float]]:
        """Iteration index -> (parameter, relative bound) of the worst relative bound (over its target
        with ``over_target``) of each of ``iterations`` on one model, every term any of their structures
        selected, each bound relative to one value per parameter (:mod:`planner.compare`); ``("", inf)``
        for a flight that cannot fit that model. On its own structure a flight that selects fewer terms
        looks tighter: on the F-16 at 12 deg the opening half-amplitude doublets, which leave out
        CY: rhat, ranked first, though CY: phat's bound was 4 times its target on the model with CY: rhat.
        A term carried from another flight that this one's record cannot separate is held out of its
        fit alone (:func:`_fit_or_none`), rather than failing the design, and counts at an infinite bound
        (with ``held``; without it, the worst of the terms the flight estimates)."""
        model = shared_model([it.evaluation for it in iterations])
        terms = tuple((c, coef.terms) for c, coef in model.coefficients.items())
        new = [it for it in iterations if (it.index, terms) not in self.refits]
        jobs = [(it.maneuver, it.evaluation.record, self.trim, self.experiment, model) for it in new]
        for it, fit in zip(new, spread(self.pool, _fit_or_none, jobs)):
            self.refits[it.index, terms] = self._held_said(it, fit)
        fits = {it.index: self.refits[it.index, terms] for it in iterations}
        self.shared.update({i: f.evaluation for i, f in fits.items() if f is not None})
        self.held_of.update({i: f.held for i, f in fits.items() if f is not None})
        fitted = [f.evaluation for f in fits.values() if f is not None]
        values = common_values(fitted)[0] if fitted else {}
        self.values = values
        flown = {it.index: it for it in iterations}
        return {i: ("", float("inf")) if f is None else worst_relative(
                    f.evaluation, values, over_target=over_target, held=f.held if held else None,
                    excused=self.excused(flown[i], f.evaluation) if over_target else ())
                for i, f in fits.items()}

    def excused(self, iteration: Iteration, fit: Evaluation) -> frozenset[str]:
        """The parameters of ``fit`` (``iteration``'s record on the model of every flight) that its
        verdict on the targets leaves out: terms another flight's structure selected that neither the
        model file declares nor ``iteration``'s own structure selected, and that no target covers.

        The targets are the user's: a target named, or a blanket one over every first-order term
        selected. :data:`planner.evaluate.IDENTIFIABLE_REL` is the project's rule for a term without
        one, which says whether a term a structure selected is identified. A term this flight's
        structure left out is one its identification would not report, so that rule has nothing to
        judge on it. It stays estimated in the fit, so that its uncertainty and its correlation with
        the targeted terms count in their bounds: a flight that selects fewer terms does not look
        tighter on the targets for it (:meth:`on_one_model`). Judged at that rule instead, the term one
        flight found held every other one to it: on the table aircraft (tests/planner/test_objectives.py)
        the truth's CY: rhat (0.5), which one 8 s flight selected, was at 53 % on the 5.66 s candidate
        that met every one of the user's targets, and at 65 % where the experiment allowed 12 s; the
        ``time`` search kept the 8 s flight, and with 12 s met nothing. Judged so, it flew 5.66 s, and
        5.19 s since the search judges on the model of every flight and the solver retries an
        inaccurate program (measured 2026-12-21). The plan names each term so left out and the flight
        that identifies it (:class:`planner.plan.WeakTerm`). A term held out of the fit (:func:`_fit_or_none`) is not among its
        parameters and is never excused: a flight that cannot estimate it at all counts it at an
        infinite bound.
        """
        declared = set(self.experiment.model.parameter_names)
        return frozenset(n for n, b in fit.parameters.items()
                         if b.target is None and n not in declared and n not in iteration.evaluation.parameters)

    def _held_said(self, iteration: Iteration, fit: SharedFit | None) -> SharedFit | None:
        """``iteration``'s fit on the model of every flight (:func:`_fit_or_none`), and a line says
        which carried terms it holds out. The flights that separate such a term still estimate it and
        the model of every flight keeps it."""
        if fit is None:
            return None
        names = list(fit.held)
        if any((iteration.index, n) not in self.held for n in names):  # each new model of every flight refits it
            self.held.update((iteration.index, n) for n in names)
            them = "it" if len(names) == 1 else "them"
            self.say(f"iteration {iteration.index}: {', '.join(names)} held out of its fit on the model of every flight "
                     f"(its record cannot tell {them} from the other terms; the flights that can estimate {them})")
        return fit

    def model_of(self, iteration: Iteration) -> Evaluation:
        """The model the next design starts from after ``iteration``: its fit in the latest ranking,
        which holds every term the flights ranked with it selected, so that the design aims at a term
        another flight found (on the F-16 at 12 deg the baseline's structure lacks CY: da, which a
        designed flight then selects with a wide bound); its own fit before any ranking."""
        return self.shared.get(iteration.index, iteration.evaluation)

    def fly(self, prior: Iteration, duration: float, criterion: str, targets: tuple[str, ...] | None,
            why: str = "") -> Iteration | None:
        """Design an input of ``duration`` s on the estimate of :meth:`model_of` ``prior``, fly it,
        append and return the iteration; None (and a line) where no input of that duration can be designed."""
        experiment, limits, index = self.experiment, self.experiment.limits, len(self.iterations)
        model = self.model_of(prior)
        try:
            problem = design_problem(experiment, model, duration, self.truth, self.trim, self.feedback,
                                     {c: self.scale * self.command.get(c, 1.0) * a for c, a in limits.amplitude.items()})
            spec, theta = problem.spec, problem.theta
            sys = linearise_model(spec, theta, self.truth.aircraft, self.trim, inputs=limits.channels)
            found = modes(sys, self.trim.state["V"])
            low, high = excitation_band(found, limits.channels, above=BAND_ABOVE)
            # A short maneuver's harmonics of 1/duration are sparse in the modes' band: widen it
            # upwards until each channel can have MIN_HARMONICS of them, or the parameters cannot separate.
            band = (low, max(high, (MIN_HARMONICS * len(limits.channels) + 0.5) / duration))
            chosen = tuple(t for t in targets if t in problem.parameters) if targets else None
            designed = self.designer(InputRequest(problem, band, criterion, chosen or None, index, experiment.seed + index,
                                                  found, dict(limits.rate), self.pool))
        except ConfigError as err:
            self.say(f"no input of {duration:.2f} s: {err}")
            return None
        current = evaluate(designed.maneuver, experiment, truth=self.truth, trim=self.trim)
        peaks, peak_limits = self.peaks(current)
        over = {c: peaks[c] / peak_limits[c] for c in peaks if peaks[c] > peak_limits[c]}
        change = (designed.description + (f" for {', '.join(chosen)}" if chosen and criterion == "worst" else "")
                  + f", {duration:.2f} s, prior from iteration {prior.index}"
                  + (" on every term flown" if model is not prior.evaluation else "") + why)
        for channel in self.feedback:
            flown = peaks[channel] / peak_limits[channel]
            if flown > 0.0:
                self.command[channel] = self.command.get(channel, 1.0) * min(COMMAND_STEP, COMMAND_MARGIN / flown)
                change += f"; {channel} flew {100 * flown:.0f} % of its limit, command {100 * self.command[channel]:.0f} % next"
        excursions = {c: r for c, r in over.items() if c not in self.feedback}
        if excursions:
            worst_channel = max(excursions, key=excursions.get)
            self.scale /= over[worst_channel]
            change += (f"; the nonlinear flight overshot the {worst_channel} limit by {100 * (over[worst_channel] - 1):.0f} %,"
                       f" amplitudes scaled to {100 * self.scale:.0f} % next")
        iteration = Iteration(index, designed.maneuver, current, change, dict(designed.predicted))
        self.iterations.append(iteration)
        self.bindings[index] = designed.binding
        self.say(_line(iteration))
        return iteration

    def peaks(self, evaluation: Evaluation) -> tuple[dict[str, float], dict[str, float]]:
        """Flown peaks and their limits: the excursions, and the deflections of the channels a
        control law adds to (the design bounds only the command; the feedback flies on top of it)."""
        limits = dict(self.experiment.limits.excursion)
        peaks = peak_excursions(evaluation, self.trim, limits)
        for channel in self.feedback:
            limits[channel] = self.experiment.limits.amplitude[channel]
            peaks[channel] = float(np.max(np.abs(evaluation.record[channel] - self.trim.controls[channel])))
        return peaks, limits

    def admissible(self, iteration: Iteration) -> bool:
        peaks, limits = self.peaks(iteration.evaluation)
        return all(peaks[c] <= limits[c] for c in peaks)


def _fit_or_none(maneuver: Maneuver, record, trim: TrimPoint, experiment: Experiment, model: ModelSpec) -> SharedFit | None:
    """``maneuver``'s flown ``record`` fitted on ``model`` (:meth:`_Session.on_one_model`), less the
    carried terms it cannot separate (:func:`planner.compare.fit_on_model`); None where it cannot be
    fitted: the flight cannot fit the richer model, and ranks last."""
    try:
        return fit_on_model(maneuver, record, trim, experiment, model)
    except EstimationError:
        return None


def design_problem(experiment: Experiment, model: Evaluation, duration: float, truth: TruthSimulator, trim: TrimPoint,
                   feedback: Mapping[str, Mapping[str, float]], amplitude: Mapping[str, float] | None = None) -> DesignProblem:
    """The problem of designing an input of ``duration`` s on ``model``'s structure and estimate at
    ``trim``, within the experiment's limits (``amplitude``, rad, in place of its amplitude limits),
    with the control law ``feedback`` (:func:`pitch_hold_feedback`) flying beside it."""
    limits, spec = experiment.limits, model.structure.spec
    return DesignProblem(
        spec=spec, theta=model.estimate.values[: len(spec.parameter_names)], aircraft=truth.aircraft, trim=trim,
        channels=limits.channels, amplitude=dict(limits.amplitude if amplitude is None else amplitude),
        duration=duration, dt=1.0 / experiment.rate_hz, noise=experiment.sensors.noise,
        excursion=dict(limits.excursion), feedback=feedback, added=alpha_powers(experiment.model, spec))


def alpha_powers(offered: ModelSpec, spec: ModelSpec) -> tuple[AeroEffect, ...]:
    """The powers of alpha among ``offered``'s candidates (the model file's) that ``spec`` lacks: the
    terms the structure determination on a flight can add that the design still counts. A flight
    with a slow excursion of alpha (the pitch hold's) selects them: on the F-16 at 20 deg alpha the
    designed flight's structure gained CX: alpha^2, CZ: alpha^3, Cm: alpha^2 and alpha^5, which its
    design's model, from flights that had selected none, lacked; they correlate with the terms of
    degree one, whose flown bounds were 5.7 (Cm: alpha) and 3.2 times (CZ: alpha) the prediction on
    that model with its own unknowns counted; with the pool's powers too, 0.90 and 1.35 times for the
    same input. Counting every candidate of the pool instead overshot (CX: alpha flew at 0.57 times
    the prediction, the median of the terms of degree one 0.77 against 0.90)."""
    return tuple(AeroEffect(c, t) for c, coef in offered.coefficients.items() if c in spec.coefficients
                 for t in coef.candidates if set(t.variables) == {"alpha"} and t not in spec.coefficients[c].terms)


def reach_of(experiment: Experiment, model: Evaluation, duration: float, truth: TruthSimulator, trim: TrimPoint) -> Reach:
    """The smallest worst relative bound that any input of ``duration`` s within the experiment's
    limits can give on ``model``'s structure, linearised at its estimate (:func:`planner.optimal.reach`)."""
    return reach(design_problem(experiment, model, duration, truth, trim, pitch_hold_feedback(experiment, truth, trim)))


def design(
    experiment: Experiment,
    *,
    progress: Callable[[str], None] | None = None,
    monte_carlo_draws: int | None = None,
    scheduler: str | None = None,
    designer: InputDesigner | None = None,
    workers: int = 1,
) -> Plan:
    """Run the loop of the module docstring on ``experiment``; returns every iteration and the plan.

    ``designer`` designs each input (default: :func:`planner.inputs.multisine_input`, or :func:`planner.inputs.classical_input` with
    ``[design] inputs = "classical"``); ``progress`` receives a line
    per iteration and the Monte Carlo's progress. ``workers``: local processes the loop spreads its
    independent fits and candidate designs over (:func:`planner.parallel.design_pool`; 1: none, the
    default of a library call; ``sidplan design`` takes one per core); the plan is the same whatever
    their number, bit for bit. A worst-bound
    multisine's two harmonic assignments and the refits of the flights on each new model of every
    flight are most of a design's time (on the F-16 at 25 deg, 8 iterations: the candidates' phases,
    overdrive and allocation 15 s and the refits 9 s of 27 s in one process, profiled once with
    cProfile on 2026-12-21; a run's own split is in its ``timings.json``).
    """
    if experiment.limits is None:
        raise ConfigError(f"{experiment.source}: design needs a [limits] table (duration and the channels it may use)")
    say = progress or (lambda line: None)
    timings: dict[str, float] = {}
    clock = time.perf_counter()
    truth: TruthSimulator = make_truth(experiment.truth, pitch_hold=experiment.pitch_hold)
    trim = truth.trim(experiment.condition)
    if designer is None:
        designer = (classical_input(experiment.pilot_rules, experiment.limits.rate) if experiment.inputs == "classical"
                    else multisine_input)
    timings["trim"] = time.perf_counter() - clock
    clock = time.perf_counter()
    # the pool closes before the Monte Carlo, which starts its own (or runs on Dask)
    with design_pool(workers) as pool:
        session = _Session(experiment, truth, trim, designer, say, pitch_hold_feedback(experiment, truth, trim),
                           pool=pool)
        first = baseline(experiment)
        session.iterations.append(Iteration(0, first, evaluate(first, experiment, truth=truth, trim=trim),
                                            "baseline: a doublet per channel at half its amplitude limit"))
        say(_line(session.iterations[-1]))
        timings["baseline"] = time.perf_counter() - clock

        clock = time.perf_counter()
        objective = experiment.objective
        best = _refine(session, session.iterations[0], experiment.limits.duration, objective)
        searched = objective == "time" and session.admissible(best) and not session.rank(
            [it for it in session.iterations if session.admissible(it)], objective)[best.index][0]
        if searched:
            # the search's candidates are the table's shorter rows; its longest is the first flight that met
            # the targets, designed to meet them, not for the smallest worst bound (on the table aircraft a
            # 4 s candidate had a smaller one than the 8 s D-optimal flight, leaving the table one row). The
            # flight for that is flown first, so that the search judges its candidates on its terms too.
            session.fly(best, experiment.limits.duration, "worst", None, " (trade table)")
            best = _shortest(session, best)
        timings["design iterations"] = time.perf_counter() - clock
        clock = time.perf_counter()
        if not searched:
            for fraction in TRADE_FRACTIONS:
                session.fly(best, fraction * best.evaluation.duration, "worst", None, " (trade table)")
        flights = on_one_model(session)
        best = chosen(session, best, flights, objective)
        trade = trade_table(flights)
        timings["trade table"] = time.perf_counter() - clock
        judged = judge(session, best, flights)
        met, message = verdict(best, session.bindings.get(best.index, ()), objective, judged)
        plan = Plan(experiment, session.iterations, best.index, met, message, None, timings, objective, trade, flights,
                    judged.weak if judged is not None else ())
    draws = experiment.monte_carlo if monte_carlo_draws is None else monte_carlo_draws
    if draws > 0:
        clock = time.perf_counter()
        say(f"Monte Carlo: {draws} noise draws of the plan")
        mc = monte_carlo(experiment, best.evaluation, draws, truth=truth, scheduler=scheduler, progress=say)
        plan = dataclasses.replace(plan, monte_carlo=mc)
        timings["monte carlo"] = time.perf_counter() - clock
    return plan


def _refine(session: _Session, start: Iteration, duration: float, objective: str) -> Iteration:
    """Iterations at ``duration`` from ``start``'s estimate until the objective's stop; the best admissible one.

    ``targets`` and ``time`` stop when every target is met on the model of every term flown
    (:meth:`planner.loop._Session.rank`); ``bounds`` keeps going until, with no target missed on the prior,
    :data:`PATIENCE` iterations in a row have not lowered the best worst relative bound by
    :data:`IMPROVEMENT`. Both stop at the iteration budget.

    The next design aims at every term of the prior's fit on the model of every flight short of its
    target (or of :data:`planner.evaluate.IDENTIFIABLE_REL`), a term the verdict excuses
    (:meth:`_Session.excused`) among them, and that is meant. Excused is the verdict's word, not the
    data's: a flight's structure selected the term, so it may be real (the table aircraft's CY: rhat,
    0.5 in the truth), it stays in every fit, and its uncertainty and correlation count in the
    targets' bounds; a flight designed for it is how the plan comes to name one that identifies it
    (:class:`planner.plan.WeakTerm`). The stop does not wait on it under ``targets`` and ``time``: the
    ranking that stops them leaves it out. Under ``bounds`` a missed excused term does hold off the
    :data:`PATIENCE` stop, spending flights up to the budget on it; the verdict and the measured
    durations of :meth:`_Session.excused` were taken with this rule.
    """
    experiment = session.experiment
    flown = [start] if session.admissible(start) else []
    best = start if flown else None
    prior, stale = start, 0
    for count in range(1, experiment.iterations):
        missing = tuple(n for n, b in session.model_of(prior).parameters.items()
                        if not b.identifiable and not is_constant(n))
        # ``bounds`` asks what ``targets`` asks while a target misses, so that it flies the same flights
        # (same designs, same seeds) until ``targets`` would stop, and its best is never one of fewer
        if count == 1:
            criterion, targets = "D", None
        elif missing:
            criterion, targets = "worst", missing
        else:
            criterion, targets = ("worst", None) if objective == "bounds" else ("D", None)
        current = session.fly(prior, duration, criterion, targets)
        if current is None:
            if best is None or prior is best:
                break
            prior = best  # its structure could be designed for; the failed one's may not separate
            continue
        admissible = session.admissible(current)
        previous = best if count > 1 else None
        if admissible:
            flown.append(current)
            ranks = session.rank(flown, objective)
            best = min(flown, key=lambda it: ranks[it.index])
        # Re-linearise about the region flown, unless the flight passed a limit: then about the best.
        prior = current if admissible or best is None else best
        if not admissible:
            continue
        if objective == "bounds":
            improved = previous is None or ranks[current.index][0] <= (1.0 - IMPROVEMENT) * ranks[previous.index][0]
            stale = 0 if improved else stale + 1
            if stale >= PATIENCE and not missing:  # while a target misses, ``targets`` would go on
                break
        elif not ranks[current.index][0]:  # every target met, on the model of every term flown
            break
    if best is None:  # no flight kept the limits: the best of them all
        ranks = session.rank(session.iterations, objective)
        return min(session.iterations, key=lambda it: ranks[it.index])
    return best


def _shortest(session: _Session, longest: Iteration) -> Iteration:
    """Objective ``time``: the shortest duration whose designed input, flown, meets every target.

    The worst relative bound of a fixed-power design falls about as ``1 / sqrt(duration)``, so the
    first candidate is ``T (worst / target)^2`` (with a 10 % margin, and between half and 0.9 of
    ``T``); after it, the geometric middle
    of the shortest duration met and the longest not met (or too short to design for), until they
    are within :data:`SEARCH_TOLERANCE`. Each candidate starts from the estimate of the shortest
    flight met; it is designed for each of :data:`SEARCH_CRITERIA` in turn until one meets the targets.

    A flight meets the targets when it meets them on the model of every flight kept so far
    (:meth:`planner.loop._Session.rank`), as the plan is chosen (:func:`planner.verdict.chosen`), and the
    flights are judged again after each candidate: on its own structure a shorter flight that selects
    fewer terms meets targets it would miss on the terms the longer ones found, and a later candidate's structure can add a term on which an earlier
    one misses. On the table aircraft a 4 s flight met the targets on the model of the 8 s flight and
    itself, and missed Cn: rhat (16.3 % of 15) once the shorter candidates had added Cl: alpha*da and
    CY: phat; the search, which had taken it as met, had not tried between 4 and 8 s.
    """
    met, lower = longest, None
    shortest = 4.0 / session.experiment.rate_hz
    for _ in range(SEARCH_STEPS):
        upper = met.evaluation.duration
        if lower is None:
            duration = upper * float(np.clip(1.1 * met.evaluation.worst[1] ** 2, 0.5, 0.9))
        elif upper / lower <= 1.0 + SEARCH_TOLERANCE:
            break
        else:
            duration = float(np.sqrt(upper * lower))
        duration = max(duration, shortest)
        for criterion in SEARCH_CRITERIA:
            current = session.fly(met, duration, criterion, None, " (shortest-time search)")
            if current is None or not session.admissible(current):
                continue
            meeting = _meeting(session)
            if not meeting:  # not even the longest meets them on every term flown: nothing to shorten
                return met
            met = meeting[0]
            if met is current:
                break
        else:
            lower = duration if lower is None else max(lower, duration)
    return met


def _meeting(session: _Session) -> list[Iteration]:
    """The flights kept that meet every target on the model of all of them, shortest (then tightest) first."""
    kept = [it for it in session.iterations if session.admissible(it)]
    ranks = session.rank(kept, "time")
    return sorted((it for it in kept if not ranks[it.index][0]), key=lambda it: (it.evaluation.duration, ranks[it.index]))


def pitch_hold_feedback(experiment: Experiment, truth: TruthSimulator, trim: TrimPoint) -> dict[str, dict[str, float]]:
    """The pitch hold's law ``de = k_alpha alpha + k_q q`` (deviations) where the design drives the
    elevator and the model integrates alpha and q: the design then predicts the closed loop it flies."""
    integrated = set(experiment.model.states)
    if not (experiment.pitch_hold and "de" in experiment.limits.channels and {"alpha", "q"} <= integrated):
        return {}
    k_alpha, k_q = truth.pitch_hold_gains(trim)
    return {"de": {"alpha": k_alpha, "q": k_q}}


def _line(iteration: Iteration) -> str:
    name, ratio = iteration.evaluation.worst
    ok = sum(b.identifiable for b in iteration.evaluation.parameters.values())
    return (f"iteration {iteration.index}: {ok}/{len(iteration.evaluation.parameters)} parameters meet their "
            f"targets; worst {name} at {ratio:.2f} x its target ({iteration.change})")
