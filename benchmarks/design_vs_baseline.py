"""The designed input against Hall, Gupta and Tyler's baseline on the F-16, at equal duration and amplitude limits.

Baseline: Hall, Gupta and Tyler's lateral input (rudder half-sine pulse of 10 deg for 2.5 s, then an aileron sine
doublet of 7 deg for 2.5 s; 10 s), at the limits of ``examples/f16-lateral.toml``. Designed: what
``sidplan design`` plans for that experiment. For the parameters both models share it prints the
worst relative bound, the D-efficiency ``(det M_design / det M_baseline)^(1/p)`` and the Monte Carlo
scatter of the actual estimates against the bounds. Target: the worst relative bound at least 2x
smaller, or the same bounds in at most half the time.

Classical rows (``classical_rows``): on JSBSim's F-16 and on the project's table aircraft, at 12
and 17.5 deg, the worst relative bound of the classical design (``[design] inputs = "classical"``:
pulses, doublets, multisteps and sines a pilot flies) against the baseline (itself a classical
sequence) and against the multisine design, on the parameters of degree one all three share, for
the example's targets and for targets out of reach. Target: the classical design at least 2x the baseline.

    .venv/bin/python benchmarks/design_vs_baseline.py [--draws 20] [--classical-only]
"""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from maneuvers import load_maneuver
from maneuvers.flyable import sequence
from planner.config import Experiment
from planner.evaluate import evaluate, is_constant
from planner.loop import design, peak_excursions
from planner.parallel import monte_carlo
from sid.model.terms import parse_effect
from sid.truth import make_truth

ROOT = Path(__file__).resolve().parents[1]


TRUTHS = ("jsbsim:f16", "table")
"""Third-party truth first (JSBSim's F-16), then the project's own table aircraft."""

TARGETS = {"the example's 10 %": None, "out of reach, 1 %": 0.01}
"""The targets the loop designs for: the example's (it stops at the first iteration that meets them),
and out of reach, so that every iteration of the budget minimises the worst bound (the tightest
bounds the limits allow)."""


def _worst(evaluation, names) -> tuple[float, str]:
    name = max(names, key=lambda n: evaluation.parameters[n].rel)
    return evaluation.parameters[name].rel, name


def _flown(plan, trim) -> list:
    """The plan's designed iterations that kept the excursion limits in the nonlinear flight."""
    limits = plan.experiment.limits.excursion
    return [it for it in plan.iterations[1:]
            if all(peak <= limits[c] for c, peak in peak_excursions(it.evaluation, trim, limits).items())]


def classical_rows(truths=TRUTHS, alphas_deg=(12.0, 17.5)) -> None:
    """The classical design against the baseline and the multisine design, per truth, trim angle of
    attack and targets.

    ``plan`` is each form's plan as the loop chose it; ``best`` the best of each form's designed
    iterations that kept the limits. Both on the parameters of degree one that every flight
    identifies, which the linear design aims at: terms such as ``alpha*beta`` come with
    large-amplitude flight, and the loop chooses by the worst bound over each flight's own structure."""
    example = Experiment.read(ROOT / "examples/f16-lateral.toml")
    baseline_maneuver = load_maneuver(ROOT / "examples/lateral-baseline.toml")
    print(f"{'truth':>10} {'alpha':>6} {'targets':>18} {'baseline %':>11} {'classical plan %':>17} {'x':>6} "
          f"{'best classical %':>17} {'x':>6} {'multisine plan %':>17} {'x':>6} {'best multisine %':>17} {'x':>6} "
          f"{'multisine gain':>15}")
    cards = []
    for truth in truths:
        for alpha in alphas_deg:
            condition = dataclasses.replace(example.condition, alpha_rad=float(np.radians(alpha)))
            # the table aircraft flies open loop, as an experiment file on it does by default
            at = dataclasses.replace(example, truth=truth, condition=condition, pitch_hold=truth != "table")
            trim = make_truth(truth, pitch_hold=at.pitch_hold).trim(condition)
            base = evaluate(baseline_maneuver, at)
            for label, target in TARGETS.items():
                experiment = at if target is None else dataclasses.replace(at, targets={"*": target})
                classical = design(dataclasses.replace(experiment, inputs="classical"), monte_carlo_draws=0)
                multisine = design(experiment, monte_carlo_draws=0)
                flown_c, flown_m = _flown(classical, trim), _flown(multisine, trim)
                designed = [it.evaluation for it in flown_c + flown_m] + [classical.final.evaluation,
                                                                          multisine.final.evaluation]
                common = [n for n in base.parameters
                          if parse_effect(n).term.degree == 1 and all(n in e.parameters for e in designed)]
                worst_b, _ = _worst(base, common)
                worst_plan, _ = _worst(classical.final.evaluation, common)
                worst_mplan, _ = _worst(multisine.final.evaluation, common)
                best = min(flown_c, key=lambda it: _worst(it.evaluation, common))
                worst_c, name = _worst(best.evaluation, common)
                worst_m, _ = min(_worst(it.evaluation, common) for it in flown_m)
                print(f"{truth:>10} {alpha:6.1f} {label:>18} {100 * worst_b:11.2f} {100 * worst_plan:17.2f} "
                      f"{worst_b / worst_plan:6.2f} {100 * worst_c:17.2f} {worst_b / worst_c:6.2f} {100 * worst_mplan:17.2f} "
                      f"{worst_b / worst_mplan:6.2f} {100 * worst_m:17.2f} {worst_b / worst_m:6.2f} {worst_c / worst_m:15.2f}")
                cards.append((f"{truth} at {alpha:g} deg, targets {label}: best classical is iteration {best.index} "
                              f"(worst {name}); classical plan: {classical.message}; multisine plan: iteration "
                              f"{multisine.best}", best.maneuver))
    print("x: the baseline's worst relative bound over the design's (target for classical: 2x); multisine gain: the "
          "best classical's worst bound over the best multisine's (above 1: the multisine is tighter)")
    for title, maneuver in cards:
        print(title)
        for entry in sequence(maneuver):
            print(f"    {entry.start_s:5.1f} s  {entry.channel}  {entry.shape:<20} {np.degrees(entry.amplitude):+6.1f} deg  "
                  f"width {entry.width_s:.1f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=20)
    parser.add_argument("--classical-only", action="store_true", help="only the classical rows")
    args = parser.parse_args()
    if args.classical_only:
        classical_rows()
        return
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
    classical_rows()


if __name__ == "__main__":
    main()
