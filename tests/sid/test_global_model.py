"""The global model: local estimates whose truth is a known polynomial in alpha, joined by weighted
least squares with the order chosen by the partial F-ratio."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sid.errors import ModelError
from sid.estimation.global_model import GlobalModel, fit_global, fit_term
from sid.estimation.trim_values import PARTIAL_VARIABLES, TrimValues, trim_values
from sid.model.terms import AeroEffect, parse_term

ALPHA = np.radians(np.arange(5.0, 31.0, 2.5))  # 11 trims, rad


def truth(alpha):
    """A quadratic in alpha, like Cn_beta falling through zero at high alpha (per rad)."""
    return 0.20 - 0.9 * (alpha - 0.2) - 2.5 * (alpha - 0.2) ** 2


def _points(seed: int, std):
    rng = np.random.default_rng(seed)
    return truth(ALPHA) + std * rng.standard_normal(ALPHA.size)


def test_a_known_quadratic_is_recovered_within_its_band_and_its_order_chosen():
    std = np.linspace(0.004, 0.012, ALPHA.size)  # bounds that grow with alpha, as at high alpha
    grid = np.linspace(ALPHA[0], ALPHA[-1], 41)
    orders, worst = [], []
    for seed in range(40):
        fit = fit_term("Cn: beta", ALPHA, _points(seed, std), std, join="select")
        orders.append(fit.order)
        value, band = fit.evaluate(grid)
        worst.append(np.max(np.abs(value - truth(grid)) / band))
    # 95 % entry test: the quadratic enters (its F is huge) and a cubic rarely does.
    assert orders.count(2) >= 34, orders
    # The band is a standard deviation: the truth lies within 3 of it along the whole span in nearly every draw.
    assert np.mean(np.array(worst) < 3.0) >= 0.9, np.round(worst, 2)


def test_the_weights_are_the_bounds():
    # Two points far off the line but with huge bounds barely move the fit; with equal bounds they would.
    std = np.full(ALPHA.size, 0.001)
    value = truth(ALPHA)
    value[[2, 7]] += 0.5
    std[[2, 7]] = 50.0
    fit = fit_term("Cl: beta", ALPHA, value, std, max_order=2, join="select")
    assert np.max(np.abs(fit.evaluate(ALPHA)[0] - truth(ALPHA))) < 1e-3
    equal = fit_term("Cl: beta", ALPHA, value, np.full(ALPHA.size, 0.001), max_order=2, join="select")
    assert np.max(np.abs(equal.evaluate(ALPHA)[0] - truth(ALPHA))) > 0.05


def test_scatter_beyond_the_bounds_widens_the_band():
    std = np.full(ALPHA.size, 0.001)
    scattered = truth(ALPHA) + 0.02 * np.random.default_rng(1).standard_normal(ALPHA.size)  # 20 x the bounds
    fit = fit_term("Cm: alpha", ALPHA, scattered, std, max_order=2, join="select")
    assert 0.012 < fit.scatter < 0.03  # the scatter drawn, beyond bounds 20 times smaller
    assert fit.evaluate(np.array([0.3]))[1][0] > 5 * 0.001 / math.sqrt(ALPHA.size)
    within = fit_term("Cm: alpha", ALPHA, truth(ALPHA) + 0.5 * std * np.random.default_rng(1).standard_normal(ALPHA.size),
                      std, max_order=2, join="select")
    assert within.scatter == 0.0


def test_a_curve_is_found_where_the_bounds_are_optimistic_and_uneven():
    # Cn_beta of a lateral campaign on JSBSim's F-16 (benchmarks/campaign.py): flat, then falling, with
    # bounds many times smaller than the estimates' errors and smallest where the curve is flat. Weighted
    # by the bounds alone the order test kept a constant, 0.22 where the truth is 0.08.
    alpha = np.radians(np.arange(5.0, 31.0, 5.0))
    value = [0.2242, 0.2281, 0.2193, 0.1641, 0.1071, 0.0554]
    std = [0.00051, 0.00034, 0.0015, 0.0027, 0.003, 0.0053]
    probe = {7.5: 0.2265, 12.5: 0.2212, 17.5: 0.1876, 22.5: 0.1255, 27.5: 0.0755}  # JSBSim's own derivatives there
    fit = fit_term("Cn: beta", alpha, value, std, join="select")
    assert fit.order >= 1 and fit.scatter > 0.003
    for alpha_deg, truth_there in probe.items():
        at, band = (float(v[0]) for v in fit.evaluate(math.radians(alpha_deg)))
        assert abs(at - truth_there) < max(3 * band, 0.2 * truth_there), (alpha_deg, at, band)


def test_a_constant_truth_keeps_order_zero_and_the_weighted_mean():
    std = np.full(ALPHA.size, 0.01)
    exact = fit_term("CY: beta", ALPHA, np.full(ALPHA.size, -0.3), std, join="select")
    assert exact.order == 0 and exact.evaluate(np.array([0.1]))[0][0] == pytest.approx(-0.3, abs=1e-12)
    rng = np.random.default_rng(5)
    orders = [fit_term("CY: beta", ALPHA, -0.3 + std * rng.standard_normal(ALPHA.size), std, join="select").order for _ in range(40)]
    assert orders.count(0) >= 34, orders  # a false entry at the 95 % test about one time in twenty


def test_bounds_that_understate_the_errors_do_not_let_a_constant_gain_a_power_of_alpha():
    # Cramér-Rao bounds of flight data are optimistic by factors of several: the order test's bar is
    # the F of the residuals (the scatter beyond the bounds estimated), not the chi-square the bounds
    # would give were they right, under which a constant gained a slope in over 30 % of these draws.
    alpha = np.radians(np.arange(5.0, 31.0, 5.0))
    std = np.array([0.057, 0.017, 0.014, 0.024, 0.030, 0.023])  # the F-16 campaign's CX_de
    rng = np.random.default_rng(11)
    for factor in (3.0, 10.0):
        orders = [fit_term("CX: de", alpha, 0.02 + factor * std * rng.standard_normal(alpha.size), std, join="select").order for _ in range(200)]
        assert np.mean(np.array(orders) > 0) <= 0.10, (factor, np.bincount(orders))  # the test's level is 5 %


def test_the_probes_cx_de_slope_is_found_from_its_own_values_at_the_campaigns_bounds():
    # JSBSim's F-16 CX_de (the probe's at the longitudinal campaign's trims) falls from 0.080 at 5 deg
    # to -0.036 at 30; the campaign's points bound it by 0.015-0.037 (benchmarks/campaign.py, the mean
    # over three noise draws). With the truth's values at those bounds the slope's partial F is 23
    # against its bar of 13.6: the order test can show the slope, and a campaign whose
    # curve stays a constant lost it to its points' errors (the module docstring), not to the test.
    alpha = np.radians(np.arange(5.0, 31.0, 5.0))
    probe = np.array([0.0800, 0.0736, 0.0480, 0.0035, -0.0318, -0.0362])
    std = np.array([0.0368, 0.0186, 0.0151, 0.0237, 0.0297, 0.0208])
    fit = fit_term("CX: de", alpha, probe, std, join="select")
    slope = fit.steps[0]
    assert (slope.lower, slope.order) == (0, 1) and slope.entered, fit.steps
    assert fit.order == 1, fit.steps
    at, band = (float(v[0]) for v in fit.evaluate(math.radians(27.5)))
    assert abs(at - -0.0339) < 3.0 * band, (at, band)  # the probe's at 27.5 deg


def test_points_that_agree_better_than_their_bounds_get_no_power_of_alpha_and_the_bounds_band():
    # On a line exactly, rising by one bound over the span: no scatter is left, and the bounds cannot
    # tell the slope from a constant. Divided by the residual mean square (zero here) the slope's partial
    # F was infinite; on JSBSim's F-16 CY_da, whose line left a third of the bounds' mean square, 21 for 6.4.
    std = np.full(ALPHA.size, 0.004)
    value = -0.0226 + 0.5 * std * np.linspace(-1.0, 1.0, ALPHA.size)
    fit = fit_term("CY: da", ALPHA, value, std, join="select")
    assert fit.scatter == 0.0
    assert fit.order == 0, fit.steps
    at, band = fit.evaluate(ALPHA)
    assert np.allclose(at, np.mean(value), rtol=0.0, atol=1e-12)  # the weighted mean of equal bounds
    assert np.allclose(band, 0.004 / math.sqrt(ALPHA.size), rtol=1e-9)  # the bounds' band, no narrower
    # Residuals within their bounds are chance: the order test's partial F is the chi-square it gains.
    slope = fit.steps[0]
    assert slope.order == 1 and slope.partial_f == pytest.approx(np.sum(((value - np.mean(value)) / std) ** 2), rel=1e-9)


def test_the_global_model_joins_each_parameter_on_its_points_and_round_trips_json():
    std = 0.005
    estimates = [(a, {"Cn: beta": (float(truth(a)), std), **({"Cn: alpha*beta": (1.0, 0.1)} if a > 0.3 else {})})
                 for a in ALPHA]
    model = fit_global(estimates, join="select")
    assert len(model.terms["Cn: beta"].alpha) == ALPHA.size
    assert len(model.terms["Cn: alpha*beta"].alpha) == int(np.sum(ALPHA > 0.3))
    assert model.alpha_range == (ALPHA[0], ALPHA[-1])
    assert not model.extrapolated(0.3) and model.extrapolated(ALPHA[-1] + 0.01)
    assert model.terms["Cn: alpha*beta"].extrapolated(0.2)
    again = GlobalModel.from_json(model.to_json())
    assert again.at(0.25) == model.at(0.25)


def test_bad_local_estimates_are_refused_by_name():
    with pytest.raises(ModelError, match="Cl: beta"):
        fit_term("Cl: beta", [0.1, 0.2], [1.0, 2.0], [0.1, 0.0])
    with pytest.raises(ModelError, match="at least one identified point"):
        fit_global([])


def test_the_values_at_the_trim_include_the_cross_terms_and_their_covariance():
    names = ["Cm: 1", "Cm: alpha", "Cm: de", "Cm: alpha*de", "Cm: alpha^2", "CZ: 1", "CZ: alpha"]
    parameters = [AeroEffect(n.split(": ")[0], parse_term(n.split(": ")[1])) for n in names]
    theta = np.array([0.02, -0.3, -0.55, 0.8, 2.0, -0.1, -3.6])
    std = np.array([0.01, 0.02, 0.03, 0.1, 0.5, 0.01, 0.05])
    alpha, alpha_ref, de = 0.30, 0.28, -0.04
    variables = {v: 0.0 for v in PARTIAL_VARIABLES} | {"alpha": alpha, "de": de, "alpha_ref": alpha_ref, "beta_ref": 0.0}
    at = trim_values(parameters, theta, np.diag(std**2), variables)["Cm"]
    mean = dict(zip(at.names, at.mean))
    assert mean["value"] == pytest.approx(0.02 - 0.3 * alpha - 0.55 * de + 0.8 * (alpha - alpha_ref) * de + 2.0 * (alpha - alpha_ref) ** 2)
    assert mean["d/alpha"] == pytest.approx(-0.3 + 0.8 * de + 4.0 * (alpha - alpha_ref))
    assert mean["d/de"] == pytest.approx(-0.55 + 0.8 * (alpha - alpha_ref))
    assert mean["d/qhat"] == 0.0
    # The value's variance: each parameter's times its term's value at the trim, squared (independent here).
    rows = np.array([1.0, alpha, de, (alpha - alpha_ref) * de, (alpha - alpha_ref) ** 2])
    assert at.covariance[0, 0] == pytest.approx(np.sum((rows * std[:5]) ** 2))
    assert at.variables["de"] == de


# A table-like truth: Cm = f(alpha) + g(alpha) * de, f piecewise linear with breakpoints at the trims
# (its slope changes sign from cell to cell, like JSBSim's F-16's), g linear, so dCm/dalpha at a
# trim is f' + 0.3 de there; every trim has Cm = 0 by its elevator.
KNOTS = np.radians(np.arange(5.0, 31.0, 5.0))
CELL_SLOPES = np.array([-0.09, 0.11, -0.16, -0.15, 0.10])


def _f(alpha):
    return 0.02 + np.interp(alpha, KNOTS, np.concatenate([[0.0], np.cumsum(CELL_SLOPES * np.diff(KNOTS))]))


def _g(alpha):
    return -0.55 + 0.3 * (alpha - 0.3)


def _trim_de(alpha):
    return -_f(alpha) / _g(alpha)


def _table_points(seed: int):
    """Local estimates at the breakpoints: values and elevator derivatives near their bounds, the
    alpha derivative the mean of the two cells' (one at the ends) off by 0.05 of structure error."""
    rng = np.random.default_rng(seed)
    estimates, at_trim = [], []
    for k, alpha in enumerate(KNOTS):
        de = _trim_de(alpha)
        slope = np.mean(CELL_SLOPES[max(k - 1, 0): k + 1]) + 0.3 * de + 0.05 * rng.standard_normal()
        std = {"value": 2e-4, "d/alpha": 0.005, "d/de": 0.003}
        mean = {"value": 2e-4 * rng.standard_normal(), "d/alpha": slope, "d/de": _g(alpha) + 0.003 * rng.standard_normal()}
        names = ("value", *(f"d/{v}" for v in PARTIAL_VARIABLES))
        at_trim.append({"Cm": TrimValues(names, np.array([mean.get(n, 0.0) for n in names]),
                                         np.diag([std.get(n, 1e-3) ** 2 for n in names]),
                                         {v: 0.0 for v in PARTIAL_VARIABLES} | {"alpha": alpha, "de": de})})
        estimates.append((alpha, {"Cm: alpha": (slope, std["d/alpha"]), "Cm: de": (mean["d/de"], std["d/de"])}))
    return estimates, at_trim


def test_a_table_like_truth_is_followed_between_the_trims_from_the_values_there():
    middles = 0.5 * (KNOTS[1:] + KNOTS[:-1])
    truth = CELL_SLOPES + 0.3 * _trim_de(middles)
    for seed in range(6):
        estimates, at_trim = _table_points(seed)
        fit = fit_global(estimates, at_trim, join="select").terms["Cm: alpha"]
        value, band = fit.evaluate(middles)
        assert np.all(np.abs(value - truth) < 0.1 * np.abs(truth)), (seed, np.round(value, 3), np.round(truth, 3))
        assert len(fit.knots) >= 3 and len(fit.cells) == len(middles)
        assert fit.cell_scatter < fit.scatter  # the points' structure error is theirs
    # The local derivatives alone cannot follow it: the same points without their values.
    alone = fit_global(estimates, join="select").terms["Cm: alpha"].evaluate(middles)[0]
    assert np.max(np.abs(alone - truth) / np.abs(truth)) > 0.5


@pytest.mark.slow  # forty campaigns' joins, each with its likelihood searches
def test_a_smooth_truth_gains_no_steps_from_the_values():
    # dC/dalpha = 0.2 - 2 (alpha - 0.3) exactly, C = 0.2 alpha - (alpha - 0.3)^2; data within their bounds.
    def value(a):
        return 0.2 * a - (a - 0.3) ** 2

    def slope(a):
        return 0.2 - 2.0 * (a - 0.3)

    middles = 0.5 * (KNOTS[1:] + KNOTS[:-1])
    kinked, within = 0, 0
    for seed in range(40):
        rng = np.random.default_rng(100 + seed)
        estimates, at_trim = [], []
        for alpha in KNOTS:
            s = slope(alpha) + 0.01 * rng.standard_normal()
            names = ("value", *(f"d/{v}" for v in PARTIAL_VARIABLES))
            mean = np.array([value(alpha) + 5e-4 * rng.standard_normal(), s] + [0.0] * (len(names) - 2))
            at_trim.append({"CZ": TrimValues(names, mean, np.diag([5e-4**2, 0.01**2] + [1e-6] * (len(names) - 2)),
                                             {v: 0.0 for v in PARTIAL_VARIABLES} | {"alpha": alpha})})
            estimates.append((alpha, {"CZ: alpha": (s, 0.01)}))
        fit = fit_global(estimates, at_trim, join="select").terms["CZ: alpha"]
        kinked += bool(fit.knots)
        got, band = fit.evaluate(middles)
        within += bool(np.all(np.abs(got - slope(middles)) < 3 * band))
    assert kinked <= 6, kinked  # a step kept about one time in twenty at the 95 % tests
    assert within >= 34, within


def test_a_global_model_with_steps_round_trips_json():
    estimates, at_trim = _table_points(0)
    model = fit_global(estimates, at_trim, join="select")
    again = GlobalModel.from_json(model.to_json())
    assert again.terms["Cm: alpha"].knots == model.terms["Cm: alpha"].knots
    assert again.at(0.2) == model.at(0.2)


def test_a_derivative_at_the_trim_takes_the_absolute_deflections_slope_on_the_trims_side():
    names = ["CX: 1", "CX: de", "CX: abs_de", "CX: alpha*abs_de"]
    parameters = [AeroEffect(n.split(": ")[0], parse_term(n.split(": ")[1])) for n in names]
    theta = np.array([-0.03, -0.0075, -0.0875, 0.2])
    alpha, alpha_ref = 0.10, 0.08
    for de in (-0.025, 0.03):
        variables = ({v: 0.0 for v in PARTIAL_VARIABLES} | {"alpha": alpha, "de": de, "alpha_ref": alpha_ref, "beta_ref": 0.0}
                     | {"abs_de": abs(de), "abs_da": 0.0, "abs_dr": 0.0})
        mean = dict(zip(*(lambda t: (t.names, t.mean))(trim_values(parameters, theta, np.diag(np.full(4, 1e-6)), variables)["CX"])))
        side = math.copysign(1.0, de)
        assert mean["d/de"] == pytest.approx(-0.0075 + side * (-0.0875 + 0.2 * (alpha - alpha_ref)))
        assert mean["d/alpha"] == pytest.approx(0.2 * abs(de))
        assert mean["value"] == pytest.approx(-0.03 - 0.0075 * de - 0.0875 * abs(de) + 0.2 * (alpha - alpha_ref) * abs(de))


# A table's axial force: its alpha slope jumps at every 5 deg row (0.41, 0.72, 0.41, 0.06, 0.27 per
# rad, JSBSim's F-16 CX_alpha near its trims), the local derivatives at the rows average the cells
# either side with a structure error of 0.08, the values at the trims are good to 0.0015.
CX_SLOPES = np.array([0.41, 0.72, 0.41, 0.06, 0.27])


def _cx_points(seed: int):
    rng = np.random.default_rng(seed)
    names = ("value", *(f"d/{v}" for v in PARTIAL_VARIABLES))
    values = np.concatenate([[0.0], np.cumsum(CX_SLOPES * np.diff(KNOTS))])
    estimates, at_trim = [], []
    for k, alpha in enumerate(KNOTS):
        slope = np.mean(CX_SLOPES[max(k - 1, 0): k + 1]) + 0.08 * rng.standard_normal()
        mean = np.array([values[k] + 0.0015 * rng.standard_normal(), slope] + [0.0] * (len(names) - 2))
        at_trim.append({"CX": TrimValues(names, mean, np.diag([0.0015**2, 0.015**2] + [1e-6] * (len(names) - 2)),
                                         {v: 0.0 for v in PARTIAL_VARIABLES} | {"alpha": alpha})})
        estimates.append((alpha, {"CX: alpha": (slope, 0.015)}))
    return estimates, at_trim


def test_a_weak_step_between_strong_ones_is_kept_by_its_own_test():
    # Removing the weakest step tests one step: with Sidak's bar over the steps left (the bar for
    # the best of them) 9 of these 20 campaigns followed every cell within 20 % or 3 bands, 13 now.
    middles = 0.5 * (KNOTS[1:] + KNOTS[:-1])
    followed = 0
    for seed in range(20):
        value, band = fit_global(*_cx_points(seed), join="select").terms["CX: alpha"].evaluate(middles)
        error = np.abs(value - CX_SLOPES)
        followed += bool(np.all((error <= 0.2 * CX_SLOPES) | (error <= 3.0 * band)))
    assert followed >= 12, followed


def test_the_order_tests_hold_their_level_where_the_scatter_beyond_the_bounds_dominates():
    # The tests' least favourable case for a scatter common to the points (the module docstring):
    # errors far beyond their bounds, equal weights, every partial F exactly an F. Pure noise about a
    # constant at six alphas, its nested fits by ordinary least squares on the powers of alpha (not the
    # module's code), tested at the bars the global fit holds orders 1-3 against a constant to: a power
    # enters at most 5 % of the time (Sidak's bars: 4.1 %). Each test at its own 5 % let in 11 %.
    alpha = np.radians(np.arange(5.0, 31.0, 5.0))
    bars = {s.order: s.f_in for s in fit_term("CX: de", alpha, np.full(6, 0.02), np.full(6, 0.01), join="select").steps if s.lower == 0}
    assert sorted(bars) == [1, 2, 3]
    x = (alpha - alpha.mean()) / (0.5 * np.ptp(alpha))
    noise = np.random.default_rng(3).standard_normal((40_000, alpha.size))
    rss = []
    for order in range(4):
        q, _ = np.linalg.qr(np.vander(x, order + 1))
        rss.append(np.sum((noise - noise @ q @ q.T) ** 2, axis=1))
    entered = np.zeros(len(noise), dtype=bool)
    for order in (1, 2, 3):
        entered |= (rss[0] - rss[order]) / order / (rss[order] / (alpha.size - order - 1)) > bars[order]
    assert 0.035 < np.mean(entered) <= 0.05, np.mean(entered)  # the standard error of 40 000 draws is 0.001


# JSBSim's F-16 CY_rhat at the lateral campaign's trims (the probe's, 5-30 deg) and at 22.5 and 27.5
# deg, with the bounds of that campaign's points with three records: precise where the curve is flat,
# weak past 20 deg where it falls.
CY_RHAT_ALPHA = np.radians(np.arange(5.0, 31.0, 5.0))
CY_RHAT = np.array([0.958, 0.962, 0.974, 0.8187, 0.4834, 0.5895])
CY_RHAT_STD = np.array([0.082, 0.062, 0.101, 0.195, 0.278, 0.431])
CY_RHAT_BETWEEN = {22.5: 0.650, 27.5: 0.5365}


def test_a_selected_constant_claims_a_band_the_points_do_not_give_and_the_average_does_not():
    # With the truth's own values the slope's F is 1.8: the selected curve is a constant whose band,
    # set by the precise points below 20 deg, puts the truth at 27.5 deg 9.5 bands off.
    selected = fit_term("CY: rhat", CY_RHAT_ALPHA, CY_RHAT, CY_RHAT_STD, join="select")
    assert selected.order == 0 and not selected.weights
    value, band = (float(v[0]) for v in selected.evaluate(math.radians(27.5)))
    assert abs(value - CY_RHAT_BETWEEN[27.5]) > 9.0 * band
    averaged = fit_term("CY: rhat", CY_RHAT_ALPHA, CY_RHAT, CY_RHAT_STD, join="average")
    assert len(averaged.weights) == 4 and sum(averaged.weights) == pytest.approx(1.0) and averaged.weights[0] < 0.9
    for alpha_deg, truth_there in CY_RHAT_BETWEEN.items():
        value, band = (float(v[0]) for v in averaged.evaluate(math.radians(alpha_deg)))
        assert abs(value - truth_there) < 1.5 * band, (alpha_deg, value, band)


def test_the_average_join_recovers_a_known_quadratic_within_its_band():
    std = np.linspace(0.004, 0.012, ALPHA.size)
    grid = np.linspace(ALPHA[0], ALPHA[-1], 41)
    covered, quadratic = [], []
    for seed in range(40):
        fit = fit_term("Cn: beta", ALPHA, _points(seed, std), std, join="average")
        value, band = fit.evaluate(grid)
        covered.append(np.max(np.abs(value - truth(grid)) / band) < 3.0)
        quadratic.append(sum(fit.weights[2:]))
    assert np.mean(covered) >= 0.9
    assert np.min(quadratic) > 0.99  # the linear and constant fits miss by far more than the bounds


def test_the_average_join_of_a_constant_truth_is_that_constant_and_covers_it():
    std = np.full(ALPHA.size, 0.01)
    exact = fit_term("CY: beta", ALPHA, np.full(ALPHA.size, -0.3), std, join="average")
    assert np.allclose(exact.evaluate(ALPHA)[0], -0.3, rtol=0.0, atol=1e-12)
    assert np.all(np.diff(exact.weights) < 0.0), exact.weights  # every order fits it exactly: the fewer unknowns, the more weight
    # The band is no narrower than the constant's: a slope of a bound's size the points cannot exclude.
    assert np.all(exact.evaluate(ALPHA)[1] >= 0.01 / math.sqrt(ALPHA.size) - 1e-12)
    rng = np.random.default_rng(5)
    grid = np.linspace(ALPHA[0], ALPHA[-1], 41)
    covered = [np.max(np.abs(f.evaluate(grid)[0] + 0.3) / f.evaluate(grid)[1]) < 3.0
               for f in (fit_term("CY: beta", ALPHA, -0.3 + std * rng.standard_normal(ALPHA.size), std, join="average")
                         for _ in range(40))]
    assert np.mean(covered) >= 0.9


def test_an_averaged_global_model_round_trips_json_and_an_unknown_join_is_refused():
    estimates = [(a, {"CY: rhat": (float(v), float(s))}) for a, v, s in zip(CY_RHAT_ALPHA, CY_RHAT, CY_RHAT_STD)]
    model = fit_global(estimates, join="average")
    data = model.to_json()
    assert len(data["terms"]["CY: rhat"]["order_weights"]) == 4
    again = GlobalModel.from_json(data)
    assert again.terms["CY: rhat"].weights == model.terms["CY: rhat"].weights
    assert again.at(math.radians(27.5)) == model.at(math.radians(27.5))
    assert "0-3" in model.summary()
    with pytest.raises(ModelError, match=r"CY: rhat: the global fit's join must be one of average, select, got 'mean'"):
        fit_global(estimates, join="mean")
