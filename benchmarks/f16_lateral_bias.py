"""Why output error puts ``CY: da`` of the F-16's 7.5 deg lateral record far off the probe.

:mod:`benchmarks.structure` found it (83 % off the truth-derivative probe, though the same fit on
the noise-free record is 1 % off) and suspected the lateral equations against JSBSim's, the weight
of ``ay``'s noise, or the record. This benchmark flies that record as
:mod:`benchmarks.structure_f16` does (the same trim, maneuver and noise draw) and prints what
decides between them:

1. **The equations.** sid's rigid-body equations fed JSBSim's own coefficients along the noise-free
   flight: their roll and yaw accelerations and side force against JSBSim's. (Measured: equal to
   round-off on this flight; ``tests/sid/test_truth_jsbsim.py`` holds them within 1e-4 of each range
   on its own Mach 0.6 flight, where they agree to 6e-5, a difference not traced.)
2. **The estimate and its bounds**: output error with the default rule's terms (those of
   ``identify``'s structure step), ``CY: da``'s error in Cramér-Rao bounds (plain and corrected for
   coloured residuals) and the parameters most correlated with it.
3. **Bias or the draw**: the same fit over :data:`DRAWS` fresh draws of the sensors' noise on the
   same flight, with the default rule's terms and with Cn's ``phat`` added: the one probe term of
   the three coefficients the rule left out, its partial F in the regression printed against F-in.

Measured (about 20 s): item 1 within 1.2e-15 of each range. Item 2: 83 % off, 4.5 coloured
bounds (12.8 plain), most correlated with ``CY: phat`` (-0.56) and ``Cn: rhat`` (-0.55); on the
noise-free record 1.3 % off. Item 3, six draws: with the default terms ``CY: da`` is 59 % off on
average with a spread of 8 % (its bound 18 %; ``CY: rhat`` 37 %, spread 12 %): a bias, every draw
far off. With ``Cn: phat`` added, 2 % with a spread of 8 % (bound 7 %; ``CY: rhat`` -2 %), as the
bounds say: information. ``Cn: phat`` has a partial F of 4.9 in the regression against an F-in of
8.6, and makes 1.6 % of Cn's RMS variation along the flight (below the 5 % that makes a term
dominant). So the root is the structure: a term of Cn the regression cannot show (its regressor's
signal under what the noise of ``beta`` adds to the measured Cn) leaves a model error in the yaw
equation, and output error, which integrates the coupled states, offsets it with CY's terms. The
noise-free fit weighs ``beta`` by its tiny residual (3.6e-5 rad against p's 2.4e-3 rad/s) and so
hardly sees that error, which is why it is 1 % off; with the sensors' noise every output weighs
about as its noise does. Neither the equations nor the weighting of ``ay`` is a defect, and sid is
not changed for it: a rule that keeps Cn's ``phat`` would need more than this record shows the
regression. Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/f16_lateral_bias.py [--draws 6]
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.structure import RULES  # noqa: E402
from benchmarks.structure_f16 import CoefficientEstimate, chain_estimate, f16_family  # noqa: E402

DRAWS = 6
DEFAULT = "to the end, Sidak (default)"
ADDED = ("Cn", "phat")


def equations_against_jsbsim(case):
    """Largest difference of sid's ``pdot rdot ay`` (its equations with JSBSim's coefficients
    along the noise-free flight) from JSBSim's, over each one's range."""
    from sid.flight import dynamics
    from sid.model.aero import AeroModel
    from sid.model.spec import STATES
    from sid.truth.jsbsim import JSBSimTruth

    clean = case.clean
    coefficients = JSBSimTruth().aero_coefficients(case.probe.trim, {k: clean[k] for k in ("V", "alpha", "beta", "p", "q", "r")},
                                                   {k: clean[k] for k in ("de", "da", "dr")})

    class Along(AeroModel):
        def __call__(self, variables):
            return coefficients

    x = np.column_stack([clean[s] if s in clean else np.zeros(clean.n) for s in STATES])
    d = dynamics.derivatives(x, {k: clean[k] for k in ("de", "da", "dr", "thrust")}, Along(), clean.aircraft, clean.density())
    ours = {"pdot": d.xdot[:, 3], "rdot": d.xdot[:, 5], "ay": d.specific_force[1]}
    return {k: float(np.max(np.abs(v - clean[k])) / np.ptp(clean[k])) for k, v in ours.items()}


def errors(case, estimate, coef, terms):
    """Per term, the estimate's relative error against the probe (signed) and its coloured bound."""
    part = CoefficientEstimate.of(estimate, coef)
    derivatives = case.probe.model_derivatives(part.names, part.theta, estimate.reference, part.cov)
    return {t: ((derivatives[t][0] - case.probe.derivative(coef, t)) / abs(case.probe.derivative(coef, t)),
                derivatives[t][1] / abs(case.probe.derivative(coef, t))) for t in terms}


def partial_f(case, selected, reference):
    """The partial F of :data:`ADDED` with the default rule's terms of its coefficient on the
    measured record, and its share of the coefficient's variation along the noise-free one (the
    probe's derivative times the regressor's RMS, over the coefficient's RMS)."""
    from sid.model.terms import parse_term, regressor_matrix
    from sid.structure.equation_error import measured_coefficients, record_variables
    from sid.structure.least_squares import least_squares

    coef, term = ADDED
    names = ["1", *selected[coef], term]
    X = regressor_matrix([parse_term(n) for n in names], record_variables(case.record, reference))
    fit = least_squares(X, measured_coefficients(case.record, [coef])[coef], names)
    clean = record_variables(case.clean, reference)[term]
    share = abs(case.probe.derivative(coef, term)) * np.std(clean) / np.std(measured_coefficients(case.clean, [coef])[coef])
    return float(fit.theta[-1] ** 2 / fit.std[-1] ** 2), float(share)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--draws", type=int, default=DRAWS, help=f"fresh noise draws ({DRAWS})")
    args = parser.parse_args(argv)
    from sid.data.record import FlightRecord
    from sid.flight.sensors import SensorModel

    # One record: the diagnosis swaps the case's record for its noise-free twin and for fresh draws,
    # which would leave separately flown repeats (structure_f16.RECORDS) beside them.
    rows = [r for r in f16_family({DEFAULT: RULES[DEFAULT]}, trims=(7.5,), sweeps=(), records=1) if r["case"].kind == "lateral"]
    case = rows[0]["case"]
    selected = {r["coef"]: sorted(r["rules"][DEFAULT]["selected"]) for r in rows}
    added = {**selected, ADDED[0]: sorted(selected[ADDED[0]] + [ADDED[1]])}
    print(f"{case.label}: the default rule's terms {selected}")
    print("1. sid's equations with JSBSim's coefficients, largest difference over the range: "
          + ", ".join(f"{k} {v:.1e}" for k, v in equations_against_jsbsim(case).items()))
    estimate = chain_estimate(case, selected)
    names = [p.name for p in estimate.parameters]
    k = names.index("CY: da")
    value, truth = estimate.values[k], case.probe.derivative("CY", "da")
    cov = estimate.information.covariance
    correlation = cov[k] / np.sqrt(cov[k, k] * np.diag(cov))
    order = [j for j in np.argsort(-np.abs(correlation)) if j != k][:4]
    print(f"2. output error: CY: da {value:+.4f} against the probe's {truth:+.4f}, {100 * abs(value - truth) / abs(truth):.0f} % off, "
          f"{abs(value - truth) / estimate.crb_coloured[k]:.1f} coloured bounds ({abs(value - truth) / estimate.information.crb[k]:.1f} plain); "
          "most correlated with " + ", ".join(f"{names[j]} {correlation[j]:+.2f}" for j in order))
    clean_estimate = chain_estimate(dataclasses.replace(case, record=case.clean), selected)
    print(f"   on the noise-free record: {100 * errors(case, clean_estimate, 'CY', ['da'])['da'][0]:+.1f} %, residual RMS "
          + ", ".join(f"{o} {np.sqrt(r):.2g}" for o, r in zip(estimate.spec.outputs, clean_estimate.R)))
    f, share = partial_f(case, selected, estimate.reference)
    print(f"3. {ADDED[0]}: {ADDED[1]}'s partial F with the default rule's terms on the measured record "
          f"{f:.1f} (its share of {ADDED[0]}'s RMS variation along the flight {100 * share:.1f} %) against F-in {next(r for r in rows if r['coef'] == ADDED[0])['rules'][DEFAULT]['f_in']:.1f}; "
          f"over {args.draws} fresh noise draws of the same flight, error against the probe (mean, spread, mean bound):")
    rng = np.random.default_rng([args.draws, 7])
    shown = [("CY", "da"), ("CY", "rhat"), ("Cn", "da"), ADDED]
    for label, terms in (("default terms", selected), (f"{ADDED[0]}: {ADDED[1]} added", added)):
        found = {key: [] for key in shown}
        for _ in range(args.draws):
            record = FlightRecord(SensorModel().apply(case.clean.data, rng), case.record.aircraft_data, case.record.rho, source=case.label)
            fit = chain_estimate(dataclasses.replace(case, record=record), terms)
            for coef, term in shown:
                if term in terms[coef]:
                    found[(coef, term)].append(errors(case, fit, coef, [term])[term])
        print(f"   {label:<18} " + "   ".join(
            f"{c}: {t} {100 * np.mean([e for e, _ in v]):+4.0f} % +-{100 * np.std([e for e, _ in v]):3.0f} % ({100 * np.mean([b for _, b in v]):3.0f} %)"
            for (c, t), v in found.items() if v))
    return 0


if __name__ == "__main__":
    sys.exit(main())
