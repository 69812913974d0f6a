"""A campaign on the table aircraft: its lateral derivatives are known functions of alpha, most of
them polynomials (``tests.known_truth.FIGHTER_LATERAL_DERIVATIVES``), so the global model must
recover them between the flown trims; a point that
cannot be trimmed is reported; ``derivatives`` marks extrapolation; Dask gives what the serial path gives.

The campaign flies the campaign's model (``examples/models/lateral-envelope.toml``, as
``examples/f16-campaign.toml`` and ``benchmarks/campaign.py``'s table campaign do), not the single-trim
one (``models/lateral.toml``, which lacks its ``beta^2*dr`` candidates). Measured (2026-12-21, the
fixture's designs flown with five noise draws, ``benchmarks/campaign_test_models.py``): with the campaign's
model the global model passes :func:`test_the_global_model_recovers_the_known_polynomials_between_the_trims`
in all five; with the single-trim model it misses in four, Cl: rhat at 15.25 deg in three of them
(0.129 to 0.138 against 0.180), Cn: phat in the fourth. The difference is the 14 deg point's Cl: rhat:
18-24 % low in every draw with the single-trim model, within 7 % with the campaign's. Neither takes
away the bias of the 16.5 deg point's own Cl: rhat, the same with either (27-34 % low, 4.2-5.0 of its
bounds, in three draws of five): the curve between the trims passes on the 14 deg point."""
from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

import planner.campaign
from planner.campaign import CampaignConfig, derivatives_at, redraw, refly_point, run_campaign, write_outputs
from planner.cli import app
from reports.document import Figure
from sid.errors import ConfigError
from sid.estimation.trim_values import PARTIAL_VARIABLES
from tests.known_truth import FIGHTER_LATERAL_DERIVATIVES, LONGITUDINAL_MODEL
from tests.planner.conftest import write_experiment

ALPHAS = (4.0, 6.5, 9.0, 11.5, 14.0, 16.5)
UNTRIMMABLE = 80.0  # the table aircraft's trim there needs an elevator far beyond any surface's travel

FIXED = ("CY: beta", "CY: dr", "Cl: rhat", "Cl: dr", "Cn: beta", "Cn: rhat", "Cn: dr")
"""Of the table aircraft's known derivatives (``FIGHTER_LATERAL_DERIVATIVES``), those the model's
terms hold at every point; the others enter where structure determination picks them."""


def campaign_file(path, alphas=(*ALPHAS, UNTRIMMABLE), iterations=2, model="lateral-envelope"):
    write_experiment(path, design=f"rate_hz = 25.0\niterations = {iterations}\nmonte_carlo = 0", model=model)
    path.write_text(path.read_text() + f"[campaign]\nalpha_deg = {list(alphas)}\n")
    return path


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    path = campaign_file(tmp_path_factory.mktemp("campaign") / "campaign.toml")
    return path, run_campaign(CampaignConfig.read(path), workers=0)


REL_TOLERANCE = 0.15
"""The flights' local estimates themselves miss these derivatives by 2-5 of their Cramér-Rao bounds (the
tables' interpolation and the terms the model lacks): between the trims the global model is asked to
lie within 3 of its bounds or, where the local bounds are that optimistic, within 15 % of the truth.
The join itself is held to its bounds on exact polynomials in tests/sid/test_global_model.py."""


def _misses(model, alpha_deg, name, truth):
    """What the global model gives for ``name`` at ``alpha_deg`` where it is neither within 3 of its
    bounds nor within :data:`REL_TOLERANCE` of ``truth`` (None where it is)."""
    value, std = model.at(math.radians(alpha_deg))[name]
    error = abs(value - truth(math.radians(alpha_deg)))
    return None if error <= 3.0 * std or error <= REL_TOLERANCE * abs(truth(math.radians(alpha_deg))) else (value, std)


def test_the_global_model_recovers_the_known_polynomials_between_the_trims(flown):
    model = flown[1].global_model
    for alpha_deg in (5.25, 10.25, 15.25):
        at = model.at(math.radians(alpha_deg))
        assert set(FIXED) <= set(at)
        for name, truth in FIGHTER_LATERAL_DERIVATIVES.items():
            if name in at:
                assert _misses(model, alpha_deg, name, truth) is None, (alpha_deg, name)


def test_the_global_model_finds_cn_beta_s_curve_with_a_band_that_does_not_pass_anything(flown):
    # The band is not so wide that anything passes: 20 % of Cn_beta's change over the span; and its curve is found.
    model = flown[1].global_model
    at = model.at(math.radians(15.25))
    cn_beta = FIGHTER_LATERAL_DERIVATIVES["Cn: beta"]
    assert at["Cn: beta"][1] < 0.2 * abs(cn_beta(math.radians(ALPHAS[-1])) - cn_beta(math.radians(ALPHAS[0])))
    assert sum(model.terms["Cn: beta"].weights[2:]) > 0.9  # the table aircraft's Cn_beta is a quadratic in alpha


def test_a_derivative_left_out_at_a_point_is_estimated_from_its_flight_and_joined(flown):
    path, campaign = flown
    model = CampaignConfig.read(path).experiment.model
    derivatives = {f"{c}: {t}" for c, spec in model.coefficients.items() for t in (*spec.terms, *spec.candidates)
                   if t.degree == 1 and t.factors[0][0] in PARTIAL_VARIABLES}
    estimated, zero = [], []  # the left-out estimates' and the local models' zeros' errors, in bounds
    for point in campaign.identified:
        assert derivatives <= set(point.joined) and not set(point.left_out) & set(point.estimates)
        for name, (value, std) in point.left_out.items():
            if name in FIGHTER_LATERAL_DERIVATIVES:
                truth = FIGHTER_LATERAL_DERIVATIVES[name](point.alpha)
                estimated.append((value - truth) / std), zero.append(truth / std)
    assert len(estimated) >= 5
    # Within the local estimates' own misses (REL_TOLERANCE's 2-5 bounds): the lowest trim's CY: phat
    # is low in every noise draw (benchmarks/campaign.py), here 0.0185 +- 0.0176 against 0.0721 at
    # 4 deg, 3.04 bounds with numpy 2.4.6, scipy 1.17.1 and JSBSim 1.3.3 (under 3 with earlier ones).
    assert max(np.abs(estimated)) < 4.0 and np.sum(np.square(estimated)) < np.sum(np.square(zero))
    for name in {n for p in campaign.identified for n in p.left_out}:
        assert len(campaign.global_model.terms[name].alpha) == len(campaign.identified), name


def test_each_points_value_at_its_trim_is_the_truths_there(flown):
    # the cell slopes divide the values' change by the trims' spacing: the local model's value there
    # carries its polynomial's rounding of the truth (planner.point_model.values_at_trim); the trim's equilibrium
    # is the table aircraft's own coefficient there, within the trim's tolerance
    from sid.model.terms import aero_variables
    from sid.truth import make_truth

    path, campaign = flown
    truth = make_truth(CampaignConfig.read(path).experiment.truth)
    ac = truth.aircraft
    for point in campaign.identified:
        s, c = point.trim.state, point.trim.controls
        true = truth.aero(aero_variables(alpha=s["alpha"], beta=s["beta"], p=s["p"], q=s["q"], r=s["r"], V=s["V"],
                                         de=c["de"], da=c["da"], dr=c["dr"], b=ac.b, cbar=ac.cbar,
                                         reference=truth.aero.reference))
        for coefficient, values in point.at_trim.items():
            k = values.index("value")
            assert values.mean[k] == pytest.approx(float(np.asarray(true[coefficient])), abs=1e-6), \
                (point.alpha_deg, coefficient)
            others = np.delete(values.covariance[k], k)
            assert values.covariance[k, k] > 0.0 and not np.any(others), (point.alpha_deg, coefficient)


def test_the_untrimmable_point_is_reported_not_joined(flown):
    path, campaign = flown
    (bad,) = campaign.reported
    assert bad.alpha_deg == UNTRIMMABLE and bad.status == "untrimmable" and "cannot be trimmed" in bad.reason
    assert [p.alpha_deg for p in campaign.identified] == list(ALPHAS)
    assert campaign.global_model.alpha_range == pytest.approx(tuple(math.radians(a) for a in (ALPHAS[0], ALPHAS[-1])), abs=1e-6)
    payload = campaign.to_json()
    assert payload["not_identified"][0]["alpha_deg"] == UNTRIMMABLE
    assert {p["alpha_deg"]: p["status"] for p in payload["points"]}[UNTRIMMABLE] == "untrimmable"


def test_derivatives_marks_extrapolation(flown, tmp_path):
    _, campaign = flown
    global_path = tmp_path / "global.json"
    global_path.write_text(json.dumps(campaign.global_json()))
    runner = CliRunner()
    inside, outside = tmp_path / "in.json", tmp_path / "out.json"
    for alpha, out in ((10.0, inside), (25.0, outside)):
        result = runner.invoke(app, ["derivatives", str(global_path), "--alpha-deg", str(alpha), "--json", str(out)])
        assert result.exit_code == 0, result.output
    inside, outside = json.loads(inside.read_text()), json.loads(outside.read_text())
    assert inside["extrapolated"] is False and outside["extrapolated"] is True
    assert "extrapolated" in result.output
    beta = inside["coefficients"]["Cn"]["beta"]
    assert beta["extrapolated"] is False
    assert (beta["value"], beta["std"]) == campaign.global_model.at(math.radians(10.0))["Cn: beta"]
    assert all(entry["extrapolated"] for terms in outside["coefficients"].values() for entry in terms.values())


@pytest.mark.slow  # every point is flown and identified twice more
def test_a_redraw_flies_the_same_designs_with_fresh_noise_and_draw_zero_is_the_campaigns_flight(flown):
    # benchmarks/campaign.py scores every family over several noise draws of the same designs
    _, campaign = flown
    again = redraw(campaign, 0, workers=0)
    assert json.dumps(again.global_json()) == json.dumps(campaign.global_json())
    fresh = redraw(campaign, 1, workers=0)
    assert [p.maneuver for p in fresh.points] == [p.maneuver for p in campaign.points]
    assert [p.status for p in fresh.points] == [p.status for p in campaign.points]
    assert fresh.reported == campaign.reported  # the untrimmable point, as it was: nothing to fly
    for old, new in zip(campaign.identified, fresh.identified):
        shared = set(old.estimates) & set(new.estimates)
        assert shared and all(old.estimates[n] != new.estimates[n] for n in shared), old.alpha_deg


@pytest.mark.slow  # a cluster of two processes starts
def test_the_dask_path_gives_the_serial_global_model(tmp_path):
    # a campaign of its own, smaller than the fixture's: only the two paths' agreement is asked here
    path = campaign_file(tmp_path / "campaign.toml", alphas=(ALPHAS[0], ALPHAS[2], ALPHAS[4], UNTRIMMABLE), iterations=1)
    serial = run_campaign(CampaignConfig.read(path), workers=0)
    parallel = run_campaign(CampaignConfig.read(path), workers=2)
    assert parallel.workers == 2
    assert json.dumps(parallel.global_json()) == json.dumps(serial.global_json())
    assert [p.status for p in parallel.points] == [p.status for p in serial.points]


def test_the_command_writes_every_output_and_names_the_reported_point(flown, tmp_path, monkeypatch):
    path, campaign = flown
    monkeypatch.setattr("planner.campaign.run_campaign", lambda *args, **kwargs: campaign)  # flown once, by the fixture
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["campaign", str(path), "--out", str(out), "--report", "html"])
    assert result.exit_code == 0, result.output
    assert {p.name for p in out.iterdir()} == {"campaign.json", "global.json", "report.json", "report.html"}
    assert "untrimmable" in result.output and "not identified" in result.output
    html = (out / "report.html").read_text()
    assert "Cn: beta" in html and "80.0" in html
    assert json.loads((out / "campaign.json").read_text()) == json.loads(json.dumps(campaign.to_json()))
    again = derivatives_at(json.loads((out / "global.json").read_text()), 9.0)
    assert again["extrapolated"] is False and np.isfinite(again["coefficients"]["Cn"]["beta"]["std"])


@pytest.mark.slow  # the PDF draws a chart per parameter
def test_the_outputs_by_default_include_the_pdf(flown, tmp_path):
    write_outputs(flown[1], tmp_path)
    assert (tmp_path / "report.pdf").read_bytes().startswith(b"%PDF")
    assert {"campaign.json", "global.json", "report.html"} <= {p.name for p in tmp_path.iterdir()}


def test_a_point_that_cannot_be_flown_within_its_limits_is_reported_and_nothing_is_joined(tmp_path):
    # A sideslip limit of 0.1 deg: the baseline doublets overshoot it tenfold, and no design is left to try.
    path = campaign_file(tmp_path / "tight.toml", alphas=(8.0,))
    path.write_text(path.read_text().replace("beta = 0.12", "beta = 0.002").replace("iterations = 2", "iterations = 1"))
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["campaign", str(path), "--out", str(out), "--workers", "0", "--report", ""])
    assert result.exit_code == 1
    assert "alpha   8.0 deg: outside limits: no design stayed within the excursion limits" in result.output
    said = " ".join(result.output.split())
    assert "overshoots beta" in said and "no point of the campaign was identified" in said
    assert not out.exists()


def test_the_report_draws_the_probe_beside_the_global_model(flown):
    from planner.reporting.campaign import PROBED, campaign_report

    _, campaign = flown
    probe = {"Cn": {**dict.fromkeys(PROBED, 0.0), "beta": 0.09}}
    probed = dataclasses.replace(campaign, points=tuple(dataclasses.replace(p, probe=probe) if p.status == "identified" else p
                                                          for p in campaign.points))
    panels = {panel.title: panel for section in campaign_report(probed).sections for block in section.blocks
              if isinstance(block, Figure) for panel in block.chart.panels}
    beside = [s for s in panels["Cn: beta"].series if s.label == "truth (JSBSim probe)"]
    assert len(beside) == 1 and beside[0].y == (0.09,) * len(ALPHAS)
    assert not any(s.label == "truth (JSBSim probe)" for s in panels["Cl: rhat"].series)  # the probe has no Cl
    for name, panel in panels.items():  # each curve spans its own parameter's points, never beyond
        (curve,) = [s for s in panel.series if s.kind == "line" and s.label.startswith("global model")]
        low, high = (math.degrees(a) for a in campaign.global_model.terms[name].alpha_range)
        assert (curve.x[0], curve.x[-1]) == pytest.approx((low, high))
    # one that stops short: a term of higher degree, kept at a few trims (a derivative is estimated at every point)
    assert any(f.alpha_range != campaign.global_model.alpha_range for f in campaign.global_model.terms.values())
    assert not any(s.label == "truth (JSBSim probe)" for p in campaign_report(campaign).sections for b in p.blocks
                   if isinstance(b, Figure) for panel in b.chart.panels for s in panel.series)


def test_a_campaign_file_without_trims_is_refused_by_name(tmp_path):
    path = campaign_file(tmp_path / "c.toml")
    path.write_text(path.read_text().replace("alpha_deg = [", "alpha_deg = [4.0, "))
    with pytest.raises(ConfigError, match="twice"):
        CampaignConfig.read(path)
    path.write_text(path.read_text().split("[campaign]")[0])
    with pytest.raises(ConfigError, match=r"c.toml: the \[campaign\] table"):
        CampaignConfig.read(path)


def test_a_campaign_files_records_must_be_a_whole_number_of_at_least_one(tmp_path):
    path = campaign_file(tmp_path / "c.toml")
    assert CampaignConfig.read(path).records == 1
    for bad in ("0", "2.5", "true", '"3"'):
        path.write_text(campaign_file(path).read_text() + f"records = {bad}\n")
        with pytest.raises(ConfigError, match=r"c.toml: \[campaign\] records must be a whole number of at least 1"):
            CampaignConfig.read(path)
    path.write_text(campaign_file(path).read_text() + "records = 3\n")
    assert CampaignConfig.read(path).records == 3


def test_a_campaign_files_join_is_average_or_select(tmp_path):
    path = campaign_file(tmp_path / "c.toml")
    assert CampaignConfig.read(path).join == "average"
    path.write_text(campaign_file(path).read_text() + 'join = "select"\n')
    assert CampaignConfig.read(path).join == "select"
    path.write_text(campaign_file(path).read_text() + 'join = "spline"\n')
    with pytest.raises(ConfigError, match=r"c.toml: \[campaign\] join must be one of average, select .*got 'spline'"):
        CampaignConfig.read(path)


def test_a_point_flown_as_two_records_flies_the_same_maneuver_with_other_noise_and_fits_both(flown, monkeypatch):
    # The structure benchmark's lesson: the same maneuver flown again from the trim, fitted together,
    # tightens every bound without the longer record's divergence on an unstable trim.
    path, campaign = flown
    config = dataclasses.replace(campaign.config, records=2)
    one = next(p for p in campaign.identified if p.alpha_deg == ALPHAS[2])
    flights = []
    real_fly = planner.campaign.fly

    def spy(*args, **kwargs):
        flights.append(real_fly(*args, **kwargs))
        return flights[-1]

    monkeypatch.setattr(planner.campaign, "fly", spy)
    two = refly_point(config, one, 0)
    assert two.status == "identified" and two.records == 2 and one.records == 1
    assert two.to_json()["records"] == 2
    (first, _), (second, _) = flights
    np.testing.assert_array_equal(first["de"] - first["de"][0], second["de"] - second["de"][0])  # one maneuver
    assert not np.allclose(first["q"], second["q"])  # each record its own noise draw
    shared = sorted(set(one.estimates) & set(two.estimates))
    assert len(shared) >= 5
    ratios = [two.estimates[n][1] / one.estimates[n][1] for n in shared]
    # Two records halve the information's inverse: bounds near 1/sqrt(2) of one record's (the first
    # record is the one-record point's own flight). The coloured bounds also follow each fit's
    # residuals, so one of them may not shrink.
    assert np.median(ratios) < 0.85 and np.mean(np.array(ratios) < 1.0) >= 0.75, dict(zip(shared, ratios))


def test_a_left_out_derivatives_partial_at_the_trim_is_its_freed_fits_own():
    # Freed beside the kept CX: abs_de, CX: de is the freed fit's de given the freed fit's abs_de:
    # the partial at the trim (elevator below zero, abs_de = -de) is their difference in that fit,
    # not the freed de added to the local model's abs_de (planner.point_model.values_at_trim).
    from types import SimpleNamespace

    from planner.point_model import values_at_trim
    from sid.flight.condition import Condition
    from sid.model.reference import Reference
    from sid.model.terms import AeroEffect, parse_term
    from sid.truth import make_truth

    truth = make_truth("table")
    trim = truth.trim(Condition(3000.0, alpha_rad=math.radians(8.0)))
    assert trim.controls["de"] < 0.0

    def estimate(terms, values, std, correlation):
        parameters = tuple(AeroEffect("CX", parse_term(t)) for t in terms)
        return SimpleNamespace(n_aero=len(terms), values=np.array(values), crb_coloured=np.array(std),
                               information=SimpleNamespace(correlation=np.array(correlation)),
                               spec=SimpleNamespace(parameters=parameters), reference=Reference(trim.state["alpha"], 0.0, trim.state["V"]))

    local = estimate(("1", "alpha", "abs_de"), (-0.08, 0.6, -0.037), (0.003, 0.017, 0.016), np.eye(3))
    rho = 0.956
    freed = estimate(("1", "alpha", "abs_de", "de"), (-0.075, 0.6, -0.141, -0.082), (0.004, 0.019, 0.061, 0.057),
                     [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, rho], [0, 0, rho, 1]])
    out = values_at_trim(local, trim, {AeroEffect("CX", parse_term("de")): (-0.082, 0.057)}, truth.aircraft, freed)["CX"]
    k = out.index("d/de")
    assert out.mean[k] == pytest.approx(-0.082 + 0.141)
    assert out.covariance[k, k] == pytest.approx(0.057**2 + 0.061**2 - 2 * rho * 0.057 * 0.061)
    assert not np.any(np.delete(out.covariance[k], k))


HELD_MODEL = LONGITUDINAL_MODEL.replace('terms = ["alpha", "alpha^2", "de"]',
                                        'terms = ["alpha"]\ncandidates = ["qhat", "de", "abs_de", "alpha^2"]')
"""The truth's longitudinal model with CX's terms but alpha left to its candidates, beside abs_de."""


def test_a_left_out_control_derivative_is_freed_beside_what_makes_its_slope_at_the_trim():
    # The known truth's CX bends in alpha (alpha^2) and its elevator slope changes at zero
    # deflection (abs_de); the elevator crosses zero from a trim at -1.7 deg and, as under the pitch
    # hold, follows alpha and q besides its 3-2-1-1. The structure left out every CX term but alpha:
    # freed beside only the derivatives, CX: de came out +0.09 +- 0.07 against the trim side's -0.17,
    # near the far side's +0.13 (planner.point_model.BESIDE_A_PARTIAL).
    from planner.point_model import freed_derivatives, values_at_trim
    from planner.evaluate import FIT_ITERATIONS
    from sid.estimation.output_error import OutputError
    from sid.flight.condition import Condition
    from sid.flight.sensors import SensorModel
    from sid.model.terms import parse_effect
    from sid.truth.polynomial import PolynomialTruth
    from sid.truth.tables import FIGHTER
    from tests.known_truth import VALUES, longitudinal_inputs, model_spec, truth_spec

    extra = {"CX: abs_de": 0.15, "CX: qhat": 2.0}
    spec = truth_spec()
    for name in extra:
        spec = spec.with_effect(parse_effect(name))
    truth = PolynomialTruth(spec, VALUES | extra, FIGHTER)
    trim = truth.trim(Condition(4572.0, alpha_rad=math.radians(4.0)))
    assert trim.controls["de"] < 0.0
    inputs = longitudinal_inputs(2.0)
    free = truth.fly(inputs, trim)  # the hold's feedback, taken from the same maneuver flown open loop
    held = dict(inputs, de=inputs["de"] + 0.5 * (free["alpha"] - trim.state["alpha"]) + 0.3 * free["q"])
    record = truth.fly(held, trim, sensors=SensorModel(), seed=3)
    assert np.any(record["de"] > 0.0) and np.any(record["de"] < 0.0)
    model = model_spec(HELD_MODEL)
    estimate = OutputError(model, max_iter=FIT_ITERATIONS).fit(record, {n: VALUES.get(n, 0.0) for n in model.parameter_names}).result_
    left_out, freed = freed_derivatives([record], model, estimate)
    assert {e.name for e in left_out} == {"CX: qhat", "CX: de"}  # abs_de is carried, not joined
    cx = values_at_trim(estimate, trim, left_out, FIGHTER, freed)["CX"]
    k = cx.index("d/de")
    slope, std = cx.mean[k], math.sqrt(cx.covariance[k, k])
    true = VALUES["CX: de"] - extra["CX: abs_de"]  # the slope on the trim's side of zero
    assert abs(slope - true) <= 3.0 * std and abs(slope - true) <= 0.2 * abs(true), (slope, std, true)


def test_a_trim_on_its_flights_edge_joins_the_slope_in_alpha_where_the_flight_measured_it():
    # A known CX, slope 0.3 through the flight but for a kink near its lowest alpha, flown all but
    # 1 % below the trim (JSBSim's F-16 at 30 deg). Fitted on 1, alpha and alpha^4 about the flight's
    # mean, the quartic takes up the kink and its lever at the trim, 2 deg above the mean, doubled
    # the slope there (planner.point_model.values_at_trim).
    from planner.point_model import values_at_trim
    from sid.flight.condition import Condition
    from sid.truth import make_truth

    truth = make_truth("table")
    trim = truth.trim(Condition(3000.0, alpha_rad=math.radians(10.0)))
    at = trim.state["alpha"]
    t = np.linspace(0.0, 10.0, 251)
    alpha = np.minimum(at - math.radians(2.6) * (1.0 - np.cos(2.0 * np.pi * t / 2.5)) * (0.6 + 0.4 * np.sin(t)), at - 1e-4)
    alpha[::100] = at + math.radians(0.1)
    slope = 0.3
    cx = -0.05 + slope * alpha + 1.5 * np.maximum(0.0, at - math.radians(4.0) - alpha)
    cx += np.random.default_rng(0).normal(0.0, 1e-3, len(t))
    lever, edge = _edge_slopes(truth, trim, alpha, cx, reference=float(np.mean(alpha)))
    k = lever.index("d/alpha")
    assert lever.mean[k] > 1.5 * slope  # what the polynomial says beyond its data
    found, bound = edge.mean[k], math.sqrt(edge.covariance[k, k])
    assert abs(found - slope) <= max(3.0 * bound, 0.1 * slope), (found, bound)
    assert not np.any(np.delete(edge.covariance[k], k))
    # A reference the model file fixes beyond the flight (2 deg above the trim) is no place to take it either.
    edge = _edge_slopes(truth, trim, alpha, cx, reference=at + math.radians(2.0))[1]
    assert abs(edge.mean[k] - slope) <= max(3.0 * math.sqrt(edge.covariance[k, k]), 0.1 * slope), edge.mean[k]
    spanned = values_at_trim(_local_fit(trim, alpha, cx, float(np.mean(alpha))), trim, {}, truth.aircraft,
                             alpha_flown=np.concatenate([alpha, 2.0 * at - alpha]))["CX"]
    assert spanned.mean[k] == pytest.approx(lever.mean[k])  # a flight on both sides: the trim's own slope


def _local_fit(trim, alpha, cx, reference):
    """A local CX model on ``1, alpha, alpha^4`` about ``reference`` (rad), least squares on ``cx``, with the
    fields of an estimate that :func:`planner.point_model.values_at_trim` reads."""
    from types import SimpleNamespace

    from sid.model.reference import Reference
    from sid.model.terms import AeroEffect, parse_term

    X = np.column_stack([np.ones_like(alpha), alpha, (alpha - reference) ** 4])
    theta = np.linalg.lstsq(X, cx, rcond=None)[0]
    covariance = np.linalg.inv(X.T @ X) * np.var(cx - X @ theta)
    std = np.sqrt(np.diag(covariance))
    return SimpleNamespace(n_aero=3, values=theta, crb_coloured=std,
                           information=SimpleNamespace(correlation=covariance / np.outer(std, std)),
                           spec=SimpleNamespace(parameters=tuple(AeroEffect("CX", parse_term(n)) for n in ("1", "alpha", "alpha^4"))),
                           reference=Reference(reference, 0.0, trim.state["V"]))


def _edge_slopes(truth, trim, alpha, cx, reference):
    """CX's values at ``trim`` from :func:`_local_fit`: without the flight's alpha, and with it."""
    from planner.point_model import values_at_trim

    local = _local_fit(trim, alpha, cx, reference)
    return values_at_trim(local, trim, {}, truth.aircraft)["CX"], values_at_trim(local, trim, {}, truth.aircraft, alpha_flown=alpha)["CX"]
