"""Relative peak factor of multisines: Schroeder phases against optimised ones, and the time it takes.

For 4 to 40 harmonics per channel on 1 to 3 channels (harmonics 1 to K*C of 1/T, flat amplitudes,
dealt out by the default interleaving k mod C, and for 3 channels also by the power of two in k,
:func:`maneuvers.multisine.dyadic`, whose channel sets are multiples of the odd or of all numbers
and reach about 1.0 where k mod 3's two off-residue channels stop near 1.1), designs the channels with
:func:`maneuvers.multisine.design_multisines` (phases optimised, shifted to start at zero) and
prints, per case, the worst and every channel's RPF, with Schroeder's phases on the same harmonics
beside them, and the wall-clock design time of the case (all its channels). RPF is measured on the
designed signals sampled at 256 points per period of their highest harmonic. Target: RPF at most
1.05 from 10 harmonics up, in under a second per case.

    .venv/bin/python benchmarks/multisine.py
"""
from __future__ import annotations

import time

import numpy as np

from maneuvers.multisine import design_multisines, dyadic, rpf

PERIOD = 10.0  # s; the peak factor does not depend on it
HARMONICS_PER_CHANNEL = (4, 6, 8, 10, 15, 20, 30, 40)
# Channel counts and how the harmonics are dealt: "mod" is interleave's default k mod C, "2^c" the
# dyadic assignment (maneuvers.dyadic), which for 3 channels gives uneven shares of 1..3K.
CASES = ((1, "mod"), (2, "mod"), (3, "mod"), (3, "2^c"))
TARGET_RPF, TARGET_SECONDS, FROM_HARMONICS = 1.05, 1.0, 10


def measured_rpf(signal) -> float:
    t = np.arange(256 * max(signal.harmonics)) * signal.period / (256 * max(signal.harmonics))
    return rpf(signal.sample(t))


def main() -> None:
    print(f"{'K/ch':>5} {'ch':>3} {'deal':>4} {'Schroeder':>10} {'optimised':>10} {'time (s)':>9}  "
          f"{'target':>6}  optimised RPF per channel (Schroeder)")
    missed = []
    for per_channel in HARMONICS_PER_CHANNEL:
        for n_channels, deal in CASES:
            harmonics = np.arange(1, per_channel * n_channels + 1)
            assignment = dyadic(harmonics, n_channels) if deal == "2^c" else None
            schroeder = design_multisines(PERIOD, harmonics, 0.01, n_channels=n_channels, assignment=assignment,
                                          optimise=False, zero_start=False)
            start = time.perf_counter()
            optimised = design_multisines(PERIOD, harmonics, 0.01, n_channels=n_channels, assignment=assignment, seed=0)
            seconds = time.perf_counter() - start
            rpf_s = [measured_rpf(s) for s in schroeder]
            rpf_o = [measured_rpf(s) for s in optimised]
            if per_channel >= FROM_HARMONICS:
                met = max(rpf_o) <= TARGET_RPF and seconds < TARGET_SECONDS
                verdict = "met" if met else "MISSED"
                if not met:
                    missed.append((per_channel, n_channels, deal, max(rpf_o), seconds))
            else:
                verdict = "-"
            channels = "  ".join(f"{o:.3f} ({s:.3f})" for o, s in zip(rpf_o, rpf_s))
            print(f"{per_channel:>5} {n_channels:>3} {deal:>4} {max(rpf_s):>10.3f} {max(rpf_o):>10.3f} {seconds:>9.2f}  "
                  f"{verdict:>6}  {channels}")
    print(f"target (from {FROM_HARMONICS} harmonics per channel): RPF <= {TARGET_RPF} in < {TARGET_SECONDS:g} s; "
          f"missed in {len(missed)} of {sum(k >= FROM_HARMONICS for k in HARMONICS_PER_CHANNEL) * len(CASES)} cases"
          + "".join(f"\n  {k} harmonics x {c} channels ({d}): worst RPF {r:.3f} "
                    f"({100 * (r / TARGET_RPF - 1):+.1f} % of the target), {s:.2f} s" for k, c, d, r, s in missed))


if __name__ == "__main__":
    main()
