"""The designed input against Hall, Gupta and Tyler's baseline, per objective, across the envelope.

Baseline: Hall, Gupta and Tyler's lateral input (rudder half-sine pulse of 10 deg for 2.5 s, then an
aileron sine doublet of 7 deg for 2.5 s; 10 s), flown at the limits of ``examples/f16-lateral.toml``
(10 s, aileron 7 deg, rudder 10 deg, every bound within 10 %). Designed: what ``sidplan design``
plans for that experiment with ``[design] objective = "bounds"`` and ``"time"``, at each angle of
attack, on the JSBSim F-16 (a third party's aircraft) and on the project's table aircraft. Each plan
is flown again over noise draws: the Monte Carlo scatter of the estimates over the predicted bound
should lie within 0.8-1.3.

Targets: ``bounds``, the worst relative bound at least 3x smaller than the baseline's; ``time``,
every target met in at most half the baseline's 10 s; the design itself within 60 s. The ratio
(column ``shared``) is taken with both records fitted on one model (see the shared-model rows
below): each on its own structure, a record that selects fewer terms looks tighter.

Classical rows (``classical_rows``): on JSBSim's F-16 and on the project's table aircraft, at 12
and 17.5 deg, the worst relative bound of the classical design (``[design] inputs = "classical"``:
pulses, doublets, multisteps and sines a pilot flies) against the baseline (itself a classical
sequence) and against the multisine design, on the parameters of degree one all three share, for
the example's targets and for targets out of reach. Target: the classical design at least 2x the baseline.

Flown against predicted (``_losses``): the plan's worst bound on the shared model as the fit's unknowns
join (the terms of degree one, which the linear design model sees, then the terms of degree two or more, the
constants, the initial states and biases, the noise on the channels read), beside the linear model's
prediction for the same input at the same fit. At 25 deg the plan's CY: da flew 26.0 % against 21.0 %
predicted: 21.2 % on the terms of degree one (the linear model is right on what it sees, the record's
information on CY: da per output within 5 % of the prediction), then 22.9 % with the terms of degree
two or more (Cl: alpha*beta, alpha^2*beta, Cn: alpha*beta, beta^3, which the design's own flight
selects), 25.0 % with the constants, 25.1 % with the initial states, 26.0 % with the noise on the
channels read; a worst-bound design aimed at CY: da lost most to the terms of degree two (19.5 to
26.2 %). The linear model cannot predict those terms' regressors: the lateral model reads alpha from
the record. At 12 and 17.5 deg the constants cost most: CY: rhat 8.4 to 13.8 % and 16.6 to 27.3 %
(a multisine in periodic steady state is orthogonal to a constant; the flight's transient from rest
is not). Raising the band's lower edge to 0.2 or 0.3 Hz at 17.5 deg did not decorrelate them: the
worst bound flown rose from 22 % to 38 and 49 %. (These figures are from before the search below.)

Objective ``bounds`` at 25 deg was 2.52x (12 deg 4.86x, 17.5 deg 3.72x). What moved it, measured here:
each worst-bound multisine flown as the best, on the linear model from rest, of each harmonic
assignment and eight phase sets (:data:`planner.inputs.PHASE_DRAWS`; their linear worst bounds spread
over 16.9-23.6 %, and flown on the truth they ranked alike), and overdriven up to gain 10
(:data:`planner.optimal.GAINS`): 2.85x (12 deg 5.26x, 17.5 deg 5.06x); 2.87x, 5.26x and 5.06x
with the flights' bounds taken from their sandwich covariance itself (before, its double inversion
had given the 25 deg plan's Cl: alpha^2*beta a bound 2e5 times below its Monte Carlo scatter). The opening D-optimal flight
searched the same way gave 3.03x (5.40x, 4.15x), but it changed the table aircraft's structure (see
:func:`planner.inputs.multisine_input`), so it was left out. What did not help: aiming the worst-bound
allocation at the flown bound, each relative variance weighted by the ratio of the previous
flight's variance (its nonlinear fit, with the terms of degree two, the constants, the initial states
and the noise on the channels read) to the linear model's for the same input: 2.67x against 2.65x
without, then 2.92x against 3.03x, within the spread of the structure determination; left out.
Widening the band to 16 times the fastest mode: 21.8 against 25.0 % flown on the loop's own model,
within that spread too (the reach on CY: da is 10.3 % with harmonics up to 0.6 Hz as up to the
Nyquist frequency: its information lies below 0.6 Hz). The gap to the reach
(about 10 % on the linear model against the plan's 18 %) is the multisine's: a periodic design of two
or three harmonics per channel at the peak factor it can reach, channels on disjoint harmonics,
flown from rest (24.5 % periodic, 31.8 % from rest, 20.5 % overdriven, for one design at 25 deg).

The linear model's prediction printed beside (``_losses``) and every design's information now count the
fit's unknowns (:class:`planner.unknowns.Unknowns`: the constants, the terms of degree two or more, the powers
of alpha the model file offers, the initial states), as the fit estimates them: CY: rhat flew 12.4 %
against 12.6 % predicted at 12 deg, 21.4 against 22.3 % at 17.5 deg, CY: da 22.9 against 21.0 % at 25 deg
(on the terms of degree one alone the prediction had been near the first figure of each line). Objective
``bounds``, measured after (``--no-shared --no-classical``): 5.58x at 12 deg, 4.92x at 17.5 deg, 2.87x
at 25 deg (the same plan as before), against 5.26x, 5.06x and 2.87x. On the merged tree (2026-12-21,
Monte Carlo medians 0.82, 0.94, 0.97): 5.58x, 3.74x and 2.87x. The 17.5 deg plan changed with
nothing but the information inverses taken through ``scaled_inverse`` (the change alone, flown on
the tree above, gives 3.74x; the bounds it gives differ by about 1e-13): the loop's path there turns on a
near tie, so the figure at 17.5 deg is one of at least two the same design gives, 3.7-4.9x. On the
tree with overdrive scaling a design down to its excursion limits, the ``time`` search judged on the
model of every flight and the solver's retry of an inaccurate program (e419607, 2026-12-21, ``--truth
jsbsim:f16 --objective bounds --no-classical --draws 5``): 5.58x, 4.76x and 2.87x (designs 15.0, 12.3
and 14.3 s; Monte Carlo medians 0.85, 1.08 and 0.91), 17.5 deg at the upper figure of that tie.

The objective rows' designs run as ``sidplan design`` runs them, over one process per core
(``design(..., workers=...)``, :func:`planner.parallel.design_pool`): the plan is the same bit for bit
as in one process (``tests/planner/test_parallel.py``), the ``design s`` column is the wall time on
this machine's cores. ``--iterations N`` replaces the example's ``[design] iterations = 5`` (the
loop's budget; the limits, targets and baseline stay the example's). Measured (2026-12-21, ``--objective
bounds --no-shared --no-classical --seeds 1 2 3``, 20 draws): spread over the 2 cores the 25 deg plans
are those of one process (2.87x, 3.25x, 2.96x at the example's 5 iterations; seed 2 designed in 15.7
against 24.5 s, load 2.4). With ``--iterations 8``: 25 deg 3.07x, 3.25x, 4.35x (design 52, 48, 57 s at
load 4-5; Monte Carlo median 0.94, 1.01, 1.01, range 0.82-1.23, 0.62-1.38, 0.62-1.64); 17.5 deg 3.74x,
3.99x, 4.61x (23, 22, 25 s at load 2-3; median 0.94, 0.87, 1.05); 12 deg 5.58x, 5.66x, 5.06x (60, 76,
38 s at load 3.6-4; median 0.82, 0.85, 0.90): at 12 deg the further flights change nothing but the
time (a target misses at every iteration there too, so the loop spends its budget), and at load 4
they pass 60 s; so the example keeps 5. Again at idle (load 0.5-1.7, ``--draws 0``): 12 deg 22, 33,
38 s and 25 deg 23, 34, 26 s, the same ratios.

``--seeds`` plans once per ``[design] seed`` (the phase draws and the simulated sensor noise follow it;
the plan and the shared model's baseline are flown with that seed's noise; the printed baseline row is
flown once, with the example's own seed), one row each: the loop's path turns on near
ties, so one seed's figure is one draw of it. Objective ``bounds``, seeds 1, 2 and 3, design without
Monte Carlo (2026-12-21, this tree): 25 deg 2.87x, 3.25x, 2.96x; 17.5 deg 3.74x, 3.99x, 4.86x; 12 deg
5.58x, 5.66x, 5.26x. The tie at 17.5 deg is wider than the bounds' 1e-13: with output error's step in
bounds taken through an unscaled ``pinv`` again, the baseline's fit stops 1e-6 to 2e-3 apart
(relative, Cn: beta^3 the most), the opening D-optimal flight (one phase set) flies another rudder
signal, selects CY: rhat in place of Cn: beta^3, and the loop another path. What did not help, each
on the same seeds and trims: the opening flight searched as the worst-bound ones are (both
assignments, eight phase sets, gains up to 10) kept that flight the same under that change (the
path still parted at iteration 3), but gave 3.05x, 2.42x, 3.41x at 25 deg, 4.76x, 2.35x, 5.18x at
17.5 deg and 5.71x, 4.15x, 4.85x at 12 deg: another draw, not a gain. Each harmonic's amplitude rounded
to 1 % of its channel's largest before the phase search kept the whole 17.5 deg path the same under
that change, but the figures moved within the spread (2.99x, 2.96x, 2.73x; 3.98x, 4.82x, 4.85x;
4.67x, 5.61x, 5.74x), two table-aircraft tests that hang on the phases drawn failed
(``tests/planner/test_optimal.py``, ``test_overdrive_reach.py``), and a prior moved by 1e-6 moved the
D-optimal shares by 1e-3 (a flat optimum, solved to the solver's tolerance), so no rounding step
removes the ties. At 25 deg the loop never reaches its :data:`planner.loop.PATIENCE` stop: a target
misses (CY: da, CY: phat, Cn: da) at every iteration, and the budget (``[design] iterations = 5``, four
designed flights) ends it; with 8 the worst bound on the loop's model went from 19.6 to 18.4 % over
the further flights and the ratio to 3.07x, in 73 s of design (over the 60 s).

Reach rows: on the shared model of each plan and the baseline (its estimate, linearised), the
smallest worst relative bound that any periodic input of the plan's duration, and of 5 s, within the same
limits can give (:func:`planner.optimal.reach`). It leaves out the transient from rest, so a record
flown from rest may beat it. Floor rows: on the same model, a bound that no input of 5 s within the
amplitude limits, of any form, flown from rest, beats on the linear model (:func:`planner.optimal.floor`,
from the mean square the limits allow each channel): where it is above a target, no 5 s design meets
it; where it is below, the target may still be out of reach (it leaves out the excursion limits and
the terms of degree two the fit estimates; since the run below it counts the constants and initial
states). Measured at 5 s on the
plans' models (2026-12-21): 10.3 % at 12 deg,
13.4 % at 17.5 deg and 13.3 % at 25 deg (CY: da each time; the periodic reach said 14.6, 30.4 and
19.3 %), all above the ``time`` objective's 10 %: no input of 5 s within the limits meets it there.
With the fit's unknowns counted in the design the 12 and 17.5 deg plans changed, and so did the models
these rows are taken on: re-measured (2026-12-21, ``--objective bounds time --no-shared --no-classical``),
the floor is 7.9 % at 12 deg, 12.1 % at 17.5 deg and 13.3 % at 25 deg (reach 14.1, 28.4 and 19.3 %). At
12 deg the floor no longer rules out 10 % in 5 s (it leaves out the unknowns the design now counts); the
periodic reach still puts it out of reach. The floor now counts, as the design does, the nuisances the input does not
change (the initial states, biases and the lateral constants, projected off: :mod:`planner.optimal.floor`),
and the row prints the floor of the parameters alone beside it. Re-measured (2026-12-21, ``--objective
bounds --no-shared --no-classical``): 9.6 % at 12 deg (CY: rhat; 7.9 % alone), 20.8 % at 17.5 deg (20.7 %
alone) and 14.1 % at 25 deg (13.3 % alone). At 12 deg it is still below the 10 % target, so the floor
alone does not prove 10 % in 5 s out of reach there; at 17.5 and 25 deg it does. The 17.5 deg plan of
that run was not the one above (3.74x, CY: rhat 28.1 % on the shared model, reach 29.3 % at 5 s), so its
floor is taken on another model; its 20.7 % alone against the earlier 12.1 % is that model's, not the
counting's. Objective ``time`` finds no flight of the full 10 s that meets
the 10 % targets at any of the three trims (12 deg: CY: phat, CY: rhat, CY: da, Cn: phat at 11-12 %;
17.5 deg: 11-20 %; 25 deg: CY: phat 14 %, CY: da 21 %), so there is nothing to shorten and it flies the
plan of ``bounds`` (5.58x, 4.92x, 2.87x; Monte Carlo median 0.82, 0.95, 0.97). On the table aircraft
(``--truth table --objective time``, same day) no plan meets them either: at 12 and 25 deg a full-length
flight met them on the model of the flights flown by then, so the search ran, but on the model of every
flight at the end nothing does (12 deg: the 7.07 s plan misses CY: da at 52 % and CY: rhat at 61 %,
shared 1.22x; 17.5 deg: 10 s, CY: da 47 %, 1.49x; 25 deg: 9.41 s, CY: rhat 37 %, 2.66x; Monte Carlo median
0.96, 1.01, 1.03). Those plans were the search's last choice; where no flight meets the targets on that
model, ``time`` now plans the flight nearest them there (``planner.verdict.chosen``), measured after
(same command): 12 deg 10 s, shared 1.08x; 17.5 deg 7.07 s, 2.45x; 25 deg 9.41 s, 1.45x; Monte Carlo
median 0.87, 1.02, 1.10. Nearest is judged over the targets with the rule for terms without one, as the
loop ranks; the shared column is the worst first-order bound against the baseline's, so the two can
disagree (at 12 deg the nearer flight is the less tight one there). Measured again on the tree of
bfa4ebd (2026-12-21, ``--truth jsbsim:f16 table --objective time --no-classical --draws 5``): on the
F-16 no 10 s flight meets the targets, and ``time`` flies the ``bounds`` plans, 5.58x, 4.76x and 2.87x
(Monte Carlo median 0.85, 1.08, 0.91); on the table aircraft 12 deg 10 s, shared 2.60x; 17.5 deg
7.07 s, 2.26x; 25 deg 10 s, 1.50x (median 0.90, 1.17, 1.00). At 25 deg there the linear model at the
plan's fit predicts Cn: beta at 11473 % against 11.3 % flown (1.6 % on the terms of degree one): not
traced.

Shared-model rows (``shared_model_row``, :mod:`planner.compare`): the baseline and the designed
input fitted on one model, every term either record's structure determination selected, with the
same sensors and noise, each bound relative to the same value (the JSBSim derivative probe's where
it has one). On each record's own terms the F-16 baseline's ``CY: phat`` stood in for ``CY: rhat``
too, and its bound relative to that biased value looked better than the design's. Printed: the
bounds, the worst relative bound over the first-order terms, the D-efficiency and the Monte Carlo
scatter against the bounds. Target: 2x.

    .venv/bin/python benchmarks/design_vs_baseline.py [--draws 20] [--alpha 12 17.5 25] [--truth jsbsim:f16 table]
        [--objective bounds time] [--classical-only | --no-classical] [--no-shared] [--seeds 1 2 3]

(``--classical-only`` takes its truths and angles from ``--truth`` and ``--alpha``; the issue's are 12 and 17.5.)
``--draws 0`` skips the Monte Carlo, as ``[design] monte_carlo = 0`` does, and its columns say ``not run``
(it had stopped on an empty set of fits): a quick look at the designs alone. A worst bound on the shared
model that is infinite (a term a record holds out of its fit) reads ``no finite bound``, as the verdict says it.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import time
from pathlib import Path

import numpy as np

from maneuvers import load_maneuver
from maneuvers.flyable import sequence
from planner.config import Experiment
from planner.evaluate import evaluate, is_constant
from planner.loop import design, design_problem, peak_excursions, pitch_hold_feedback, reach_of
from planner.optimal import floor
from planner.optimal.problem import record_information
from planner.parallel import default_workers, monte_carlo
from planner.plan import CONSISTENT
from sid.flight.condition import Condition
from sid.model.terms import parse_effect
from sid.truth import make_truth
from planner.compare import bound_losses, compare, relative_text
from sid.estimation.information import Information
from sid.truth.probe import probe_derivatives

ROOT = Path(__file__).resolve().parents[1]


TRUTHS = ("jsbsim:f16", "table")
"""Third-party truth first (JSBSim's F-16), then the project's own table aircraft."""

TARGETS = {"the example's 10 %": None, "out of reach, 1 %": 0.01}
"""The targets the loop designs for: the example's (it stops at the first iteration that meets them),
and out of reach, so that every iteration of the budget minimises the worst bound (the tightest
bounds the limits allow)."""


REACH_DURATION = 5.0
"""Half the baseline's 10 s, the ``time`` objective's target: the reach rows say what any input of
that length within the limits can give on the shared model (:func:`planner.optimal.reach`)."""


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
          f"{'multisine gain':>15} {'shared: classical x':>20} {'multisine x':>12}")
    cards = []
    for truth in truths:
        for alpha in alphas_deg:
            condition = dataclasses.replace(example.condition, alpha_rad=float(np.radians(alpha)))
            # the table aircraft flies open loop, as an experiment file on it does by default
            at = dataclasses.replace(example, truth=truth, condition=condition, pitch_hold=truth != "table")
            simulator = make_truth(truth, pitch_hold=at.pitch_hold)
            trim = simulator.trim(condition)
            probed = probe_derivatives(simulator, trim).parameters if truth.startswith("jsbsim:") else None
            base = evaluate(baseline_maneuver, at, truth=simulator, trim=trim)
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
                on_one = [compare(baseline_maneuver, p.final.maneuver, experiment, truth=simulator, trim=trim,
                                  truth_values=probed).ratio for p in (classical, multisine)]
                print(f"{truth:>10} {alpha:6.1f} {label:>18} {100 * worst_b:11.2f} {100 * worst_plan:17.2f} "
                      f"{worst_b / worst_plan:6.2f} {100 * worst_c:17.2f} {worst_b / worst_c:6.2f} {100 * worst_mplan:17.2f} "
                      f"{worst_b / worst_mplan:6.2f} {100 * worst_m:17.2f} {worst_b / worst_m:6.2f} {worst_c / worst_m:15.2f} "
                      f"{on_one[0]:20.2f} {on_one[1]:12.2f}")
                cards.append((f"{truth} at {alpha:g} deg, targets {label}: best classical is iteration {best.index} "
                              f"(worst {name}); classical plan: {classical.message}; multisine plan: iteration "
                              f"{multisine.best}", best.maneuver))
    print("x: the baseline's worst relative bound over the design's (target for classical: 2x); multisine gain: the "
          "best classical's worst bound over the best multisine's (above 1: the multisine is tighter); shared: the "
          "baseline's worst relative bound over each plan's, both fitted on one model (planner.compare)")
    for title, maneuver in cards:
        print(title)
        for entry in sequence(maneuver):
            print(f"    {entry.start_s:5.1f} s  {entry.channel}  {entry.shape:<20} {np.degrees(entry.amplitude):+6.1f} deg  "
                  f"width {entry.width_s:.1f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=20, help="Monte Carlo noise draws per plan")
    parser.add_argument("--alpha", type=float, nargs="+", default=[12.0, 17.5, 25.0], help="trim angles of attack, deg")
    parser.add_argument("--truth", nargs="+", default=["jsbsim:f16", "table"])
    parser.add_argument("--objective", nargs="+", default=["bounds", "time"])
    parser.add_argument("--classical-only", action="store_true", help="only the classical rows")
    parser.add_argument("--no-classical", action="store_true", help="without the classical rows")
    parser.add_argument("--no-shared", action="store_true", help="without the shared-model rows")
    parser.add_argument("--iterations", type=int, default=None,
                        help="[design] iterations, the loop's budget (default: the example's)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[],
                        help="[design] seeds to plan with, one row each (default: the example's)")
    args = parser.parse_args()
    if args.draws == 1 or args.draws < 0:
        parser.error("--draws must be 0 (no Monte Carlo) or at least 2, the fewest a scatter is taken from")
    if args.classical_only:
        classical_rows(tuple(args.truth), tuple(args.alpha))
        return
    base_experiment = Experiment.read(ROOT / "examples/f16-lateral.toml")
    if args.iterations is not None:
        if args.iterations < 1:
            parser.error("--iterations must be at least 1")
        base_experiment = dataclasses.replace(base_experiment, iterations=args.iterations)
    limits = base_experiment.limits
    print(f"limits: {limits.duration:g} s, " + ", ".join(f"{c} {math.degrees(a):.1f} deg" for c, a in limits.amplitude.items())
          + f"; targets: every relative bound within {100 * base_experiment.targets['*']:.0f} %; "
          + (f"Monte Carlo {args.draws} draws, consistent within {CONSISTENT[0]:g}-{CONSISTENT[1]:g}" if args.draws
             else "Monte Carlo not run (--draws 0)"))
    print("worst %: the plan's worst relative bound on its own structure; shared: the baseline's worst relative "
          "bound over the plan's, both fitted on one model (planner.compare), relative to the same values")
    print(f"{'truth':<11} {'alpha':>5} {'input':<9} {'T (s)':>6} {'worst %':>8} {'worst parameter':<16} "
          f"{'shared':>7} {'met':>4} {'MC median':>9} {'MC range':>10} {'design s':>8} {'MC s':>6}")
    baseline_maneuver = load_maneuver(ROOT / "examples/lateral-baseline.toml")
    for truth in args.truth:
        for alpha in args.alpha:
            experiment = dataclasses.replace(
                base_experiment, truth=truth, pitch_hold=base_experiment.pitch_hold and truth != "table",
                condition=Condition(base_experiment.condition.altitude_m, alpha_rad=math.radians(alpha)))
            simulator = make_truth(truth, pitch_hold=experiment.pitch_hold)
            trim = simulator.trim(experiment.condition)
            probed = probe_derivatives(simulator, trim).parameters if truth.startswith("jsbsim:") else None
            base = evaluate(baseline_maneuver, experiment, truth=simulator, trim=trim)
            _row(truth, alpha, "baseline", base, 1.0, base.met, _scatter(experiment, base, args.draws), None, None)
            for objective, seed in [(o, n) for o in args.objective for n in args.seeds or [experiment.seed]]:
                run = dataclasses.replace(experiment, seed=seed)
                label = objective if not args.seeds else f"{objective}/{seed}"
                start = time.perf_counter()
                plan = design(dataclasses.replace(run, objective=objective), monte_carlo_draws=0,
                              workers=default_workers())
                wall = time.perf_counter() - start
                start = time.perf_counter()
                mc = _scatter(run, plan.final.evaluation, args.draws)
                mc_wall = None if mc is None else time.perf_counter() - start
                shared = compare(baseline_maneuver, plan.final.maneuver, run, truth=simulator, trim=trim,
                                 truth_values=probed)
                _row(truth, alpha, label, plan.final.evaluation, shared.ratio, plan.met, mc, wall, mc_wall)
                print("    trade: " + ", ".join(f"{p.duration:.2f} s {100 * p.worst_rel:.1f} %" for p in plan.trade))
                (nb, wb), (nd, wd) = shared.worst("baseline"), shared.worst("design")
                print(f"    shared model: baseline {nb} {relative_text(wb)}, plan {nd} {relative_text(wd)}; plan: {plan.message}")
                reaches = [reach_of(run, shared.design, d, simulator, trim)
                           for d in sorted({plan.final.evaluation.duration, REACH_DURATION})]
                print("    reach: " + "; ".join(r.summary() for r in reaches))
                problem = design_problem(run, shared.design, REACH_DURATION, simulator, trim,
                                         pitch_hold_feedback(run, simulator, trim))
                alone = floor(dataclasses.replace(problem, count_unknowns=False)).worst
                print("    floor: " + floor(problem).summary()
                      + f"; {100 * alone[1]:.1f} % ({alone[0]}) on the parameters alone, as if the fit knew the rest")
                print(f"    flown against predicted: {_losses(run, shared, plan.final.maneuver, simulator, trim)}")
    if not args.no_shared and "jsbsim:f16" in args.truth:
        for alpha in args.alpha:
            shared_model_row(base_experiment, alpha, args.draws)
    if not args.no_classical:
        classical_rows()


def _losses(experiment, shared, maneuver, simulator, trim) -> str:
    """The plan's worst parameter on the shared model, flown (:func:`planner.compare.bound_losses`)
    beside what the linear design model at the same fit predicts for the same input."""
    name, _ = shared.worst("design")
    value = shared.values[name]
    problem = design_problem(experiment, shared.design, maneuver.duration, simulator, trim,
                             pitch_hold_feedback(experiment, simulator, trim))
    linear = Information.from_matrix(record_information(problem, maneuver), problem.parameters)
    predicted = linear.crb[problem.parameters.index(name)] / abs(value)
    return (f"{bound_losses(shared.design, name, value, experiment.sensors.noise).summary()}; the linear model at "
            f"that fit predicts {100 * predicted:.1f} %")


def shared_model_row(example, alpha: float, draws: int) -> None:
    """The example's plan against the baseline at ``alpha`` (deg) on one shared model (:func:`planner.compare.compare`)."""
    experiment = dataclasses.replace(example, condition=dataclasses.replace(example.condition, alpha_rad=math.radians(alpha)))
    truth = make_truth(experiment.truth, pitch_hold=experiment.pitch_hold)
    trim = truth.trim(experiment.condition)
    plan = design(experiment, monte_carlo_draws=0)
    result = compare(load_maneuver(ROOT / "examples/lateral-baseline.toml"), plan.final.maneuver, experiment,
                     truth=truth, trim=trim, truth_values=probe_derivatives(truth, trim).parameters)
    print(f"shared model: F-16 at {experiment.condition.describe()}, {experiment.limits.duration:g} s, limits "
          + ", ".join(f"{c} {np.degrees(a):.1f} deg" for c, a in experiment.limits.amplitude.items()))
    print(result.summary())
    print(f"target 2x; design: {plan.message}")
    if draws == 0:
        print("Monte Carlo not run (--draws 0)")
        return
    fixed = dataclasses.replace(experiment, model=result.model)
    for label, evaluation in (("baseline", result.baseline), ("designed", result.design)):
        mc = monte_carlo(fixed, evaluation, draws, truth=truth)
        keep = [i for i, n in enumerate(mc.names) if n in result.names]
        print(f"Monte Carlo ({mc.draws} draws) {label}: scatter/bound median {np.median(mc.ratio[keep]):.2f}, "
              f"range {mc.ratio[keep].min():.2f}-{mc.ratio[keep].max():.2f}")


def _scatter(experiment, evaluation, draws: int, **kwargs):
    """The Monte Carlo of ``draws`` noise draws, or None for ``--draws 0`` (as ``[design] monte_carlo = 0``:
    none run)."""
    return monte_carlo(experiment, evaluation, draws, **kwargs) if draws > 0 else None


def _row(truth, alpha, label, evaluation, shared, met, mc, wall, mc_wall) -> None:
    """One table row; ``mc`` None (``--draws 0``) prints the Monte Carlo columns as not run."""
    name, rel = evaluation.worst_bound
    if mc is None:
        scatter = f"{'not run':>9} {'':>10}"
    else:
        ratio = mc.ratio[[i for i, n in enumerate(mc.names) if not is_constant(n)]]
        scatter = f"{np.median(ratio):9.2f} {f'{ratio.min():4.2f}-{ratio.max():4.2f}':>10}"
    print(f"{truth:<11} {alpha:5.1f} {label:<9} {evaluation.duration:6.2f} {100 * rel:8.2f} {name:<16} "
          f"{shared:7.2f} {'yes' if met else 'no':>4} {scatter} {'' if wall is None else f'{wall:8.1f}':>8} "
          f"{'' if mc_wall is None else f'{mc_wall:6.1f}':>6}", flush=True)


if __name__ == "__main__":
    main()
