"""The third-party family of :mod:`benchmarks.structure`: twelve records flown on JSBSim's F-16,
each coefficient's dominant terms from JSBSim's own coefficients, and the rules' selections judged
against them and against the truth-derivative probe (the module docstring of
:mod:`benchmarks.structure` says how). Run through ``benchmarks/structure.py``."""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from sid.structure.least_squares import least_squares
from sid.model.candidates import TABLE_1
from sid.structure.stepwise import stepwise

F16_TRIMS_DEG = (7.5, 12.5, 17.5, 22.5, 27.5)
F16_SWEEPS = ((5.0, 20.0), (20.0, 8.0))
"""(trim alpha, alpha at the top of the ramp), deg: the large-amplitude records, a slow elevator ramp
out and back (:func:`_swept` sizes it) with 3-2-1-1s and lateral doublets on it."""
SWEEP_DE_S, SWEEP_DA_S, SWEEP_DR_S = (1.2, 4.8, 10.0, 14.0), (2.0, 6.0, 11.0, 15.0), (4.0, 8.0, 13.0, 17.0)
"""Start times of a sweep's elevator 3-2-1-1s (0.4 s unit), aileron (0.8 s) and rudder (1.0 s)
doublets, s: four of each, at four different alphas of the ramp, the aileron's and the rudder's
never together, as a card mapping control power along a sweep asks. Two pulses per surface (as
before) sample ``Cn_da(alpha)`` or ``Cm_de(alpha)`` at two alphas only, and ``da``, ``alpha*da``
and ``alpha^2*da`` take each other's place: on the 5 to 20 deg sweep ``alpha^2*da`` stood for
``da`` and ``alpha*da`` (partial F 128 and 71 with the truth's terms), and the elevator's products
``alpha*de ... alpha^3*de`` of Cm had variance inflations of 24 to 86. The aileron and rudder
doublets are sized as a local record's (:data:`LOCAL_PEAKS`, flown from the sweep's trim): at a
fixed 3 deg the sweep from 20 deg reached 0.9 deg of sideslip and 7 deg/s of roll rate, against
the card's 2 deg and 20 deg/s, and CY's ``da`` stood at a partial F of 12.5 against 10.7 with the
truth's own terms."""
REPEATS = 2
LATERAL_S, LATERAL_DA_S, LATERAL_DR_S, LONGITUDINAL_DE_S = 12.0, 1.0, 5.0, 1.0
"""A lateral record's length per repeat and its pulses' start times in the first, s (the ``k``-th
repeat's start ``k`` lengths later), and the first elevator 3-2-1-1's (the longitudinal record's
repeats are :data:`LONGITUDINAL_REPEATS`'): the lateral maneuver flown :data:`REPEATS`
times, every other one mirrored (an aileron doublet of 1 s, a rudder doublet of 1.2 s; an elevator 3-2-1-1 of 0.5 s
unit), as a card repeats a maneuver to average the noise. Flown once (12 s lateral, 10 s
longitudinal), the records left standard errors of 9 to 16 % of the probe's value on CY's ``da``
and ``phat`` and CZ's ``de`` (whose forces are near the accelerometers' noise in a small maneuver,
and the pitch hold moves ``de`` with ``alpha`` and ``q``), so an estimate within 15 % of the probe
was a matter of luck; and CY's ``rhat`` at 7.5 deg stood at a partial F of 6.8 against an F-in of
8.6 with the truth's own terms. The amplitudes stay those of :data:`LOCAL_PEAKS`: larger ones leave
the tables' 5 deg cells about the trim, where no local derivative describes the truth. Mirrored, the
repeat brings the aircraft back about the trim (bank and heading do not run away), and the odd
terms' regressors change sign between the two while the even terms' (``beta^2``) do not, which
keeps them apart. Flown four times: :mod:`benchmarks.structure`'s paragraph "Lateral repeats".
The longitudinal record's repeats are :data:`LONGITUDINAL_REPEATS`'."""
LONGITUDINAL_REPEATS, LONGITUDINAL_RECORD_S = 4, 20.0
"""The longitudinal record: four elevator 3-2-1-1s (0.5 s unit, every other one mirrored, sized as
:data:`LOCAL_PEAKS` asks) in 20 s, the ``k``-th starting at ``1 + 0.9 k L / N`` s (4.5 s apart; flown
twice, before issue 12's last miss list, at 1 and 10 s). The seven dominant terms the twice-flown
records missed were their information (partial F 0.0-5.5 with the truth's own terms against F-ins of
7.5-7.9), so the maneuver is repeated as a card would, within the same 20 s: alpha's RMS goes from
0.69 to 0.96 deg at every trim with the same 2 deg peaks, and the elevator stays on its side of zero
(-2.9..-0.9 deg at 7.5 deg to -11.4..+0.2 deg at 27.5 deg, 0 to 3.4 % of each record past zero, by
0.3 deg at most; twice flown 0.7 deg), as :data:`F16_PITCH_HOLD_WN` asks. The figures, before and
after, are :mod:`benchmarks.structure`'s paragraph "Longitudinal repeats"
(``--f16-longitudinal-repeats``, ``--f16-longitudinal-s``).

Why not the maneuver flown more times over a longer record, as the lateral option does: JSBSim's
F-16 is statically unstable at 12.5 and 27.5 deg (the probe's ``Cm_alpha`` +0.108 and +0.096 /rad;
-0.09 to -0.16 at the other trims) and flies the record through its pitch hold, while output error
integrates the model open loop from the recorded elevator, so the longer the record the further the
unstable mode grows. Flown three times over 30 s, the regression's start values depart at both
unstable trims and ``identify`` says so ("the model diverges ... already at the start values"): at
12.5 deg the model's alpha falls from 12.2 deg at 5 s to 1.7 deg at 15 s and leaves the envelope at
18.3 s, where the measured alpha stays within 11.5-12.9 deg. Flown four times over 40 s, they depart
at 27.5 deg; at 12.5 deg they stay in the envelope, but Newton's method on the RK4 recursion does not
converge from the measured states, each iteration flies its 41 perturbed parameter sets in the time
loop (about 5 s of CPU, against 0.1 s on a 20 s record), and the fit stops at its 40 iterations
unconverged (170 to 216 s a fit, three fits a record, several more with the re-test). That was the
stall once reported on the 40 s records (6 minutes of CPU, placed at 27.5 deg): not the flight, the
trim, the probe, the truth's design nor the selection (the 27.5 deg case flown so, alone, takes 18 s
of CPU with its chain, its elevator within -12.0..+0.7 deg, 0.9 % past zero; at 12.5 deg within
-4.7..+0.6 deg, 2.6 %, alpha 10.5..14.5 deg: in its cell) but output error on an unstable airframe
over a record longer than its divergence allows. Part of the time was a defect of sidplan's: after a failure Newton restarted from the measured states, which the model had
left, and failed again. It now restarts from the iterate's own flight; that fit (12.5 deg, 40 s, the
default rule's terms, measured alone) went from 216 to 154 s of CPU and det(R) 3.9e-20 to 1.2e-20,
still unconverged at 40 iterations, and its bounds are infinite, not zero (what ``CoefficientEstimate.of``
turned into NaN): the growing sensitivities leave the information singular at working precision
(16 of 20 parameters, the weakest ``Cm: 1`` against ``Cm: alpha``), which the estimate's message now says."""
RECORDS, RECORDS_TAG = 3, 0x5E9A
"""Times each local record (lateral and longitudinal) is flown as a separate record from the same
trim, its inputs the same and its noise drawn afresh (deterministically, :func:`f16_cases`), the
chain (selection, regression, output error, re-test) fitting them together as ``sidplan identify``
fits several records (``--f16-records``): the information of a longer record without its length,
over which output error on the unstable trims diverges (:data:`LONGITUDINAL_REPEATS`). The dominant
terms and the probe are those of one record: the repeats' noise-free flights are the same flight,
so the dominance test on all of them stacked is the test on the first, and the noise-free checks
(the rule and least squares on the noise-free record) stay the one record's, where copies of the
same rows would only inflate the F statistics. The sweeps are flown once. Three, not one (before):
every column of the benchmark gains (:mod:`benchmarks.structure`'s paragraph "Separate records" has
the figures of one to four)."""
F16_PITCH_HOLD_WN = 1.0
"""Short-period frequency the pitch hold places, rad/s. The trims sit in the middles of the tables'
alpha cells so that a local derivative describes the truth; the hold's gain keeps the elevator in
its cell too. JSBSim's drag and lift tables break in ``de`` at 0 and +-12.5 deg, where CX's slope in
``de`` changes about fivefold, and the probe's derivative holds on one side only. At 1.5 rad/s (the
value before issue 12's last measurement) the hold's part of the elevator was as large as the
3-2-1-1's and carried it from -4.5..+0.6 deg (7.5 deg trim) to -16.6..+5.3 deg (27.5 deg), 2 to 7 %
of each record past zero: least squares on the probe's own terms, noise-free, was then up to 110 %
off on CX (93 of 100 within 15 %). At 1.0 rad/s the same 2 deg alpha peaks take -3.1..-0.8 to
-12.0..+0.7 deg (0 to 3 % past zero, by 0.7 deg at most) and that check gives 101 of 101 within 9 %,
so the records measure what the probe gives. A smaller 3-2-1-1 at 1.5 rad/s instead keeps the
elevator on its side but leaves alpha peaks of 0.8-1.4 deg and loses the information (dominant terms
on the longitudinal records 43 of 46 -> 37 of 49). The truth's default of 2.5 rad/s asks 6 deg of
elevator per degree of alpha at 30 deg; the elevator then moves with alpha and q (the loop) far more
than with the maneuver, which makes ``de`` a near-twin of ``alpha`` and ``qhat``."""
F16_RATE_HZ = 50.0
LATERAL_COEFFICIENTS, LONGITUDINAL_COEFFICIENTS = ("CY", "Cl", "Cn"), ("CX", "CZ", "Cm")
LOCAL_TERMS = {"CY": ("beta", "phat", "rhat", "da", "dr"), "Cl": ("beta", "phat", "rhat", "da", "dr"),
               "Cn": ("beta", "phat", "rhat", "da", "dr"), "CX": ("alpha", "qhat", "de"),
               "CZ": ("alpha", "qhat", "de"), "Cm": ("alpha", "qhat", "de")}
DOMINANT_SHARE = 0.05
COLLINEAR_VIF = 10.0
TRUTH_R2 = 0.99
"""R^2 of the truth's fit below which the pool is said not to represent the truth along the record."""
CONTROLS = {"de", "da", "dr"}
"""Variance inflation above which a dominant term is reported as collinear with the record's others."""
EXCITED = {"alpha": np.radians(0.1), "beta": np.radians(0.1), "phat": 1e-4, "qhat": 1e-4, "rhat": 1e-4,
           "de": np.radians(0.1), "da": np.radians(0.1), "dr": np.radians(0.1)}
"""Standard deviation a base variable must reach in the noise-free flight for its terms to be offered:
a surface the maneuver does not move (de in a lateral record, held by the pitch hold within a
hundredth of a degree) makes its products twins of lower-order terms."""


@dataclass
class FlightCase:
    label: str
    kind: str  # "lateral", "longitudinal" or "sweep"
    record: object
    clean: object
    probe: object
    design: dict
    """The truth's aerodynamic coefficients (``CX`` ...) on the record's own values of each state and
    surface shuffled independently (``alpha`` ...: rad, rad/s, m/s), and along the noise-free record
    (``along``)."""
    more: tuple = field(default=())
    """The local record's repeats flown as separate records (:data:`RECORDS`): the same inputs from
    the same trim, so the same noise-free flight (``clean``), each with its own draw of the sensors' noise."""

    @property
    def records(self):
        """The records fitted together: ``record`` and its repeats."""
        return [self.record, *self.more]


def eq1_pool():
    """Hall, Gupta and Tyler's Eq. (1) to cubic order in alpha and beta, times one rate or control at most."""
    from sid.model.terms import parse_term

    angles = ["*".join(["alpha"] * i + ["beta"] * j) for i in range(4) for j in range(4) if 1 <= i + j <= 3]
    times = ["phat", "qhat", "rhat", "de", "da", "dr"]
    names = angles + times + [f"{a}*{x}" for x in times for a in angles]
    return list(dict.fromkeys(parse_term(n) for n in names))


def _doublet(t, start, width, amplitude_deg):
    return np.radians(amplitude_deg) * (((t >= start) & (t < start + width)) * 1.0 - ((t >= start + width) & (t < start + 2 * width)))


def _multistep(t, start, unit, amplitude_deg):
    u = np.zeros_like(t)
    for k, width in enumerate((3, 2, 1, 1)):
        u[(t >= start) & (t < start + width * unit)] = (-1.0) ** k * np.radians(amplitude_deg)
        start += width * unit
    return u


LOCAL_PEAKS = {"de": {"alpha": np.radians(2.0)}, "da": {"p": np.radians(20.0), "beta": np.radians(2.0)},
               "dr": {"beta": np.radians(2.0)}}
"""Surface -> {response: peak deviation} a local record's input is sized for, the smallest input that
reaches one of its peaks: +-2 deg alpha from the elevator 3-2-1-1, 20 deg/s roll rate from the
aileron doublet, 2 deg sideslip from the rudder doublet and from the aileron's adverse yaw. These
are the amplitudes a flight-test card asks of a small-perturbation maneuver: large against the 0.1
deg and 0.1 deg/s of the instruments' noise, small enough to stay linear. A fixed surface amplitude
would not do: the pitch hold's gains grow fivefold from 5 to 30 deg alpha, and 1.5 deg of elevator
moved alpha by 0.08 deg RMS at 30 deg, less than the vane's noise. Sized on the roll rate alone, the
aileron doublet drove the sideslip to 2.9 to 4.7 deg from 12.5 to 27.5 deg alpha, past the card and
into the curvature of the tables in beta."""


def _sized(f16, trim, t, surface, shape):
    """``shape`` (a unit-amplitude input of ``surface``) scaled so that the noise-free responses stay
    within their :data:`LOCAL_PEAKS` peaks, one reaching it, within the surface's travel from the trim."""
    from sid.flight.sensors import SensorModel

    clean = f16.fly({"t": t, surface: shape}, trim, sensors=SensorModel.noiseless())
    scale = min(peak / np.max(np.abs(clean[response] - clean[response][0])) for response, peak in LOCAL_PEAKS[surface].items())
    lo, hi = f16.control_limits[surface]
    room = min(trim.controls[surface] - lo, hi - trim.controls[surface])
    return shape * min(scale, 0.9 * room / np.max(np.abs(shape)))


def _swept(f16, trim, t, ramp, to_alpha):
    """The elevator ramp (``ramp`` scaled, rad) whose noise-free flight reaches ``to_alpha`` (rad) on
    its plateau, by the secant method from a 2 deg ramp (each step at most 1.5 times the last ramp: the
    tables' stall region lies beyond). Eight steps, not four: the pitch hold opposes the ramp (about
    0.7 deg of alpha per degree of elevator from 20 deg), and four steps of at most 1.5 times reach
    a 10 deg ramp, which carried the sweep "20 to 8 deg" only down to 11.6 deg."""
    from sid.flight.sensors import SensorModel

    plateau = (t >= 9.0) & (t <= 11.0)

    def miss(amplitude):
        clean = f16.fly({"t": t, "de": amplitude * ramp}, trim, sensors=SensorModel.noiseless())
        return np.mean(clean["alpha"][plateau]) - to_alpha

    a0, a1 = 0.0, -np.sign(to_alpha - trim.state["alpha"]) * np.radians(2.0)
    m0, m1 = trim.state["alpha"] - to_alpha, miss(a1)
    for _ in range(8):
        a0, a1, m0 = a1, np.clip(a1 - m1 * (a1 - a0) / (m1 - m0), *sorted((0.5 * a1, 1.5 * a1))), m1
        m1 = miss(a1)
        if abs(m1) < np.radians(0.5):
            break
    return a1 * ramp


def f16_cases(repeats=REPEATS, trims=F16_TRIMS_DEG, sweeps=F16_SWEEPS, longitudinal_repeats=LONGITUDINAL_REPEATS,
              longitudinal_s=LONGITUDINAL_RECORD_S, lateral_s=None, records=RECORDS):
    """Records flown on JSBSim's F-16 (pitch hold on), each with its noise-free twin and the probe at
    its trim; the lateral maneuvers flown ``repeats`` times (in ``lateral_s``, s, the pulses' starts
    scaled with it: :data:`LATERAL_S` a repeat unless given) and the longitudinal ones
    ``longitudinal_repeats`` times in ``longitudinal_s`` (s), at ``trims`` (deg) and the ``sweeps``
    (each record's noise drawn by its place in the list: the first trim's are those of the whole family);
    each local one flown ``records`` times (:data:`RECORDS`), the ``k``-th repeat's noise drawn from
    ``[RECORDS_TAG, place, k]``, apart from every first record's and from the noise draws'."""
    from sid.data.record import FlightRecord
    from sid.flight.condition import Condition
    from sid.flight.sensors import SensorModel
    from sid.truth.jsbsim import JSBSimTruth
    from sid.truth.probe import probe_derivatives

    f16 = JSBSimTruth(pitch_hold=True, pitch_hold_wn=F16_PITCH_HOLD_WN)
    cases = []

    def fly(label, kind, inputs, trim):
        clean = f16.fly(inputs, trim, sensors=SensorModel.noiseless())
        record = f16.fly(inputs, trim, seed=len(cases))
        more = tuple(FlightRecord(SensorModel().apply(clean.data, np.random.default_rng([RECORDS_TAG, len(cases), k])),
                                  record.aircraft_data, record.rho, meta={**record.meta, "seed": None}, source=f"{label}, repeat {k}")
                     for k in range(1, records if kind != "sweep" else 1))
        cases.append(FlightCase(label, kind, record, clean, probe_derivatives(f16, trim),
                                truth_design(f16, trim, clean, np.random.default_rng(len(cases))), more))

    for alpha in trims:
        trim = f16.trim(Condition(4572.0, alpha_rad=np.radians(alpha)))
        scale = (lateral_s or repeats * LATERAL_S) / (repeats * LATERAL_S)
        t = np.arange(0.0, scale * repeats * LATERAL_S + 1e-9, 1.0 / F16_RATE_HZ)
        da = sum(_doublet(t, scale * (LATERAL_DA_S + k * LATERAL_S), 1.0, (-1.0) ** k) for k in range(repeats))
        dr = sum(_doublet(t, scale * (LATERAL_DR_S + k * LATERAL_S), 1.2, (-1.0) ** k) for k in range(repeats))
        fly(f"{alpha:g} deg lateral", "lateral", {"t": t, "da": _sized(f16, trim, t, "da", da), "dr": _sized(f16, trim, t, "dr", dr)}, trim)
        t = np.arange(0.0, longitudinal_s + 1e-9, 1.0 / F16_RATE_HZ)
        spacing = 0.9 * longitudinal_s / longitudinal_repeats
        de = sum(_multistep(t, LONGITUDINAL_DE_S + spacing * k, 0.5, (-1.0) ** k) for k in range(longitudinal_repeats))
        fly(f"{alpha:g} deg longitudinal", "longitudinal", {"t": t, "de": _sized(f16, trim, t, "de", de)}, trim)
    for alpha, to_deg in sweeps:
        trim = f16.trim(Condition(4572.0, alpha_rad=np.radians(alpha)))
        t = np.arange(0.0, 20.0 + 1e-9, 1.0 / F16_RATE_HZ)
        ramp = np.interp(t, [0.0, 1.0, 9.0, 11.0, 19.0, 20.0], [0.0, 0.0, 1.0, 1.0, 0.0, 0.0])
        de = _swept(f16, trim, t, ramp, np.radians(to_deg)) + sum(_multistep(t, s, 0.4, 1.5) for s in SWEEP_DE_S)
        da = _sized(f16, trim, t, "da", sum(_doublet(t, s, 0.8, 1.0) for s in SWEEP_DA_S))
        dr = _sized(f16, trim, t, "dr", sum(_doublet(t, s, 1.0, 1.0) for s in SWEEP_DR_S))
        fly(f"sweep {alpha:g} to {to_deg:g} deg", "sweep", {"t": t, "de": de, "da": da, "dr": dr}, trim)
    return cases


def truth_design(f16, trim, clean, rng, copies=2):
    """JSBSim's coefficients where the record's variables move independently: ``copies`` shuffles of
    the noise-free record's values of each state and surface, each shuffled on its own. The design
    covers the record's region with the record's own spread of each variable but none of the
    correlation the flight puts between them (the pitch hold ties ``de`` to ``alpha`` and ``q``,
    the short period ties ``q`` to ``alpha``), so a fit to it separates what the record cannot."""
    states, controls = ("V", "alpha", "beta", "p", "q", "r"), ("de", "da", "dr")
    design = {k: np.concatenate([clean[k][rng.permutation(clean.n)] for _ in range(copies)]) for k in states + controls}
    along = f16.aero_coefficients(trim, {k: clean[k] for k in states}, {k: clean[k] for k in controls})
    coefficients = f16.aero_coefficients(trim, {k: design[k] for k in states}, {k: design[k] for k in controls})
    return {**design, **coefficients, "along": along}


def offered(pool, clean_variables):
    """The terms of ``pool`` whose variables all move in the noise-free flight (:data:`EXCITED`)."""
    moving = {v for v, bar in EXCITED.items() if np.std(clean_variables[v]) >= bar}
    return [t for t in pool if set(t.variables) <= moving]


def dominant_terms(X_design, y_design, X_flown, y_flown, names, r2=0.999, most=12):
    """The terms that dominate the truth's coefficient along the record.

    The truth's flight fit is the forward path on :func:`truth_design` (every candidate let in,
    the best first) stopped where it explains ``r2`` of the variation there. A term's contribution
    over the record is the part of its share of that fit, ``theta * x`` along the noise-free record
    (``X_flown``), that the fit's other terms cannot stand in for: what is left of it after least
    squares on them (and the constant) along the record, its RMS against the RMS variation of the
    truth's coefficient there (``y_flown``). It is dominant when that is at least DOMINANT_SHARE.

    Why not the RMS of ``theta * x`` itself, as this measure was first: the fit is made where the
    variables move independently, and along the record the pitch hold ties ``de`` to ``alpha``, so
    terms the truth needs apart (a table the pool approximates by ``alpha^k`` and ``alpha^k*de``)
    cancel along the flight. At 22.5 deg alpha the longitudinal record's CX had eleven "dominant"
    terms, ``alpha^3*de`` at 195 % of the coefficient's own variation and ``alpha*de`` at 72 %, with
    variance inflations of 400 to 1700 among them: shares the flight itself does not contain, which
    no rule can find in it. The part a term adds beyond the truth's other terms is what the record
    shows of it (its share over the square root of its variance inflation among them); a term
    collinear with the others but for a part below 5 % is not one the flight can be asked for.
    Returns term -> (its coefficient in the fit, its contribution; its contribution alone, the RMS
    of ``theta * x``), and the R^2 the fit reached (short of ``r2`` after ``most`` terms where the
    pool cannot represent the truth)."""
    path = stepwise(X_design, y_design, names, f_in=0.0, f_out=0.0, criterion="none", max_steps=most).history
    steps = next((k + 1 for k, h in enumerate(path) if h["r2"] >= r2), len(path))
    terms = ["1"] + [h["term"] for h in path[:steps]]
    fit = least_squares(X_design[:, [names.index(n) for n in terms]], y_design, terms)
    shares = {}
    for n, theta in zip(terms, fit.theta):
        if n == "1":
            continue
        part = theta * X_flown[:, names.index(n)]
        others = X_flown[:, [names.index(o) for o in terms if o != n]]
        unique = part - others @ np.linalg.lstsq(others, part, rcond=None)[0]
        shares[n] = (theta, float(np.std(unique) / np.std(y_flown)), float(np.std(part) / np.std(y_flown)))
    return {n: v for n, v in shares.items() if v[1] >= DOMINANT_SHARE}, path[steps - 1]["r2"]


def stacked(pool, variables):
    """The regressors of ``pool`` on each of ``variables`` (one mapping per record), one record's
    rows after another's, as the structure step regresses several records."""
    from sid.model.terms import regressor_matrix
    from sid.structure.determine import stacked_series

    return regressor_matrix(pool, stacked_series(variables))


def stacked_coefficients(records, coefficients):
    """The measured ``coefficients`` of ``records``, one record's samples after another's."""
    from sid.structure.determine import stacked_series
    from sid.structure.equation_error import measured_coefficients

    return stacked_series([measured_coefficients(r, coefficients) for r in records])


def inflation(X, names, terms):
    """Variance inflation factor of each of ``terms`` among them all (and the constant) in ``X``:
    1 / (1 - R^2) of its regressor on the others'. Above 10 the record hardly tells it from them."""
    out = {}
    for term in terms:
        others = [names.index("1")] + [names.index(n) for n in terms if n != term]
        x = X[:, names.index(term)]
        residual = x - X[:, others] @ np.linalg.lstsq(X[:, others], x, rcond=None)[0]
        out[term] = float(np.var(x) / max(np.var(residual), 1e-300))
    return out


def case_variables(case):
    """sidplan's default reference on ``case``'s records, the Eq. (1) pool they move (:func:`offered`, and the excitation
    guard as ``determine_structure`` applies it), and the variables of the noise-free record and the truth's design."""
    from sid.model.reference import decide_reference
    from sid.model.terms import CONSTANT, aero_variables
    from sid.structure.determine import EXCITATION_FLOOR
    from sid.structure.equation_error import excitation, record_variables

    reference = decide_reference(None, None, None, case.records)
    clean_variables, moving, d = record_variables(case.clean, reference), excitation(case.records), case.design
    pool = [CONSTANT] + [t for t in offered(eq1_pool(), clean_variables) if all(moving[v] >= EXCITATION_FLOOR for v in t.variables)]
    design = aero_variables(alpha=d["alpha"], beta=d["beta"], p=d["p"], q=d["q"], r=d["r"], V=d["V"], de=d["de"], da=d["da"],
                            dr=d["dr"], b=case.record.aircraft.b, cbar=case.record.aircraft.cbar, reference=reference)
    return reference, pool, clean_variables, design


def f16_family(rules, repeats=REPEATS, method="output-error", retest=False, longitudinal_repeats=LONGITUDINAL_REPEATS,
               longitudinal_s=LONGITUDINAL_RECORD_S, lateral_s=None, records=RECORDS, **which):
    """Per record and coefficient: the dominant terms, and per rule what it selected and how long it
    took (the lateral maneuvers flown ``repeats`` times in ``lateral_s``, the longitudinal ``longitudinal_repeats``
    times over ``longitudinal_s``, each local record flown ``records`` times as separate records and
    regressed together, :data:`RECORDS`); on the local records, what ``identify`` with ``method`` makes of the default rule's
    structure, and with ``retest`` what ``identify --retest`` makes of it (the left-out candidates
    offered: :func:`chain_estimate`). ``which``: :func:`f16_cases`' ``trims`` and ``sweeps``, all of
    them unless given."""
    from sid.structure.equation_error import measured_coefficients, record_variables
    from sid.model.terms import parse_term, regressor_matrix

    default = next(iter(rules))
    rows = []
    for case in f16_cases(repeats, longitudinal_repeats=longitudinal_repeats, longitudinal_s=longitudinal_s,
                          lateral_s=lateral_s, records=records, **which):
        coefficients = {"lateral": LATERAL_COEFFICIENTS, "longitudinal": LONGITUDINAL_COEFFICIENTS}.get(
            case.kind, LATERAL_COEFFICIENTS + LONGITUDINAL_COEFFICIENTS)
        reference, pool, clean_variables, design_variables = case_variables(case)
        names = [t.name for t in pool]
        # The measured records stacked, as the structure step regresses several; the noise-free
        # record once (its repeats are the same flight) except beside the measured rows (X_clean_rows).
        measured_variables = [record_variables(r, reference) for r in case.records]
        X, X_clean = stacked(pool, measured_variables), regressor_matrix(pool, clean_variables)
        X_clean_rows = np.tile(X_clean, (len(case.records), 1))
        X_smooth = stacked(pool, [record_variables(r, reference, smooth=True) for r in case.records])
        y, y_clean = stacked_coefficients(case.records, coefficients), measured_coefficients(case.clean, coefficients)
        X_design = regressor_matrix(pool, design_variables)
        # How far each measured regressor stands above what the sensors' noise adds to it: an
        # equation-error estimate on a regressor at a signal-to-noise of 2 is biased low by about 20 %
        # (errors in the variables), and a term whose regressor is mostly noise no rule can find.
        noise = np.std(X - X_clean_rows, axis=0)
        regressor_snr = dict(zip(names, np.where(noise > 0.0, np.std(X_clean, axis=0) / np.where(noise > 0.0, noise, 1.0), np.inf)))
        for coef in coefficients:
            # Hall, Gupta and Tyler's Table 1: each coefficient's static part in alpha and beta, its
            # control effectiveness and dynamic terms those of its own axis.
            keep = [j for j, t in enumerate(pool) if set(t.variables) <= {"alpha", "beta", *TABLE_1[coef]}]
            names_c = [names[j] for j in keep]
            Xc, Xc_clean, Xc_smooth, Xc_design = X[:, keep], X_clean[:, keep], X_smooth[:, keep], X_design[:, keep]
            Xc_clean_rows = X_clean_rows[:, keep]
            shares, truth_r2 = dominant_terms(Xc_design, case.design[coef], Xc_clean, case.design["along"][coef], names_c)
            dominant = {n: theta for n, (theta, _, _) in shares.items()}
            row = {"case": case, "coef": coef, "dominant": set(dominant), "rules": {}, "snr": regressor_snr, "truth_r2": truth_r2,
                   "vif": inflation(Xc_clean, names_c, sorted(dominant)),
                   "contribution": {n: share[1:] for n, share in shares.items()},
                   "evidence": evidence(Xc, Xc_clean, y[coef], y_clean[coef], names_c, dominant),
                   "representation": representation(Xc_clean, case.design["along"][coef], names_c, dominant)}
            if truth_r2 < TRUTH_R2:
                powers = [parse_term(f"{a}{c}^{k}") for c in sorted(set(TABLE_1[coef]) & CONTROLS) if c in names_c
                          for a, k in (("", 2), ("", 3), ("alpha*", 2))]
                extended = [pool[j] for j in keep] + powers
                row["control_powers"] = control_powers(
                    stacked(extended, measured_variables), *(regressor_matrix(extended, v) for v in (clean_variables, design_variables)),
                    y[coef], case.design[coef], case.design["along"][coef], [t.name for t in extended], rules[default])
            for rule, select in rules.items():
                start = time.process_time()
                result = select(Xc_smooth if rule in SMOOTHED_RULES else Xc, y[coef], names_c)
                seconds = time.process_time() - start
                row["rules"][rule] = {"selected": set(result.selected) - {"1"}, "seconds": seconds, "f_in": result.f_in,
                                      "local": local_errors(case, coef, row["dominant"], result.fit, reference)}
            # The default rule on the noise-free record: a dominant term it misses there too is not
            # lost to the sensors' noise but to the record and the pool.
            row["noise_free_selected"] = set(rules[default](Xc_clean, y_clean[coef], names_c).selected) - {"1"}
            # The floor the record allows: least squares on the probe's own terms, no selection, on
            # the measured record and on its noise-free twin (what the truth's curvature and the
            # record's correlations leave of a linear model with no noise at all).
            linear = ["1"] + [n for n in LOCAL_TERMS[coef] if n in names_c]
            columns = [names_c.index(n) for n in linear]
            row["linear"] = local_errors(case, coef, row["dominant"], least_squares(Xc[:, columns], y[coef], linear), reference)
            row["linear_clean"] = local_errors(case, coef, row["dominant"], least_squares(Xc_clean[:, columns], y_clean[coef], linear), reference)
            # The noise-free regressors with the measured coefficient: what the regressors' own noise
            # (errors in the variables) takes, apart from the coefficient's.
            row["linear_clean_x"] = local_errors(case, coef, row["dominant"], least_squares(Xc_clean_rows[:, columns], y[coef], linear), reference)
            # The default rule's terms with the probe's linear terms it left out added (:func:`completed`):
            # an estimate off by a term missing from its structure, not by the record or the equations,
            # comes back with it.
            row["offered"] = names_c
            full = ["1", *completed(row["rules"][default]["selected"], coef, names_c)]
            row["completed"] = local_errors(case, coef, row["dominant"], least_squares(Xc[:, [names_c.index(n) for n in full]], y[coef], full), reference)
            rows.append(row)
        if case.kind != "sweep":
            _chain_rows(case, rows[-len(coefficients):], pool, reference, rules[default], default, method, retest)
    return rows


def _chain_rows(case, record_rows, pool, reference, select, default, method, retest):
    """On a local record's rows (one per coefficient): what ``identify`` with ``method`` makes of the
    default rule's structure and of it completed, with ``retest`` what ``identify --retest`` makes of
    it, and the regression over fresh draws of the sensors' noise (:func:`noise_draws`)."""
    selected = {r["coef"]: r["rules"][default]["selected"] for r in record_rows}
    estimate = chain_estimate(case, selected, method)
    estimate_full = chain_estimate(case, {r["coef"]: completed(selected[r["coef"]], r["coef"], r["offered"]) for r in record_rows}, method)
    for r in record_rows:
        r["chain"], r["chain_completed"] = (e if isinstance(e, str) else local_errors(
            case, r["coef"], r["dominant"], CoefficientEstimate.of(e, r["coef"]), e.reference) for e in (estimate, estimate_full))
    if retest:
        _retest_rows(case, record_rows, selected, method)
    missed = {r["coef"]: (r["offered"], r["dominant"] - r["rules"][default]["selected"]) for r in record_rows}
    draws, kept = noise_draws(case, pool, selected, reference, select, missed)
    for r in record_rows:
        r["draws"] = {term: draws[r["coef"]][term] for term in r["rules"][default]["local"]}
        r["kept_over_draws"] = kept[r["coef"]]


def _retest_rows(case, record_rows, selected, method):
    """``identify --retest`` on the default rule's structure, the candidates it left out offered:
    per row its local errors (``chain_retest``) and the coefficient's terms entered (``retest_entered``)."""
    offered_left = {r["coef"]: [n for n in r["offered"] if n != "1" and n not in selected[r["coef"]]] for r in record_rows}
    again = chain_estimate(case, selected, method, candidates=offered_left)
    for r in record_rows:
        r["chain_retest"] = again if isinstance(again, str) else local_errors(
            case, r["coef"], r["dominant"], CoefficientEstimate.of(again.identification.estimate, r["coef"]), again.identification.reference)
        r["retest_entered"] = () if isinstance(again, str) else tuple(
            e.effect for e in again.entered if e.effect.startswith(f"{r['coef']}: "))


def completed(selected, coef, offered):
    """``selected`` (terms) with the probe's linear terms of ``coef`` (:data:`LOCAL_TERMS`) that the
    record offers added: the local structure a small-perturbation model is expected to need."""
    return sorted(set(selected) | {n for n in LOCAL_TERMS[coef] if n in offered})


NOISE_DRAWS = 20
"""Fresh draws of the sensors' noise on a local record's noise-free flight, for :func:`noise_draws`."""


def fresh_records(case, rng):
    """``case``'s records with the sensors' noise drawn afresh from ``rng`` on its noise-free flight."""
    from sid.data.record import FlightRecord
    from sid.flight.sensors import SensorModel

    return [FlightRecord(SensorModel().apply(case.clean.data, rng), case.record.aircraft_data, case.record.rho, source=case.label)
            for _ in case.records]


def noise_draws(case, pool, selected, reference, select, missed):
    """The regression's local derivatives with the structure held (``selected``: coefficient ->
    terms) over :data:`NOISE_DRAWS` fresh draws of the sensors' noise on the same noise-free flight:
    per coefficient and probe variable, (the mean estimate's relative error against the probe, the
    spread's, the fraction of draws within 15 %). A mean near the probe with a spread near the
    standard error says an estimate beyond 15 % was the draw's, not a bias of the method. And per
    coefficient and dominant term the record's selection missed (``missed``: coefficient -> (the
    terms offered, the missed ones)), the fraction of draws in which ``select`` keeps it: a term
    the rule keeps in most draws was lost to this draw's noise, one it keeps in none to the record."""
    from sid.structure.equation_error import record_variables

    rng = np.random.default_rng([NOISE_DRAWS, case.record.meta["seed"]])
    names = [t.name for t in pool]
    estimates = {coef: {v: [] for v in LOCAL_TERMS[coef]} for coef in selected}
    kept = {coef: dict.fromkeys(terms, 0.0) for coef, (_, terms) in missed.items()}
    for _ in range(NOISE_DRAWS):
        records = fresh_records(case, rng)
        X = stacked(pool, [record_variables(r, reference) for r in records])
        y = stacked_coefficients(records, list(selected))
        for coef, terms in selected.items():
            chosen = ["1", *sorted(terms)]
            fit = least_squares(X[:, [names.index(n) for n in chosen]], y[coef], chosen)
            derivatives = case.probe.model_derivatives(fit.names, fit.theta, reference)
            for v in estimates[coef]:
                estimates[coef][v].append(derivatives[v][0])
            offered, terms = missed[coef]
            if terms:
                chosen = set(select(X[:, [names.index(n) for n in offered]], y[coef], offered).selected)
                for term in terms:
                    kept[coef][term] += (term in chosen) / NOISE_DRAWS
    out = {}
    for coef, per in estimates.items():
        out[coef] = {}
        for v, values in per.items():
            truth = case.probe.derivative(coef, v)
            errors = np.abs(np.array(values) - truth) / abs(truth)
            out[coef][v] = (float(abs(np.mean(values) - truth) / abs(truth)), float(np.std(values) / abs(truth)), float(np.mean(errors <= 0.15)))
    return out, kept


CHAIN_MODELS = {"lateral": {"states": ["beta", "p", "r", "phi"], "outputs": ["beta", "p", "r", "phi", "ay"]},
                "longitudinal": {"states": ["V", "alpha", "q", "theta"], "outputs": ["V", "alpha", "q", "theta", "ax", "az"]}}
"""The model file a local record's chain estimate fits (``examples/models/lateral.toml`` and
``longitudinal.toml``'s states and outputs, the initial state fitted): the states the maneuver moves
are integrated, the others read from the record."""


@dataclass
class CoefficientEstimate:
    """One coefficient's share of a maximum-likelihood estimate, shaped as a least-squares fit for
    :func:`local_errors`: its terms, their values and their covariance (the Cramér-Rao bounds
    corrected for coloured residuals, the ``std`` ``sidplan identify`` reports)."""

    names: list[str]
    theta: np.ndarray
    cov: np.ndarray

    @classmethod
    def of(cls, estimate, coef):
        index = [k for k, p in enumerate(estimate.parameters) if p.kind == "aero" and p.name.startswith(f"{coef}: ")]
        scale = estimate.crb_coloured[index] / estimate.crb[index]
        cov = estimate.information.covariance[np.ix_(index, index)] * np.outer(scale, scale)
        return cls([estimate.parameters[k].name.split(": ", 1)[1] for k in index], estimate.values[index], cov)


def chain_estimate(case, selected, method="output-error", candidates=None):
    """What ``sidplan identify`` gives the user on a local record with ``selected`` (coefficient ->
    terms) as the model's terms: the regression's estimates as the start, then ``method`` (output
    error, its default, or filter error, whose Kalman filter takes what the state equations miss as
    process noise). With ``candidates`` (coefficient -> the terms the rule left out) they are the
    model's candidates too and the identification is ``identify --retest``'s
    (:func:`sid.diagnosis.retest.retest`): its :class:`~sid.diagnosis.retest.Retested` is returned.
    The structure step, offered them beside the forced terms, stops where the rule did (the same
    regression). Where it fails (the model diverges along the record), the message ``identify`` would
    give, to print."""
    from sid.diagnosis.retest import retest
    from sid.errors import EstimationError
    from sid.identification import identify
    from sid.model.spec import ModelSpec

    model = {"model": {"name": case.label, **CHAIN_MODELS[case.kind], "fit_initial_state": True},
             "coefficients": {coef: {"terms": sorted(terms), **({"candidates": list(candidates[coef])} if candidates else {})}
                              for coef, terms in selected.items()}}
    try:
        identification = identify(case.records, ModelSpec.from_dict(model), method=method)
        return identification.estimate if candidates is None else retest(identification, case.records)
    except EstimationError as err:
        return str(err)


def representation(X_clean, y_along, names, dominant):
    """How well the whole pool represents the truth along the noise-free record: least squares of
    JSBSim's own coefficient there on every term offered, its R^2 and, per dominant term, its
    coefficient's relative error against the truth's fit (which was made where the variables move
    independently). Where the pool cannot represent the truth, the record's correlations decide
    which terms absorb what it misses, so even a record without noise does not return the truth's
    fit: the limit is the pool's, not the rule's nor the noise's."""
    fit = least_squares(X_clean, y_along, names)
    r2 = 1.0 - np.var(y_along - X_clean @ fit.theta) / np.var(y_along)
    return float(r2), {n: float(abs(fit.theta[names.index(n)] - theta) / abs(theta)) for n, theta in dominant.items()}


def control_powers(X, X_clean, X_design, y, y_design, y_along, names, select):
    """The pool with powers of the coefficient's controls (``de^2``, ``de^3``, ``alpha*de^2``: integer
    powers the term grammar holds, though beyond Eq. (1)'s one control per term) offered as well,
    measured where the pool falls short of the truth (a table's kink in the control the record
    crosses, as CX's at ``de`` = 0 and -10 deg): the truth's fit R^2 with them, its dominant terms,
    those ``select`` (the default rule) keeps on the measured record, and the full pool's R^2 along
    the noise-free record. Measured, not adopted: see :mod:`benchmarks.structure`'s docstring."""
    shares, r2 = dominant_terms(X_design, y_design, X_clean, y_along, names)
    selected = set(select(X, y, names).selected)
    return {"truth_r2": r2, "dominant": set(shares), "found": set(shares) & selected,
            "pool_r2": representation(X_clean, y_along, names, {})[0]}


def evidence(X, X_clean, y, y_clean, names, dominant):
    """What the record itself shows of each dominant term, the truth's structure given: least squares
    on the constant and the dominant terms alone, on the measured record, gives the term's partial F
    (``theta^2 / s^2``, against a rule's F-in), and on the noise-free record its coefficient's
    relative error against the truth's fit (what correlation and curvature alone leave). A term at a
    partial F below F-in is one no rule that tests significance can keep."""
    terms = ["1", *sorted(dominant)]
    columns = [names.index(n) for n in terms]
    fit, clean = least_squares(X[:, columns], y, terms), least_squares(X_clean[:, columns], y_clean, terms)
    return {n: (float(fit.theta[k] ** 2 / fit.std[k] ** 2), float(abs(clean.theta[k] - dominant[n]) / abs(dominant[n])))
            for k, n in enumerate(terms) if n != "1"}


def local_errors(case, coef, dominant, fit, reference):
    """Per dominant linear term of the probe (local records only): (relative error of the fitted
    model's derivative at the probe's trim against the probe's, its standard error relative to the
    probe's value, the model's derivative itself). The model's derivative is taken at the trim, not read off its linear
    coefficient, which is the slope at the reference, the record's mean
    (:meth:`sid.truth.probe.TruthDerivatives.model_derivatives`)."""
    if case.kind == "sweep":
        return {}
    derivatives = case.probe.model_derivatives(fit.names, fit.theta, reference, fit.cov)
    out = {}
    for variable in LOCAL_TERMS[coef]:
        if variable in dominant and variable in fit.names:
            (estimate, std), truth = derivatives[variable], case.probe.derivative(coef, variable)
            out[variable] = (abs(estimate - truth) / abs(truth), std / abs(truth), estimate)
    return out


SMOOTHED_RULES = {"to the end, Sidak, smoothed states"}
