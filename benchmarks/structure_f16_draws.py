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

    OPENBLAS_NUM_THREADS=1 python benchmarks/structure_f16_draws.py [--trim 22.5] [--records 1 3 5 7] [--draws 40] [--coefficients CX] [--peak-deg 2.0] [--rule "to the end, Sidak, exchange"]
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


def kept_over_draws(trim_deg, records, draws, coefficients, rule="to the end, Sidak (default)"):
    """Per coefficient of the benchmark's longitudinal record at ``trim_deg`` flown ``records``
    times: (dominant terms, those the benchmark's draw misses, term -> (fraction of ``draws`` fresh
    draws keeping it, its median partial F with the truth's terms, :func:`~benchmarks.structure_f16.evidence`),
    Counter of the sets missed per draw), the selection by ``rule`` of :data:`benchmarks.structure.RULES`."""
    from sid.data.record import FlightRecord
    from sid.flight.sensors import SensorModel
    from sid.model.candidates import TABLE_1
    from sid.model.terms import regressor_matrix
    from sid.structure.equation_error import measured_coefficients, record_variables

    select = RULES[rule]
    trims = f16.F16_TRIMS_DEG[:f16.F16_TRIMS_DEG.index(trim_deg) + 1]
    case = f16.f16_cases(trims=trims, sweeps=(), records=records)[-1]  # the trim's longitudinal record, flown as in the family
    reference, pool, clean_variables, design_variables = f16.case_variables(case)
    names = [t.name for t in pool]
    X_clean, X_design = regressor_matrix(pool, clean_variables), regressor_matrix(pool, design_variables)
    X, y = f16.stacked(pool, [record_variables(r, reference) for r in case.records]), f16.stacked_coefficients(case.records, coefficients)
    rng = np.random.default_rng([f16.NOISE_DRAWS, case.record.meta["seed"]])
    fresh = [[FlightRecord(SensorModel().apply(case.clean.data, rng), case.record.aircraft_data, case.record.rho) for _ in case.records]
             for _ in range(draws)]
    out = {}
    for coef in coefficients:
        keep = [j for j, t in enumerate(pool) if set(t.variables) <= {"alpha", "beta", *TABLE_1[coef]}]
        names_c = [names[j] for j in keep]
        shares = f16.dominant_terms(X_design[:, keep], case.design[coef], X_clean[:, keep], case.design["along"][coef], names_c)[0]
        dominant, theta = set(shares), {n: share[0] for n, share in shares.items()}
        clean_rows, y_clean = np.tile(X_clean[:, keep], (records, 1)), np.tile(measured_coefficients(case.clean, [coef])[coef], records)
        kept, missed, f = Counter(), Counter(), {n: [] for n in dominant}
        for again in fresh:
            Xd, yd = f16.stacked(pool, [record_variables(r, reference) for r in again])[:, keep], f16.stacked_coefficients(again, [coef])[coef]
            chosen = set(select(Xd, yd, names_c).selected)
            kept.update(dominant & chosen)
            missed[tuple(sorted(dominant - chosen))] += 1
            for n, (partial_f, _) in f16.evidence(Xd, clean_rows, yd, y_clean, names_c, theta).items():
                f[n].append(partial_f)
        this = dominant - set(select(X[:, keep], y[coef], names_c).selected)
        out[coef] = (dominant, this, {n: (kept[n] / draws, float(np.median(f[n]))) for n in dominant}, missed)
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
    args = parser.parse_args()
    f16.LOCAL_PEAKS["de"] = {"alpha": np.radians(args.peak_deg)}  # read by the family's sizing when it flies
    for n in args.records:
        case, per = kept_over_draws(args.trim, n, args.draws, args.coefficients, args.rule)
        de, trim_de = np.degrees(case.clean["de"]), np.degrees(case.clean["de"][0])
        print(f"{case.label}, flown {n} times, rule {args.rule!r}, elevator sized for {args.peak_deg:g} deg of alpha: de {de.min():.1f}..{de.max():.1f} deg "
              f"({100 * np.mean(np.sign(de) != np.sign(trim_de)):.1f} % of the record past zero), "
              f"alpha {np.degrees(case.clean['alpha']).min():.1f}..{np.degrees(case.clean['alpha']).max():.1f} deg")
        for coef, (dominant, this, kept, missed) in per.items():
            print(f"  {coef}: dominant {', '.join(sorted(dominant))}; the benchmark's draw misses {', '.join(sorted(this)) or '-'}; "
                  f"kept over {args.draws} fresh draws (median partial F): " + ", ".join(f"{t} {100 * kept[t][0]:.0f} % ({kept[t][1]:.1f})" for t in sorted(dominant))
                  + f"; all {100 * missed[()] / args.draws:.0f} %; missed most often: "
                  + "; ".join(f"{' + '.join(k) or 'none'} ({v})" for k, v in missed.most_common(4)), flush=True)


if __name__ == "__main__":
    main()
