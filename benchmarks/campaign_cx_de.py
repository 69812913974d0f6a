"""Why a point of the F-16 longitudinal campaign states ``CX: de`` off the probe: structure, noise or probe.

Run as ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/campaign_cx_de.py`` (``--alpha-deg 20``
for one point, ``--duration 15`` for the longer card of ``benchmarks/campaign.py --duration``).
Each point of that benchmark's longitudinal family is designed and flown as the campaign does (the
same index, seeds and design: :func:`planner.campaign.fly_point`), and printed per point:

* the trim elevator, and the designed flight's elevator and alpha flown without noise: how far the
  elevator goes past JSBSim's drag and lift tables' breaks at 0 and +-12.5 deg;
* the probe's ``CX: de`` (its central difference and the two one-sided ones: equal where the
  difference straddles no break) and the truth's own slope along the flight on the trim's side of
  zero; the point's estimate (the campaign's own noise draw) and its bound;
* least squares of the truth's CX along the noise-free flight (:meth:`JSBSimTruth.aero_coefficients`,
  as :mod:`benchmarks.structure_f16` does) on the campaign flight's CX terms (the local model's with
  the left-out derivatives and ``abs_de`` freed, :func:`planner.point_model.freed_derivatives`), its partial by
  ``de`` at the trim split into the truth's parts it comes from: alpha alone (the trim's elevator, no
  rate), the elevator's (at the flight's alpha, no rate) and the rate's. Least squares is linear, so
  the parts add up to the whole. Then with ``alpha*de`` added, and with the tables' alpha rows the
  flight spans (every 5 deg) as hinges ``max(0, alpha - row)`` besides: the truth's own structure,
  which no model of the tool offers (the rows are JSBSim's), to tell a model's structure from the record.

Measured (2026-12-21, about 2 min; beside it ``--duration 15 --alpha-deg 20 25`` and ``--duration 20
--alpha-deg 20 25``). Trim elevator -1.4, -2.5, -1.8, -3.6, -5.7 and -5.7 deg at 5-30 deg; the 10 s
flights' elevator passes zero at 5, 10, 15 and 20 deg (in 10, 3, 42 and 30 % of the flight, by 0.6,
1.2, 1.7 and 0.4 deg), never at 25 and 30, and none reaches +-12.5 deg. Every probe's one-sided
differences are equal: no trim is within its 0.5 deg step of a break, so the probe is the truth's
derivative on the trim's side. At 20 deg (probe 0.0035) the flight spans alpha 13.6-26.7 deg (the
excursion limit's 6.9 deg), three of the tables' rows, over which the truth's own slope in ``de``
runs from +0.05 at its lowest alpha to -0.04 at its highest (its mean along the flight on the trim's
side +0.020). Noise-free, the campaign's terms ``1 alpha alpha^2 alpha^4 qhat de abs_de`` give
+0.027 (the point's three draws 0.017, 0.045 and 0.054, ten draws' mean 0.035): the bias is the
structure's, not the noise's; of it +0.037 is the elevator's own part (its slope changing with
alpha, which ``de`` and ``abs_de`` average over the flight; with ``alpha*de``, +0.003), +0.002
alpha's and -0.012 the rate's. With ``alpha*de`` the whole is +0.043, the alpha polynomial's misfit
of the rows entering through it (alpha part +0.041); with the rows' hinges besides, +0.0001. The 15
s card's flight (alpha 15.4-26.0, the elevator never past zero, no ``abs_de``): +0.025, of it +0.023
alpha's part, the polynomial's misfit now taken up by ``de`` (hinges and ``alpha*de``: +0.0035; the
point's draw 0.059 +- 0.019); the 20 s card's (14.4-24.8 deg): -0.011 (+0.0017; the draw -0.0025 +-
0.0195). So a local model of the flight states the probe's value once its structure follows the
tables, and which part lets the bias in depends on the flight: the judgement of the point is not at
issue. The other trims, noise-free on the campaign's terms against the probe (with ``alpha*de`` and
hinges): 5 deg 0.101 (0.089) against 0.080, 10 deg 0.062 (0.074) against 0.074, 15 deg 0.059 (0.050)
against 0.048, 25 deg -0.020 (-0.032) against -0.032, 30 deg -0.036 (+0.061: there ``alpha*de``
takes up alpha's part, +0.097, not traced) against -0.036; at 25 deg on the longer cards -0.035 and
-0.050 (hinges -0.031), their draws +0.011 +- 0.025 and +0.006 +- 0.034: there the noise. Not
adopted: offering ``alpha*de`` to CX (noise-free on the 10 s flights 20 deg +0.043, 30 deg +0.076, 5
deg +0.151); the rows' hinges are the truth's own knowledge, which the tool does not have.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

# Measure this checkout's code, not whichever one an editable install elsewhere points at.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from maneuvers.schedule import Maneuver  # noqa: E402
from planner.campaign import DRAW_SEED, _point_experiment, fly_point  # noqa: E402
from planner.point_model import freed_derivatives  # noqa: E402
from planner.evaluate import evaluate, fly  # noqa: E402
from sid.model.terms import parse_term, regressor_matrix  # noqa: E402
from sid.structure.equation_error import record_variables  # noqa: E402
from sid.truth import make_truth  # noqa: E402
from sid.truth.probe import probe_derivatives  # noqa: E402
from benchmarks.campaign import FAMILIES, config  # noqa: E402

ALPHAS = (5.0, 10.0, 15.0, 20.0, 25.0, 30.0)
TABLE_ROW_DEG = 5.0
"""The F-16 drag and lift tables' alpha rows are every 5 deg: the hinges sit on those the flight spans."""
STEP = math.radians(0.5)


def noise_free_flight(experiment, maneuver, truth, trim):
    """The point's maneuver flown on ``truth`` without sensor noise: the record, and the states and
    controls along it (zero where the record has none) that the truth's ``aero_coefficients`` takes."""
    clean, _ = fly(dataclasses.replace(experiment, sensors=experiment.sensors.noiseless()), maneuver, truth=truth, trim=trim)
    zero = np.zeros(clean.n)
    states = {k: clean[k] if k in clean else zero for k in ("V", "alpha", "beta", "p", "q", "r")}
    controls = {k: clean[k] if k in clean else zero for k in ("de", "da", "dr")}
    return clean, states, controls


def trace(cfg, alpha_deg: float) -> None:
    index = ALPHAS.index(alpha_deg)
    point = fly_point(cfg, index)
    if not point.flown:
        print(f"{alpha_deg:4g} deg: {point.status} ({point.reason})")
        return
    experiment = dataclasses.replace(_point_experiment(cfg.experiment, alpha_deg, index), pitch_hold=point.pitch_hold)
    maneuver, trim = Maneuver.from_toml(point.maneuver), point.trim
    truth = make_truth(experiment.truth, pitch_hold=point.pitch_hold)
    probe = probe_derivatives(truth, trim)
    flight = evaluate(maneuver, experiment, truth=truth, trim=trim, seed=experiment.seed + DRAW_SEED)
    freed = freed_derivatives([flight.record], flight.structure.spec, flight.estimate)[1]
    terms = [str(t) for t in (freed or flight.estimate).spec.coefficients["CX"].terms]
    reference = flight.estimate.reference
    clean, states, controls = noise_free_flight(experiment, maneuver, truth, trim)
    zero = np.zeros(clean.n)
    de, de_trim = clean["de"], float(trim.controls["de"])

    def cx(states=states, **moved):
        return truth.aero_coefficients(trim, states, {**controls, **moved})["CX"]

    slope = (cx(de=de + STEP) - cx(de=de - STEP)) / (2.0 * STEP)
    still = {**states, "q": zero}
    whole, alpha_only, with_elevator = cx(), cx(still, de=np.full(clean.n, de_trim)), cx(still)
    parts = {"alpha": alpha_only, "elevator": with_elevator - alpha_only, "rate": whole - with_elevator}
    variables = record_variables(clean, reference)
    low, high = (math.degrees(f(clean["alpha"])) / TABLE_ROW_DEG for f in (np.min, np.max))
    rows_deg = [TABLE_ROW_DEG * k for k in range(math.floor(low) + 1, math.ceil(high))]
    hinges = np.array([np.maximum(0.0, clean["alpha"] - math.radians(r)) for r in rows_deg]).reshape(len(rows_deg), clean.n).T

    def partial(names, y, extra=None):
        X = regressor_matrix([parse_term(n) for n in names], variables)
        if extra is not None:
            X = np.column_stack([X, extra])
        theta = np.linalg.lstsq(X, y, rcond=None)[0][: len(names)]  # the hinges hold no de
        return probe.model_derivatives(names, theta, reference)["de"][0]

    side = de < 0.0 if de_trim < 0.0 else de > 0.0
    cx_trim = point.at_trim["CX"]
    k = cx_trim.index("d/de")
    print(f"{alpha_deg:4g} deg, {point.duration:g} s{', pitch hold' if point.pitch_hold else ''}: trim de {math.degrees(de_trim):+.2f} deg; "
          f"flown de {math.degrees(de.min()):+.2f} to {math.degrees(de.max()):+.2f} deg, past 0 in {100 * np.mean(de > 0):.0f} % "
          f"(by {math.degrees(max(de.max(), 0.0)):.2f} deg), past +-12.5 in {100 * np.mean(np.abs(de) > math.radians(12.5)):.0f} %; "
          f"alpha {math.degrees(clean['alpha'].min()):.1f} to {math.degrees(clean['alpha'].max()):.1f} deg")
    forward, backward = probe.one_sided["CX"]["de"]
    print(f"  probe {probe.derivative('CX', 'de'):+.4f} (one-sided {forward:+.4f}, {backward:+.4f}); the truth's slope along the "
          f"flight on the trim's side, mean {slope[side].mean():+.4f}; the point {cx_trim.mean[k]:+.4f} +- {math.sqrt(cx_trim.covariance[k][k]):.4f}")
    plain = [t for t in terms if t != "abs_de"] + ([] if "de" in terms else ["de"])
    rows = {f"CX terms {' '.join(terms)}": (terms, None), "without abs_de": (plain, None), "+ alpha*de": (terms + ["alpha*de"], None),
            f"+ alpha*de, hinges at {', '.join(f'{r:g}' for r in rows_deg)} deg": (terms + ["alpha*de"], hinges), "without abs_de, + alpha*de, hinges": (plain + ["alpha*de"], hinges)}
    for label, (names, extra) in rows.items():
        print(f"    noise-free least squares, {label}: {partial(names, whole, extra):+.4f} ("
              + ", ".join(f"{p} {partial(names, y, extra):+.4f}" for p, y in parts.items()) + ")")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--alpha-deg", type=float, nargs="+", default=list(ALPHAS), choices=ALPHAS)
    parser.add_argument("--duration", type=float, help="every point's longest maneuver, s (default: the experiment file's)")
    args = parser.parse_args()
    cfg = config(FAMILIES["longitudinal"], list(ALPHAS), Path(tempfile.mkdtemp(prefix="campaign-cx-de-")) / "model.toml", args.duration)
    for alpha_deg in args.alpha_deg:
        trace(cfg, alpha_deg)


if __name__ == "__main__":
    main()
