"""The real HFB-320 longitudinal flight record against a reference output-error result.

Converts the record with ``sidplan convert`` and ``examples/hfb320-map.toml``, fits the classical
11-parameter model (``examples/models/hfb320-longitudinal.toml``, whose pitch rate divides by the
reference speed as the reference's model does: ``rate_speed = "reference"``) from the regression's start values
with the initial state fixed as in the reference, and prints estimates, bounds, residual RMS per
output, det(R), iterations and fit time beside the reference's figures (quoted in the data's README).

    .venv/bin/python benchmarks/hfb320.py PATH/TO/hfb320_1_10.asc

The data are not part of the project; without the path the benchmark says so and stops.
"""
from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from sid.model.spec import ModelSpec
from sid.data.record import FlightRecord
from sid.identification import identify

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = {
    "cost": 3.016e-24,
    "iterations": 5,
    "rms": {"V": 0.571, "alpha": 0.00228, "theta": 0.0120, "q": 0.00263, "qdot": 0.00790, "ax": 0.0246, "az": 0.217},
    "estimates": {"Cm: alpha": (-1.0024, 0.0087), "Cm: qhat": (-27.06, 0.68), "Cm: de": (-1.437, 0.017), "CL: alpha": (3.212, 0.039)},
}
X0 = {"V": 106.023, "alpha": 0.111685, "theta": 0.104887, "q": -0.00332659}
LATERAL = ("beta", "p", "r", "phi", "ay", "pdot", "rdot", "da", "dr")


def main(path: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "hfb320.csv"
        subprocess.run([str(Path(sys.executable).with_name("sidplan")), "convert", path, "--map",
                        str(ROOT / "examples/hfb320-map.toml"), "--out", str(out)], check=True)
        record = FlightRecord.read(out)
    # The classical model is purely longitudinal: drop the lateral channels so the equations take
    # sideslip, roll and yaw as zero, as the reference does.
    record = record.replace(data={k: v for k, v in record.data.items() if k not in LATERAL})
    spec = ModelSpec.read(ROOT / "examples/models/hfb320-longitudinal.toml")
    start = time.perf_counter()
    r = identify(record, spec, initial_states=[X0], log=print).estimate
    t_fit = time.perf_counter() - start
    print(r.summary())
    print(f"\nregression and output-error fit {t_fit:.2f} s, {len(r.iterations)} iterations "
          f"(reference: {REFERENCE['iterations']})")
    print(f"cost det(R) = {r.cost:.4e} (reference {REFERENCE['cost']:.4e}, ratio {r.cost / REFERENCE['cost']:.4f})")
    print(f"{'output':>6} {'rms':>10} {'reference':>10}")
    for name, fit in r.fits.items():
        print(f"{name:>6} {fit.rms:10.4g} {REFERENCE['rms'][name]:10.4g}")
    print(f"{'parameter':>10} {'estimate':>10} {'CRB':>8} {'reference':>10} {'ref CRB':>8} {'diff/CRB':>8}")
    for name, (value, crb) in REFERENCE["estimates"].items():
        i = r.names.index(name)
        print(f"{name:>10} {r.values[i]:10.4f} {r.crb[i]:8.4f} {value:10.4f} {crb:8.4f} {(r.values[i] - value) / crb:8.2f}")


if __name__ == "__main__":
    if len(sys.argv) != 2 or not Path(sys.argv[1]).is_file():
        print("usage: benchmarks/hfb320.py PATH/TO/hfb320_1_10.asc  (the record is not shipped with sidplan)")
        sys.exit(2)
    main(sys.argv[1])
