"""Level and power of the global model's order test on six points: how often a power of alpha enters.

Run as ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/global_order.py`` (``--draws 600``, the
default, and ``--limit-draws 2000``: about 3 min). :func:`sid.estimation.global_model.fit_term` at
the six trims of a campaign (5-30 deg in 5 deg steps), each draw's points the truth plus errors:

* a constant truth (its level: how often a power of alpha enters, target at most 5 %, the
  confidence asked), with errors at the bounds of the F-16 longitudinal campaign's CX_de
  (0.014-0.057, four to one), at 3, 5, 30 and 10 000 times them; at them plus one scatter common to
  the points of 5-20 times their mean; and at them plus a common scatter of 10 000 times, the
  case the test's bars are set for (every partial F an F exactly);
* JSBSim's own CX_de at those trims (the probe's, 0.080 at 5 deg to -0.036 at 30) with the errors at
  the bounds and at 3 times them (its power: how often the slope, or a higher power, enters).

Measured (2026-12-21, 3 min; the standard error of a level near 5 % is 0.9 % on 600 draws, 0.5 %
on 2000):

==========================================  =================  ====================
errors                                      Sidak (the rule)   common level (tried)
==========================================  =================  ====================
constant, at the bounds                     0.0 %              0.0 %
constant, 3 x the bounds                    1.7 %              2.7 %
constant, 5 x the bounds                    2.8 %              3.2 %
constant, 30 x the bounds                   **6.7 %**          **9.0 %**
constant, 10 000 x the bounds               **8.3 %**          **9.7 %**
constant, the bounds + scatter 5-20 x       4.2 %              5.2 %
constant, the bounds + scatter 10 000 x     3.5 %              4.5 %
probe CX_de, at the bounds (power)          52.5 %             60.8 %
probe CX_de, 3 x the bounds (power)         9.0 %              12.5 %
==========================================  =================  ====================

The common level was tried in place of Sidak's correction: each test of orders 1-3 against a
constant held to the one level at which their family's is 5 % where a common scatter dominates
(there the tests' joint law depends on the counts alone; bars 13.6, 18.2 and 46.8 against Sidak's
15.5, 21.2 and 58.2; through :func:`fit_term` 4.96 % of 8000 such constant truths, Sidak's 4.1 %).
It gains power, but errors many times bounds that differ from point to point are a worse case than
the common scatter: there the weights become equal while the errors are not, and the level rises
past 5 % under either rule, more under the common level. Re-joined on the same flown points (the
F-16 lateral and longitudinal campaigns and the table aircraft's, one and three records, three
noise draws each), it changed no judged cell of ``benchmarks/campaign.py``. Not adopted.
"""
from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

# Measure this checkout's code, not whichever one an editable install elsewhere points at.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sid.estimation.global_model import fit_term  # noqa: E402

ALPHA = np.radians(np.arange(5.0, 31.0, 5.0))
BOUNDS = np.array([0.057, 0.017, 0.014, 0.024, 0.030, 0.023])
"""The F-16 longitudinal campaign's CX_de bounds at 5-30 deg (``benchmarks/campaign.py``)."""
PROBE = np.array([0.0800, 0.0736, 0.0480, 0.0035, -0.0318, -0.0362])
"""JSBSim's F-16 CX_de at its trims at 5-30 deg (:mod:`sid.truth.probe`), per rad."""
CONSTANT = 0.02

Errors = Callable[[np.random.Generator], np.ndarray]


def entered(truth: np.ndarray | float, errors: Errors, draws: int, seed: int) -> float:
    """Share of ``draws`` in which the global fit of ``truth + errors`` takes a power of alpha."""
    rng = np.random.default_rng(seed)
    return float(np.mean([fit_term("CX: de", ALPHA, truth + errors(rng), BOUNDS).order > 0 for _ in range(draws)]))


def scaled(factor: float) -> Errors:
    return lambda rng: factor * BOUNDS * rng.standard_normal(ALPHA.size)


def one_scatter(rng: np.random.Generator) -> np.ndarray:
    return BOUNDS * rng.standard_normal(ALPHA.size) + rng.uniform(5.0, 20.0) * BOUNDS.mean() * rng.standard_normal(ALPHA.size)


def common_scatter(rng: np.random.Generator) -> np.ndarray:
    """The order test's least favourable case for a scatter common to the points: every partial F an F."""
    return BOUNDS * rng.standard_normal(ALPHA.size) + 1e4 * BOUNDS.mean() * rng.standard_normal(ALPHA.size)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=600)
    parser.add_argument("--limit-draws", type=int, default=2000)
    args = parser.parse_args(argv)
    start = time.perf_counter()
    rows = [("constant", "errors at the bounds", CONSTANT, scaled(1.0), args.draws),
            ("constant", "errors 3 x the bounds", CONSTANT, scaled(3.0), args.draws),
            ("constant", "errors 5 x the bounds", CONSTANT, scaled(5.0), args.draws),
            ("constant", "errors 30 x the bounds", CONSTANT, scaled(30.0), args.draws),
            ("constant", "errors 10 000 x the bounds", CONSTANT, scaled(1e4), args.draws),
            ("constant", "at the bounds + one scatter 5-20 x", CONSTANT, one_scatter, args.draws),
            ("constant", "at the bounds + one scatter 10 000 x", CONSTANT, common_scatter, args.limit_draws),
            ("probe CX_de", "errors at the bounds", PROBE, scaled(1.0), args.draws),
            ("probe CX_de", "errors 3 x the bounds", PROBE, scaled(3.0), args.draws)]
    print(f"{'truth':<12} {'errors':<38} {'draws':>6} {'a power entered':>16}")
    for seed, (truth, errors_name, values, errors, draws) in enumerate(rows, start=1):
        share = entered(values, errors, draws, seed)
        print(f"{truth:<12} {errors_name:<38} {draws:>6} {100 * share:>14.1f} %")
    print(f"level target: at most 5 % for the constant truth; {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
