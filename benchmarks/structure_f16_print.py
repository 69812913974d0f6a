"""The printed tables of :mod:`benchmarks.structure_f16`'s third-party family: per record and
coefficient what each rule kept and missed, the rules' summary, why each dominant term was missed,
and the local estimates off the probe, each classified by its cause (:func:`classify`). Kept apart
from the family's flying and measuring, which it only reads."""
from __future__ import annotations

import numpy as np

from benchmarks.structure_f16 import COLLINEAR_VIF, DOMINANT_SHARE, NOISE_DRAWS, TRUTH_R2

TABLE_RULES = ("to the end, Sidak (default)", "to the end, Sidak, hierarchy", "to the end, Sidak, smoothed states", "total F, Sidak (old default)")
"""The rules the per-record table shows (the summary shows all)."""


def flown_apart(rows):
    """The header's note of the local records' repeats flown as separate records, if any."""
    times = max(len(r["case"].records) for r in rows)
    return f" (each local one flown {times} times as separate records, fitted together)" if times > 1 else ""


def print_f16(rows, rules, method="output-error"):
    rule_width = max(len(name) for name in rules)
    print("Third-party truth: JSBSim F-16 (jsbsim:f16, pitch hold), "
          f"{len({id(r['case']) for r in rows})} records{flown_apart(rows)}, the Eq. (1) pool of the variables each moves, "
          f"the rates and controls of each coefficient's own axis (Table 1); dominant: >= {100 * DOMINANT_SHARE:g} % of the truth's RMS "
          "variation along the record, in the truth's fit on the record's variables decorrelated")
    shown = [r for r in rules if r in TABLE_RULES]
    print(f"{'record':<24} {'coef':<4} {'dominant':>8}  " + "  ".join(f"{r + ': kept / missed':<40}" for r in shown))
    for row in rows:
        cells = []
        for rule in shown:
            chosen = row["rules"][rule]["selected"]
            missed = [t + ("~" if row["vif"][t] > COLLINEAR_VIF else "") for t in sorted(row["dominant"] - chosen)]
            cells.append(f"{len(chosen):>3} / {', '.join(missed) or '-':<34}")
        print(f"{row['case'].label:<24} {row['coef']:<4} {len(row['dominant']):>8}  " + "  ".join(cells))
    print("(~: collinear with the record's other dominant terms, variance inflation above "
          f"{COLLINEAR_VIF:g} in the noise-free record)")
    print()
    print(f"{'rule':<{rule_width}} {'dominant found':>14} {'coefficients all found':>22} {'local within 15 %':>17} "
          f"{'worst local':>11} {'CPU ms / coefficient':>20}")
    for rule in rules:
        found = sum(len(r["dominant"] & r["rules"][rule]["selected"]) for r in rows)
        total = sum(len(r["dominant"]) for r in rows)
        complete = sum(r["dominant"] <= r["rules"][rule]["selected"] for r in rows)
        local = [e for r in rows for e, *_ in r["rules"][rule]["local"].values()]
        times = [1e3 * r["rules"][rule]["seconds"] for r in rows]
        print(f"{rule:<{rule_width}} {found:>6} of {total:<5} {complete:>11} of {len(rows):<8} "
              f"{sum(e <= 0.15 for e in local):>8} of {len(local):<6} {100 * max(local, default=0.0):>10.1f}% {np.median(times):>7.1f} median, {max(times):.1f} max")
    first = next(iter(rules))
    chain = [e for r in rows if isinstance(r.get("chain"), dict) for e, *_ in r["chain"].values()]
    failed = sorted({r["case"].label for r in rows if isinstance(r.get("chain"), str)})
    print(f"{'  then ' + method + ' (identify)':<{rule_width}} {'':>14} {'':>22} {sum(e <= 0.15 for e in chain):>8} of {len(chain):<6} "
          f"{100 * max(chain, default=0.0):>10.1f}%   (sidplan identify's final estimate, {method} from '{first}''s structure"
          f"{'; failed on ' + ', '.join(failed) + ', whose estimates are not counted' if failed else ''})")
    for label in failed:
        print(f"  {method} on {label}: {next(r['chain'] for r in rows if r['case'].label == label)}")
    if any("chain_retest" in r for r in rows):
        print_retest(rows, rule_width, method)
    print_misses(rows, first)
    print_local_misses(rows, first, method)
    for key, what in (("linear", "measured record"), ("linear_clean", "noise-free record")):
        errors = [e for r in rows for e, *_ in r[key].values()]
        print(f"least squares on the probe's terms, no selection, on the {what}: {sum(e <= 0.15 for e in errors)} "
              f"of {len(errors)} local estimates within 15 %, worst {100 * max(errors, default=0.0):.1f} %")
    kinked = [f"{r['case'].label} {r['coef']}: {t}" for r in rows for t in r["rules"][first]["local"]
              if r["case"].probe.asymmetry(r["coef"], t) > 0.1]
    print(f"probe derivatives compared whose one-sided differences differ by more than 10 % (a breakpoint or strong curvature at the trim): "
          f"{', '.join(kinked) or 'none'}")
    missed = [(r["snr"][term], term) for r in rows for term in r["dominant"] - r["rules"][first]["selected"]]
    collinear = sum(r["vif"][term] > COLLINEAR_VIF for r in rows for term in r["dominant"] - r["rules"][first]["selected"])
    print(f"dominant terms '{first}' missed: {len(missed)}, of which {collinear} collinear (~) and "
          f"{sum(snr < 1.0 for snr, _ in missed)} with a measured regressor that is more noise than signal (SNR < 1); "
          f"median regressor SNR of the missed {np.median([snr for snr, _ in missed]) if missed else float('nan'):.2f}, "
          f"of all dominant terms {np.median([r['snr'][t] for r in rows for t in r['dominant']]):.2f}")
    print()


def miss_cause(row, term, f_in):
    """Why a dominant term was missed, from :func:`evidence` and the variance inflation: the record
    does not separate it from the other dominant terms (collinear, or least squares on them is off by
    more than 15 % even without noise: the pool's terms only approximate the truth along the record),
    the record does not excite it above the noise (partial F below F-in on the truth's own terms), or
    the rule passed over a term the record shows."""
    f, clean_error = row["evidence"][term]
    if row["vif"][term] > COLLINEAR_VIF:
        return "collinear"
    if clean_error > 0.15:
        return "not separable without noise"
    return "excitation: F below F-in" if f < f_in else "rule: the record shows it"


def print_misses(rows, rule):
    """Per dominant term ``rule`` missed: why, in the record's own figures (:func:`evidence`)."""
    print(f"dominant terms '{rule}' missed: contribution (of the truth's RMS variation along the record, beyond the truth's "
          "other terms, and alone), partial F "
          "with the truth's dominant terms alone on the measured record against the rule's F-in, variance inflation "
          "among them (noise-free), the noise-free least-squares error of the coefficient on them, and the cause:")
    shown = 0
    missed = [(r, t) for r in rows for t in sorted(r["dominant"] - r["rules"][rule]["selected"])]
    for r, term in missed:
        f, clean_error = r["evidence"][term]
        f_in = r["rules"][rule]["f_in"]
        shows = f >= f_in and clean_error <= 0.15
        shown += shows
        unique, alone = r["contribution"][term]
        draws = f"in {100 * r['kept_over_draws'][term]:.0f} %" if "kept_over_draws" in r else "not measured on"  # sweeps
        pool_r2, pool_error = r["representation"]
        print(f"  {r['case'].label:<24} {r['coef']:<3} {term:<16} {100 * unique:6.1f} % ({100 * alone:5.1f} % alone)  F {f:9.1f} / {f_in:4.1f}"
              f"  VIF {r['vif'][term]:7.1f}  noise-free error {100 * clean_error:6.0f} %  {miss_cause(r, term, f_in)}; "
              f"the whole pool, noise-free: R^2 {pool_r2:.3f} of the truth, the term off by {100 * pool_error[term]:.0f} %; "
              f"{'kept' if term in r['noise_free_selected'] else 'missed'} by the rule on the noise-free record (of "
              f"{len(r['noise_free_selected'])} terms it keeps there), {draws} of {NOISE_DRAWS} fresh noise draws")
    for r in rows:
        if "control_powers" in r:
            c = r["control_powers"]
            print(f"  {r['case'].label:<24} {r['coef']:<3} with the controls' powers offered: the truth's fit R^2 {r['truth_r2']:.3f} -> "
                  f"{c['truth_r2']:.3f}, the whole pool's noise-free R^2 {r['representation'][0]:.3f} -> {c['pool_r2']:.3f}; dominant found "
                  f"{len(r['dominant'] & r['rules'][rule]['selected'])} of {len(r['dominant'])} -> {len(c['found'])} of {len(c['dominant'])}"
                  f" (missed {', '.join(sorted(c['dominant'] - c['found'])) or '-'})")
    short = [f"{r['case'].label} {r['coef']} {r['truth_r2']:.2f}" for r in rows if r["truth_r2"] < TRUTH_R2]
    print(f"  the truth's fit short of R^2 0.99 on the pool (its dominant terms are the pool's approximation of a truth it "
          f"cannot represent, e.g. a table's kink the record crosses): {', '.join(short) or 'none'}")
    represented = [r for r in rows if r["truth_r2"] >= TRUTH_R2]
    print(f"  on the {len(represented)} coefficients the pool represents: {sum(len(r['dominant'] & r['rules'][rule]['selected']) for r in represented)} "
          f"of {sum(len(r['dominant']) for r in represented)} dominant terms found, all in {sum(r['dominant'] <= r['rules'][rule]['selected'] for r in represented)}")
    print(f"  {sum(t in r['noise_free_selected'] for r, t in missed)} of {len(missed)} missed terms kept by the rule on the noise-free record "
          "(the sensors' noise would be what hides the others)")
    print(f"  {shown} of {len(missed)} missed terms are shown by the record (partial F at least F-in with the truth's own terms, "
          "and least squares on them within 15 % without noise); the others no rule testing significance can keep")


CLASSES = ("information", "structure", "bias")


def classify(error, completed, mean_over_draws=None):
    """The cause of a local estimate off the probe by more than 15 %, from its (error, bound, ...)
    relative to the probe, the same estimator's with the completed structure
    (:func:`benchmarks.structure_f16.completed`) and, where measured, the mean error over fresh
    noise draws of the same flight. ``information``: the record cannot tell more, the error is
    within 3 of its bounds and the mean over draws (if measured) within 15 %. Otherwise the method
    misses on this record whatever the draw: ``structure`` when the completed structure halves the
    error or (without draws) brings it within 3 of its bounds (a term the rule left out, of this
    coefficient or of another the fit couples it to), ``bias`` when it does not (what the pool or
    the equations cannot represent of the truth, or the regressors' noise)."""
    e, sd = error[:2]
    if e <= 3.0 * sd and (mean_over_draws is None or mean_over_draws <= 0.15):
        return "information"
    if completed is not None and (completed[0] <= 0.5 * e or (mean_over_draws is None and completed[0] <= 3.0 * completed[1])):
        return "structure"
    return "bias"


def print_retest(rows, rule_width, method):
    """The row of ``identify --retest`` (:func:`sid.diagnosis.retest.retest`) beside ``identify``'s,
    the terms it entered per record, and each local estimate off the probe by more than 15 % with
    or without it, before and after."""
    chain = [e for r in rows if isinstance(r.get("chain_retest"), dict) for e, *_ in r["chain_retest"].values()]
    print(f"{'  then ' + method + ' + re-test':<{rule_width}} {'':>14} {'':>22} {sum(e <= 0.15 for e in chain):>8} of {len(chain):<6} "
          f"{100 * max(chain, default=0.0):>10.1f}%   (identify --retest: left-out candidates re-tested after {method})")
    entered = {}
    for r in rows:
        entered.setdefault(r["case"].label, []).extend(r.get("retest_entered", ()))
    print(f"  re-test entered {sum(map(len, entered.values()))} terms: "
          + "; ".join(f"{label}: {', '.join(terms)}" for label, terms in entered.items() if terms))
    for r in rows:
        before, after = r.get("chain"), r.get("chain_retest")
        if isinstance(after, str):
            print(f"  re-test on {r['case'].label} {r['coef']}: {after}")
            continue
        if not isinstance(before, dict) or after is None:
            continue
        for term, e in after.items():
            if term in before and max(before[term][0], e[0]) > 0.15:
                print(f"  {r['case'].label:<22} {r['coef'] + ': ' + term:<9} {100 * before[term][0]:5.1f} % ({before[term][0] / before[term][1]:4.1f} bounds)"
                      f" -> {100 * e[0]:5.1f} % ({e[0] / e[1]:4.1f} bounds)")


def print_local_misses(rows, rule, method):
    """Each local estimate of ``rule`` (the regression) or of ``method`` from its structure off the
    probe by more than 15 %, with its figures and its class (:func:`classify`), then the count per class."""
    print(f"local estimates off the probe by more than 15 %: the probe's derivative; per estimator (the regression of "
          f"'{rule}', then {method} from its structure) the estimate, its error and bound relative to the probe, the "
          "error in bounds, the error and bound with the completed structure (the probe's linear terms added), and the "
          "class; the regression's mean error and spread over fresh noise draws (and the draws within 15 %); the measured regressor's signal-to-noise "
          "ratio; least squares on the probe's terms alone on the measured record, its noise-free regressors with the "
          "measured coefficient, and the noise-free record:")
    counts = {method_: dict.fromkeys(CLASSES, 0) for method_ in ("regression", method)}
    for r in rows:
        chain, chain_full = (r.get(key) if isinstance(r.get(key), dict) else {} for key in ("chain", "chain_completed"))
        for term, error in r["rules"][rule]["local"].items():
            pairs = (("regression", error, r["completed"].get(term)), (method, chain.get(term), chain_full.get(term)))
            if not any(e is not None and e[0] > 0.15 for _, e, _ in pairs):
                continue
            cells = []
            bias, spread, within = r["draws"][term]
            for name, e, full in pairs:
                if e is None:
                    cells.append(f"{name}: -")
                    continue
                cause = classify(e, full, bias if name == "regression" else None) if e[0] > 0.15 else "within 15 %"
                counts[name][cause] = counts[name].get(cause, 0) + 1
                then = f"{100 * full[0]:3.0f} % +-{100 * full[1]:3.0f} %" if full is not None else "-"
                cells.append(f"{name} {e[2]:+.4f} {100 * e[0]:3.0f} % +-{100 * e[1]:3.0f} % ({e[0] / e[1]:4.1f}; completed {then}) {cause:<11}")
            alone = " ".join(f"{100 * r[key][term][0]:3.0f} %" if term in r[key] else "  - " for key in ("linear", "linear_clean_x", "linear_clean"))
            print(f"  {r['case'].label:<22} {r['coef'] + ': ' + term:<9} probe {r['case'].probe.derivative(r['coef'], term):+.4f}  "
                  + "  ".join(cells) + f"  {NOISE_DRAWS} draws {100 * bias:3.0f} % +-{100 * spread:3.0f} % ({100 * within:3.0f} % within 15 %)  SNR {r['snr'][term]:5.1f}  alone {alone}")
    for name, per in counts.items():
        print(f"  {name}: " + ", ".join(f"{per[c]} {c}" for c in CLASSES) + " (of the estimates off by more than 15 %)")
