"""The designed input against Hall, Gupta and Tyler's baseline on the F-16, at equal duration and amplitude limits.

Baseline: Hall, Gupta and Tyler's lateral input (rudder half-sine pulse of 10 deg for 2.5 s, then an aileron sine
doublet of 7 deg for 2.5 s; 10 s), at the limits of ``examples/f16-lateral.toml``. Designed: what
``sidplan design`` plans for that experiment. Both records are fitted on the same model, every term
either record's structure determination selected, with the same sensors and noise, and every bound
is relative to the same value, the JSBSim derivative probe's where it has one
(:mod:`planner.compare`: on each record's own terms the F-16 baseline's ``CY: phat`` stood in for
``CY: rhat`` too, and its bound relative to that biased value looked better than the design's). It
prints the bounds, the worst relative bound over the first-order terms (those a blanket target
covers), the D-efficiency ``(det Cov_baseline / det Cov_design)^(1/p)`` and the Monte Carlo scatter of
the actual estimates against the bounds. Target: the worst relative bound at least 2x smaller, or
the same bounds in at most half the time.

    .venv/bin/python benchmarks/design_vs_baseline.py [--draws 20] [--alpha 17.5]
"""
from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path

import numpy as np

from maneuvers import load_maneuver
from planner.compare import compare
from planner.config import Experiment
from planner.loop import design
from planner.parallel import monte_carlo
from sid.truth import make_truth
from sid.truth.probe import probe_derivatives

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=20)
    parser.add_argument("--alpha", type=float, help="trim angle of attack, deg (default: the example's)")
    args = parser.parse_args()
    experiment = Experiment.read(ROOT / "examples/f16-lateral.toml")
    if args.alpha is not None:
        experiment = dataclasses.replace(
            experiment, condition=dataclasses.replace(experiment.condition, alpha_rad=math.radians(args.alpha)))
    truth = make_truth(experiment.truth, pitch_hold=experiment.pitch_hold)
    trim = truth.trim(experiment.condition)
    plan = design(experiment, monte_carlo_draws=0)
    result = compare(load_maneuver(ROOT / "examples/lateral-baseline.toml"), plan.final.maneuver, experiment,
                     truth=truth, trim=trim, truth_values=probe_derivatives(truth, trim).parameters)
    print(f"F-16 at {experiment.condition.describe()}, {experiment.limits.duration:g} s, limits "
          + ", ".join(f"{c} {np.degrees(a):.1f} deg" for c, a in experiment.limits.amplitude.items()))
    print(result.summary())
    print(f"target 2x; design: {plan.message}")
    fixed = dataclasses.replace(experiment, model=result.model)
    for label, evaluation in (("baseline", result.baseline), ("designed", result.design)):
        mc = monte_carlo(fixed, evaluation, args.draws, truth=truth)
        keep = [i for i, n in enumerate(mc.names) if n in result.names]
        print(f"Monte Carlo ({mc.draws} draws) {label}: scatter/bound median {np.median(mc.ratio[keep]):.2f}, "
              f"range {mc.ratio[keep].min():.2f}-{mc.ratio[keep].max():.2f}")


if __name__ == "__main__":
    main()
