"""The designed input against Hall, Gupta and Tyler's baseline, per objective, across the envelope.

Baseline: Hall, Gupta and Tyler's lateral input (rudder half-sine pulse of 10 deg for 2.5 s, then an
aileron sine doublet of 7 deg for 2.5 s; 10 s), flown at the limits of ``examples/f16-lateral.toml``
(10 s, aileron 7 deg, rudder 10 deg, every bound within 10 %). Designed: what ``sidplan design``
plans for that experiment with ``[design] objective = "bounds"`` and ``"time"``, at each angle of
attack, on the JSBSim F-16 (a third party's aircraft) and on the project's table aircraft. Each plan
is flown again over noise draws: the Monte Carlo scatter of the estimates over the predicted bound
should lie within 0.8-1.3.

Targets: ``bounds``, the worst relative bound at least 3x smaller than the baseline's; ``time``,
every target met in at most half the baseline's 10 s; the design itself within 60 s.

    .venv/bin/python benchmarks/design_vs_baseline.py [--draws 20] [--alpha 12 17.5 25] [--truth jsbsim:f16 table]
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import time
from pathlib import Path

import numpy as np

from maneuvers import load_maneuver
from planner.config import Experiment
from planner.evaluate import evaluate, is_constant
from planner.loop import design
from planner.parallel import monte_carlo
from planner.plan import CONSISTENT
from sid.flight.condition import Condition

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=20, help="Monte Carlo noise draws per plan")
    parser.add_argument("--alpha", type=float, nargs="+", default=[12.0, 17.5, 25.0], help="trim angles of attack, deg")
    parser.add_argument("--truth", nargs="+", default=["jsbsim:f16", "table"])
    parser.add_argument("--objective", nargs="+", default=["bounds", "time"])
    args = parser.parse_args()
    base_experiment = Experiment.read(ROOT / "examples/f16-lateral.toml")
    limits = base_experiment.limits
    print(f"limits: {limits.duration:g} s, " + ", ".join(f"{c} {math.degrees(a):.1f} deg" for c, a in limits.amplitude.items())
          + f"; targets: every relative bound within {100 * base_experiment.targets['*']:.0f} %; "
          f"Monte Carlo {args.draws} draws, consistent within {CONSISTENT[0]:g}-{CONSISTENT[1]:g}")
    print(f"{'truth':<11} {'alpha':>5} {'input':<9} {'T (s)':>6} {'worst %':>8} {'worst parameter':<16} "
          f"{'base/it':>7} {'met':>4} {'MC median':>9} {'MC range':>10} {'design s':>8} {'MC s':>6}")
    for truth in args.truth:
        for alpha in args.alpha:
            experiment = dataclasses.replace(
                base_experiment, truth=truth, pitch_hold=base_experiment.pitch_hold and truth != "table",
                condition=Condition(base_experiment.condition.altitude_m, alpha_rad=math.radians(alpha)))
            base = evaluate(load_maneuver(ROOT / "examples/lateral-baseline.toml"), experiment)
            _row(truth, alpha, "baseline", base, base, base.met, monte_carlo(experiment, base, args.draws), None, None)
            for objective in args.objective:
                start = time.perf_counter()
                plan = design(dataclasses.replace(experiment, objective=objective), monte_carlo_draws=0)
                wall = time.perf_counter() - start
                start = time.perf_counter()
                mc = monte_carlo(experiment, plan.final.evaluation, args.draws)
                _row(truth, alpha, objective, plan.final.evaluation, base, plan.met, mc, wall,
                     time.perf_counter() - start)
                print("    trade: " + ", ".join(f"{p.duration:.2f} s {100 * p.worst_rel:.1f} %" for p in plan.trade))


def _row(truth, alpha, label, evaluation, base, met, mc, wall, mc_wall) -> None:
    name, rel = evaluation.worst_bound
    ratio = mc.ratio[[i for i, n in enumerate(mc.names) if not is_constant(n)]]
    print(f"{truth:<11} {alpha:5.1f} {label:<9} {evaluation.duration:6.2f} {100 * rel:8.2f} {name:<16} "
          f"{base.worst_bound[1] / rel:7.2f} {'yes' if met else 'no':>4} {np.median(ratio):9.2f} "
          f"{ratio.min():4.2f}-{ratio.max():4.2f} {'' if wall is None else f'{wall:8.1f}':>8} "
          f"{'' if mc_wall is None else f'{mc_wall:6.1f}':>6}", flush=True)


if __name__ == "__main__":
    main()
