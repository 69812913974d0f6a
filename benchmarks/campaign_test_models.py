"""Which lateral model the table aircraft's campaign test flies, judged over noise draws.

Run as ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/campaign_test_models.py`` (``--draws 5``,
the default; about 2 min on 2 cores). The campaign of ``tests/planner/test_campaign.py`` (its trims,
its designs of two iterations, one record a point) is designed with each lateral model,
``models/lateral.toml`` (the single-trim one) and ``models/lateral-envelope.toml`` (the campaign's,
which offers the rudder power's change with sideslip besides), and its designs are flown again with
each noise draw (:func:`planner.campaign.redraw`; draw 0 is the campaign's own). Printed per model
and draw: the global model's misses at the test's unflown alphas by the test's rule (within 3 of its
bounds or 15 % of the truth), and each point's Cl: rhat against the truth.

Measured (2026-12-21, 2 min at load 1-2): with the campaign's model no draw of five misses; with the
single-trim model four do, Cl: rhat at 15.25 deg in three of them (0.129-0.138 against 0.180) and
Cn: phat in the fourth (CY: phat besides in one). The difference is the 14 deg point, whose design and
structure the model changes: its Cl: rhat is 18-24 % low in every draw with the single-trim model
(2.7-4.0 of its bounds), 1 % low to 7 % high with the campaign's. The 16.5 deg point flies the same
design and structure with either, and its Cl: rhat is the same: 7-34 % low, 27-34 % (4.2-5.0 bounds)
in three draws; the curve between the trims passes on the 14 deg point, the 16.5 deg point's own
bias stays (its yaw rate spans 0.007 against sideslip's 0.21 rad, and what the model lacks aliases
into it).
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from planner.campaign import CampaignConfig, redraw, run_campaign  # noqa: E402
from tests.known_truth import FIGHTER_LATERAL_DERIVATIVES  # noqa: E402
from tests.planner.test_campaign import _misses, campaign_file  # noqa: E402

MODELS = ("lateral", "lateral-envelope")
BETWEEN = (5.25, 10.25, 15.25)
"""The test's unflown alphas, deg."""


def misses(campaign) -> list[str]:
    """The global model's misses at :data:`BETWEEN`, as text."""
    out = []
    for alpha_deg in BETWEEN:
        at = campaign.global_model.at(math.radians(alpha_deg))
        for name, truth in FIGHTER_LATERAL_DERIVATIVES.items():
            if name in at:
                miss = _misses(campaign.global_model, alpha_deg, name, truth)
                if miss is not None:
                    out.append(f"{name} at {alpha_deg} deg {miss[0]:.4f} +- {miss[1]:.4f} against {truth(math.radians(alpha_deg)):.4f}")
    return out


def cl_rhat(campaign) -> str:
    cells = []
    for point in campaign.identified:
        value, std = point.joined["Cl: rhat"]
        truth = FIGHTER_LATERAL_DERIVATIVES["Cl: rhat"](point.alpha)
        cells.append(f"{point.alpha_deg:g}: {100 * (value - truth) / truth:+.0f} % ({(value - truth) / std:+.1f})")
    return ", ".join(cells)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=5, help="noise draws of each model's designs (the first is the campaign's own)")
    parser.add_argument("--workers", type=int, default=2, help="Dask workers (0: one point after another in this process)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        for model in MODELS:
            clock = time.perf_counter()
            path = campaign_file(Path(scratch) / f"{model}.toml", model=model)
            campaign = run_campaign(CampaignConfig.read(path), workers=args.workers)
            missed = 0
            print(f"\n== models/{model}.toml")
            for draw in range(args.draws):
                flown = campaign if draw == 0 else redraw(campaign, draw, workers=args.workers)
                found = misses(flown)
                missed += bool(found)
                print(f"  draw {draw}: {'; '.join(found) or 'no miss'}")
                print(f"          Cl: rhat at the trims, error (in bounds): {cl_rhat(flown)}")
            print(f"  {missed} of {args.draws} draws miss ({time.perf_counter() - clock:.0f} s)")


if __name__ == "__main__":
    main()
