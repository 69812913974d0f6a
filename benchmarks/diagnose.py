"""Diagnosis on randomised known truths: is the missing effect found first, and nothing on clean data?

Each effect case flies the known polynomial truth of ``tests/known_truth.py`` with one effect that
the declared model (lateral or longitudinal, initial states estimated) lacks, and runs
:func:`sid.diagnosis.diagnose` as the CLI does: structure determination for the start values, 99 %
confidence, default detectors. Each clean case flies one of the same maneuvers without an effect.

Kinds, each on the maneuver that makes it observable (see ``tests/sid/test_diagnosis.py``), with
the magnitude drawn uniformly:

- ``Cl: alpha^2*beta`` -1 .. -3, trim 10 deg, elevator 3-2-1-1 during a long rudder doublet;
- ``CY: beta^3`` -4 .. -10, 8-deg rudder doublet;
- ``Cm: alpha*de`` +-(1 .. 3), elevator 3-2-1-1;
- ``Cm: alphadot_hat`` -2 .. -6, roll to 50 deg of bank with elevator pulses;
- ``delay(de | da | dr)`` 40 .. 150 ms on the recorded control;
- ``bias(alpha | beta)`` +-(0.5 .. 2) deg on the vane;
- ``scale(p | q | r)`` +-(2 .. 5) % on the rate gyro.

Every case also draws the input amplitude (x0.8 .. 1.2) and the sensor noise (x1 .. 10 of
:data:`sid.sensors.DEFAULT_NOISE`, log-uniform). The SNR of a record is the median over the fitted
outputs of ``std(noise-free output) / std(noise)``. Prints one line per case, then: the rate of the
right effect found first (at SNR >= 10 and overall, and per kind), the false-alarm rate on clean
cases (anything added), and the mean improvement ``1 - nrmse_after / nrmse_before`` of the effect
cases. Target: 90 % right at SNR >= 10, at most 5 % false alarms.

    python -m benchmarks.diagnose [--cases 35] [--seed 0] [--jobs 2]
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small matrices: BLAS threads only contend

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the known truth lives with the tests
from sid.diagnosis import diagnose  # noqa: E402
from sid.sensors import DEFAULT_NOISE, SensorModel  # noqa: E402
from tests.known_truth import LATERAL_MODEL as LATERAL  # noqa: E402
from tests.known_truth import LONGITUDINAL_MODEL as LONGITUDINAL  # noqa: E402
from tests.known_truth import model_spec as spec  # noqa: E402
from tests.known_truth import banked_pitch_inputs, lateral_inputs, longitudinal_inputs  # noqa: E402
from tests.known_truth import fly_inputs as record  # noqa: E402

KINDS = ("Cl: alpha^2*beta", "CY: beta^3", "Cm: alpha*de", "Cm: alphadot_hat", "delay", "bias", "scale")


def draw(kind: str, rng: np.random.Generator, clean: bool) -> dict:
    """One case: the effect's name, the truth's extra terms, the sensor errors, the model, inputs, alpha."""
    family = kind
    amp = rng.uniform(0.8, 1.2)
    sign = rng.choice([-1.0, 1.0])
    lateral = dict(model=LATERAL, inputs=lateral_inputs(dr=6.0 * amp, da=5.0 * amp), alpha=6.0)
    longitudinal = dict(model=LONGITUDINAL, inputs=longitudinal_inputs(de=3.0 * amp), alpha=8.0)
    errors: dict[str, dict[str, float]] = {}
    extra: dict[str, float] = {}
    if kind == "Cl: alpha^2*beta":
        case = dict(model=LATERAL, inputs=lateral_inputs(de=3.0 * amp, dr=6.0 * amp, da=5.0 * amp), alpha=10.0)
        extra[kind] = rng.uniform(-3.0, -1.0)
    elif kind == "CY: beta^3":
        case = dict(lateral, inputs=lateral_inputs(dr=8.0 * amp, da=5.0 * amp))
        extra[kind] = rng.uniform(-10.0, -4.0)
    elif kind == "Cm: alpha*de":
        case = longitudinal
        extra[kind] = sign * rng.uniform(1.0, 3.0)
    elif kind == "Cm: alphadot_hat":
        case = dict(model=LONGITUDINAL, inputs=banked_pitch_inputs(), alpha=8.0)
        extra[kind] = rng.uniform(-6.0, -2.0)
    elif kind == "delay":
        channel = str(rng.choice(["de", "da", "dr"]))
        case = longitudinal if channel == "de" else lateral
        kind = f"delay({channel})"
        errors["delay"] = {channel: rng.uniform(0.04, 0.15)}
    elif kind == "bias":
        channel = str(rng.choice(["alpha", "beta"]))
        case = longitudinal if channel == "alpha" else lateral
        kind = f"bias({channel})"
        errors["bias"] = {channel: sign * np.radians(rng.uniform(0.5, 2.0))}
    else:
        channel = str(rng.choice(["p", "q", "r"]))
        case = longitudinal if channel == "q" else lateral
        kind = f"scale({channel})"
        errors["scale"] = {channel: sign * rng.uniform(0.02, 0.05)}
    noise = float(np.exp(rng.uniform(0.0, np.log(10.0))))
    magnitude = next(iter(extra.values())) if extra else next(iter(next(iter(errors.values())).values()))
    return dict(case, family=family, effect=None if clean else kind, extra={} if clean else extra, errors={} if clean else errors,
                noise=noise, seed=int(rng.integers(1 << 30)), magnitude=0.0 if clean else float(magnitude))


def run(case: dict) -> dict:
    noise = {k: v * case["noise"] for k, v in DEFAULT_NOISE.items()}
    sensors = SensorModel(noise=noise, **case["errors"])
    rec = record(case["inputs"], case["alpha"], extra=case["extra"], sensors=sensors, seed=case["seed"])
    clean = record(case["inputs"], case["alpha"], extra=case["extra"], sensors=SensorModel(noise={}, **case["errors"]), seed=case["seed"])
    model = spec(case["model"])
    snr = float(np.median([np.std(clean[o]) / noise[o] for o in model.outputs]))
    start = time.perf_counter()
    try:
        result = diagnose(rec, model, confidence=0.99)
        found = [a.effect for a in result.added]
        improvement, message = result.improvement, ""
    except Exception as err:  # noqa: BLE001 - a failed case is counted as a miss and reported, not hidden
        found, improvement, message = [], float("nan"), f"{type(err).__name__}: {err}"
    return dict(case, snr=snr, found=found, improvement=improvement, seconds=time.perf_counter() - start, error=message)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", type=int, default=35, help="effect cases (as many clean ones)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2, help="worker processes")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    cases = [draw(KINDS[i % len(KINDS)], rng, clean=False) for i in range(args.cases)]
    cases += [draw(KINDS[i % len(KINDS)], rng, clean=True) for i in range(args.cases)]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(run, cases))
    print(f"{'case':>4} {'effect':<18} {'size':>9} {'SNR':>6} {'found first':<20} {'improvement':>11} {'s':>5}")
    for i, r in enumerate(results):
        first = r["found"][0] if r["found"] else "-"
        more = f" (+{len(r['found']) - 1})" if len(r["found"]) > 1 else ""
        print(f"{i:>4} {r['effect'] or 'clean':<18} {r['magnitude']:>9.4g} {r['snr']:>6.1f} {first + more:<20} "
              f"{r['improvement']:>11.3f} {r['seconds']:>5.1f} {r['error']}")
    effects = [r for r in results if r["effect"]]
    clean = [r for r in results if not r["effect"]]
    right = lambda rs: [bool(r["found"]) and r["found"][0] == r["effect"] for r in rs]  # noqa: E731
    strong = [r for r in effects if r["snr"] >= 10.0]
    print(f"\nright effect found first: {np.mean(right(strong)):.0%} of {len(strong)} cases at SNR >= 10, "
          f"{np.mean(right(effects)):.0%} of all {len(effects)} (SNR {min(r['snr'] for r in effects):.1f}-"
          f"{max(r['snr'] for r in effects):.1f})")
    for family in KINDS:
        group = [r for r in effects if r["family"] == family]
        if group:
            print(f"  {family:<18} {np.mean(right(group)):.0%} of {len(group)}")
    alarms = [r for r in clean if r["found"]]
    print(f"false alarms on clean records: {len(alarms)} of {len(clean)} ({len(alarms) / len(clean):.0%})"
          + (": " + ", ".join(a for r in alarms for a in r["found"]) if alarms else ""))
    print(f"mean improvement of the effect cases: {np.nanmean([r['improvement'] for r in effects]):.3f}; "
          f"mean time per diagnosis {np.mean([r['seconds'] for r in results]):.1f} s")


if __name__ == "__main__":
    main()
