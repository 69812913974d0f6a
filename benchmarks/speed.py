"""Speed of the output-error fit: against scipy's least_squares, and its scaling.

The same fit (Hall, Gupta and Tyler's lateral case on the polynomial truth of benchmarks/efficiency.py, 50 Hz,
from start values 50 % off) by ``sidplan``'s Gauss-Newton with one batched simulation per
iteration, and by ``scipy.optimize.least_squares`` (trust-region reflective, finite-difference
Jacobian) over the same simulator with the noise covariance fixed at the sensors' (scipy has no
relaxation). Prints the time ratio (target: ours at least 5x faster), iterations and final cost,
then our fit time against the number of samples (500 to 4000) and of parameters (10 to 40).
``--scale`` instead runs ``sidplan identify`` (structure determination, then output error) on
records of 1,000 to 100,000 samples at 100 Hz (100,000: 17 min of flight), each in its own process,
and prints wall and CPU time, peak memory and CPU time per sample and iteration (targets: 100,000
samples in at most 60 s and 2 GB, growing linearly).

    .venv/bin/python benchmarks/speed.py [--scale [SAMPLES ...]]
"""
from __future__ import annotations

import json
import resource
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a script: the project root, for benchmarks.*
from benchmarks.efficiency import LATERAL, TRUTH_MODEL, VALUES  # noqa: E402
from maneuvers import HalfSinePulse, Maneuver, SineDoublet
from sid.flight.condition import Condition
from sid.estimation.output_error import OutputError
from sid.estimation.record_model import RecordModel
from sid.model.spec import ModelSpec
from sid.flight.sensors import DEFAULT_NOISE, SensorModel
from sid.truth.polynomial import PolynomialTruth
from sid.truth.tables import FIGHTER

EXTRA_TERMS = ["alpha*beta", "alpha^2*beta", "beta^3", "alpha*phat", "alpha*rhat", "alpha*da", "alpha*dr", "beta^2", "da*beta"]


def record(duration: float, rate_hz: float = 50.0, seed: int = 1):
    truth = PolynomialTruth(ModelSpec.from_dict(tomllib.loads(TRUTH_MODEL)), VALUES, FIGHTER)
    trim = truth.trim(Condition(4572.0, alpha_rad=np.radians(10.0)))
    pulses = [(2.5 + 10.0 * k, HalfSinePulse(np.radians(10.0), 2.5)) for k in range(int(duration // 10))]
    doublets = [(5.0 + 10.0 * k, SineDoublet(np.radians(7.0), 2.5)) for k in range(int(duration // 10))]
    m = Maneuver(channels={"dr": pulses, "da": doublets}, duration=duration)
    s = m.sample(rate_hz)
    noise = {k: DEFAULT_NOISE[k] for k in ("beta", "p", "r", "phi", "ay")}
    return truth.fly({"t": s.t, "de": s.de, "da": s.da, "dr": s.dr}, trim, sensors=SensorModel(noise=noise), seed=seed)


def model(n_extra_per_coefficient: int = 0) -> ModelSpec:
    data = tomllib.loads(LATERAL)
    data["model"]["fit_initial_state"] = False
    for coef in ("CY", "Cl", "Cn"):
        data["coefficients"][coef]["terms"] += [t for t in EXTRA_TERMS if t not in data["coefficients"][coef]["terms"]][:n_extra_per_coefficient]
    return ModelSpec.from_dict(data)


def against_scipy() -> None:
    rec = record(10.0)
    spec = model()
    truth = np.array([VALUES.get(n, 0.0) for n in spec.parameter_names])
    start = 0.5 * truth
    begin = time.perf_counter()
    ours = OutputError(spec).fit(rec, start).result_
    t_ours = time.perf_counter() - begin

    rm = RecordModel(rec, spec)
    sigma = np.sqrt(ours.R)
    calls = 0

    def residual(theta):
        nonlocal calls
        calls += 1
        return ((rm.measured - rm.fly(theta[None]).outputs[0]) / sigma).ravel()

    begin = time.perf_counter()
    sol = least_squares(residual, start, method="trf", x_scale="jac")
    t_scipy = time.perf_counter() - begin
    v = residual(sol.x).reshape(rm.measured.shape) * sigma
    det_scipy = float(np.prod(np.mean(v**2, axis=0)))
    print(f"{rec.n} samples, {len(truth)} parameters, start 50 % off")
    print(f"  sidplan Gauss-Newton: {t_ours:6.2f} s, {len(ours.iterations)} iterations, det(R) {ours.cost:.4e}")
    print(f"  scipy least_squares:  {t_scipy:6.2f} s, {sol.njev} Jacobians / {calls} simulations, det(R) {det_scipy:.4e}")
    print(f"  ratio: sidplan {t_scipy / t_ours:.1f}x faster; largest estimate difference "
          f"{np.max(np.abs(sol.x - ours.values[: len(truth)]) / ours.crb[: len(truth)]):.2f} bounds")


def scaling() -> None:
    print("\nfit time against samples (12 parameters):")
    for duration in (10.0, 20.0, 40.0, 80.0):
        rec = record(duration)
        spec = model()
        start = np.array([VALUES.get(n, 0.0) for n in spec.parameter_names]) * 0.8
        begin = time.perf_counter()
        r = OutputError(spec).fit(rec, start).result_
        print(f"  {rec.n:5d} samples: {time.perf_counter() - begin:6.2f} s, {len(r.iterations)} iterations")
    print("\nfit time against parameters (500 samples):")
    rec = record(10.0)
    for extra in (0, 3, 6, 9):
        spec = model(extra)
        start = np.array([VALUES.get(n, 0.0) for n in spec.parameter_names]) * 0.8
        begin = time.perf_counter()
        r = OutputError(spec, check_identifiable=False).fit(rec, start).result_
        print(f"  {len(spec.parameter_names):3d} parameters: {time.perf_counter() - begin:6.2f} s, {len(r.iterations)} iterations")


ROOT = Path(__file__).resolve().parents[1]
SCALE_SAMPLES = (1_000, 10_000, 30_000, 100_000)


def _children_cpu_s() -> float:
    """CPU seconds of the finished children: on a shared machine wall time measures the other load too."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def at_scale(sizes: tuple[int, ...]) -> None:
    """``sidplan identify`` on records of ``sizes`` (increasing) samples at 100 Hz, each in a fresh process."""
    print("sidplan identify against samples (100 Hz, examples/models/lateral.toml, polynomial truth):")
    print(f"  {'samples':>8}  {'wall s':>7}  {'CPU s':>7}  {'peak MB':>8}  {'iterations':>10}  {'CPU us / sample / iteration':>28}")
    sidplan = Path(sys.executable).with_name("sidplan")
    largest = None
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            path = Path(tmp) / f"run{n}.csv"
            record(n / 100.0, rate_hz=100.0).write(path)
            out = Path(tmp) / f"out{n}.json"
            begin, cpu_before = time.perf_counter(), _children_cpu_s()
            done = subprocess.run([str(sidplan), "identify", str(path), "--model", str(ROOT / "examples/models/lateral.toml"),
                                   "--json", str(out)], capture_output=True, text=True)
            wall, cpu = time.perf_counter() - begin, _children_cpu_s() - cpu_before
            if done.returncode != 0 or not out.exists():
                print(f"  {n:>8}  failed: {done.stderr.strip().splitlines()[-2:]}")
                continue
            # The largest child so far: the sizes increase, so it is this one's.
            peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
            iterations = json.loads(out.read_text())["iterations"]
            print(f"  {n:>8}  {wall:>7.1f}  {cpu:>7.1f}  {peak_mb:>8.0f}  {iterations:>10}  {1e6 * cpu / n / max(iterations, 1):>28.2f}")
            largest = (n, cpu, peak_mb)
    if largest and largest[0] >= 100_000:
        n, cpu, peak_mb = largest
        met = "met" if cpu <= 60.0 and peak_mb <= 2048.0 else "NOT met"
        print(f"  target {n:,} samples in at most 60 CPU s and 2 GB: {met} ({cpu:.1f} s, {peak_mb:.0f} MB)")


if __name__ == "__main__":
    if "--scale" in sys.argv:
        given = [int(a) for a in sys.argv[sys.argv.index("--scale") + 1:]]
        at_scale(tuple(given) or SCALE_SAMPLES)
    else:
        against_scipy()
        scaling()
