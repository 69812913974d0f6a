"""Evaluate a maneuver before it is flown: the Cramér-Rao bounds it will give.

The maneuver is flown on the experiment's truth aircraft (tables or JSBSim, never the polynomials
being fitted) at its condition with its sensor noise; structure determination chooses the model's
terms from that record, maximum likelihood estimates them, and the Fisher information along the
flight with the experiment's sensor-noise covariance gives the predicted bounds, counting the noise
on the channels the model reads from the record (:mod:`sid.estimation.forced_noise`).
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from maneuvers import Maneuver
from planner.config import Experiment
from sid.flight.condition import TrimPoint
from sid.display import Summarised, bound_text, json_number
from sid.errors import ConfigError, EstimationError
from sid.estimation.base import EstimationResult
from sid.estimation.forced_noise import errors_in_variables, input_noise_responses
from sid.estimation.information import Information, WeakDirection
from sid.data.record import FlightRecord
from sid.identification import identify
from sid.structure.determine import StructureResult
from sid.model.terms import parse_effect
from sid.truth import make_truth
from sid.truth.base import TruthSimulator

FIT_ITERATIONS = 25
"""Gauss-Newton iterations at most of an evaluation's fit (each maneuver the planner tries is one)."""

IDENTIFIABLE_REL = 0.5
"""Where no target is asked, a parameter counts as identifiable when its bound is below half its value."""


def is_constant(name: str) -> bool:
    """A coefficient's constant term (``"Cl: 1"``): its value at trim is often zero by symmetry, so a
    bound relative to it means nothing; a target for every parameter (``rel_crb = 0.1``) leaves it
    out, and it counts as identifiable when the data can separate it."""
    return name.endswith(": 1")


def outside_blanket_target(name: str) -> bool:
    """A parameter a target for every parameter (``rel_crb = 0.1``) leaves out: a constant
    (:func:`is_constant`), or a term of degree two or more, which, expanded about the reference (Hall,
    Gupta and Tyler's Eq. (1)), is second order in the deviations a maneuver about the trim makes: large-amplitude
    flight identifies it, and the design (linearised about the trim) cannot aim at it. Either counts as
    identifiable when the data can separate it; a target naming it applies."""
    return is_constant(name) or parse_effect(name).term.degree >= 2


def parameter_target(experiment: Experiment, name: str) -> float | None:
    """The relative bound ``experiment`` asks of ``name``: a target naming it, or the blanket one
    unless :func:`outside_blanket_target` leaves it out; None when none applies."""
    return experiment.targets.get(name) if outside_blanket_target(name) else experiment.target(name)


@dataclasses.dataclass(frozen=True)
class ParameterBound:
    """One parameter's predicted accuracy.

    Attributes
    ----------
    value : the estimate from the simulated flight (units of the coefficient per unit of the term).
    crb : predicted Cramér-Rao bound (standard deviation), same unit; ``inf`` where the flight cannot
        determine the parameter (:func:`sid.estimation.information.undetermined`).
    rel : ``crb / |value|`` (``inf`` where ``crb`` is, or the value is 0).
    target : the relative bound asked, or None.
    identifiable : ``rel <= target`` (or :data:`IDENTIFIABLE_REL` without a target), and not in a
        direction the data cannot separate.
    """

    value: float
    crb: float
    rel: float
    target: float | None
    identifiable: bool

    def to_json(self) -> dict[str, Any]:
        """``crb`` and ``rel`` are null where infinite (JSON has no infinity)."""
        return {"value": self.value, "crb": json_number(self.crb), "rel": json_number(self.rel),
                "identifiable": self.identifiable, "target": self.target}

    def summary(self) -> str:
        target = "no target" if self.target is None else f"target {self.target:.3g}"
        if np.isinf(self.crb):
            return f"{self.value:.5g}, {bound_text(self.crb, '')} ({target})"
        return (f"{self.value:.5g} ± {self.crb:.3g} (rel. bound {self.rel:.3g}, {target}, "
                f"{'identifiable' if self.identifiable else 'NOT identifiable'})")


@dataclasses.dataclass(frozen=True, repr=False)
class Evaluation(Summarised):
    """What a maneuver will identify.

    Attributes
    ----------
    maneuver : the maneuver evaluated.
    record : the simulated (noisy) record.
    trim : the trim it was flown from.
    structure : structure determination on the record.
    estimate : maximum likelihood on the record.
    information : Fisher information with the experiment's sensor noise.
    parameters : aerodynamic parameter name -> :class:`ParameterBound`.
    weak : the weakest directions of the information, named by parameter.
    """

    maneuver: Maneuver
    record: FlightRecord
    trim: TrimPoint
    structure: StructureResult
    estimate: EstimationResult
    information: Information
    parameters: Mapping[str, ParameterBound]
    weak: list[WeakDirection]

    @property
    def duration(self) -> float:
        return float(self.maneuver.duration)

    @property
    def worst(self) -> tuple[str, float]:
        """The parameter furthest from its target: (name, rel / target); those outside a blanket target
        (:func:`outside_blanket_target`) left out unless named."""
        ratios = {n: b.rel / (b.target or IDENTIFIABLE_REL) for n, b in self.parameters.items()
                  if b.target is not None or not outside_blanket_target(n)}
        name = max(ratios, key=ratios.get)
        return name, ratios[name]

    @property
    def worst_bound(self) -> tuple[str, float]:
        """The largest relative bound (``crb / |value|``) and its parameter, constants left out: what
        the objective ``"bounds"`` minimises."""
        rel = {n: b.rel for n, b in self.parameters.items() if not is_constant(n)}
        name = max(rel, key=rel.get)
        return name, rel[name]

    @property
    def met(self) -> bool:
        return all(b.identifiable for b in self.parameters.values())

    def to_json(self) -> dict[str, Any]:
        """``sidplan evaluate``'s output (``docs/outputs.md``)."""
        return {
            "parameters": {n: b.to_json() for n, b in self.parameters.items()},
            "duration": self.duration,
            "weak_directions": [w.describe() for w in self.weak],
            "reference": self.estimate.reference.to_json(),
        }

    def summary(self) -> str:
        """The verdict in a line, then each parameter's predicted bound and the weakest directions."""
        name, ratio = self.worst
        good = sum(b.identifiable for b in self.parameters.values())
        width = max([9] + [len(n) for n in self.parameters])
        lines = [f"{good} of {len(self.parameters)} parameters identifiable from {self.duration:.2f} s of "
                 f"'{self.maneuver.name or 'maneuver'}'; worst {name} at {ratio:.3g} x its target",
                 f"{'parameter':<{width}}  {'value':>11}  {'CRB':>9}  {'rel.':>7}  {'target':>7}  identifiable"]
        for n, b in self.parameters.items():
            target = "–" if b.target is None else f"{b.target:.3g}"
            verdict = "yes" if b.identifiable else "NO" if np.isfinite(b.crb) else f"NO: {bound_text(b.crb, '')}"
            lines.append(f"{n:<{width}}  {b.value:>11.5g}  {b.crb:>9.3g}  {b.rel:>7.3g}  {target:>7}  "
                         f"{verdict}")
        lines += [f"weak: {w.describe()}" for w in self.weak]
        return "\n".join(lines)


def fly(experiment: Experiment, maneuver: Maneuver, *, truth: TruthSimulator | None = None,
        trim: TrimPoint | None = None, seed: int | None = None) -> tuple[FlightRecord, TrimPoint]:
    """Fly ``maneuver`` on the experiment's truth with its sensors; returns the record and the trim."""
    truth = make_truth(experiment.truth, pitch_hold=experiment.pitch_hold) if truth is None else truth
    trim = truth.trim(experiment.condition) if trim is None else trim
    samples = maneuver.sample(experiment.rate_hz)
    inputs = {"t": samples.t, "de": samples.de, "da": samples.da, "dr": samples.dr}
    record = truth.fly(inputs, trim, sensors=experiment.sensors, seed=experiment.seed if seed is None else seed)
    return record, trim


def evaluate(
    maneuver: Maneuver,
    experiment: Experiment,
    *,
    truth: TruthSimulator | None = None,
    trim: TrimPoint | None = None,
    seed: int | None = None,
) -> Evaluation:
    """Predict the bounds ``maneuver`` gives on ``experiment`` (see the module docstring)."""
    samples = maneuver.sample(experiment.rate_hz)
    if not any(np.any(getattr(samples, channel) != 0.0) for channel in ("de", "da", "dr")):
        # A flight at trim excites nothing: its "bounds" would come from the noise alone.
        raise ConfigError(f"maneuver '{maneuver.name or 'unnamed'}' deflects no control surface (de, da and dr are zero "
                          "throughout); it cannot inform any parameter. Give it at least one input away from trim")
    record, trim = fly(experiment, maneuver, truth=truth, trim=trim, seed=seed)
    return assess(maneuver, record, trim, experiment)


def assess(maneuver: Maneuver, record: FlightRecord, trim: TrimPoint, experiment: Experiment) -> Evaluation:
    """The bounds of :func:`evaluate` from ``maneuver``'s flown ``record``: the same flight judged on
    another model (the loop ranks its flights on one, :mod:`planner.compare`) needs no new flight."""
    try:
        identification = identify(record, experiment.model, max_iter=FIT_ITERATIONS)
    except EstimationError as err:
        raise EstimationError(f"maneuver '{maneuver.name or 'unnamed'}' on {experiment.truth}: {err}") from None
    structure, estimate = identification.structure, identification.estimate
    noise = np.array([experiment.sensors.noise.get(o, 0.0) ** 2 for o in structure.spec.outputs])
    if np.any(noise <= 0.0):
        silent = [o for o, v in zip(structure.spec.outputs, noise) if v <= 0.0]
        raise EstimationError(f"{experiment.source}: the fitted output(s) {', '.join(silent)} have no sensor noise in [noise]; "
                              "the bounds would be zero")
    # Predicted, not fitted: the sensors' noise covariance weights the estimate's sensitivities, so the
    # bound is what the instruments allow, whatever a given draw's residuals happened to be; the noise
    # on the channels the model reads rather than integrates counts too (errors in variables).
    responses = input_noise_responses(structure.spec, [record], estimate.values, experiment.sensors.noise,
                                      seed=experiment.seed, reference=estimate.reference)
    info = errors_in_variables(estimate.sensitivities, noise, responses, estimate.names)
    names = structure.spec.parameter_names
    weak = info.weak_directions(count=3)
    unseparable = {n for w in info.unidentifiable(estimate.values) for n in w.combination}
    parameters = {}
    for i, name in enumerate(names):
        value, crb = float(estimate.values[i]), float(info.crb[i])
        rel = crb / abs(value) if value != 0.0 else float("inf")
        blanket = outside_blanket_target(name)
        target = parameter_target(experiment, name)
        if target is None and blanket:
            ok = name not in unseparable
        else:
            ok = rel <= (target if target is not None else IDENTIFIABLE_REL) and name not in unseparable
        parameters[name] = ParameterBound(value, crb, rel, target, bool(ok))
    return Evaluation(maneuver, record, trim, structure, estimate, info, parameters, weak)

