"""Monte Carlo confirmation of a plan: K noise draws, the estimates' actual scatter against the bounds.

Without process noise a noise draw costs no new flight: the clean record of the plan is flown once
and each draw adds the sensors' noise to it (:meth:`sid.sensors.SensorModel.apply`). The draws'
maximum-likelihood fits run in local processes by default, or on a Dask cluster when a scheduler
address is given (the ``dask`` extra).
"""
from __future__ import annotations

import concurrent.futures
import os
from collections.abc import Callable, Iterator, Mapping, Sequence

import numpy as np

from planner.config import Experiment
from planner.evaluate import Evaluation
from planner.plan import MonteCarlo
from sid.errors import ConfigError, EstimationError
from sid.estimation.output_error import OutputError
from sid.model import ModelSpec
from sid.record import FlightRecord
from sid.truth import make_truth
from sid.truth.base import TruthSimulator

GAUSS_NEWTON_ITERATIONS = 10
"""Each draw starts at the plan's estimate (initial states included), so a few iterations converge."""


def _fit_draw(spec: ModelSpec, clean: FlightRecord, experiment_noise: dict, seed: int, start: np.ndarray) -> np.ndarray:
    from sid.sensors import SensorModel

    data = SensorModel(noise=experiment_noise).apply(clean.data, seed)
    record = clean.replace(data=data)
    try:
        result = OutputError(spec, max_iter=GAUSS_NEWTON_ITERATIONS, check_identifiable=False).fit(record, start).result_
    except EstimationError:
        return np.full(len(spec.parameter_names), np.nan)
    return result.values[: len(spec.parameter_names)]


def monte_carlo(
    experiment: Experiment,
    evaluation: Evaluation,
    draws: int,
    *,
    truth: TruthSimulator | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> MonteCarlo:
    """Fit ``draws`` noisy copies of ``evaluation``'s flight and compare the scatter with its bounds;
    ``progress`` gets a line as the draws are fitted."""
    truth = make_truth(experiment.truth, pitch_hold=experiment.pitch_hold) if truth is None else truth
    samples = evaluation.maneuver.sample(experiment.rate_hz)
    clean = truth.fly({"t": samples.t, "de": samples.de, "da": samples.da, "dr": samples.dr}, evaluation.trim,
                      sensors=experiment.sensors.noiseless(), seed=experiment.seed)
    spec = evaluation.structure.spec
    start = evaluation.estimate.values  # initial states too: every draw flies the same clean flight
    seeds = [experiment.seed + 1000 + k for k in range(draws)]
    estimates = fit_draws(spec, clean, experiment.sensors.noise, seeds, start, scheduler=scheduler, workers=workers,
                          progress=progress)
    good = np.all(np.isfinite(estimates), axis=1)
    if good.sum() < 2:
        raise EstimationError(f"the Monte Carlo fits failed for {draws - good.sum()} of {draws} draws")
    names = tuple(spec.parameter_names)
    crb = np.array([evaluation.parameters[n].crb for n in names])
    return MonteCarlo(int(good.sum()), names, estimates[good].mean(axis=0), estimates[good].std(axis=0, ddof=1), crb)


def fit_draws(
    spec: ModelSpec,
    clean: FlightRecord,
    noise: Mapping[str, float],
    seeds: Sequence[int],
    start: np.ndarray,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> np.ndarray:
    """Output-error estimates ``(len(seeds), p)`` of ``spec`` on noisy copies of ``clean`` (NaN rows where a fit failed).

    ``noise`` is channel -> standard deviation (SI); each seed draws one copy. ``progress`` gets a
    line each time about a tenth of the draws more are fitted.
    """
    args = [(spec, clean, dict(noise), s, start) for s in seeds]
    results = []
    every = max(1, len(args) // 10)
    for k, estimate in enumerate(_run(args, scheduler, workers), 1):
        results.append(estimate)
        if progress is not None and (k % every == 0 or k == len(args)):
            progress(f"Monte Carlo: {k} of {len(args)} draws fitted")
    return np.array(results)


def _run(args: Sequence[tuple], scheduler: str | None, workers: int | None) -> Iterator[np.ndarray]:
    if scheduler is not None:
        try:
            from distributed import Client
        except ImportError:
            raise ConfigError("--scheduler needs Dask: pip install 'sidplan[dask]'") from None
        with Client(scheduler) as client:
            futures = client.map(lambda a: _fit_draw(*a), list(args), pure=False)
            yield from client.gather(futures)
            return
    workers = workers or min(len(args), os.cpu_count() or 1)
    if workers <= 1:
        yield from (_fit_draw(*a) for a in args)
        return
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers) as pool:
        yield from pool.map(_fit_draw, *zip(*args))
