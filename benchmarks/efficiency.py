"""Efficiency of maximum likelihood: Monte Carlo scatter of the estimates against the Cramér-Rao bound.

Hall, Gupta and Tyler's lateral case (rudder half-sine pulse of 10 deg for 2.5 s, then an aileron sine doublet
of 7 deg; 10 s), flown on a polynomial truth whose lateral part IS the identification model (12
aerodynamic parameters), so the estimator has the right model: 100 samples at 10 Hz, and a
1000-sample 50 Hz version (20 s). Noise (sidplan's defaults) is on the fitted outputs only; the
states read from the record are clean, as the likelihood assumes. For every parameter it prints the
scatter over the mean bound (target 0.85 to 1.2) and the bias in bounds (target under 0.3).

    .venv/bin/python benchmarks/efficiency.py [--draws 200]
"""
from __future__ import annotations

import argparse
import time
import tomllib

import numpy as np

from maneuvers import HalfSinePulse, Maneuver, SineDoublet
from planner.parallel import fit_draws
from sid.flight.condition import Condition
from sid.estimation.output_error import OutputError
from sid.model.spec import ModelSpec
from sid.flight.sensors import DEFAULT_NOISE, SensorModel
from sid.truth.polynomial import PolynomialTruth
from sid.truth.tables import FIGHTER

LATERAL = """
[model]
name = "lateral case of Hall, Gupta and Tyler"
states = ["beta", "p", "r", "phi"]
outputs = ["beta", "p", "r", "phi", "ay"]
fit_initial_state = true
[coefficients.CY]
terms = ["beta", "dr"]
[coefficients.Cl]
terms = ["beta", "phat", "rhat", "da"]
[coefficients.Cn]
terms = ["beta", "rhat", "dr"]
"""
# The truth: the known-truth aircraft of the tests, its lateral part cut to the model's terms.
TRUTH_MODEL = LATERAL.replace('name = "lateral case of Hall, Gupta and Tyler"', 'name = "truth"') + """
[coefficients.CX]
terms = ["alpha", "alpha^2", "de"]
[coefficients.CZ]
terms = ["alpha", "qhat", "de"]
[coefficients.Cm]
terms = ["alpha", "qhat", "de"]
"""
VALUES = {
    "CX: 1": -0.02, "CX: alpha": 0.15, "CX: alpha^2": 1.5, "CX: de": -0.02,
    "CZ: 1": -0.10, "CZ: alpha": -3.8, "CZ: qhat": -6.0, "CZ: de": -0.6,
    "Cm: 1": 0.01, "Cm: alpha": -0.55, "Cm: qhat": -6.5, "Cm: de": -0.95,
    "CY: beta": -0.95, "CY: dr": 0.09,
    "Cl: beta": -0.10, "Cl: phat": -0.40, "Cl: rhat": 0.10, "Cl: da": 0.075,
    "Cn: beta": 0.09, "Cn: rhat": -0.36, "Cn: dr": -0.055,
}


def case(rate_hz: float, duration: float, draws: int) -> None:
    spec = ModelSpec.from_dict(tomllib.loads(LATERAL))
    truth = PolynomialTruth(ModelSpec.from_dict(tomllib.loads(TRUTH_MODEL)), VALUES, FIGHTER)
    trim = truth.trim(Condition(4572.0, alpha_rad=np.radians(10.0)))
    seed_input = Maneuver(channels={"dr": [(0.0, HalfSinePulse(np.radians(10.0), 2.5))],
                                    "da": [(2.5, SineDoublet(np.radians(7.0), 2.5))]}, duration=duration)
    s = seed_input.sample(rate_hz)
    clean = truth.fly({"t": s.t, "de": s.de, "da": s.da, "dr": s.dr}, trim, sensors=SensorModel.noiseless())
    noise = {k: DEFAULT_NOISE[k] for k in spec.outputs}
    truth_values = np.array([VALUES.get(n, 0.0) for n in spec.parameter_names])
    # The bound at the truth, with the sensors' noise: what an efficient estimator's scatter should be.
    one = clean.replace(data=SensorModel(noise=noise).apply(clean.data, 0))
    fit = OutputError(spec).fit(one, dict(zip(spec.parameter_names, truth_values))).result_
    start = fit.values
    crb = fit.information.crb[: len(truth_values)]
    begin = time.perf_counter()
    estimates = fit_draws(spec, clean, noise, list(range(1, draws + 1)), start)
    elapsed = time.perf_counter() - begin
    good = np.all(np.isfinite(estimates), axis=1)
    est = estimates[good]
    scatter, bias = est.std(axis=0, ddof=1), (est.mean(axis=0) - truth_values) / crb
    print(f"\n{clean.n} samples at {rate_hz:g} Hz, {good.sum()} of {draws} draws converged, {elapsed:.1f} s "
          f"({elapsed / draws:.2f} s per fit on 2 processes)")
    print(f"{'parameter':>10} {'truth':>9} {'mean':>9} {'scatter':>9} {'CRB':>9} {'ratio':>6} {'bias/CRB':>8}")
    for name, value, mean, sd, c, b in zip(spec.parameter_names, truth_values, est.mean(axis=0), scatter, crb, bias):
        print(f"{name:>10} {value:9.4f} {mean:9.4f} {sd:9.2e} {c:9.2e} {sd / c:6.2f} {b:8.2f}")
    ratio = scatter / crb
    print(f"ratio scatter/CRB: median {np.median(ratio):.2f}, range {ratio.min():.2f}-{ratio.max():.2f} (target 0.85-1.2); "
          f"largest |bias| {np.abs(bias).max():.2f} bounds (target < 0.3); "
          f"sampling error of a ratio with {good.sum()} draws: +-{1 / np.sqrt(2 * (good.sum() - 1)):.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=200)
    args = parser.parse_args()
    case(10.0, 10.0, args.draws)
    case(50.0, 20.0, args.draws)


if __name__ == "__main__":
    main()
