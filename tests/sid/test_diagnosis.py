"""Diagnosis: each kind of missing effect is traced to its name and added; clean records get nothing.

Every record is flown on the known polynomial truth (:mod:`tests.known_truth`) with one effect the
declared model lacks. Maneuvers and conditions are chosen so the effect is observable:

- ``Cl: alpha^2*beta``: 10 deg trim, an elevator 3-2-1-1 *during* a long rudder doublet, so alpha
  sweeps 3..18 deg while beta is large (with alpha nearly constant the term is ``alpha0^2 beta`` and
  hides in ``Cl: beta`` and ``Cl: alpha*beta``);
- ``CY: beta^3``: an 8-deg rudder doublet, sideslip to about 9 deg;
- ``Cm: alpha*de``: an elevator 3-2-1-1 that moves alpha and de together (the part ``alpha0 de``
  hides in ``Cm: de``);
- ``Cm: alphadot_hat``: a roll held to 50 deg of bank with elevator pulses. In wings-level pitching
  ``alphadot_hat`` is a linear combination of ``qhat``, alpha and de (the short-period equations),
  so it is absorbed whole; banking, sideslip and roll rate make ``alphadot`` differ from ``q``;
- sensor errors on the standard maneuvers.

The lateral and longitudinal models estimate their initial states: a noisy first sample as the
initial state leaves a decaying transient of the noise's size, coloured, in every residual.
Fits start from the truth values, to keep the run short; the CLI test runs structure determination.
"""
import dataclasses
import json
import types

import numpy as np
import pytest
from typer.testing import CliRunner

import planner.cli.diagnose  # noqa: F401  (registers the command)
from planner.cli.app import app
from sid.diagnosis.residuals import analyse
from sid.diagnosis.result import Clock
from sid.diagnosis.screens import Screens
from sid.diagnosis.tracing import (MATERIAL, _block_lr, _explained, _folds, _kinematic_guard, _record_addition, _round,
                                   diagnose)
from sid.estimation.output_error import OutputError
from sid.diagnosis.effects.base import Detector, FitContext, dispersion, joint_ratio
from sid.diagnosis.effects.plausibility import Plausibility, model_channels, term_implausible
from sid.diagnosis.effects.sensors import CorrectionCandidate, SensorErrors
from sid.errors import EstimationError, ModelError
from sid.diagnosis.effects.aero_terms import AeroTerms, UnsteadyTerms, GroupCandidate, TermCandidate, TermGroup, eq1_pool, partial_f, symmetric, table_1
from sid.diagnosis.effects.compatibility import reconstruct
from sid.diagnosis.effects.base import noise_level
from sid.diagnosis.effects.sensors import advance, corrected
from sid.flight.sensors import DEFAULT_NOISE, SensorModel
from sid.model.terms import SensorEffect, parse_effect, parse_term
from tests.known_truth import LATERAL_MODEL as LATERAL
from tests.known_truth import LONGITUDINAL_MODEL as LONGITUDINAL
from tests.known_truth import (DT, VALUES, banked_pitch_inputs, lateral_inputs, longitudinal_inputs, model_spec)
from tests.known_truth import fly_inputs as record



def run(model_text, rec, **kwargs):
    model = model_spec(model_text)
    return diagnose(rec, model, start=np.array([VALUES.get(n, 0.0) for n in model.parameter_names]), **kwargs)


def assert_found(result, name):
    assert result.added, result.summary()
    assert result.added[0].effect == name, result.summary()
    assert result.after.nrmse < result.before.nrmse
    assert result.added[0].gain > 0.0
    assert result.improvement == pytest.approx(1.0 - result.after.nrmse / result.before.nrmse)


# -- the library's pieces ------------------------------------------------------------------------


def test_pool_is_the_expansion_of_hall_gupta_and_tyler_and_keeps_parity():
    pool = eq1_pool(("alpha", "beta", "de", "rhat"), 3)
    # alpha^i beta^j up to degree 3 (9), and each of de, rhat alone and times alpha (2 x 2): the paper
    # expands control effectiveness and damping to first order in alpha only
    assert len(pool) == 9 + 2 * 2 and len(set(pool)) == len(pool)
    assert parse_term("alpha^2*beta") in pool and parse_term("beta*alpha*alpha") in pool
    assert parse_term("alpha*de") in pool and parse_term("rhat") in pool and parse_term("alpha*rhat") in pool
    for product in ("de^2", "rhat*de", "rhat^2*de", "alpha^3*de", "alpha*beta*de", "alpha^2*rhat", "beta*de"):
        assert parse_term(product) not in pool
    assert symmetric("Cl", parse_term("alpha^2*beta")) and not symmetric("Cl", parse_term("alpha^2"))
    assert symmetric("Cm", parse_term("alpha*de")) and not symmetric("Cm", parse_term("beta*de"))
    assert symmetric("CD", parse_term("beta^2"))


def test_each_coefficient_is_offered_the_rates_and_controls_of_its_own_equation():
    # Table 1 of Hall, Gupta and Tyler: a rate or surface of the other axis, or alphadot in the axial
    # force, is offered only when the model file asks for it
    model = model_spec(LONGITUDINAL)
    rec = record(longitudinal_inputs(), 6.0)
    context = types.SimpleNamespace(records=[rec], spec=model, analysis=types.SimpleNamespace(coefficients=dict.fromkeys(model.coefficients)))
    pools = {coef: set(terms) for coef, terms in UnsteadyTerms()._pool(context).items()}
    assert parse_term("alphadot_hat") in pools["Cm"] and parse_term("alphadot_hat") not in pools["CX"]
    steady = {coef: set(terms) for coef, terms in AeroTerms()._pool(context).items()}
    assert parse_term("alpha*qhat") in steady["CX"] and not any({"phat", "rhat"} & set(t.variables) for t in steady["CX"])
    assert table_1("Cl", parse_term("alpha*da")) and not table_1("Cl", parse_term("beta*de"))
    assert table_1("Cx_custom", parse_term("beta*de"))  # a coefficient Table 1 does not name takes any


def test_partial_f_is_the_f_of_entering_the_term():
    rng = np.random.default_rng(3)
    m = 400
    X = np.column_stack([np.ones(m), rng.standard_normal(m)])
    x = rng.standard_normal(m)
    y = X @ [1.0, 2.0] + 0.3 * x + 0.5 * rng.standard_normal(m)
    F, r = partial_f(y, X, np.column_stack([x, 2.0 * X[:, 1]]))
    full = np.column_stack([X, x])
    theta, sse = np.linalg.lstsq(full, y, rcond=None)[:2]
    s2 = sse[0] / (m - 3)
    t2 = theta[2] ** 2 / (s2 * np.linalg.inv(full.T @ full)[2, 2])
    assert F[0] == pytest.approx(t2, rel=1e-9) and r[0] > 0
    assert np.isnan(F[1])  # a multiple of a term already in


def test_band_limited_shift_keeps_noise_variance_and_shifts_signals():
    rng = np.random.default_rng(0)
    noise = rng.standard_normal(2000)
    assert np.var(advance(noise, 0.5)) == pytest.approx(np.var(noise), rel=0.01)
    t = np.arange(300) * DT
    shifted = advance(np.sin(2.0 * np.pi * 0.5 * t), 0.3)
    np.testing.assert_allclose(shifted[20:-20], np.sin(2.0 * np.pi * 0.5 * (t[20:-20] + 0.3 * DT)), atol=1e-4)
    assert noise_level(np.sin(t) + 0.01 * rng.standard_normal(len(t))) == pytest.approx(0.01, rel=0.2)


def test_a_delayed_control_is_re_read_later():
    rec = record(longitudinal_inputs(), 8.0, sensors=SensorModel(delay={"de": 0.08}))
    fixed = corrected(rec, SensorEffect("delay", "de"), 0.08)
    clean = record(longitudinal_inputs(), 8.0)
    np.testing.assert_allclose(fixed["de"][:-2], clean["de"][:-2], atol=1e-12)


def test_reconstruction_finds_a_vane_bias_the_altitude_contradicts():
    rec = record(longitudinal_inputs(), 8.0, sensors=SensorModel(bias={"alpha": np.radians(1.0)}))
    base = reconstruct(rec)
    fit = reconstruct(rec, [SensorEffect("bias", "alpha")])
    value, std = fit.error(SensorEffect("bias", "alpha"))
    assert base.rms["h"] > 4.0 and fit.rms["h"] < 1.5  # 1 m altitude noise
    assert abs(value - np.radians(1.0)) < 4.0 * std and std < np.radians(0.05)


# -- each kind of missing effect -------------------------------------------------------------------


@pytest.fixture(scope="module")
def beta_cubed():
    rec = record(lateral_inputs(dr=8.0), 6.0, extra={"CY: beta^3": -8.0})
    return run(LATERAL, rec)


def test_missing_cubic_side_force(beta_cubed):
    assert_found(beta_cubed, "CY: beta^3")
    assert beta_cubed.added[0].value == pytest.approx(-8.0, rel=0.1)
    assert "ay" in beta_cubed.added[0].evidence


@pytest.mark.slow
def test_missing_dihedral_growing_with_alpha_squared():
    rec = record(lateral_inputs(de=3.0), 10.0, extra={"Cl: alpha^2*beta": -2.0})
    result = run(LATERAL, rec)
    assert_found(result, "Cl: alpha^2*beta")
    assert result.added[0].value == pytest.approx(-2.0, rel=0.1)


def test_alpha_dependent_elevator_power():
    rec = record(longitudinal_inputs(), 8.0, extra={"Cm: alpha*de": -2.0})
    result = run(LONGITUDINAL, rec)
    assert_found(result, "Cm: alpha*de")
    assert result.added[0].value == pytest.approx(-2.0, rel=0.1)


@pytest.mark.slow
def test_missing_alphadot_term():
    rec = record(banked_pitch_inputs(), 8.0, extra={"Cm: alphadot_hat": -5.0})
    result = run(LONGITUDINAL, rec)
    assert_found(result, "Cm: alphadot_hat")
    assert result.added[0].value == pytest.approx(-5.0, rel=0.15)


@pytest.mark.slow
def test_control_delay_checked_on_a_second_maneuver():
    late = SensorModel(delay={"da": 0.12})
    rec = record(lateral_inputs(), 6.0, sensors=late, seed=1)
    second = record(lateral_inputs(dr=-5.0, da=-6.0), 6.0, sensors=late, seed=2)
    result = run(LATERAL, rec, holdout=second)
    assert_found(result, "delay(da)")
    assert result.added[0].value == pytest.approx(0.12, abs=0.01)  # a quarter of a 40-ms sample
    assert result.corrections == {"delay(da)": result.added[0].value}


def test_vane_bias_is_found_by_compatibility():
    bias = np.radians(1.0)
    rec = record(longitudinal_inputs(), 8.0, sensors=SensorModel(bias={"alpha": bias}))
    result = run(LONGITUDINAL, rec)
    assert_found(result, "bias(alpha)")
    assert result.added[0].likelihood == "flight-path reconstruction"
    assert result.added[0].value == pytest.approx(bias, abs=np.radians(0.1))
    # The output-error fit had absorbed the bias in the constants; corrected, they return to the truth.
    assert abs(result.after.value("CZ: 1") - VALUES["CZ: 1"]) < 0.3 * abs(result.before.value("CZ: 1") - VALUES["CZ: 1"])


def test_rate_gyro_scale_error():
    rec = record(lateral_inputs(), 6.0, sensors=SensorModel(scale={"p": 0.03}))
    result = run(LATERAL, rec)
    assert_found(result, "scale(p)")
    assert result.added[0].value == pytest.approx(0.03, abs=0.003)


@pytest.mark.parametrize("model, inputs, alpha_deg, seed", [
    (LATERAL, lateral_inputs(), 6.0, 21), (LATERAL, lateral_inputs(de=3.0), 10.0, 22),
    (LONGITUDINAL, longitudinal_inputs(), 8.0, 23), (LONGITUDINAL, banked_pitch_inputs(), 8.0, 24),
])
def test_clean_records_get_nothing(model, inputs, alpha_deg, seed):
    result = run(model, record(inputs, alpha_deg, seed=seed))
    assert result.added == (), result.summary()
    assert result.after is result.before
    assert "consistent with noise" in result.message


def test_json_is_the_interface_shape(beta_cubed):
    out = json.loads(json.dumps(beta_cubed.to_json(), allow_nan=False))
    assert set(out) >= {"before", "after", "added", "improvement"}
    assert (out["reference"]["alpha"], out["reference"]["beta"]) == (0.0, 0.0) and out["reference"]["V"] > 50.0  # the model file's
    for fit in ("before", "after"):
        assert set(out[fit]) >= {"converged", "coefficients", "fit"}
        assert set(out[fit]["fit"]["outputs"]) == {"beta", "p", "r", "phi", "ay"}
    assert "beta^3" in out["after"]["coefficients"]["CY"] and "beta^3" not in out["before"]["coefficients"]["CY"]
    (entry,) = out["added"]
    assert entry["effect"] == "CY: beta^3" and entry["evidence"] and entry["gain"] > 0
    assert out["improvement"] == pytest.approx(1.0 - out["after"]["fit"]["nrmse"] / out["before"]["fit"]["nrmse"])


def test_where_the_time_goes_is_kept_out_of_the_reproducible_output(beta_cubed):
    seconds = beta_cubed.seconds
    # Given start values there is no structure determination; every fit, analysis and detector ran.
    assert "structure determination" not in seconds
    assert {"full fits", "quick fits", "residual analyses", "guards", "detector: aero terms", "detector: sensors"} <= set(seconds)
    assert all(s > 0.0 for s in seconds.values())
    assert "seconds" not in beta_cubed.to_json() and "full fits" not in beta_cubed.summary()


def test_cli_writes_the_diagnosis(tmp_path, selection_criteria):
    rec = record(longitudinal_inputs(), 8.0, extra={"Cm: alpha*de": -2.0})
    rec.write(tmp_path / "run.csv")
    (tmp_path / "model.toml").write_text(LONGITUDINAL)
    out = tmp_path / "out.json"
    result = CliRunner().invoke(app, ["diagnose", str(tmp_path / "run.csv"), "--model", str(tmp_path / "model.toml"),
                                      "--json", str(out), "--confidence", "0.99", "--report", str(tmp_path / "report")])
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["added"][0]["effect"] == "Cm: alpha*de"
    assert 0.0 < data["improvement"] < 1.0
    assert selection_criteria and set(selection_criteria) == {"none"}
    report = json.loads((tmp_path / "report" / "report.json").read_text())
    sections = [s["id"] for s in report["sections"]]
    assert sections[:2] == ["diagnosis", "structure"] and "estimates" in sections
    assert "Cm: alpha*de" in json.dumps(report["sections"][0])
    assert (tmp_path / "report" / "report.html").stat().st_size > 0


def test_cli_refuses_bad_input_without_writing(tmp_path):
    out = tmp_path / "out.json"
    result = CliRunner().invoke(app, ["diagnose", str(tmp_path / "none.csv"), "--model", str(tmp_path / "m.toml"), "--json", str(out)])
    assert result.exit_code == 1
    assert "no such flight record" in " ".join(result.output.split()) and "Traceback" not in result.output
    assert not out.exists()


# -- the guards that keep out what is not there ------------------------------------------------------


def test_plausible_ranges_and_their_overrides():
    default = Plausibility()
    assert default.sensor(SensorEffect("bias", "r"), np.radians(15.4)).startswith("implausible: model error?")
    assert default.sensor(SensorEffect("bias", "r"), np.radians(0.5)) == ""
    assert default.sensor(SensorEffect("bias", "alpha"), np.radians(2.0)) == ""
    assert default.sensor(SensorEffect("bias", "az"), 0.6) and not default.sensor(SensorEffect("bias", "az"), 0.4)
    assert default.sensor(SensorEffect("scale", "p"), -0.95) and not default.sensor(SensorEffect("scale", "p"), 0.1)
    assert default.sensor(SensorEffect("delay", "de"), 0.5) and not default.sensor(SensorEffect("delay", "de"), 0.08)
    tight = Plausibility.from_table({"bias(r)": 0.001, "scale": [-0.05, 0.1]})
    assert tight.sensor(SensorEffect("bias", "r"), 0.002) and not tight.sensor(SensorEffect("bias", "q"), 0.002)
    assert tight.sensor(SensorEffect("scale", "q"), -0.06) and not tight.sensor(SensorEffect("scale", "q"), 0.08)
    with pytest.raises(ModelError, match=r"\[plausible\] 'scale'"):
        Plausibility.from_table({"scale": [0.2, 0.1]})
    with pytest.raises(ModelError, match="neither a kind"):
        Plausibility.from_table({"Cl: beta": 1.0})


def test_a_term_cannot_move_its_coefficient_more_than_the_coefficient_moves():
    x = np.linspace(-1.0, 1.0, 50)
    assert term_implausible("Cn: rhat^2*da", 0.05 * x, 0.01 * x).startswith("implausible: model error?")
    assert term_implausible("Cn: beta", 0.004 * x, 0.01 * x) == ""


def test_the_channels_a_model_reads_or_fits():
    longitudinal, lateral = model_spec(LONGITUDINAL), model_spec(LATERAL)
    assert model_channels(longitudinal) >= {"V", "alpha", "q", "theta", "ax", "az", "de"}
    assert not model_channels(longitudinal) & {"p", "r", "beta", "phi", "ay", "da", "dr"}
    # The lateral model reads the longitudinal states (their trim values set its kinematics), not ax or az.
    assert model_channels(lateral) >= {"beta", "p", "r", "phi", "ay", "da", "dr", "V", "alpha", "q", "theta"}
    assert not model_channels(lateral) & {"ax", "az"}


def test_a_bias_on_a_channel_the_model_neither_reads_nor_fits_is_a_finding_not_an_addition():
    rec = record(longitudinal_inputs(), 8.0, sensors=SensorModel(bias={"ay": 0.3}), seed=5)
    result = run(LONGITUDINAL, rec)
    assert result.added == (), result.summary()
    (finding,) = [f for f in result.findings if f.effect == "bias(ay)"]
    assert finding.value == pytest.approx(0.3, abs=0.05) and finding.likelihood == "flight-path reconstruction"
    out = json.loads(json.dumps(result.to_json(), allow_nan=False))
    (entry,) = [f for f in out["findings"] if f["effect"] == "bias(ay)"]
    assert entry["value"] == finding.value and "gain" not in entry
    assert "data-compatibility finding" in result.summary()


def test_an_implausible_estimate_is_not_added():
    rec = record(longitudinal_inputs(), 8.0, sensors=SensorModel(bias={"alpha": np.radians(1.0)}))
    result = run(LONGITUDINAL, rec, plausible={"bias(alpha)": np.radians(0.5)})
    assert result.added == (), result.summary()
    verdicts = [t.verdict for r in result.rounds for t in r.trials if t.effect == "bias(alpha)"]
    assert verdicts and verdicts[0].startswith("implausible: model error?")


@pytest.mark.slow
def test_a_rate_gyro_bias_of_15_deg_per_s_is_never_added():
    # Issue 13's F-16 diagnosis added bias(r) = -15.4 deg/s to a clean record: no rate gyro is that far
    # off, so a fit asking for it is absorbing model error. Here the yaw-rate channel really is offset by
    # that much, so both detectors ask for it with overwhelming evidence; the range still keeps it out.
    rec = record(lateral_inputs(), 6.0, sensors=SensorModel(bias={"r": np.radians(-15.4)}), seed=3)
    result = run(LATERAL, rec, max_effects=1)
    assert "bias(r)" not in [a.effect for a in result.added], result.summary()
    assert all(not Plausibility().sensor(parse_effect(a.effect), a.value) for a in result.added), result.summary()
    verdicts = [t.verdict for t in result.rounds[0].trials if t.effect == "bias(r)"]
    assert verdicts and all(v.startswith("implausible: model error? bias(r) = -15.") for v in verdicts), verdicts


class Planted(Detector):
    """A detector whose one candidate wrecks the records: a -95 % scale error of the roll gyro."""

    name = "planted"

    def pool_size(self, context):
        return 1

    def candidates(self, context):
        return [CorrectionCandidate(effect=SensorEffect("scale", "p"), score=1e4, statistic=1e4, estimate=-0.95,
                                    evidence="planted", start=context.start())]


def test_a_departing_candidate_is_dropped_with_a_note_and_never_blamed_on_the_record():
    rec = record(lateral_inputs(), 6.0, seed=21)
    with pytest.raises(EstimationError, match="correction scale"):
        corrected(rec, SensorEffect("scale", "p"), -0.999)  # not the RecordError meant for the user's file
    result = run(LATERAL, rec, detectors=[Planted()], plausible={"scale": 1.0})
    assert result.added == ()
    (trial,) = result.rounds[0].trials
    assert trial.verdict.startswith("candidate scale(p): the model departs")


def test_detectors_agree_on_a_sensor_error():
    rec = record(longitudinal_inputs(), 8.0)
    screens = Screens(Plausibility(), model_channels(model_spec(LONGITUDINAL)))
    effect = SensorEffect("bias", "q")
    # An output-error candidate that makes the rate gyro disagree with the air data and attitudes.
    candidate = CorrectionCandidate(effect=effect, score=50.0, statistic=50.0, estimate=np.radians(0.8), evidence="")
    assert "kinematic consistency" in screens.agree(candidate, None, None, [rec], [corrected(rec, effect, np.radians(0.8))], rec.n, 0.99)
    assert screens.agree(candidate, None, None, [rec], [corrected(rec, effect, np.radians(0.001))], rec.n, 0.99) == ""
    # A reconstruction candidate must not worsen the output-error likelihood.
    found = dataclasses.replace(candidate, likelihood="flight-path reconstruction")
    fit = lambda R: types.SimpleNamespace(R=np.array(R), spec=None)  # noqa: E731
    assert "output-error fit" in screens.agree(found, fit([1.0, 1.0]), fit([1.1, 1.0]), [rec], [rec], rec.n, 0.99)
    assert screens.agree(found, fit([1.0, 1.0]), fit([0.99, 1.0]), [rec], [rec], rec.n, 0.99) == ""


def test_an_effect_is_judged_on_blocks_of_the_record_it_was_not_fitted_on():
    t = np.arange(0.0, 20.0 + 1e-9, DT)
    inputs = {k: np.concatenate([v, v[1:]]) for k, v in lateral_inputs(dr=8.0).items() if k != "t"}
    rec = record(dict(inputs, t=t), 6.0, extra={"CY: beta^3": -8.0})
    (train, test), (train2, test2) = _folds([rec])
    # Each fold fits one half and predicts the other; the predicted halves make up the record.
    np.testing.assert_array_equal(train[0].t, test2[0].t) and np.testing.assert_array_equal(train2[0].t, test[0].t)
    np.testing.assert_array_equal(np.concatenate([test[0].t, test2[0].t]), rec.t)
    lateral = model_spec(LATERAL)
    start = {n: VALUES.get(n, 0.0) for n in lateral.parameter_names}
    current = OutputError(lateral).fit(rec, start).result_
    cubic = OutputError(lateral.with_effect(parse_effect("CY: beta^3"))).fit(rec, start).result_
    candidate = TermCandidate(effect=parse_effect("CY: beta^3"), score=1.0, statistic=1.0, estimate=-8.0, evidence="")
    gains = [_block_lr(current, cubic, fold, fold, candidate) for fold in _folds([rec])]
    assert min(gains) > 20.0  # the true term predicts each half it was not fitted on
    # The other way round, the model without it predicts worse.
    assert max(_block_lr(cubic, current, fold, fold, candidate) for fold in _folds([rec])) < -20.0


def test_an_attitude_has_no_scale_factor_but_its_gyro_has():
    rec = record(lateral_inputs(), 6.0, seed=2)
    pool = SensorErrors()._pool(types.SimpleNamespace(records=[rec]))
    names = {e.name for e in pool}
    assert {"scale(p)", "scale(r)", "bias(phi)", "delay(phi)"} <= names
    assert not names & {"scale(phi)", "scale(theta)"}


def _share(R0, R1, *, likelihood="output-error", effect=SensorEffect("delay", "alpha"), estimate=0.05, noise=0.1):
    rng = np.random.default_rng(4)
    t = np.linspace(0.0, 40.0, 4000)
    records = [{o: np.sin(0.3 * t + k) + noise * rng.standard_normal(t.size) for k, o in enumerate(("alpha", "q"))}]
    spec = types.SimpleNamespace(outputs=("alpha", "q"))
    fit = lambda R: types.SimpleNamespace(spec=spec, R=np.array(R, dtype=float))  # noqa: E731
    candidate = types.SimpleNamespace(likelihood=likelihood, effect=effect, estimate=estimate)
    return _explained(candidate, fit(R0), fit(R1), records)


def test_an_addition_is_judged_by_its_share_of_the_model_error_beyond_the_noise():
    # noise variance 0.01 on both outputs; model error 0.1 and 0.5
    assert _share([0.11, 0.51], [0.105, 0.51]) == pytest.approx((0.005 / 0.11) / (0.1 / 0.11 + 0.5 / 0.51), rel=0.05)
    assert _share([0.11, 0.51], [0.105, 0.51]) < MATERIAL < _share([0.11, 0.51], [0.02, 0.3])
    # residuals at the noise: nothing to soak up, so significance alone judges
    assert _share([0.0105, 0.0101], [0.0104, 0.0101]) == float("inf")
    # the reconstruction's evidence is kinematic
    assert _share([0.11, 0.51], [0.11, 0.51], likelihood="flight-path reconstruction") == float("inf")
    # a rescaled fitted output is compared at the recorded scale: dividing alpha by 1.1 shrinks its
    # residual variance by 1.21 without explaining anything
    assert _share([0.11, 0.51], [0.11 / 1.21, 0.51], effect=SensorEffect("scale", "alpha"), estimate=0.1) == pytest.approx(0.0, abs=1e-9)


# -- a power of Eq. (1) missing from several coefficients at once ------------------------------


def test_groups_are_the_static_powers_of_eq1_shared_within_an_axis():
    a2, b2, ab, ade = (parse_term(t) for t in ("alpha^2", "beta^2", "alpha*beta", "alpha*de"))
    pools = {"CX": [a2, b2, ade], "CZ": [a2, b2], "Cm": [a2, ade], "Cl": [ab, b2], "Cn": [ab, b2]}
    groups = {g.name: g for g in AeroTerms()._groups(pools)}
    # alpha*de is a control term, not a power; beta^2 in Cl has the wrong parity; no group spans two axes
    assert set(groups) == {"alpha^2 in CX, CZ, Cm", "beta^2 in CX, CZ", "alpha*beta in Cl, Cn"}
    assert [m.name for m in groups["alpha^2 in CX, CZ, Cm"].members] == ["CX: alpha^2", "CZ: alpha^2", "Cm: alpha^2"]
    assert AeroTerms(groups=False)._groups(pools) == []


@pytest.fixture(scope="module")
def quadratic_context():
    """A linear longitudinal model fitted to a record whose CX, CZ and Cm all have an alpha^2 term."""
    from tests.known_truth import LINEAR_LONGITUDINAL
    rec = record(longitudinal_inputs(de=3.0), 8.0, extra={"CZ: alpha^2": -2.0, "Cm: alpha^2": -0.5},
                 sensors=SensorModel(noise={k: 3.0 * v for k, v in DEFAULT_NOISE.items()}), seed=3)
    spec = model_spec(LINEAR_LONGITUDINAL)
    fit = OutputError(spec).fit(rec, {n: VALUES.get(n, 0.0) for n in spec.parameter_names}).result_
    return FitContext(spec, [rec], fit, analyse(fit, [rec]), 0.99)


def test_a_group_is_offered_for_the_powers_the_screening_ranks_and_scored_jointly(quadratic_context):
    context = quadratic_context
    found = AeroTerms().candidates(context)
    groups = [c for c in found if isinstance(c, GroupCandidate)]
    assert groups and {c.name for c in groups} <= {"alpha^2 in CX, CZ, Cm", "alpha^3 in CX, CZ, Cm"}, [c.name for c in groups]
    # beta is only read from this record (noise): a power of it is on no shortlist, and its group,
    # offered, would fit the noise with coefficients in the thousands
    singles = {c.name: c for c in found if not isinstance(c, GroupCandidate)}
    quadratic = next(c for c in groups if c.name.startswith("alpha^2"))
    assert quadratic.dof == 3 and len(quadratic.estimates) == 3 and np.isnan(quadratic.estimate)
    # the joint score of nested parameters is at least that of each member alone
    assert all(quadratic.statistic >= singles[m.name].statistic - 1e-9 for m in quadratic.effect.members if m.name in singles)
    # and one parameter's joint score is its score
    effect = parse_effect("Cm: alpha^2")
    (dv,) = context.term_sensitivities([effect], [1e-4])
    one, joint = context.score(dv), context.joint_score([dv])
    assert joint.statistic == pytest.approx(one.statistic, rel=1e-9)
    assert joint.estimate[0] == pytest.approx(one.estimate, rel=1e-9)


def test_a_group_is_judged_on_its_converged_fit(quadratic_context):
    # A group moves the estimated parameters far with its members: a one-step quick fit keeps much of
    # the base model's residual and of its colour, and would judge the group on a likelihood it has not
    # reached. Its statistic is that of the converged fit, whatever the quick fits' iterations.
    context = quadratic_context
    step = _round(context, [AeroTerms()], 0, (1, 40), 0.99, Screens(Plausibility(), set()), lambda line: None, Clock())
    (statistic, candidate, _, _), = [r for r in step.ranked if isinstance(r[1], GroupCandidate)]
    spec, records, start = candidate.augment(context.spec, context.records)
    fit = OutputError(spec, max_iter=40, check_identifiable=False).fit(records, start).result_
    lr = context.n_samples * float(np.sum(np.log(context.result.R)) - np.sum(np.log(fit.R)))
    colour = max(candidate.inflation, dispersion(candidate.direction, fit.residuals, fit.R,
                                                 [fit.value(m.name) for m in candidate.effect.members]))
    assert statistic == pytest.approx(lr / colour, rel=1e-6)
    one = OutputError(spec, max_iter=1, check_identifiable=False).fit(records, start).result_
    lr_one = context.n_samples * float(np.sum(np.log(context.result.R)) - np.sum(np.log(one.R)))
    assert lr_one < lr - 5.0  # one step falls short (419 against 430 here): the first assertion tells them apart


def test_the_joint_colour_factor_reduces_to_the_single_ratio():
    assert joint_ratio(np.array([[2.0]]), np.array([[6.0]]), None) == pytest.approx(3.0)
    # independent parameters: the factor lies between theirs, weighted by where the estimate points
    white, actual = np.diag([1.0, 1.0]), np.diag([2.0, 10.0])
    assert joint_ratio(white, actual, np.array([1.0, 0.0])) == pytest.approx(2.0)
    assert joint_ratio(white, actual, np.array([0.0, 1.0])) == pytest.approx(10.0)
    assert 2.0 < joint_ratio(white, actual, np.array([1.0, 1.0])) < 10.0


def test_a_group_is_implausible_when_one_member_is_and_is_added_as_its_members():
    group = TermGroup(parse_term("alpha^2"), ("CZ", "Cm"))
    candidate = GroupCandidate(effect=group, score=1.0, statistic=30.0, estimate=float("nan"), evidence="joint", dof=2)
    alpha = np.linspace(-0.1, 0.1, 50)
    analysis = types.SimpleNamespace(
        coefficients={c: types.SimpleNamespace(measured=[np.linspace(0.0, 0.2, 50)]) for c in ("CZ", "Cm")},
        trajectories=[types.SimpleNamespace(variables={"alpha": alpha})])
    fit = lambda values: types.SimpleNamespace(value=values.get)  # noqa: E731
    screens = Screens(Plausibility(), set())
    assert screens.fitted(candidate, fit({"CZ: alpha^2": -2.0, "Cm: alpha^2": -0.5}), analysis) == ""
    note = screens.fitted(candidate, fit({"CZ: alpha^2": -2.0, "Cm: alpha^2": -500.0}), analysis)
    assert note.startswith("implausible: model error? Cm: alpha^2")
    added = []
    assert _record_addition(added, candidate, 30.0, 0.4) == "added"
    assert [(a.effect, a.group, a.gain) for a in added] == [("CZ: alpha^2", group.name, 0.4), ("Cm: alpha^2", group.name, 0.4)]


# -- a data correction is confirmed where its evidence lies ----------------------------------


def test_a_data_correction_is_confirmed_by_the_kinematics_of_data_it_was_not_estimated_on():
    bias = np.radians(-1.8)
    biased = SensorModel(bias={"alpha": bias})
    rec = record(longitudinal_inputs(), 8.0, sensors=biased, seed=7)
    candidate = CorrectionCandidate(effect=SensorEffect("bias", "alpha"), score=1.0, statistic=1e3, estimate=bias,
                                    evidence="", likelihood="flight-path reconstruction")
    assert _kinematic_guard(candidate, [], [rec], {}) == ""  # each half, corrected by the other's estimate
    second = record(longitudinal_inputs(de=-3.0), 8.0, sensors=biased, seed=8)
    assert _kinematic_guard(candidate, [second], [rec], {}) == ""
    clean = record(longitudinal_inputs(de=-3.0), 8.0, seed=8)
    assert "held-out data" in _kinematic_guard(candidate, [clean], [rec], {})


@pytest.mark.slow
def test_a_vane_bias_is_added_though_the_halves_of_its_record_predict_each_other_badly():
    # The benchmark's case of a -1.8 deg vane bias (SNR 32): the elevator 3-2-1-1 is in the first half, so
    # each half predicts the other's output-error residuals poorly with or without the correction (ten
    # times the fit's variances), and the output-error blocks rejected a bias the reconstruction finds
    # at 6000 against 14. Judged on the kinematics of the blocks, it is added.
    noise = {k: 1.144 * v for k, v in DEFAULT_NOISE.items()}
    rec = record(longitudinal_inputs(), 8.0, sensors=SensorModel(noise=noise, bias={"alpha": np.radians(-1.815)}), seed=720763499)
    result = diagnose(rec, model_spec(LONGITUDINAL))
    assert_found(result, "bias(alpha)")
    assert result.added[0].value == pytest.approx(np.radians(-1.815), abs=np.radians(0.1))
