"""Diagnosis on truths the project did not write: the bare JSBSim F-16 and the real HFB-320 record.

The failures issue 13 lists, each reproduced: on clean records nothing that is not there is added
(no rate-gyro bias soaking up model error, no accelerometer bias for a gain of 0, no product of two
controls with an absurd coefficient), a departing candidate does not end the diagnosis, and on the
real HFB-320 record with its classical model nothing is added. Two effect cases of the benchmark's
F-16 family that went wrong are kept right: the alpha dependence of the dihedral and a roll-gyro
scale error. The HFB-320 check needs the shared flight data and is skipped without it.

On these records the diagnosis from before the guards (commit 8cdab2d's parent) adds ``Cm: alpha^2``
and ``CX: alpha^2`` to the clean longitudinal record, which the F-16 has, and no rate-gyro bias: the
issue's ``bias(r) = -15.4 deg/s`` came from a record that is not reproduced here. That a fit asking for
a rate-gyro bias of that size is refused is ``test_a_rate_gyro_bias_of_15_deg_per_s_is_never_added``
in ``test_diagnosis.py``, which fails without the plausible ranges.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from sid.flight.condition import Condition
from sid.data.convert import ColumnMap, convert
from sid.diagnosis.tracing import diagnose
from sid.diagnosis.effects.aero_terms import STEADY_VARIABLES, eq1_pool
from sid.model.spec import ModelSpec
from sid.flight.sensors import SensorModel
from sid.model.terms import AeroEffect, SensorEffect, parse_effect
from tests.known_truth import LINEAR_LATERAL, LINEAR_LONGITUDINAL, lateral_inputs, longitudinal_inputs, model_spec, multistep

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
HFB320 = Path(os.environ.get("SIDPLAN_HFB320", ""))
"""The real HFB-320 record, where ``SIDPLAN_HFB320`` names it (the project ships no flight data)."""



@pytest.fixture(scope="module")
def f16():
    from sid.truth.jsbsim import JSBSimTruth

    return JSBSimTruth()


def fly(f16, inputs, alpha_deg, seed=1):
    trim = f16.trim(Condition(4572.0, alpha_rad=np.radians(alpha_deg)))
    return f16.fly(inputs, trim, sensors=SensorModel(), seed=seed)


def assert_nothing_false(result):
    """No sensor error on a clean record, every added term of the expansion's form."""
    pool = set(eq1_pool(STEADY_VARIABLES, 3))
    for a in result.added:
        effect = parse_effect(a.effect)
        assert not isinstance(effect, SensorEffect), result.summary()
        assert isinstance(effect, AeroEffect) and (effect.term in pool or effect.term.name == "alphadot_hat"), result.summary()


def test_clean_longitudinal_record_gets_no_rate_gyro_bias(f16):
    result = diagnose(fly(f16, longitudinal_inputs(de=2.0), 5.0), model_spec(LINEAR_LONGITUDINAL))
    assert_nothing_false(result)


def test_clean_lateral_record_gets_no_accelerometer_bias(f16):
    result = diagnose(fly(f16, lateral_inputs(), 5.0), model_spec(LINEAR_LATERAL))
    assert_nothing_false(result)
    assert all(parse_effect(f.effect).channel not in ("ax", "az") or f.likelihood == "flight-path reconstruction"
               for f in result.findings)


def test_lateral_record_at_high_alpha_gets_no_product_of_two_controls(f16):
    result = diagnose(fly(f16, lateral_inputs(), 17.5), model_spec(LINEAR_LATERAL))
    assert_nothing_false(result)


def test_an_alpha_sweep_whose_candidates_depart_still_ends_in_a_diagnosis(f16):
    t = np.arange(0.0, 12.0 + 1e-9, 0.04)
    de = np.interp(t, [0.0, 1.0, 9.0, 12.0], [0.0, 0.0, -np.radians(4.0), -np.radians(4.0)])
    rec = fly(f16, {"t": t, "de": de + multistep(t, [1, 1, 1, 1], 2.0, 1.0, np.radians(1.0))}, 5.0)
    assert np.degrees(np.ptp(rec["alpha"])) > 20.0
    result = diagnose(rec, model_spec(LINEAR_LONGITUDINAL))  # before the guards: "channel 'p' reaches 14.18 ... deg/s"
    assert_nothing_false(result)


def test_lateral_maneuver_with_elevator_finds_the_alpha_dependence_of_the_dihedral(f16):
    # The F-16's Cl(alpha, beta) table: dCl/dbeta goes from -0.14 at 5 deg to -0.25 at 15 deg. Before the
    # pool kept the paper's form, Cl: alpha*beta*de (alpha*beta times the trim elevator) came first;
    # before the terms were screened on the record too, alpha*beta was not even shortlisted.
    result = diagnose(fly(f16, lateral_inputs(de=3.0), 10.0), model_spec(LINEAR_LATERAL))
    assert result.added and result.added[0].effect == "Cl: alpha*beta", result.summary()
    assert result.after.value("Cl: alpha*beta") < 0.0


def test_a_roll_gyro_scale_error_is_named_as_the_gyro_not_the_bank_angle(f16):
    # Output error cannot tell scale(p) from scale(phi); before attitudes lost their scale factor,
    # scale(phi) = -3.9 % was added.
    trim = f16.trim(Condition(4572.0, alpha_rad=np.radians(5.0)))
    rec = f16.fly(lateral_inputs(), trim, sensors=SensorModel(scale={"p": 0.04}), seed=1)
    result = diagnose(rec, model_spec(LINEAR_LATERAL))
    assert result.added and result.added[0].effect == "scale(p)", result.summary()
    assert result.added[0].value == pytest.approx(0.04, rel=0.25)


@pytest.mark.skipif(not HFB320.is_file(), reason="no HFB-320 flight record: set SIDPLAN_HFB320 to its path")
def test_real_hfb320_record_with_its_classical_model_gets_nothing_added():
    rec = convert(HFB320, ColumnMap.read(ROOT / "examples/hfb320-map.toml"))
    spec = ModelSpec.read(ROOT / "examples/models/hfb320-longitudinal.toml")
    result = diagnose(rec, spec)
    # Before the guards: bias(p) and bias(ay), channels this model neither reads nor fits. Before the
    # materiality guard: delay(alpha) = 70.6 ms, significant and confirmed on the blocks, but 3 % of a
    # model error the library does not name; it is listed as a finding.
    assert result.added == (), result.summary()
    for finding in result.findings:
        effect = parse_effect(finding.effect)
        if finding.kind == "compatibility":  # on channels the model does not use
            assert effect.channel in ("p", "r", "beta", "phi", "ay", "da", "dr")
        else:
            assert finding.kind == "immaterial" and "model error" in finding.note
    assert "delay(alpha)" in {f.effect for f in result.findings if f.kind == "immaterial"}, result.summary()
