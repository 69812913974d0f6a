"""How often the default rule keeps the F-16's dominant terms over fresh noise draws, as the local
records are flown more times: one command for the figures the structure benchmark's paragraph "More
records" (:mod:`benchmarks.structure`) quotes.

:mod:`benchmarks.structure`'s F-16 family judges one draw of the sensors' noise: a dominant term it
finds may have been found by luck, one it misses may be kept in most draws. Here the benchmark's own
longitudinal record at a trim (its inputs and seeds, :func:`benchmarks.structure_f16.f16_cases`) is
flown ``N`` times as separate records, and the sensors' noise drawn afresh on its noise-free flight
``--draws`` times (the generator of :func:`benchmarks.structure_f16.noise_draws`): per coefficient,
the dominant terms, those the benchmark's draw misses, the fraction of draws in which the rule keeps
each and all of them, and the commonest sets it misses. ``--peak-deg`` sizes the elevator 3-2-1-1s
for another alpha peak than :data:`benchmarks.structure_f16.LOCAL_PEAKS`' 2 deg, and prints the
elevator's excursion (it should stay on its side of zero, where JSBSim's tables break in ``de``).

Measured (``--draws 40``, ``N`` = 1 / 3 / 5 / 7; each run about half a minute), the default rule on
CX of the longitudinal records (kept in percent of the draws, median partial F with the truth's
terms in brackets, F-in about 7.4):

- 22.5 deg (dominant ``alpha``, ``alpha*de``, ``alpha^2``, ``de``, ``qhat``): all five kept in none
  of the draws at any ``N``. ``de`` 5 / 22 / 55 / 62 % (2.3 / 6.9 / 12.6 / 17.9: about 2.4 a record,
  the F-in reached between three and four records in the median draw; the benchmark's draw had 1.9
  at three), ``alpha`` 65 /
  70 / 70 / 68 % (1.0 / 2.6 / 4.8 / 5.2), ``alpha*de`` 8 / 25 / 28 / 30 % (0.5 / 1.1 / 1.3 / 1.6).
  With five and seven records the commonest misses are ``alpha*de`` alone and ``alpha`` alone: they
  stand in for each other. ``de`` is a control, not a deviation, in the expansion, so ``alpha*de``
  is ``de_trim * alpha`` plus ``alpha * (de - de_trim)``, and the pitch hold moves ``de - de_trim``
  with ``alpha``, which ties the rest to ``alpha^2``: least squares on the five alone is 18 % off
  on ``alpha`` without noise (variance inflation 8.8; the benchmark's miss list). More records give ``de`` its information,
  not what separates ``alpha`` from ``alpha*de``.
- 27.5 deg: ``alpha^2`` kept in 12 / 40 / 60 / 78 % (10.6 / 37 / 58 / 79: the record shows it, and
  the rule keeps a stand-in from the pool instead); all four kept in 5 / 40 / 60 / 78 %, the
  benchmark's draw finding them from three records on. 17.5 deg: all four in 45 / 92 / 100 / 100 %
  (``de`` 8.2 / 23 / 39 / 56). 7.5 and 12.5 deg: 92-100 % from one record on.
- CZ and Cm at 22.5 deg: all kept in every draw from one record on.

The exchange (``--rule "to the end, Sidak, exchange"``, :mod:`sid.structure.exchange`: a selected
term swapped for a candidate while that lowers the residual and every term keeps F-out), same draws:

- 27.5 deg: ``alpha^2`` kept in 20 / 72 / 90 / 92 % (default 12 / 40 / 60 / 78 %), all four in
  5 / 70 / 90 / 92 % (5 / 40 / 60 / 78 %). The stand-in is ``alpha^2*de`` (``de`` a control, not a
  deviation, so it is mostly ``de_trim * alpha^2``); at three records every draw the exchange
  leaves it in (10 of 40) is one where it fits the draw better than ``alpha^2`` (SSE 0.02 to 0.6 %
  lower with the same other terms): information, not path.
- 22.5 deg: all five in none of the draws, as the default; ``alpha`` 45 / 65 / 65 / 72 % (default
  65 / 70 / 70 / 68), ``alpha*de`` 28 / 22 / 32 / 25 % (8 / 25 / 28 / 30), ``alpha^2`` 60 / 60 / 72
  / 70 % (72 / 57 / 72 / 70): the swaps trade ``alpha`` and ``alpha*de`` for each other, which the
  record does not separate.

Controls as deviations too (``--control-deviations mean``, an experiment for a decision, not what
the model's terms do: the contract's reference point shifts only alpha and beta): in every product
``de`` is ``de - de_ref``, the first record's mean elevator (``trim``: the trim's gives the same
figures to the draw), so ``alpha*de`` loses its ``de_trim * alpha`` and ``alpha^2*de`` its
``de_trim * alpha^2``; degree-one ``de`` unchanged; the dominant terms from the same shifted pool.
The dominant sets do not change (with the constant and ``alpha`` among them the shifted terms span
what the contract's do), and among the dominant terms' partial F and noise-free errors only
``alpha``'s change (the term the old products copied); CX, same draws, ``N`` = 1 / 3 / 5 / 7,
contract -> shifted:

- 22.5 deg: ``alpha`` kept 65 / 70 / 70 / 68 -> 70 / 98 / 98 / 98 %, its partial F 1.0 / 2.6 / 4.8 /
  5.2 -> 14.6 / 44 / 70 / 97, its noise-free least-squares error 18 -> 0 %, its variance inflation
  among the five 8.8 -> 1.2 (``alpha*de`` 9.1 -> 1.8); ``alpha^2`` 72 / 57 / 72 / 70 -> 88 / 100 /
  100 / 100 %, ``de`` 5 / 22 / 55 / 62 -> 5 / 38 / 75 / 88 %. But all five kept in 0 / 0 / 0 / 0 ->
  0 / 0 / 2 / 2 %: ``alpha*de`` is kept 8 / 25 / 28 / 30 -> 0 / 0 / 2 / 2 %, its partial F 0.5 / 1.1 /
  1.3 / 1.6 and noise-free error 17 % unchanged (the same column span): what the contract's pool kept
  under that name was mostly the copy of ``alpha``, and the elevator's own cross term is below any
  F-in in these records. The benchmark's draw misses ``alpha`` and ``de`` at three records, ``alpha``
  at five -> ``alpha*de`` and ``de`` at three, none at five. Other terms kept a draw 0.3 / 0.5 /
  0.3 / 0.4 -> 0.1 / 0.1 / 0.1 / 0.3.
- 27.5 deg: all four kept 5 / 40 / 60 / 78 -> 20 / 92 / 100 / 100 % (``alpha^2`` 12 / 40 / 60 / 78 ->
  65 / 98 / 100 / 100 %, partial F unchanged, 10.6 / 37 / 58 / 79): the stand-in ``alpha^2*de`` is
  no longer a copy of ``alpha^2``, more than the exchange gives (above). Other terms kept a draw 0.8
  / 0.6 / 0.5 / 0.4 -> 0.2 / 0.1 / 0.1 / 0.1.
- 17.5 deg: all four 45 / 92 / 100 / 100 -> 48 / 95 / 100 / 100 %. CZ and Cm at 17.5, 22.5 and 27.5
  deg: all kept in every draw from three records on, either way.

Not measured: the structure benchmark's full F-16 family with the shifted pool (its local estimates
go through ``identify`` and the probe's model derivatives, which evaluate the terms as the contract
does, so the option would need sid's terms, or a copy of them, to take it), the alpha sweeps (where
``de`` moves far from any one reference) and the lateral records (``da`` and ``dr`` trim at zero
there, so the shift hardly moves them).

A larger elevator input (``--peak-deg 2.4``) at 22.5 deg keeps alpha within 20.1-24.9 deg (the
cell's edges are 20 and 25) and ``de`` within -9.2..0.0 deg; it raises ``de``'s partial F by 40-45 %
(9.9 / 18.0 / 25.4 with three, five and seven records) and keeps ``de`` in 55 / 92 / 92 % of the
draws, but all five in 0 / 0 / 8 %: ``alpha`` and ``alpha*de`` still stand in for each other (60 and
40 % with three records). At the other trims the same sizing carries the elevator past zero (12.5,
17.5 and 27.5 deg: to +0.8, +0.4 and +1.3 deg, 6.3, 3.2 and 3.0 % of the record), which
:data:`benchmarks.structure_f16.F16_PITCH_HOLD_WN` is set to avoid, so it is no default. Faster
3-2-1-1s (0.25-0.4 s unit at the same 2 deg, measured with a scratch flight at 22.5 deg, other
seeds) move ``de`` more for the same alpha but cross zero (2-13 % of the record at 0.35 s and below)
or change which terms are dominant (at 0.4 s and five repeats ``alpha`` is no longer), not the
rule's finding them.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/structure_f16_draws.py [--trim 22.5] [--records 1 3 5 7] [--draws 40] [--coefficients CX] [--peak-deg 2.0] [--rule "to the end, Sidak, exchange"] [--control-deviations mean]
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import numpy as np

# Measure the sid of this checkout, not whichever one an editable install elsewhere points at.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks import structure_f16 as f16  # noqa: E402
from benchmarks.structure import RULES  # noqa: E402


def about_controls(pool, variables, shift):
    """The regressors of ``pool`` on ``variables``, its products (degree two or more) with a control
    of ``shift`` (control -> reference value, rad) taking the control's deviation from it, as the
    contract takes alpha's and beta's; degree-one controls, and ``abs_de``'s spline, unchanged."""
    from sid.model.terms import regressor_matrix

    X = regressor_matrix(pool, variables)
    if shift:
        moved = regressor_matrix(pool, {**variables, **{c: variables[c] - ref for c, ref in shift.items()}})
        products = [j for j, t in enumerate(pool) if t.degree >= 2 and set(t.variables) & set(shift)]
        X[:, products] = moved[:, products]
    return X


def kept_over_draws(trim_deg, records, draws, coefficients, rule="to the end, Sidak (default)", control_deviations=None):
    """Per coefficient of the benchmark's longitudinal record at ``trim_deg`` flown ``records``
    times: (dominant terms, those the benchmark's draw misses, term -> (fraction of ``draws`` fresh
    draws keeping it, its median partial F with the truth's terms, :func:`~benchmarks.structure_f16.evidence`,
    the noise-free least squares' relative error, its variance inflation among the dominant terms on the noise-free rows),
    Counter of the sets missed per draw, the mean count of other terms kept), the selection by ``rule`` of :data:`benchmarks.structure.RULES`.
    ``control_deviations`` ``"mean"`` or ``"trim"``: the controls in products are deviations from the
    first record's mean or the trim's (:func:`about_controls`), for the pool, the dominant terms and the selection alike."""
    from sid.model.candidates import TABLE_1
    from sid.structure.determine import stacked_series
    from sid.structure.equation_error import measured_coefficients, record_variables

    select = RULES[rule]
    trims = f16.F16_TRIMS_DEG[:f16.F16_TRIMS_DEG.index(trim_deg) + 1]
    case = f16.f16_cases(trims=trims, sweeps=(), records=records)[-1]  # the trim's longitudinal record, flown as in the family
    reference, pool, clean_variables, design_variables = f16.case_variables(case)
    names = [t.name for t in pool]
    at = {"mean": lambda c: float(np.mean(case.records[0][c])), "trim": lambda c: float(case.clean[c][0]), None: None}[control_deviations]
    shift = {c: at(c) for c in sorted(f16.CONTROLS) if c in case.records[0]} if at else {}
    flown = lambda recs: about_controls(pool, stacked_series([record_variables(r, reference) for r in recs]), shift)
    X_clean, X_design = about_controls(pool, clean_variables, shift), about_controls(pool, design_variables, shift)
    X, y = flown(case.records), f16.stacked_coefficients(case.records, coefficients)
    rng = np.random.default_rng([f16.NOISE_DRAWS, case.record.meta["seed"]])
    fresh = [f16.fresh_records(case, rng) for _ in range(draws)]
    out = {}
    for coef in coefficients:
        keep = [j for j, t in enumerate(pool) if set(t.variables) <= {"alpha", "beta", *TABLE_1[coef]}]
        names_c = [names[j] for j in keep]
        shares = f16.dominant_terms(X_design[:, keep], case.design[coef], X_clean[:, keep], case.design["along"][coef], names_c)[0]
        dominant, theta = set(shares), {n: share[0] for n, share in shares.items()}
        clean_rows, y_clean = np.tile(X_clean[:, keep], (records, 1)), np.tile(measured_coefficients(case.clean, [coef])[coef], records)
        kept, missed, f, error, extra = Counter(), Counter(), {n: [] for n in dominant}, {}, []
        for again in fresh:
            Xd, yd = flown(again)[:, keep], f16.stacked_coefficients(again, [coef])[coef]
            chosen = set(select(Xd, yd, names_c).selected)
            kept.update(dominant & chosen)
            missed[tuple(sorted(dominant - chosen))] += 1
            extra.append(len(chosen - dominant - {"1"}))
            for n, (partial_f, error[n]) in f16.evidence(Xd, clean_rows, yd, y_clean, names_c, theta).items():
                f[n].append(partial_f)
        this = dominant - set(select(X[:, keep], y[coef], names_c).selected)
        vif = f16.inflation(clean_rows, names_c, sorted(dominant))
        out[coef] = (dominant, this, {n: (kept[n] / draws, float(np.median(f[n])), error[n], vif[n]) for n in dominant}, missed, float(np.mean(extra)))
    return case, out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trim", type=float, default=22.5, choices=f16.F16_TRIMS_DEG, help="trim alpha, deg (22.5)")
    parser.add_argument("--records", type=int, nargs="+", default=[1, 3, 5, 7], help="times the record is flown (1 3 5 7)")
    parser.add_argument("--draws", type=int, default=40, help="fresh noise draws (40)")
    parser.add_argument("--coefficients", nargs="+", default=["CX"], choices=f16.LONGITUDINAL_COEFFICIENTS)
    parser.add_argument("--peak-deg", type=float, default=np.degrees(f16.LOCAL_PEAKS["de"]["alpha"]),
                        help="alpha peak the elevator 3-2-1-1s are sized for, deg (2)")
    parser.add_argument("--rule", default="to the end, Sidak (default)", choices=list(RULES),
                        help="the selection rule of benchmarks/structure.py's RULES (the default rule)")
    parser.add_argument("--control-deviations", choices=("mean", "trim"), default=None,
                        help="controls in products as deviations from the record's mean or the trim's, as alpha and beta are "
                             "(an experiment; the model's terms take controls as they are)")
    args = parser.parse_args()
    f16.LOCAL_PEAKS["de"] = {"alpha": np.radians(args.peak_deg)}  # read by the family's sizing when it flies
    for n in args.records:
        case, per = kept_over_draws(args.trim, n, args.draws, args.coefficients, args.rule, args.control_deviations)
        de, trim_de = np.degrees(case.clean["de"]), np.degrees(case.clean["de"][0])
        print(f"{case.label}, flown {n} times, rule {args.rule!r}{f', controls in products about the {args.control_deviations}' * bool(args.control_deviations)}, elevator sized for {args.peak_deg:g} deg of alpha: de {de.min():.1f}..{de.max():.1f} deg "
              f"({100 * np.mean(np.sign(de) != np.sign(trim_de)):.1f} % of the record past zero), "
              f"alpha {np.degrees(case.clean['alpha']).min():.1f}..{np.degrees(case.clean['alpha']).max():.1f} deg")
        for coef, (dominant, this, kept, missed, extra) in per.items():
            print(f"  {coef}: dominant {', '.join(sorted(dominant))}; the benchmark's draw misses {', '.join(sorted(this)) or '-'}; "
                  f"kept over {args.draws} fresh draws (median partial F; noise-free error, variance inflation): "
                  + ", ".join(f"{t} {100 * kept[t][0]:.0f} % ({kept[t][1]:.1f}; {100 * kept[t][2]:.0f} %, {kept[t][3]:.1f})" for t in sorted(dominant))
                  + f"; all {100 * missed[()] / args.draws:.0f} %; missed most often: "
                  + "; ".join(f"{' + '.join(k) or 'none'} ({v})" for k, v in missed.most_common(4)) + f"; {extra:.1f} other terms kept a draw", flush=True)


if __name__ == "__main__":
    main()
