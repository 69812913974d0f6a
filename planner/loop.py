"""The iterative input design of Hall, Gupta and Tyler: design on a simple model, verify on the complex one, refine.

1. A baseline of doublets (one per channel, in sequence) is flown on the truth; structure
   determination and maximum likelihood on that record give the identification model's structure
   and prior values.
2. Each iteration linearises the identification model at those values about the trim (python-
   control), takes the band of its modes, and designs a multisine by convex optimisation (cvxpy):
   D-optimal first, then minimising the worst relative bound of the parameters that miss their
   targets. The design flies on the nonlinear truth with the sensors' noise; its bounds are
   recomputed there and the estimate becomes the next prior (re-linearising about the region flown).
3. Where the nonlinear flight overshoots an excursion limit the amplitudes are scaled down; the loop
   ends when every target is met or the iteration budget is spent, with the best plan and, when a
   target is out of reach, the parameters that miss and the limits that bind.
"""
from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable

import numpy as np

from maneuvers import Doublet, Maneuver
from planner.config import Experiment
from planner.evaluate import Evaluation, evaluate, is_constant
from planner.linear import excitation_band, linearise_model, modes
from planner.optimal import DesignProblem, design_multisine
from planner.parallel import monte_carlo
from planner.plan import Iteration, Plan
from sid.condition import TrimPoint
from sid.errors import ConfigError
from sid.truth import make_truth
from sid.truth.base import TruthSimulator

BASELINE_AMPLITUDE = 0.5
"""Baseline doublets use this fraction of each channel's amplitude limit."""


def peak_excursions(evaluation: Evaluation, trim: TrimPoint, channels) -> dict[str, float]:
    """Largest |channel - trim value| of the flown record, for the channels with an excursion limit."""
    record = evaluation.record
    return {c: float(np.max(np.abs(record[c] - trim.state.get(c, 0.0)))) for c in channels if c in record}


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


def design(
    experiment: Experiment,
    *,
    progress: Callable[[str], None] | None = None,
    monte_carlo_draws: int | None = None,
    scheduler: str | None = None,
) -> Plan:
    """Run the loop of the module docstring on ``experiment``; returns every iteration and the plan."""
    if experiment.limits is None:
        raise ConfigError(f"{experiment.source}: design needs a [limits] table (duration and the channels it may use)")
    say = progress or (lambda line: None)
    timings: dict[str, float] = {}
    clock = time.perf_counter()
    truth: TruthSimulator = make_truth(experiment.truth, pitch_hold=experiment.pitch_hold)
    trim = truth.trim(experiment.condition)
    timings["trim"] = time.perf_counter() - clock
    limits = experiment.limits

    clock = time.perf_counter()
    first = baseline(experiment)
    current = evaluate(first, experiment, truth=truth, trim=trim)
    iterations = [Iteration(0, first, current, "baseline: a doublet per channel at half its amplitude limit")]
    say(_line(iterations[-1]))
    timings["baseline"] = time.perf_counter() - clock

    scale = 1.0
    binding: tuple[str, ...] = ()
    clock = time.perf_counter()
    for index in range(1, experiment.iterations):
        if iterations[-1].evaluation.met and index > 1:
            break
        prior = current
        spec = prior.structure.spec
        theta = prior.estimate.values[: len(spec.parameter_names)]
        missing = [n for n, b in prior.parameters.items() if not b.identifiable and not is_constant(n)]
        criterion = "D" if index == 1 or not missing else "worst"
        problem = DesignProblem(
            spec=spec, theta=theta, aircraft=truth.aircraft, trim=trim, channels=limits.channels,
            amplitude={c: scale * a for c, a in limits.amplitude.items()}, duration=limits.duration,
            dt=1.0 / experiment.rate_hz, noise=experiment.sensors.noise,
            excursion={c: v for c, v in limits.excursion.items()},
        )
        sys = linearise_model(spec, theta, truth.aircraft, trim, inputs=limits.channels)
        band = excitation_band(modes(sys, trim.state["V"]), limits.channels)
        targets = [n for n in missing if n in problem.parameters] or None
        optimal = design_multisine(problem, band, criterion=criterion, targets=targets if criterion == "worst" else None)
        binding = optimal.binding
        maneuver = optimal.maneuver(seed=experiment.seed + index, name=f"optimal multisine {index}")
        current = evaluate(maneuver, experiment, truth=truth, trim=trim)
        peaks = peak_excursions(current, trim, limits.excursion)
        over = {c: peaks[c] / limits.excursion[c] for c in peaks if peaks[c] > limits.excursion[c]}
        change = (f"{'D-optimal' if criterion == 'D' else 'worst-bound'} multisine over {band[0]:.2f}-{band[1]:.2f} Hz"
                  + (f" for {', '.join(targets)}" if targets and criterion == "worst" else "")
                  + f", prior from iteration {index - 1}")
        if over:
            worst_channel = max(over, key=over.get)
            scale = scale / over[worst_channel]
            change += (f"; the nonlinear flight overshot the {worst_channel} limit by {100 * (over[worst_channel] - 1):.0f} %,"
                       f" amplitudes scaled to {100 * scale:.0f} % next")
        predicted = {n: float(c / abs(v)) for n, c, v in zip(optimal.parameters, optimal.crb, problem.values) if v != 0.0}
        iterations.append(Iteration(index, maneuver, current, change, predicted))
        say(_line(iterations[-1]))
        if current.met and not over:
            break
    timings["design iterations"] = time.perf_counter() - clock

    admissible = [it for it in iterations if _within(it, trim, experiment)] or iterations
    best = min(admissible, key=lambda it: it.evaluation.worst[1])
    met = best.evaluation.met
    message = _verdict(best, binding, met)
    plan = Plan(experiment, iterations, best.index, met, message, None, timings)
    draws = experiment.monte_carlo if monte_carlo_draws is None else monte_carlo_draws
    if draws > 0:
        clock = time.perf_counter()
        say(f"Monte Carlo: {draws} noise draws of the plan")
        plan = dataclasses.replace(plan, monte_carlo=monte_carlo(experiment, best.evaluation, draws, truth=truth, scheduler=scheduler,
                                                                     progress=say))
        timings["monte carlo"] = time.perf_counter() - clock
    return plan


def _within(iteration: Iteration, trim: TrimPoint, experiment: Experiment) -> bool:
    limits = experiment.limits.excursion
    peaks = peak_excursions(iteration.evaluation, trim, limits)
    return all(peaks[c] <= limits[c] for c in peaks)


def _line(iteration: Iteration) -> str:
    name, ratio = iteration.evaluation.worst
    ok = sum(b.identifiable for b in iteration.evaluation.parameters.values())
    return (f"iteration {iteration.index}: {ok}/{len(iteration.evaluation.parameters)} parameters meet their "
            f"targets; worst {name} at {ratio:.2f} x its target ({iteration.change})")


def _verdict(best: Iteration, binding: tuple[str, ...], met: bool) -> str:
    params = best.evaluation.parameters
    if met:
        return f"every target is met by iteration {best.index}: all {len(params)} parameters identifiable"
    missing = [(n, b) for n, b in params.items() if not b.identifiable]
    missing_text = ", ".join(f"{n} ({100 * b.rel:.0f} % against {100 * (b.target or 0.5):.0f} %)" for n, b in missing)
    limit_text = ", ".join(binding) if binding else "the maneuver's duration"
    return (f"the targets cannot be met within the limits: {missing_text} miss; the best plan is iteration {best.index}; "
            f"binding: {limit_text}")
