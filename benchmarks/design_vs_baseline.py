"""The designed input against Hall, Gupta and Tyler's baseline on the F-16, at equal duration and amplitude limits.

Baseline: Hall, Gupta and Tyler's lateral input (rudder half-sine pulse of 10 deg for 2.5 s, then an aileron sine
doublet of 7 deg for 2.5 s; 10 s), at the limits of ``examples/f16-lateral.toml``. Designed: what
``sidplan design`` plans for that experiment. For the parameters both models share it prints the
worst relative bound, the D-efficiency ``(det M_design / det M_baseline)^(1/p)`` and the Monte Carlo
scatter of the actual estimates against the bounds. Target: the worst relative bound at least 2x
smaller, or the same bounds in at most half the time.

    .venv/bin/python benchmarks/design_vs_baseline.py [--draws 20]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from maneuvers import load_maneuver
from planner.config import Experiment
from planner.evaluate import evaluate, is_constant
from planner.loop import design
from planner.parallel import monte_carlo

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=20)
    args = parser.parse_args()
    experiment = Experiment.read(ROOT / "examples/f16-lateral.toml")
    base = evaluate(load_maneuver(ROOT / "examples/lateral-baseline.toml"), experiment)
    plan = design(experiment, monte_carlo_draws=0)
    best = plan.final.evaluation
    common = [n for n in base.parameters if n in best.parameters and not is_constant(n)]
    print(f"F-16 at {experiment.condition.describe()}, {experiment.limits.duration:g} s, limits "
          + ", ".join(f"{c} {np.degrees(a):.1f} deg" for c, a in experiment.limits.amplitude.items()))
    print(f"{'parameter':>10} {'baseline rel %':>15} {'designed rel %':>15} {'ratio':>7}")
    for n in common:
        b, d = base.parameters[n].rel, best.parameters[n].rel
        print(f"{n:>10} {100 * b:15.2f} {100 * d:15.2f} {b / d:7.2f}")
    worst_b = max(base.parameters[n].rel for n in common)
    worst_d = max(best.parameters[n].rel for n in common)
    idx_b = [base.information.names.index(n) for n in common]
    idx_d = [best.information.names.index(n) for n in common]
    # D-efficiency on the shared parameters, from their marginal covariances.
    cov_b = base.information.covariance[np.ix_(idx_b, idx_b)]
    cov_d = best.information.covariance[np.ix_(idx_d, idx_d)]
    d_eff = np.exp((np.linalg.slogdet(cov_b)[1] - np.linalg.slogdet(cov_d)[1]) / len(common))
    print(f"worst relative bound: baseline {100 * worst_b:.2f} %, designed {100 * worst_d:.2f} % "
          f"({worst_b / worst_d:.2f}x smaller; target 2x)")
    print(f"D-efficiency of the design over the baseline: {d_eff:.2f}")
    print(f"design: {plan.message}")
    for label, evaluation in (("baseline", base), ("designed", best)):
        mc = monte_carlo(experiment, evaluation, args.draws)
        keep = [i for i, n in enumerate(mc.names) if n in common]
        print(f"Monte Carlo ({mc.draws} draws) {label}: scatter/bound median {np.median(mc.ratio[keep]):.2f}, "
              f"range {mc.ratio[keep].min():.2f}-{mc.ratio[keep].max():.2f}")


if __name__ == "__main__":
    main()
