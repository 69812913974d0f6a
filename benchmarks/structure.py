"""Model-structure determination on randomised known truths: stepwise regression against STLSQ.

Each case builds a candidate pool of polynomial terms (up to degree 3) in a few flight-like signals
(angle of attack, sideslip, rates, surface deflections: sums of low-frequency sines, mixed so that
they are correlated, around a non-zero operating point), draws a sparse truth among the candidates,
adds white noise at a given signal-to-noise ratio, and asks each method which terms are in the model.

* stepwise: :func:`sid.regression.stepwise` at 95 % confidence, the constant forced. Its default:
  Hall, Gupta and Tyler's rule (global maximum of the total F-ratio) with the entry test made for the best of
  the k candidates offered (``multiplicity="sidak"``: F-in the F quantile at ``0.95 ** (1 / k)``);
  Hall, Gupta and Tyler's own per-test F-in (``multiplicity="none"``), alone and followed by backward pruning on
  the total F (``prune=True``); and, with the default F-in, the minimum-PSE rule (sigma_max^2 the
  residual variance of the whole pool, the default, or Klein & Morelli's variance of y) and the
  plain final stepwise model;
* STLSQ: PySINDy's sequentially thresholded least squares on the same X and y, columns standardised
  and y centred (so the intercept is not thresholded), with its threshold picked by 5-fold
  cross-validation (contiguous folds, as for time series) over a grid, then refitted on all data.

Case parameters, drawn per case: 20-60 candidates, 2-10 true terms, SNR 5-50 (std of the noise-free
output over std of the noise, log-uniform), 100-2000 samples (log-uniform) over 10-40 s. Each true
term's coefficient is ``±U(0.5, 2) / std(x_j)``: every true term moves the output by 0.5 to 2 of its
own standard deviations' worth, so all are meant to be found. With ``--weak`` the factor is
log-uniform in 0.05-2 instead: some true effects are then smaller than the noise, which the total-F
rule is built to leave out (it keeps the terms that dominate the fit, not every significant one).

Prints precision, recall and F1 of the selected terms (the constant not counted), pooled over the
cases of each SNR band and overall, the fraction of cases recovered exactly, and the time per
selection. Usage::

    python benchmarks/structure.py [--cases 200] [--seed 0] [--weak]

PySINDy is a benchmark-only dependency: ``pip install 'sidplan[bench]'``.
"""
from __future__ import annotations

import argparse
import itertools
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# Measure the sid of this checkout, not whichever one an editable install elsewhere points at.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sid.regression import stepwise  # noqa: E402

SIGNALS = ("alpha", "beta", "p", "q", "r", "de", "da", "dr")
SNR_BANDS = ((5.0, 10.0), (10.0, 20.0), (20.0, 50.0))
STLSQ_GRID = np.geomspace(1e-3, 1.0, 30)  # thresholds, in units of std(y)
STLSQ_FOLDS = 5


@dataclass
class Case:
    X: np.ndarray
    y: np.ndarray
    names: list[str]
    truth: set[str]
    snr: float


def flight_signals(rng, t, n_signals):
    """Correlated, smooth, flight-like signals of unit standard deviation about an operating point."""
    base = []
    for _ in range(n_signals):
        freq = np.exp(rng.uniform(np.log(0.05), np.log(1.5), rng.integers(3, 6)))
        amp = rng.uniform(0.3, 1.0, freq.size)
        phase = rng.uniform(0, 2 * np.pi, freq.size)
        s = (amp * np.sin(2 * np.pi * np.outer(t, freq) + phase)).sum(axis=1)
        base.append((s - s.mean()) / s.std())
    mixing = np.eye(n_signals) + rng.uniform(-0.5, 0.5, (n_signals, n_signals)) * (1 - np.eye(n_signals))
    signals = np.column_stack(base) @ mixing
    signals /= signals.std(axis=0)
    return signals + rng.uniform(-0.5, 0.5, n_signals)


def monomials(n_signals, degree=3):
    """Exponent tuples of all monomials of total degree 1..degree."""
    return [e for e in itertools.product(range(degree + 1), repeat=n_signals) if 0 < sum(e) <= degree]


def term_name(exponents):
    parts = [SIGNALS[i] + (f"^{k}" if k > 1 else "") for i, k in enumerate(exponents) if k]
    return "*".join(parts)


def make_case(rng, weak=False) -> Case:
    n_candidates = int(rng.integers(20, 61))
    n_true = int(rng.integers(2, 11))
    snr = float(np.exp(rng.uniform(np.log(5.0), np.log(50.0))))
    m = int(np.exp(rng.uniform(np.log(100), np.log(2000))))
    n_signals = next(k for k in range(3, len(SIGNALS) + 1) if len(monomials(k)) >= n_candidates)
    pool = monomials(n_signals)
    linear = [e for e in pool if sum(e) == 1]
    higher = [e for e in pool if sum(e) > 1]
    chosen = linear + [higher[i] for i in rng.choice(len(higher), n_candidates - len(linear),
                                                     replace=False)]
    t = np.linspace(0.0, rng.uniform(10.0, 40.0), m)
    s = flight_signals(rng, t, n_signals)
    columns = np.column_stack([np.prod(s ** np.array(e), axis=1) for e in chosen])
    names = ["1"] + [term_name(e) for e in chosen]
    X = np.column_stack([np.ones(m), columns])
    true_idx = 1 + rng.choice(n_candidates, n_true, replace=False)
    theta = np.zeros(X.shape[1])
    theta[0] = rng.uniform(-1.0, 1.0)
    size = np.exp(rng.uniform(np.log(0.05), np.log(2.0), n_true)) if weak else rng.uniform(0.5, 2.0, n_true)
    theta[true_idx] = rng.choice([-1.0, 1.0], n_true) * size / X[:, true_idx].std(axis=0)
    clean = X @ theta
    y = clean + clean.std() / snr * rng.standard_normal(m)
    return Case(X, y, names, {names[j] for j in true_idx}, snr)


def select_stepwise(case: Case, criterion: str, **options) -> set[str]:
    return set(stepwise(case.X, case.y, case.names, criterion=criterion, **options).selected) - {"1"}


def select_stlsq(case: Case) -> set[str]:
    from pysindy.optimizers import STLSQ

    Z = case.X[:, 1:]
    y = case.y
    m = y.size
    folds = np.array_split(np.arange(m), STLSQ_FOLDS)
    scale = y.std()

    def fit(Z_train, y_train, threshold):
        mean_z, std_z, mean_y = Z_train.mean(axis=0), Z_train.std(axis=0), y_train.mean()
        opt = STLSQ(threshold=threshold * scale)
        opt.fit((Z_train - mean_z) / std_z, y_train - mean_y)
        coef = np.ravel(opt.coef_) / std_z
        return coef, mean_y - mean_z @ coef

    cv_error = np.zeros(STLSQ_GRID.size)
    for k, threshold in enumerate(STLSQ_GRID):
        for test in folds:
            train = np.setdiff1d(np.arange(m), test)
            coef, intercept = fit(Z[train], y[train], threshold)
            cv_error[k] += np.mean((y[test] - Z[test] @ coef - intercept) ** 2)
    coef, _ = fit(Z, y, STLSQ_GRID[int(np.argmin(cv_error))])
    return {case.names[1 + j] for j in np.flatnonzero(coef)}


def scores(selections, truths):
    tp = sum(len(s & t) for s, t in zip(selections, truths))
    fp = sum(len(s - t) for s, t in zip(selections, truths))
    fn = sum(len(t - s) for s, t in zip(selections, truths))
    precision = tp / (tp + fp) if tp + fp else 1.0
    recall = tp / (tp + fn) if tp + fn else 1.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    exact = np.mean([s == t for s, t in zip(selections, truths)])
    return precision, recall, f1, exact


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", type=int, default=200, help="number of random cases (200)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the case generator (0)")
    parser.add_argument("--weak", action="store_true", help="true effects down to 0.05 of a std")
    args = parser.parse_args(argv)
    try:
        import pysindy  # noqa: F401
        from threadpoolctl import threadpool_limits
    except ImportError:
        print("This benchmark compares against PySINDy: pip install 'sidplan[bench]'", file=sys.stderr)
        return 1
    # These problems are small: a multi-threaded BLAS spends more on threads than on arithmetic,
    # and its timings swing with the machine's load. Both methods run single-threaded.
    threadpool_limits(1)

    methods = {
        "stepwise, Sidak (default)": lambda c: select_stepwise(c, "total_f"),
        "stepwise, per-test (seed)": lambda c: select_stepwise(c, "total_f", multiplicity="none"),
        "stepwise, per-test + prune": lambda c: select_stepwise(c, "total_f", multiplicity="none", prune=True),
        "stepwise, min PSE": lambda c: select_stepwise(c, "pse"),
        "stepwise, min PSE, var(y)": lambda c: select_stepwise(c, "pse", sigma2_max=np.var(c.y)),
        "stepwise, final model": lambda c: select_stepwise(c, "none"),
        "STLSQ, 5-fold CV": select_stlsq,
    }
    cases = [make_case(np.random.default_rng([args.seed, k]), args.weak) for k in range(args.cases)]
    selections = {name: [] for name in methods}
    seconds = {name: 0.0 for name in methods}
    warnings.simplefilter("ignore")  # STLSQ warns whenever a grid threshold removes every term
    for case in cases:
        for name, method in methods.items():
            start = time.perf_counter()
            selections[name].append(method(case))
            seconds[name] += time.perf_counter() - start

    snr = np.array([c.snr for c in cases])
    print(f"Model-structure benchmark: {len(cases)} cases{' (weak effects)' if args.weak else ''}, "
          f"seed {args.seed}; "
          f"{np.mean([c.X.shape[1] - 1 for c in cases]):.0f} candidates, "
          f"{np.mean([len(c.truth) for c in cases]):.1f} true terms, "
          f"{np.mean([c.X.shape[0] for c in cases]):.0f} samples on average")
    header = f"{'SNR band':<10} {'cases':>5}  {'method':<26} {'precision':>9} {'recall':>7} {'F1':>6} {'exact':>6}"
    print(header)
    print("-" * len(header))
    bands = [(f"{lo:g}-{hi:g}", (snr >= lo) & (snr < hi)) for lo, hi in SNR_BANDS]
    bands.append(("all", np.ones(len(cases), bool)))
    for label, mask in bands:
        for name in methods:
            chosen = [s for s, keep in zip(selections[name], mask) if keep]
            truth = [c.truth for c, keep in zip(cases, mask) if keep]
            p, r, f1, exact = scores(chosen, truth)
            print(f"{label:<10} {int(mask.sum()):>5}  {name:<26} {p:>9.3f} {r:>7.3f} {f1:>6.3f} {exact:>6.2f}")
        print()
    print("time per selection:")
    for name in methods:
        print(f"  {name:<26} {1e3 * seconds[name] / len(cases):8.2f} ms")
    print(f"  (STLSQ: {STLSQ_GRID.size} thresholds x {STLSQ_FOLDS} folds + 1 refit per selection)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
