"""Tracing the residuals of a fit to the effects the model lacks, and adding them.

One round, from the current output-error fit (:class:`~sid.estimation.output_error.OutputError`):

1. analyse its residuals (:func:`sid.diagnosis.residuals.analyse`);
2. every detector of :mod:`sid.diagnosis.effects` proposes candidates with a predicted likelihood gain;
3. the ``quick`` most promising output-error candidates get a quick fit, a few Gauss-Newton
   iterations of the augmented model from the current estimate, and with it the likelihood-ratio
   statistic ``LR = N (ln det R0 - ln det R1)`` (``N`` samples; minus the Jacobian term of a
   rescaled output, :meth:`~sid.diagnosis.effects.base.Candidate.data_term`), divided by the factor by which
   the quick fit's coloured residuals inflate it (:func:`~sid.diagnosis.effects.base.dispersion`: states read
   from the noisy record carry their noise into the residuals, filtered, and the plain ratio would
   take that colour for evidence). Data-compatibility candidates keep the Wald statistic of their
   flight-path reconstruction, where their evidence lies;
   A group of terms (:class:`~sid.diagnosis.effects.aero_terms.TermGroup`, one power of alpha or
   beta in every coefficient of an axis) is one candidate of as many degrees of freedom as members,
   its colour factor that of the joint statistic (:func:`~sid.diagnosis.effects.base.joint_ratio`);
   it has :data:`QUICK_GROUPS` quick fits of its own, each to convergence (its members move the
   estimated parameters far, and two steps leave much of the base model's residual, whose colour the
   factor then charges to the group), and is tried after every single candidate, the simpler
   explanation, and every guard below applies to each of its members;
4. the best is added when it is significant, ``LR > chi2_dof^-1(1 - alpha / K)`` with
   ``alpha = 1 - confidence`` and ``K`` the number of candidates the detectors examined (Bonferroni:
   the best of K is tested, not one named beforehand), and it passes the over-fitting guard:

   - with held-out records (a segment or a second maneuver): the augmented model must predict them
     better (``LR`` on them above 0);
   - otherwise the same on blocks of the records themselves (:data:`FOLDS`-fold time split): each
     model is fitted to all but one block of every record (a few Gauss-Newton iterations from its
     full fit) and predicts the block left out;
   - when the records are too short for blocks, or a block cannot identify the model (an input
     flown only in another block), the predicted square error
     ``PSE = mean_j(R_j / s_j^2) + p / N`` (Klein and Morelli, sec. 5.4, per output normalised by the
     first fit's variances ``s_j^2``; ``p`` parameters) must fall;
   - a data correction found by the flight-path reconstruction is judged where its evidence is, in
     the kinematics (:func:`_kinematic_guard`): corrected by its estimate, the held-out records, or
     each block corrected by the estimate from the other blocks, must be more consistent. Judged by
     the output-error blocks instead, a true vane bias was rejected whenever the halves of a
     maneuver predict each other badly with or without it (the input flown in one half);

   and the guards that keep out what is not there:

   - *plausibility* (:mod:`sid.diagnosis.effects.plausibility`): a sensor error outside its physical range, or
     a term that would move its coefficient by more than the coefficient moves over the record, is
     the model's error absorbed, "implausible: model error?", and not added;
   - *agreement of the detectors*: a sensor error found by the output-error fit must not worsen the
     flight-path reconstruction's kinematic consistency (``N ln det R`` of the reconstruction, by no
     more than ``chi2_dof^-1(confidence)``), and one found by the reconstruction must not worsen the
     output-error likelihood by more than that;
   - *relevance*: an instrument error on a channel the declared model neither reads nor fits
     (:func:`~sid.diagnosis.effects.plausibility.model_channels`) is a data-compatibility finding, listed with
     its value, not an addition;
   - *materiality* (:func:`_explained`): an output-error addition must explain at least
     :data:`MATERIAL` of the model error, the residual variance beyond the outputs' noise. With
     hundreds of samples and residuals full of an error the library cannot name, an effect that
     reshapes a sliver of that error passes the tests of significance and of held-out blocks alike
     (the error is there in every block), yet it is as likely the model's error in the effect's
     shape as the effect. It is listed as a finding with its value and evidence, not added. A
     fixed least gain in fit would not do: a true effect on a noisy record gains little fit (the
     noise stays), but it explains most of what is not noise;

5. the augmented model is fitted to convergence and the round repeats, until nothing significant
   remains or ``max_effects`` are in.

A candidate whose quick or full fit departs (the augmented model diverges, or its correction makes a
channel absurd) is dropped with a note, "candidate X: the model departs"; it never ends the
diagnosis, and nothing simulated or corrected is blamed on the user's record.

A sensor error found again (its first estimate is one linearised step) is refined, not listed twice:
the corrections are kept as totals and applied once to the records as given.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import scipy.stats

from sid.diagnosis.effects import default_detectors
from sid.diagnosis.effects.aero_terms import TermGroup
from sid.diagnosis.effects.base import RECONSTRUCTION, Candidate, Detector, FitContext, dispersion, noise_level
from sid.diagnosis.effects.compatibility import REQUIRED, reconstruct
from sid.diagnosis.effects.plausibility import Plausibility, model_channels
from sid.diagnosis.effects.sensors import corrected, describe_value
from sid.errors import ConfigError, SidplanError
from sid.estimation.base import EstimationResult
from sid.estimation.output_error import OutputError
from sid.estimation.record_model import RecordModel
from sid.identification import identify
from sid.model.spec import ModelSpec
from sid.data.record import FlightRecord
from sid.diagnosis.residuals import ResidualAnalysis, analyse
from sid.diagnosis.result import Added, Clock, Diagnosis, Finding, Round, Trial
from sid.diagnosis.screens import Screens
from sid.model.terms import SensorEffect, parse_effect

FOLDS = 2
"""Blocks of each record for the held-out check when no held-out record is given: halves, so each
block keeps the maneuver's longest input and the fit on the other keeps enough data."""

MIN_BLOCK = 50
"""Fewest samples of a block: shorter records are judged by PSE instead."""

BLOCK_ITERATIONS = 3
"""Gauss-Newton iterations of a fit to the other blocks, from the full fit's estimate."""

MATERIAL = 0.1
"""Least share of the model error (:func:`_explained`) an output-error addition must explain. A
missing effect the library holds is most of the model error, or the largest part of it when several
are missing; a tenth keeps an effect among three or four of like size and leaves out one that
explains a few per cent, the shape of an error it does not name."""

QUICK_GROUPS = 1
"""Groups (:class:`~sid.diagnosis.effects.aero_terms.TermGroup`) quick-fitted per round, besides the
single effects: the most promising, since the groups of one axis share their members (each is fitted
to convergence, the cost of a full fit)."""

QUICK_FRACTION = 0.25
"""Candidates predicted to gain less than this fraction of the significance threshold get no quick
fit: the prediction is the first Gauss-Newton step's gain, and a fourfold nonlinear surprise is rare."""


def diagnose(
    records: FlightRecord | Sequence[FlightRecord],
    spec: ModelSpec,
    *,
    confidence: float = 0.99,
    start: Mapping[str, float] | np.ndarray | None = None,
    holdout: FlightRecord | Sequence[FlightRecord] = (),
    detectors: Sequence[Detector] | None = None,
    max_effects: int = 3,
    quick: int = 3,
    quick_iterations: int = 2,
    max_iter: int = 40,
    plausible: Plausibility | Mapping[str, Any] | None = None,
    log: Callable[[str], None] | None = None,
) -> Diagnosis:
    """Fit ``spec``, trace its residuals to missing effects, add them, fit again (module docstring).

    Parameters
    ----------
    records : the records to fit.
    spec : the declared model.
    confidence : of the significance tests (and of structure determination when ``start`` is None).
    start : start values of the first fit (by name, or in ``spec.parameter_names`` order); None runs
        structure determination on all the records for them and for the candidates' selection.
    holdout : records kept out of the fit that judge each addition (else PSE does).
    detectors : default :func:`sid.diagnosis.effects.default_detectors`.
    max_effects : most effects added.
    quick : output-error candidates quick-fitted per round.
    quick_iterations : Gauss-Newton iterations of a quick fit.
    max_iter : of the full fits.
    plausible : the plausible ranges of sensor errors, or a model file's ``[plausible]`` table
        overriding the defaults (:class:`~sid.diagnosis.effects.plausibility.Plausibility`).
    log : called with a line per step.
    """
    if not 0.0 < confidence < 1.0:
        raise ConfigError(f"confidence must be between 0 and 1 (e.g. 0.99), got {confidence}")
    originals = [records] if isinstance(records, FlightRecord) else list(records)
    held = [holdout] if isinstance(holdout, FlightRecord) else list(holdout)
    say = log or (lambda line: None)
    detectors = default_detectors() if detectors is None else list(detectors)
    plausible = plausible if isinstance(plausible, Plausibility) else Plausibility.from_table(plausible or {})
    screens = Screens(plausible, model_channels(spec))
    clock = Clock()
    structure, before = _first_fit(originals, spec, start, confidence, max_iter, clock)
    spec = before.spec
    setting = _Setting(originals, held, before.R, max_iter, screens, clock, say)
    with clock("residual analyses"):
        analysis_before = analysis = analyse(before, originals, confidence=confidence)
    say(f"declared model: fit nrmse {before.nrmse:.4f}; {analysis.verdict()}")
    current, current_spec, current_records = before, spec, originals
    corrections: dict[SensorEffect, float] = {}
    added: list[Added] = []
    rounds: list[Round] = []
    findings: dict[str, Finding] = {}
    for _ in range(2 * max_effects):
        if len({a.group or a.effect for a in added}) >= max_effects:
            break
        context = FitContext(current_spec, current_records, current, analysis, confidence)
        step = _round(context, detectors, quick, (quick_iterations, max_iter), confidence, screens, say, clock)
        findings.update(step.findings)
        chosen = None
        trials = list(step.trials)
        for statistic, candidate, _, quick_fit in step.ranked:
            if statistic < scipy.stats.chi2.isf((1.0 - confidence) / step.examined, candidate.dof):
                continue
            verdict, immaterial, chosen = _tried(setting, context, corrections, candidate, statistic, quick_fit)
            findings.update((f.effect, f) for f in immaterial)
            if chosen is not None:
                break
            trials[step.index[candidate.name]] = dataclasses.replace(trials[step.index[candidate.name]], verdict=verdict)
        rounds.append(Round(step.examined, step.threshold, tuple(trials), candidate.name if chosen else None))
        if chosen is None:
            break
        current_spec, current_records, full, corrections = chosen.spec, chosen.records, chosen.fit, chosen.corrections
        verb = _record_addition(added, candidate, statistic, 1.0 - full.nrmse / current.nrmse)
        trials[step.index[candidate.name]] = dataclasses.replace(trials[step.index[candidate.name]], verdict=verb)
        rounds[-1] = dataclasses.replace(rounds[-1], trials=tuple(trials))
        limit = scipy.stats.chi2.isf((1.0 - confidence) / step.examined, candidate.dof)
        say(f"{verb} {candidate.name} (statistic {statistic:.1f} > {limit:.1f}): fit nrmse {current.nrmse:.4f} -> {full.nrmse:.4f}")
        current = full
        with clock("residual analyses"):
            analysis = analyse(current, current_records, confidence=confidence)
    totals = {effect.name: value for effect, value in corrections.items()}
    added = [dataclasses.replace(a, value=totals[a.effect] if a.effect in totals else current.value(a.effect)) for a in added]
    message = _message(added, analysis, rounds)
    say(message)
    return Diagnosis(before, current, tuple(added), analysis_before, analysis, totals, tuple(rounds), confidence, message,
                     tuple(findings.values()), structure, clock.seconds)


@dataclasses.dataclass(frozen=True)
class _Setting:
    """What stays fixed through a diagnosis: the records as given and held out, the first fit's noise
    covariance ``R``, the full fits' iterations, the screens, the clock and the log (the tests'
    confidence and the number of samples are each round's :class:`FitContext`'s)."""

    originals: Sequence[FlightRecord]
    held: Sequence[FlightRecord]
    R: np.ndarray
    max_iter: int
    screens: Screens
    clock: Clock
    say: Callable[[str], None]


@dataclasses.dataclass(frozen=True)
class _Accepted:
    """A candidate that passed the full fit, the screens and the guards: its model, the records with
    the sensor corrections applied, its fit, and the corrections so far (effect -> value, SI)."""

    spec: ModelSpec
    records: Sequence[FlightRecord]
    fit: EstimationResult
    corrections: Mapping[SensorEffect, float]


def _tried(setting: _Setting, context: FitContext, corrections: Mapping[SensorEffect, float], candidate: Candidate,
           statistic: float, quick_fit) -> tuple[str, list[Finding], _Accepted | None]:
    """``candidate`` added to ``context``'s model, fitted in full and put through the screens and
    guards: (the verdict that rejects it, "" if none; the findings of an immaterial one; where it is
    accepted, what it brings, else None)."""
    current, records, clock = context.result, context.records, setting.clock
    totals = _merge(corrections, candidate)
    try:
        new_spec, _, new_start = candidate.augment(context.spec, records)
        new_records = _apply(setting.originals, totals)
        if quick_fit is not None:
            new_start = dict(zip(quick_fit.names, quick_fit.values))
        with clock("full fits"):
            full = OutputError(new_spec, max_iter=setting.max_iter).fit(new_records, new_start).result_
    except SidplanError as err:
        verdict = f"candidate {candidate.name}: the model departs in the full fit ({err})"
        setting.say(verdict)
        return verdict, [], None
    with clock("guards"):
        verdict = (setting.screens.after(candidate, full, totals, context.analysis)
                   or setting.screens.agree(candidate, current, full, records, new_records, context.n_samples,
                                            context.confidence)
                   or _guard(candidate, current, full, setting.held, setting.originals, corrections, totals, setting.R,
                             context.n_samples))
    immaterial = [] if verdict else _immaterial(candidate, statistic, current, full, records, totals)
    verdict = verdict or (immaterial[0].note if immaterial else "")
    if verdict:
        setting.say(f"  {candidate.name}: {verdict}")
        return verdict, immaterial, None
    return "", immaterial, _Accepted(new_spec, new_records, full, totals)


def _record_addition(added: list[Added], candidate, statistic: float, gain: float) -> str:
    """Add ``candidate`` to ``added`` (in place; a group as each of its members, named by the group),
    or compound its gain where it refines an effect already added; returns ``"added"`` or ``"refined"``."""
    previous = next((a for a in added if a.effect == candidate.name), None)
    if previous is None:
        group = candidate.name if isinstance(candidate.effect, TermGroup) else ""
        for name in _members(candidate):
            added.append(Added(name, candidate.evidence, gain, candidate.estimate, statistic, candidate.likelihood, group))
        return "added"
    added[added.index(previous)] = dataclasses.replace(previous, gain=1.0 - (1.0 - previous.gain) * (1.0 - gain))
    return "refined"


def _members(candidate: Candidate) -> list[str]:
    """The names of the effects a candidate adds: a group's members, else itself."""
    effect = candidate.effect
    return [m.name for m in effect.members] if isinstance(effect, TermGroup) else [candidate.name]


def _immaterial(candidate, statistic: float, current, full, records, totals) -> list[Finding]:
    """The findings (one per effect it adds) of a candidate that passed every test but explains less than
    :data:`MATERIAL` of the model error (the residual variance beyond the noise); none when it explains enough to be added."""
    share = _explained(candidate, current, full, records)
    if share >= MATERIAL:
        return []
    note = (f"not added: significant and confirmed on held-out data, but it explains {share:.1%} of the "
            f"model error (residual variance beyond the noise), less than the {MATERIAL:.0%} an addition must")
    if isinstance(candidate.effect, SensorEffect):
        return [Finding(candidate.name, totals[candidate.effect], statistic, candidate.likelihood, candidate.evidence, note, kind="immaterial")]
    return [Finding(name, full.value(name), statistic, candidate.likelihood, candidate.evidence, note, kind="immaterial")
            for name in _members(candidate)]


def _first_fit(records, spec, start, confidence: float, max_iter: int, clock: Clock):
    """The declared model's fit: from ``start``, or after structure determination (:func:`sid.identify`)
    when none is given; returns the structure step (None with ``start``) and the estimate."""
    if start is None:
        with clock("structure determination and first fit"):
            identification = identify(records, spec, confidence=confidence, max_iter=max_iter)
        return identification.structure, identification.estimate
    with clock("full fits"):
        return None, OutputError(spec, max_iter=max_iter).fit(records, start).result_


@dataclasses.dataclass(frozen=True)
class _Step:
    examined: int
    threshold: float
    ranked: list[tuple[float, Candidate, str, EstimationResult | None]]
    trials: list[Trial]
    index: dict[str, int]
    findings: dict[str, Finding]


def _round(context: FitContext, detectors: Sequence[Detector], quick: int, iterations: tuple[int, int], confidence: float,
           screens: Screens, say: Callable[[str], None], clock: Clock) -> _Step:
    """Collect the candidates, screen them, quick-fit the most promising, rank them by the statistic they are judged on."""
    examined = max(1, sum(d.pool_size(context) for d in detectors))
    threshold = float(scipy.stats.chi2.isf((1.0 - confidence) / examined, 1))
    found = []
    for d in detectors:
        with clock(f"detector: {d.name}"):
            found += [(d.name, c) for c in d.candidates(context)]
    found.sort(key=lambda dc: -dc[1].statistic)
    best: dict[str, tuple[str, Candidate]] = {}
    for detector, candidate in found:
        best.setdefault(candidate.name, (detector, candidate))
    ranked, trials = [], []
    findings: dict[str, Finding] = {}
    n, R0 = context.n_samples, context.result.R
    fitted = {False: 0, True: 0}  # quick fits of single effects, of groups: a group never takes a single's place
    for detector, candidate in best.values():
        # A term's first-step estimate can overshoot on a strongly nonlinear record: its value is judged once fitted.
        note = screens.value(candidate, candidate.estimate)
        if not screens.relevant(candidate):
            # Only the flight-path reconstruction speaks for such a channel: the output-error fit can
            # move it only through couplings the model is not built to represent.
            significant = candidate.statistic > scipy.stats.chi2.isf((1.0 - confidence) / examined, candidate.dof)
            if candidate.likelihood == RECONSTRUCTION and significant:
                findings[candidate.name] = Finding(candidate.name, candidate.estimate, candidate.statistic, candidate.likelihood,
                                                   candidate.evidence, note)
            verdict = "data-compatibility finding" if candidate.name in findings else "not examined"
            trials.append(Trial(candidate.name, detector, candidate.statistic, None,
                                f"{verdict}: the model neither reads nor fits {candidate.effect.channel}"))
            continue
        if note:
            trials.append(Trial(candidate.name, detector, candidate.statistic, None, note))
            say(f"  {candidate.name}: {note}")
            continue
        if candidate.likelihood == RECONSTRUCTION:
            ranked.append((candidate.statistic, candidate, detector, None))
            trials.append(Trial(candidate.name, detector, candidate.statistic, candidate.statistic, "not significant"))
            continue
        group = isinstance(candidate.effect, TermGroup)
        if (fitted[group] >= (QUICK_GROUPS if group else quick)
                or candidate.statistic < QUICK_FRACTION * scipy.stats.chi2.isf((1.0 - confidence) / examined, candidate.dof)):
            trials.append(Trial(candidate.name, detector, candidate.statistic, None, "not tried: predicted gain too small"))
            continue
        fitted[group] += 1
        try:
            spec, records, start = candidate.augment(context.spec, context.records)
            with clock("quick fits"):
                fit = OutputError(spec, max_iter=iterations[group], check_identifiable=False).fit(records, start).result_
        except SidplanError as err:
            # An internal failure of the augmented model, not the user's: noted, and the diagnosis goes on.
            trials.append(Trial(candidate.name, detector, candidate.statistic, None, f"candidate {candidate.name}: the model departs ({err})"))
            say(f"  candidate {candidate.name}: the model departs ({err})")
            continue
        note = "" if isinstance(candidate.effect, SensorEffect) else screens.fitted(candidate, fit, context.analysis)
        if note:
            trials.append(Trial(candidate.name, detector, candidate.statistic, None, note))
            say(f"  {candidate.name}: {note}")
            continue
        lr = n * float(np.sum(np.log(R0)) - np.sum(np.log(fit.R))) - candidate.data_term(context.spec, n)
        along = [fit.value(m.name) for m in candidate.effect.members] if group else None
        inflation = (max(candidate.inflation, dispersion(candidate.direction, fit.residuals, fit.R, along))
                     if candidate.direction is not None else 1.0)
        ranked.append((lr / inflation, candidate, detector, fit))
        trials.append(Trial(candidate.name, detector, candidate.statistic, lr / inflation, "not significant", inflation))
        say(f"  quick fit of {candidate.name}: LR {lr:.1f} / {inflation:.2f} for coloured residuals "
            f"(predicted {candidate.statistic:.1f}, threshold {scipy.stats.chi2.isf((1.0 - confidence) / examined, candidate.dof):.1f})")
    # A group is tried after every single effect: it is the fallback for an effect spread over the
    # coefficients, and the simpler explanation comes first.
    ranked.sort(key=lambda r: (isinstance(r[1].effect, TermGroup), -r[0]))
    return _Step(examined, threshold, ranked, trials, {t.effect: i for i, t in enumerate(trials)}, findings)


def _merge(corrections: Mapping[SensorEffect, float], candidate: Candidate) -> dict[SensorEffect, float]:
    """The total corrections once ``candidate`` is in (its estimate is relative to those already made)."""
    totals = dict(corrections)
    effect = candidate.effect
    if isinstance(effect, SensorEffect):
        old = totals.get(effect, 0.0)
        totals[effect] = (1.0 + old) * (1.0 + candidate.estimate) - 1.0 if effect.kind == "scale" else old + candidate.estimate
    return totals


def _apply(records: Sequence[FlightRecord], corrections: Mapping[SensorEffect, float]) -> list[FlightRecord]:
    fixed = []
    for record in records:
        for effect, value in corrections.items():
            record = corrected(record, effect, value)
        fixed.append(record)
    return fixed


def _guard(candidate: Candidate, current: EstimationResult, full: EstimationResult, held: Sequence[FlightRecord],
           originals: Sequence[FlightRecord], corrections: Mapping[SensorEffect, float], totals: Mapping[SensorEffect, float], first_R: np.ndarray,
           n: int) -> str:
    """Why the over-fitting guard rejects the addition, or '' when it passes (module docstring)."""
    if candidate.likelihood == RECONSTRUCTION:
        return _kinematic_guard(candidate, held, originals, corrections)
    if held:
        n_held = sum(r.n for r in held)
        lr = n_held * float(np.sum(np.log(_prediction_variance(current, _apply(held, corrections), None)))
                            - np.sum(np.log(_prediction_variance(full, _apply(held, totals), None)))) - candidate.data_term(current.spec, n_held)
        return "" if lr > 0.0 else f"rejected by the held-out data (LR {lr:.1f} there)"
    if min(r.n for r in originals) >= FOLDS * MIN_BLOCK:
        try:
            lr = sum(_block_lr(current, full, old, new, candidate)
                     for old, new in zip(_folds(_apply(originals, corrections)), _folds(_apply(originals, totals))))
        except SidplanError:  # a block that cannot identify the model (an input flown only in the other) cannot judge it
            lr = float("nan")
        if np.isfinite(lr):
            return "" if lr > 0.0 else f"rejected by the blocks of the record it was not fitted on (LR {lr:.1f} there)"
    pse = lambda fit: float(np.mean(fit.R / first_R)) + len(fit.names) / n  # noqa: E731
    return "" if pse(full) < pse(current) else f"rejected by PSE ({pse(full):.4f} against {pse(current):.4f})"


def _kinematic_guard(candidate: Candidate, held: Sequence[FlightRecord], originals: Sequence[FlightRecord],
                     corrections: Mapping[SensorEffect, float]) -> str:
    """Why a data correction found by the flight-path reconstruction is not confirmed on data it was not
    estimated on, or ''. Its evidence is kinematic, so it is judged there: the held-out records, corrected by
    its estimate, or each block of the records, corrected by the estimate from the other blocks, must be
    more consistent (``-2 ln L`` of their reconstructions lower). Blocks that predict the output-error fit
    badly (a maneuver's input in one half only) would judge the model, not the instrument."""
    effect = candidate.effect
    if held:
        if not all(r.has(*REQUIRED) for r in held):
            return ""
        lr = _consistency_gain(_apply(held, corrections), effect, candidate.estimate)
        return "" if lr > 0.0 else f"rejected by the held-out data (its flight-path reconstruction: LR {lr:.1f})"
    if min(r.n for r in originals) < FOLDS * MIN_BLOCK:
        return ""
    lr = 0.0
    for train, test in _folds(_apply(originals, corrections)):
        try:
            fits = [reconstruct(r, [effect]) for r in train]
        except SidplanError:
            return ""
        values, stds = np.array([f.error(effect) for f in fits]).T
        weight = 1.0 / np.maximum(stds, 1e-300) ** 2
        lr += _consistency_gain(test, effect, float(np.sum(weight * values) / np.sum(weight)))
    return "" if lr > 0.0 else f"rejected by the blocks of the record it was not estimated on (their flight-path reconstruction: LR {lr:.1f})"


def _consistency_gain(records: Sequence[FlightRecord], effect: SensorEffect, value: float) -> float:
    """How much correcting ``records`` by ``value`` of ``effect`` lowers ``-2 ln L`` of their flight-path reconstructions."""
    try:
        return sum(r.n * float(np.sum(np.log(reconstruct(r, tests=False).R))
                               - np.sum(np.log(reconstruct(corrected(r, effect, value), tests=False).R))) for r in records)
    except SidplanError:  # the correction makes a block absurd: it is not confirmed there
        return float("-inf")


def _explained(candidate: Candidate, current: EstimationResult, full: EstimationResult, records: Sequence[FlightRecord]) -> float:
    """The share of the model error that an addition explains; ``inf`` when there is none to explain.

    Per output ``j``, the model error is the residual variance beyond the noise, ``e_j = R0_j - s_j^2``
    (``s_j`` the recorded channel's white-noise level, :func:`~sid.diagnosis.effects.base.noise_level`),
    and the share is ``sum_j (R0_j - R1_j) / R0_j`` over ``sum_j max(e_j, 0) / R0_j`` (each output in
    its own residual's units, as the likelihood weighs them). A rescaled fitted output has its residual
    variance compared at the recorded scale. A data correction found by the flight-path reconstruction
    has its evidence in the kinematics, not in the output-error fit, and is not judged by it. When the
    residual variances exceed the noise by a tenth or less on average, what is left is the noise and
    the estimates' scatter, no model error to soak up: ``inf``."""
    if candidate.likelihood == RECONSTRUCTION:
        return float("inf")
    outputs = current.spec.outputs
    noise = np.array([np.mean([noise_level(r[o]) ** 2 for r in records]) for o in outputs])
    R0, R1 = current.R, np.array(full.R, dtype=float)
    effect = candidate.effect
    if isinstance(effect, SensorEffect) and effect.kind == "scale" and effect.channel in outputs:
        R1[outputs.index(effect.channel)] *= (1.0 + candidate.estimate) ** 2
    error = float(np.sum(np.maximum(R0 - noise, 0.0) / R0))
    if error <= 0.1 * len(outputs):
        return float("inf")
    return float(np.sum((R0 - R1) / R0)) / error


def _folds(records: Sequence[FlightRecord]) -> list[tuple[list[FlightRecord], list[FlightRecord]]]:
    """Per fold, the blocks to fit (all but one of every record) and the blocks to predict."""
    blocks = []
    for record in records:
        cuts = np.linspace(0, record.n, FOLDS + 1).astype(int)
        blocks.append([record.segment(record.t[a], record.t[b - 1]) for a, b in zip(cuts[:-1], cuts[1:])])
    return [([b for bs in blocks for j, b in enumerate(bs) if j != k], [bs[k] for bs in blocks]) for k in range(FOLDS)]


def _block_lr(current: EstimationResult, full: EstimationResult, old: tuple[list[FlightRecord], list[FlightRecord]],
              new: tuple[list[FlightRecord], list[FlightRecord]], candidate: Candidate) -> float:
    """``LR`` of the augmented model over the current one on the blocks of one fold they were not fitted on
    (``old``: the blocks corrected as the current model's records, ``new``: as the augmented model's)."""
    fitted = [OutputError(_pinned(result), max_iter=BLOCK_ITERATIONS)
              .fit(train, {name: result.value(name) for name in result.spec.parameter_names}).result_
              for result, (train, _) in ((current, old), (full, new))]
    n_test = sum(r.n for r in old[1])
    # Each fit saw FOLDS - 1 blocks of every record, record by record (_folds): test block k is
    # predicted with the output biases fitted on the first of record k's other blocks.
    own = [k * (FOLDS - 1) for k in range(len(old[1]))]
    return (n_test * float(np.sum(np.log(_prediction_variance(fitted[0], old[1], own)))
                           - np.sum(np.log(_prediction_variance(fitted[1], new[1], own))))
            - candidate.data_term(current.spec, n_test))


def _pinned(result: EstimationResult) -> ModelSpec:
    """``result``'s model expanded about its own reference point: a block's mean alpha is not the record's."""
    reference = result.extras["reference"]
    return dataclasses.replace(result.spec, reference_V=reference.V, reference_alpha=reference.alpha, reference_beta=reference.beta)


def _prediction_variance(result: EstimationResult, records: Sequence[FlightRecord], fitted: Sequence[int] | None) -> np.ndarray:
    """Residual variances of ``result``'s model predicting ``records`` (each from its first sample),
    with the output biases of the fit's record ``fitted[k]`` on record ``k``, or with ``fitted`` None
    (records the fit did not see) their mean (:meth:`~sid.estimation.base.EstimationResult.output_biases`)."""
    reference = result.extras["reference"]
    aero = result.values[: result.n_aero]
    residuals = []
    for k, record in enumerate(records):
        model = RecordModel(record, result.spec, reference=reference)
        bias = result.output_biases(None if fitted is None else fitted[k])
        residuals.append(model.measured - model.fly(aero).outputs[0] - bias)
    return np.maximum(np.mean(np.concatenate(residuals) ** 2, axis=0), 1e-30)


def _message(added: Sequence[Added], analysis: ResidualAnalysis, rounds: Sequence[Round]) -> str:
    last = rounds[-1] if rounds else None
    judged = [t for t in last.trials if t.statistic is not None] if last else []
    best = max(judged, key=lambda t: t.statistic, default=None)
    remaining = (f"best remaining candidate {best.effect}: {best.statistic:.1f} against {last.threshold:.1f}" if best
                 else "no candidate came near significance")
    if not added:
        if any(t.verdict.startswith("not added") for t in judged):
            return (f"nothing is added: the significant candidates explain too small a share of the model error "
                    f"(listed as findings), and {analysis.verdict()}")
        if analysis.white:
            return f"nothing is missing: {analysis.verdict()}; no candidate effect is significant ({remaining})"
        return (f"no candidate effect is significant ({remaining}), but {analysis.verdict()}: "
                "the model may lack an effect outside the library")
    names = []
    for a in added:
        effect = parse_effect(a.effect)
        names.append(f"{a.effect} = {describe_value(effect, a.value)}" if isinstance(effect, SensorEffect) else a.effect)
    return f"added {', '.join(names)}; now {analysis.verdict()} ({remaining})"
