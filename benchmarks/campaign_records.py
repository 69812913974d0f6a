"""Why several records a point moved the F-16 longitudinal campaign's CX: alpha: the 30 deg point's trim at its flight's edge.

Run as ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/campaign_records.py`` (``--records 1 3``,
the default; about 2 min). The longitudinal family of ``benchmarks/campaign.py`` is flown with each
number of records a point (:func:`planner.campaign.run_campaign`, the campaign's own noise draw),
and printed per point, side by side for the numbers of records:

* the flights' alpha: span, mean (the reference the local model's powers of alpha expand about,
  :mod:`sid.model.reference`) and the share of samples above the trim;
* CX's terms, its partial by alpha at the trim with its bound (the datum the global model joins,
  :func:`planner.point_model.values_at_trim`) and the linear term (the slope at the reference);
* the truth's slope in alpha at the trim's speed and elevator 0.5 deg below and above the trim
  (JSBSim's aerodynamics, :meth:`JSBSimTruth.aero_coefficients`) and the probe's central difference;
* least squares of the truth's CX along the point's noise-free flight on the local model's CX
  terms: its partial by alpha at the trim without any noise (:meth:`TruthDerivatives.model_derivatives`).

Then the global CX: alpha: its structure (steps at the flown alphas, order, the points' and the
cells' scatter) and its values at the unflown alphas against the probe.

Measured (2026-12-21, 2.5 min at load 2), before :func:`planner.point_model.values_at_trim` took a trim on
its flight's edge at the reference (:data:`planner.point_model.EDGE_SHARE`): since, the 30 deg point's
partial at the trim is its linear term, 0.236 +- 0.025, and the three records' global CX: alpha has
its steps again (0.4069 +- 0.0058 at 7.5 deg). One record and three are the same flight plus two (the
first record's noise is the one record's), and the references agree to 0.01 deg: no defect of the
stacking or of the reference (every record's terms, and the freed fit's, expand about the first
record's mean). The 30 deg trim sits on the top edge of its flight: alpha 24.5-30.2 deg, mean
27.20, 1 % of the samples above the trim, where every other point's flight spans its trim (20-55 %
above). JSBSim's CX slope in alpha is a sawtooth: it rises through each 5 deg cell of its tables
and drops at each row (0.5 deg either side of the trims: 0.453 and 0.155 at 5 deg, 0.657 and 0.464 at
10, 0.981 and 0.150 at 15, 0.676 and -0.171 at 20, 0.301 and 0.054 at 25, 0.495 and -0.042 at 30),
and the probe's central difference at 30 deg is 0.245, while the flight sees the lower side only.
With one record the structure keeps ``1 alpha`` there and its slope, the flight's mean, is 0.315 +-
0.036; with three ``alpha^4`` enters (measured beside it: partial F 28, and on each of the three
records alone nothing, ``alpha^2`` at 9.0, ``alpha^4`` at 15.9), and its slope at the trim, 2.8 deg above its
expansion point, is the linear term 0.236 plus ``4 c (2.8 deg)^3``: 0.916 +- 0.144. The truth's own
CX along the noise-free flight on those terms gives 0.882 (on ``1 alpha`` 0.247): the lever is the
structure's, not the noise's. In the two further noise draws of ``benchmarks/campaign.py`` (measured
beside it) 0.801 +- 0.132 and 0.992 +- 0.122, ``alpha^4`` kept each time. That one datum takes the
global CX: alpha off the cells: the points' scatter beyond their bounds grows from 0.043 to 0.088,
the restricted likelihood gives the cell slopes the same (their bounds 0.003-0.023), and the steps at
the flown alphas fail their joint test (F 7.3 against 9.1; one record 25.3), so the curve is a cubic:
0.5645 +- 0.048 at 7.5 deg against the probe's 0.406 (one record, the steps: 0.4044 +- 0.0053); in
the other draws 0.554 and 0.565. Measured beside it on the same points: with the 30 deg point's
datum its linear term instead (the slope at its flight's mean), the steps return in all three draws
(7.5 deg 0.407, 0.393, 0.402, every cell within its tolerance) and the one-record join is unchanged;
the same datum placed at the flight's mean alpha (27.2 deg) instead of the trim, the one-record join
turns into a cubic and misses 7.5 deg (0.555 +- 0.049): the join's structure choice is that fragile.
Without the point, or without both end points, the steps still fail and the curve stays a cubic
(7.5 deg 0.550 and 0.459).
Expanded about the trim instead of the flight's mean (``[model] reference``), the 30 deg point's
slope is 0.543 +- 0.062 (``1 alpha alpha^2 de qhat``) and the 10 deg point's 0.681 +- 0.037 (was 0.622
+- 0.008, probe 0.568): not a fix. A flight on both sides of the 30 deg trim would measure its slope
there; with the pitch hold (measured) that point's design fails (the model diverges at its start values).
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
from planner.campaign import DRAW_SEED, CampaignPoint, _point_experiment, run_campaign  # noqa: E402
from planner.evaluate import fly  # noqa: E402
from sid.model.terms import parse_term, regressor_matrix  # noqa: E402
from sid.structure.equation_error import record_variables  # noqa: E402
from sid.truth import make_truth  # noqa: E402
from sid.truth.probe import probe_derivatives  # noqa: E402
from benchmarks.campaign import FAMILIES, config, probed  # noqa: E402
from benchmarks.campaign_cx_de import noise_free_flight  # noqa: E402

ALPHAS = [5.0, 10.0, 15.0, 20.0, 25.0, 30.0]
SIDE = math.radians(0.5)
"""Where the truth's one-sided slopes are taken, either side of the trim (the probe's step)."""
STEP = 1e-4
"""rad: the central difference of the truth's CX for its slope at one alpha."""


def truth_slope(truth, trim, alpha: float) -> float:
    """d(CX)/d(alpha) of the truth at ``alpha`` (rad), the trim's speed and controls, no rate."""
    one = lambda v: np.array([float(v)])  # noqa: E731
    states = {k: one(trim.state.get(k, 0.0)) for k in ("V", "alpha", "beta", "p", "q", "r")}
    controls = {k: one(trim.controls[k]) for k in ("de", "da", "dr")}
    cx = [truth.aero_coefficients(trim, {**states, "alpha": one(alpha + s)}, controls)["CX"][0] for s in (STEP, -STEP)]
    return float((cx[0] - cx[1]) / (2.0 * STEP))


def trace_point(cfg, point: CampaignPoint) -> str:
    index = cfg.alpha_deg.index(point.alpha_deg)
    experiment = dataclasses.replace(_point_experiment(cfg.experiment, point.alpha_deg, index), pitch_hold=point.pitch_hold)
    truth, trim, maneuver = make_truth(experiment.truth, pitch_hold=point.pitch_hold), point.trim, Maneuver.from_toml(point.maneuver)
    seed = experiment.seed + DRAW_SEED  # the campaign's draw 0: record r flies with seed + r
    flown = [fly(experiment, maneuver, truth=truth, trim=trim, seed=seed + r)[0] for r in range(cfg.records)]
    alpha, at = np.degrees(np.concatenate([r["alpha"] for r in flown])), math.degrees(trim.state["alpha"])
    cx = point.at_trim["CX"]
    k = cx.index("d/alpha")
    terms = [n.split(": ", 1)[1] for n in point.estimates if n.startswith("CX: ")]
    clean, states, controls = noise_free_flight(experiment, maneuver, truth, trim)
    own = truth.aero_coefficients(trim, states, controls)["CX"]
    reference = experiment.model.reference_for(flown)
    theta = np.linalg.lstsq(regressor_matrix([parse_term(t) for t in terms], record_variables(clean, reference)), own, rcond=None)[0]
    noise_free = probe_derivatives(truth, trim).model_derivatives(terms, theta, reference)["alpha"][0]
    below, above = (truth_slope(truth, trim, float(trim.state["alpha"]) + s) for s in (-SIDE, SIDE))
    return (f"  alpha {alpha.min():.1f}-{alpha.max():.1f} mean {alpha.mean():.2f} deg ({100 * np.mean(alpha > at):.0f} % above the trim); "
            f"CX {' '.join(terms)}\n"
            f"    d/alpha at the trim {cx.mean[k]:.3f} +- {math.sqrt(cx.covariance[k, k]):.3f}, linear term "
            f"{point.estimates['CX: alpha'][0]:.3f}; noise-free on these terms {noise_free:.3f}; "
            f"truth {below:.3f} below, {above:.3f} above, probe {point.probe['CX']['alpha']:.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--records", type=int, nargs="+", default=[1, 3])
    args = parser.parse_args()
    scratch = Path(tempfile.mkdtemp(prefix="campaign-records-"))
    family = FAMILIES["longitudinal"]
    campaigns = {n: run_campaign(config(family, ALPHAS, scratch / f"model-{n}.toml", records=n), workers=0) for n in args.records}
    for alpha_deg in ALPHAS:
        print(f"\n== {alpha_deg:g} deg")
        for n, campaign in campaigns.items():
            point = next(p for p in campaign.points if p.alpha_deg == alpha_deg)
            print(f" {n} record(s): " + (trace_point(campaign.config, point).lstrip() if point.status == "identified" else point.status))
    between = [0.5 * (a + b) for a, b in zip(ALPHAS, ALPHAS[1:])]
    for n, campaign in campaigns.items():
        fit = campaign.global_model.terms["CX: alpha"]
        print(f"\nglobal CX: alpha, {n} record(s): steps at {[round(math.degrees(k), 1) for k in fit.knots]} deg, order {fit.order}, "
              f"scatter beyond the bounds: points {fit.scatter:.3f}, cells {fit.cell_scatter:.3f}")
        for step in fit.steps:
            print(f"  {'steps' if step.knots else 'order'} {step.lower} -> {step.order}"
                  + (f" at {[round(math.degrees(k), 1) for k in step.knots]} deg" if step.knots else "")
                  + f": F {step.partial_f:.1f} against {step.f_in:.1f}")
        for alpha_deg in between:
            value, std = fit.evaluate(math.radians(alpha_deg))
            print(f"  {alpha_deg:4.1f} deg: {value[0]:.4f} +- {std[0]:.4f}, probe {probed(campaign, alpha_deg)[1]['CX: alpha']:.4f}")


if __name__ == "__main__":
    main()
