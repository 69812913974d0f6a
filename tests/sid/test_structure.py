"""Structure determination on simulated records: known truth, and Hall, Gupta and Tyler's Fig. 3 on the table aircraft."""
import tomllib

import numpy as np
import pytest

from sid.flight.condition import Condition
from sid.structure.equation_error import excitation, measured_coefficients, record_variables, trim_coefficients
from sid.model.spec import ModelSpec
from sid.flight.sensors import SensorModel
from sid.structure.determine import determine_structure, inseparable_terms
from sid.model.terms import parse_term
from sid.truth.tables import TableTruth
from tests.known_truth import VALUES, fly, fly_inputs, longitudinal_inputs, maneuver

LONGITUDINAL = """
[model]
states = ["V", "alpha", "q", "theta"]
outputs = ["V", "alpha", "q", "theta", "az"]
[coefficients.CZ]
candidates = ["alpha", "alpha^2", "alpha^3", "qhat", "de", "alpha*de", "beta^2"]
[coefficients.Cm]
candidates = ["alpha", "alpha^2", "alpha^3", "qhat", "de", "alpha*de", "beta^2"]
"""


def _spec(text):
    return ModelSpec.from_dict(tomllib.loads(text), source="<test>")


def test_measured_coefficients_are_the_true_ones():
    rec = fly(seed=0, sensors=SensorModel.noiseless())
    measured = measured_coefficients(rec, ["CX", "CY", "CZ", "Cl", "Cm", "Cn"])
    truth = fly(seed=0, sensors=SensorModel.noiseless())  # same flight: recompute the model's coefficients
    from sid.model.aero import PolynomialAero
    from sid.structure.equation_error import record_variables
    from tests.known_truth import truth_spec

    spec = truth_spec()
    aero = PolynomialAero(spec, np.array([VALUES.get(n, 0.0) for n in spec.parameter_names]))
    model = aero(record_variables(truth, aero.reference))  # the truth expands about its own reference
    for coef in ("CX", "CY", "CZ", "Cm"):
        np.testing.assert_allclose(measured[coef], model[coef], atol=2e-6, err_msg=coef)
    # Moments from the recorded angular accelerations agree exactly; the rolling/yawing moments too.
    np.testing.assert_allclose(measured["Cl"], model["Cl"], atol=2e-6)
    np.testing.assert_allclose(measured["Cn"], model["Cn"], atol=2e-6)


@pytest.mark.parametrize("alpha_deg", [5.0, 20.0])
def test_the_coefficients_a_trim_implies_are_the_truths_there(alpha_deg):
    # the table aircraft's own trim: its tables at the trim state hold every acceleration at zero
    from sid.model.terms import aero_variables

    truth = TableTruth()
    trim = truth.trim(Condition(4572.0, alpha_rad=np.radians(alpha_deg)))
    s, c, ac = trim.state, trim.controls, truth.aircraft
    variables = aero_variables(alpha=s["alpha"], beta=s["beta"], p=s["p"], q=s["q"], r=s["r"], V=s["V"], de=c["de"],
                               da=c["da"], dr=c["dr"], b=ac.b, cbar=ac.cbar, reference=truth.aero.reference)
    true = truth.aero(variables)
    implied = trim_coefficients(trim, ac, ["CX", "CY", "CZ", "Cl", "Cm", "Cn"])
    assert abs(implied["CX"]) > 1e-3 and abs(implied["CZ"]) > 0.1  # gravity and thrust at work, not zeros
    for coef, value in implied.items():
        assert value == pytest.approx(float(np.asarray(true[coef])), abs=1e-6), coef


@pytest.mark.parametrize("multiplicity", ["none", "sidak"])
@pytest.mark.parametrize("seed", [0, 3, 5])
def test_known_truth_terms_are_recovered(seed, multiplicity):
    sensors = SensorModel(noise={"ax": 0.02, "az": 0.05, "qdot": 0.002, "alpha": 0.0005, "q": 0.0005, "V": 0.05})
    rec = fly(seed=seed, sensors=sensors)
    result = determine_structure(rec, _spec(LONGITUDINAL), confidence=0.99, multiplicity=multiplicity)
    assert all(step.multiplicity == multiplicity for step in result.steps.values())
    total_f_rule = determine_structure(rec, _spec(LONGITUDINAL), confidence=0.99, multiplicity=multiplicity, criterion="total_f")
    for coef in ("Cm", "CZ"):
        assert set(total_f_rule.steps[coef].selected) == {"1", "alpha", "qhat", "de"}
        # The final model keeps every true term; what it adds besides moves the coefficient by little.
        step = result.steps[coef]
        assert set(step.selected) >= {"1", "alpha", "qhat", "de"}
        y = measured_coefficients(rec, [coef])[coef]
        for extra in set(step.selected) - {"1", "alpha", "qhat", "de"}:
            x = parse_term(extra).evaluate(record_variables(rec, result.reference))
            share = np.std(step.fit.theta[step.fit.names.index(extra)] * x) / np.std(y)
            assert share < 0.05, (coef, extra, share)
    for name, value, std in zip(result.spec.parameter_names, result.start, result.std):
        if name in ("Cm: alpha", "Cm: de", "CZ: alpha"):
            assert abs(value - VALUES[name]) < 4 * std + 0.02 * abs(VALUES[name]), name


def test_table_aircraft_history_has_an_f_maximum_while_r2_rises():
    truth = TableTruth()
    trim = truth.trim(Condition(4572.0, alpha_rad=np.radians(12.0)))
    t = np.arange(0.0, 10.0 + 1e-9, 0.05)
    rec = truth.fly(maneuver(t, scale=1.5), trim, seed=2)
    spec = _spec(LONGITUDINAL.replace('"beta^2"]', '"beta^2", "alpha^4", "alpha^2*de", "alpha*qhat"]'))
    result = determine_structure(rec, spec, confidence=0.95, criterion="none")
    history = result.steps["Cm"].history
    r2 = [h["r2"] for h in history]
    total_f = [h["total_f"] for h in history]
    entered = [h for h in history if h["action"] == "enter"]
    assert len(entered) >= 4
    assert all(b >= a - 1e-12 for a, b in zip(r2, r2[1:])) or any(h["action"] == "remove" for h in history)
    best = int(np.argmax(total_f))
    assert 0 < best < len(total_f) - 1  # an interior maximum, as in Hall, Gupta and Tyler's Fig. 3
    kept = determine_structure(rec, spec, confidence=0.95, criterion="total_f").steps["Cm"]
    assert kept.best_step == best + 1


def test_table_aircraft_at_16_deg_keeps_alpha_de_without_pruning():
    # With model error the tables' alpha-de coupling shows as Cm: alpha*de. Hall, Gupta and Tyler's per-test F-in
    # finds it in most of these records; Sidak's F-in keeps it in nearly all of those (7 of 8 when
    # written), while pruning those models deletes it (0 of 8): why Sidak, not pruning, is the
    # default.
    truth = TableTruth()
    trim = truth.trim(Condition(4572.0, alpha_rad=np.radians(16.0)))
    t = np.arange(0.0, 10.0 + 1e-9, 0.05)
    # Measured with the terms expanded about zero alpha, as when written (the model file's reference).
    spec = _spec(LONGITUDINAL.replace('"beta^2"]', '"beta^2", "alpha^4", "alpha^2*de", "alpha*qhat"]')
                 .replace("[model]", "[model]\nreference = {alpha = 0.0, beta = 0.0}"))
    kept = {"per_test": 0, "sidak": 0, "pruned": 0}
    for seed in range(10):
        rec = truth.fly(maneuver(t, scale=1.5), trim, seed=seed)
        if "alpha*de" not in determine_structure(rec, spec, criterion="total_f", multiplicity="none").steps["Cm"].selected:
            continue
        kept["per_test"] += 1
        kept["sidak"] += "alpha*de" in determine_structure(rec, spec, criterion="total_f", multiplicity="sidak").steps["Cm"].selected
        kept["pruned"] += "alpha*de" in determine_structure(rec, spec, criterion="total_f", multiplicity="none",
                                                            prune=True).steps["Cm"].selected
    assert kept["per_test"] >= 5
    assert kept["sidak"] >= 0.75 * kept["per_test"]
    assert kept["pruned"] <= 0.25 * kept["per_test"]


def test_history_json_is_the_interface_shape():
    rec = fly(seed=1)
    result = determine_structure(rec, _spec(LONGITUDINAL))
    history = result.history_json()
    assert set(history) == {"CZ", "Cm"}
    for entry in history["Cm"]:
        assert entry["action"] in ("enter", "remove")
        assert {"term", "partial_f", "total_f", "r2"} <= set(entry)
    coefficients = result.coefficients_json()
    assert coefficients["Cm"]["1"]["std"] > 0.0


def test_pruning_reaches_a_higher_total_f_and_keeps_the_declared_terms():
    truth = TableTruth()
    trim = truth.trim(Condition(4572.0, alpha_rad=np.radians(8.0)))
    t = np.arange(0.0, 10.0 + 1e-9, 0.05)
    rec = truth.fly(maneuver(t, scale=1.5), trim, seed=0)
    pool = '"alpha", "alpha^2", "alpha^3", "de", "alpha*de", "beta^2", "alpha^4", "alpha^2*de", "alpha*qhat"'
    spec = _spec(LONGITUDINAL.split("[coefficients.CZ]")[0] + f"""
[coefficients.CZ]
candidates = [{pool}, "qhat"]
[coefficients.Cm]
terms = ["qhat"]
candidates = [{pool}]
""")
    # Hall, Gupta and Tyler's per-test F-in lets in the weak term that pruning is for.
    total_f_rule = determine_structure(rec, spec, confidence=0.95, criterion="total_f", multiplicity="none")
    pruned = determine_structure(rec, spec, confidence=0.95, criterion="total_f", prune=True, multiplicity="none")
    for coef in ("CZ", "Cm"):
        before, after = total_f_rule.steps[coef], pruned.steps[coef]
        assert total_f_rule.steps[coef].pruned == []
        assert after.fit.total_f >= before.fit.total_f
        assert set(after.selected) <= set(before.selected)
        assert len(after.selected) == len(before.selected) - len(after.pruned)
    assert "qhat" in pruned.steps["Cm"].selected  # declared, so never pruned
    assert any(pruned.steps[c].pruned for c in ("CZ", "Cm")), "this record has a weak term for pruning to remove"


ALPHA_DA = """
[model]
states = ["beta", "p", "r", "phi"]
outputs = ["beta", "p", "r", "phi", "ay"]
[coefficients.Cl]
terms = ["beta", "alpha*beta", "phat", "rhat", "da", "alpha*da", "dr"]
"""


def test_the_same_maneuver_at_two_trims_gives_the_same_alpha_da_coefficient():
    # The truth's roll power falls with alpha: Cl = 0.075 da - 0.3 alpha da (about zero alpha).
    # Expanded about each record's mean alpha, the alpha*da coefficient is the same at both trims and
    # the da coefficient is the local derivative there, 0.075 - 0.3 alpha_ref.
    from tests.known_truth import DT, fly_inputs, multistep

    t = np.arange(0.0, 12.0 + 1e-9, DT)
    inputs = {"t": t, "de": multistep(t, [3, 2, 1, 1], 1.0, 0.7, np.radians(3.0)),
              "da": multistep(t, [1, 1, 1, 1, 1, 1], 1.0, 0.9, np.radians(5.0)),
              "dr": multistep(t, [1, 1], 8.0, 1.0, np.radians(4.0))}
    fits = {}
    for alpha_deg in (8.0, 11.0):
        rec = fly_inputs(inputs, alpha_deg, extra={"Cl: alpha*da": -0.3}, seed=2)
        result = determine_structure(rec, _spec(ALPHA_DA))
        assert result.reference.alpha == pytest.approx(np.mean(rec["alpha"]))
        fits[alpha_deg] = (dict(zip(result.spec.parameter_names, result.start)), dict(zip(result.spec.parameter_names, result.std)),
                           result.reference.alpha)
    (v8, s8, a8), (v11, s11, a11) = fits[8.0], fits[11.0]
    assert abs(v8["Cl: alpha*da"] - v11["Cl: alpha*da"]) < 3.0 * np.hypot(s8["Cl: alpha*da"], s11["Cl: alpha*da"])
    assert v8["Cl: alpha*da"] == pytest.approx(-0.3, rel=0.1)
    for values, std, alpha_ref in ((v8, s8, a8), (v11, s11, a11)):
        assert abs(values["Cl: da"] - (0.075 - 0.3 * alpha_ref)) < 4.0 * std["Cl: da"] + 0.002
    assert v11["Cl: da"] < v8["Cl: da"] - 0.01  # 3 deg apart the local roll power differs by 0.016


def test_a_candidate_whose_variable_only_moves_by_noise_is_not_offered():
    # A longitudinal record: sideslip stays at zero under the vane's noise (0.1 deg).
    rec = fly_inputs(longitudinal_inputs(), 6.0, seed=1)
    moving = excitation([rec])
    assert moving["beta"] < 1.0 < 10.0 < moving["alpha"] and moving["qhat"] > 10.0
    spec = _spec(LONGITUDINAL.replace('"beta^2"]', '"beta^2", "alpha*beta"]'))
    result = determine_structure(rec, spec)
    assert result.unexcited == {"CZ": ("beta^2", "alpha*beta"), "Cm": ("beta^2", "alpha*beta")}
    assert result.to_json()["unexcited"] == {"CZ": ["beta^2", "alpha*beta"], "Cm": ["beta^2", "alpha*beta"]}
    assert "not offered" in result.summary()
    assert all({"beta^2", "alpha*beta"}.isdisjoint(h["term"] for h in step.history) for step in result.steps.values())
    assert determine_structure(rec, spec, least_excitation=0.0).unexcited == {}


def test_smoothed_regressors_carry_less_noise_and_keep_the_signal():
    rec = fly(seed=2)
    clean = fly(seed=2, sensors=SensorModel.noiseless())
    raw, smoothed, true = (record_variables(r, smooth=s) for r, s in ((rec, False), (rec, True), (clean, False)))
    for name in ("alpha", "qhat"):
        noise, left = np.std(raw[name] - true[name]), np.std(smoothed[name] - true[name])
        assert left < 0.7 * noise, (name, left, noise)
    np.testing.assert_array_equal(smoothed["de"], raw["de"])  # surfaces are not smoothed


def test_a_surfaces_absolute_value_is_offered_only_where_the_surface_crosses_zero():
    # On one side of zero abs_de is -de or de itself: nothing of its own to show, so not offered.
    rec = fly_inputs(longitudinal_inputs(), 6.0, seed=1)
    de = rec["de"] - np.mean(rec["de"])
    below, across = rec.with_channels(de=de - np.max(de) - 0.01), rec.with_channels(de=de)
    spec = _spec(LONGITUDINAL.replace('"beta^2"]', '"beta^2", "abs_de"]'))
    assert "abs_de" in determine_structure(below, spec).unexcited["CZ"]
    assert "abs_de" not in determine_structure(across, spec).unexcited["CZ"]
    assert "abs_de" not in determine_structure([below, across], spec).unexcited["CZ"]  # the corner visited in one of the two
    # A structure carried over from a record that crossed zero: its surface's own term is then the copy.
    carried = _spec(LONGITUDINAL.replace('[coefficients.CZ]\n', '[coefficients.CZ]\nterms = ["abs_de"]\n'))
    assert "de" in determine_structure(below, carried).unexcited["CZ"]
    assert "de" not in determine_structure(across, carried).unexcited.get("CZ", ())


def test_inseparable_terms_are_the_free_ones_a_record_cannot_tell_from_the_others():
    rec = fly_inputs(longitudinal_inputs(), 6.0, seed=1)
    de = rec["de"] - np.mean(rec["de"])
    below, across = rec.with_channels(de=de - np.max(de) - 0.01), rec.with_channels(de=de)
    declared = LONGITUDINAL.replace('"de", "alpha*de"', '"alpha*de"')
    spec = _spec(declared.replace('[coefficients.CZ]\n', '[coefficients.CZ]\nterms = ["de", "abs_de"]\n'))
    de_term, absolute = parse_term("de"), parse_term("abs_de")
    assert inseparable_terms(below, spec, {"CZ": [absolute]}) == {"CZ": (absolute,)}
    assert inseparable_terms(below, spec, {"CZ": [de_term]}) == {"CZ": (de_term,)}  # the declared one is kept first
    assert inseparable_terms(across, spec, {"CZ": [absolute]}) == {}
    assert inseparable_terms(below, spec, {}) == {}  # a declared term is never held: the fit then says why it fails
    # a dependent pair among the declared terms does not take a free term after them that the record separates
    with_alpha = _spec(declared.replace('candidates = ["alpha", "alpha^2"', 'candidates = ["alpha^2"', 1)
                       .replace('[coefficients.CZ]\n', '[coefficients.CZ]\nterms = ["de", "abs_de", "alpha"]\n'))
    assert inseparable_terms(below, with_alpha, {"CZ": [parse_term("alpha")]}) == {}
