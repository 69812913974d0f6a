"""A campaign across the envelope on JSBSim's F-16, judged at the alphas it did not fly.

Run as ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/campaign.py`` (``--alpha-deg 5 15 25``
for a quick run). For the lateral and the longitudinal example experiment
(``examples/f16-lateral.toml``, ``examples/f16-longitudinal.toml``; their models' candidate pools without powers of beta) at 5-30
deg alpha in 5 deg steps, ``sidplan campaign`` designs, flies and identifies every point on ``jsbsim:f16`` and joins
the local models into the global one. At the unflown alphas halfway between the points the global
model's derivatives of degree one are compared with the truth's own (:mod:`sid.truth.probe`,
central differences of JSBSim's aerodynamics at the trim there): a derivative passes within 20 %
of the probe's or within 3 of the global model's bounds.

Printed: every point's status, the table of derivatives at the unflown alphas, the pass count per
experiment, the campaign's wall time on the machine's cores with 2 Dask workers and, with
``--speedup``, the wall time with 1 worker and the speed-up.
"""
from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import tomli_w

from planner.campaign import CampaignConfig, run_campaign
from planner.reporting.campaign import PROBED
from sid.condition import Condition
from sid.errors import ConfigError
from sid.files import read_toml
from sid.truth.jsbsim import JSBSimTruth
from sid.truth.probe import probe_derivatives

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = {"lateral": ROOT / "examples/f16-lateral.toml", "longitudinal": ROOT / "examples/f16-longitudinal.toml"}
REL_TOLERANCE = 0.20
BOUNDS_TOLERANCE = 3.0


def config(path: Path, alphas: list[float], scratch: Path) -> CampaignConfig:
    """The example experiment at ``alphas``; its model's candidate pools without powers of beta
    (a longitudinal flight holds beta near zero, and a beta term picked from noise would ask the
    design for an input the elevator cannot give)."""
    data = dict(read_toml(path, "experiment file", ConfigError))
    model_path = path.parent / data["model"]["file"]
    model = read_toml(model_path, "model file", ConfigError)
    for table in model.get("coefficients", {}).values():
        if "pool" in table:
            table["pool"] = {k: v for k, v in table["pool"].items() if k != "beta"}
    scratch.write_text(tomli_w.dumps(model))
    data["model"] = {**data["model"], "file": str(scratch)}
    data["campaign"] = {"alpha_deg": alphas}
    return CampaignConfig.from_dict(data, source=str(path), base=path.parent)


def judge(campaign, between: list[float]) -> tuple[list[tuple], int, int]:
    """Rows (alpha, parameter, global, std, probe, rel. error, pass) at ``between`` (deg)."""
    model = campaign.global_model
    truth = JSBSimTruth("f16")
    altitude = campaign.config.experiment.condition.altitude_m
    rows, passed, total = [], 0, 0
    for alpha_deg in between:
        trim = truth.trim(Condition(altitude, alpha_rad=math.radians(alpha_deg)))
        probe = probe_derivatives(truth, trim).derivatives
        for name, (value, std) in model.at(float(trim.state["alpha"])).items():
            coef, term = name.split(": ", 1)
            if term not in PROBED or coef not in probe:
                continue
            true = probe[coef][term]
            error = abs(value - true)
            ok = error <= REL_TOLERANCE * abs(true) or error <= BOUNDS_TOLERANCE * std
            rows.append((alpha_deg, name, value, std, true, error / abs(true) if true else math.inf, ok))
            passed, total = passed + ok, total + 1
    return rows, passed, total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--alpha-deg", type=float, nargs="+", default=[5.0, 10.0, 15.0, 20.0, 25.0, 30.0])
    parser.add_argument("--experiments", nargs="+", default=list(EXPERIMENTS), choices=list(EXPERIMENTS))
    parser.add_argument("--speedup", action="store_true", help="also fly the campaign with 1 worker and print the speed-up")
    args = parser.parse_args()
    alphas = sorted(args.alpha_deg)
    between = [0.5 * (a + b) for a, b in zip(alphas, alphas[1:])]
    times: dict[int, float] = {}
    scratch = Path(tempfile.mkdtemp(prefix="campaign-benchmark-"))
    for key in args.experiments:
        cfg = config(EXPERIMENTS[key], alphas, scratch / f"{key}-model.toml")
        clock = time.perf_counter()
        campaign = run_campaign(cfg, workers=2)
        times[2] = times.get(2, 0.0) + time.perf_counter() - clock
        print(f"\n== {key}: {campaign.summary()}")
        if campaign.global_model is None:
            print("no point identified: no global model")
            continue
        rows, passed, total = judge(campaign, [a for a in between if campaign.global_model.alpha_range[0] <= math.radians(a)
                                               <= campaign.global_model.alpha_range[1]])
        print(f"{'alpha':>6}  {'parameter':<14} {'global':>10} {'± std':>9} {'probe':>10} {'rel.err':>8}  pass")
        for alpha_deg, name, value, std, true, rel, ok in rows:
            print(f"{alpha_deg:>6.1f}  {name:<14} {value:>10.4g} {std:>9.3g} {true:>10.4g} {100 * rel:>7.0f}%  {'yes' if ok else 'NO'}")
        print(f"{key}: {passed} of {total} derivatives at the unflown alphas within {100 * REL_TOLERANCE:.0f} % or "
              f"{BOUNDS_TOLERANCE:g} bounds of the probe's")
        if args.speedup:
            clock = time.perf_counter()
            run_campaign(cfg, workers=1)
            times[1] = times.get(1, 0.0) + time.perf_counter() - clock
    print(f"\nwall time of the campaign(s), 2 Dask workers on 2 cores: {times[2]:.1f} s")
    if 1 in times:
        print(f"wall time with 1 worker: {times[1]:.1f} s; speed-up with 2 workers: {times[1] / times[2]:.2f}")


if __name__ == "__main__":
    main()
