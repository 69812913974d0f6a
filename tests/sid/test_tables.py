"""The example table aircraft: it stalls, pitches up and loses directional stability where its tables say."""
import numpy as np
import pytest

from sid.model.aero import TableAero
from sid.errors import ModelError, SimulationError
from sid.truth.tables import TableTruth, example_fighter
from sid.flight.condition import Condition


def _coefficients(tables, alpha, beta=0.0, **controls):
    alpha = np.asarray(alpha, dtype=float)
    v = {k: np.zeros_like(alpha) for k in ("phat", "qhat", "rhat", "de", "da", "dr")}
    v.update({k: np.full_like(alpha, val) for k, val in controls.items()})
    v["alpha"], v["beta"] = alpha, np.full_like(alpha, beta)
    return tables(v)


def test_lift_curve_breaks_near_the_stall():
    tables = example_fighter()
    alpha = np.radians(np.arange(0.0, 60.0, 0.25))
    c = _coefficients(tables, alpha)
    lift = -c["CZ"] * np.cos(alpha) + c["CX"] * np.sin(alpha)
    peak = np.degrees(alpha[np.argmax(lift)])
    assert 26.0 < peak < 31.0
    slope = np.gradient(lift, alpha)
    assert slope[alpha < np.radians(10)].min() > 3.5  # attached flow
    assert slope[np.argmin(np.abs(alpha - np.radians(40)))] < 0.0  # past the break


def test_directional_stability_is_lost_at_high_alpha():
    tables = example_fighter()
    alpha = np.radians(np.arange(0.0, 45.0, 0.5))
    db = np.radians(1.0)
    cn_beta = (_coefficients(tables, alpha, db)["Cn"] - _coefficients(tables, alpha, -db)["Cn"]) / (2 * db)
    crossing = np.degrees(alpha[np.argmax(cn_beta < 0.0)])
    assert cn_beta[0] > 0.05
    assert 25.0 < crossing < 29.0  # Cn_beta = 0.10 - 0.45 alpha^2 vanishes at 27 deg


def test_pitch_up_region():
    tables = example_fighter()
    alpha = np.radians(np.arange(0.0, 40.0, 0.5))
    cm_alpha = np.gradient(_coefficients(tables, alpha)["Cm"], alpha)
    assert cm_alpha[alpha < np.radians(8)].max() < 0.0  # stable at low alpha
    assert cm_alpha[(alpha > np.radians(14)) & (alpha < np.radians(22))].max() > 0.0  # pitch-up


def test_controls_follow_the_records_signs():
    tables = example_fighter()
    alpha = np.radians([5.0])
    base = _coefficients(tables, alpha)
    assert _coefficients(tables, alpha, de=0.05)["Cm"][0] < base["Cm"][0]
    assert _coefficients(tables, alpha, da=0.05)["Cl"][0] > base["Cl"][0]
    assert _coefficients(tables, alpha, dr=0.05)["Cn"][0] < base["Cn"][0]


def test_leaving_the_tables_is_reported():
    full = example_fighter()
    keep = full.alpha <= np.radians(30.0)
    controls = {c: (grid, table[keep]) for c, (grid, table) in full.controls.items()}
    short = TableAero(full.alpha[keep], full.beta, full.static[keep], controls, {r: d[keep] for r, d in full.damping.items()})
    truth = TableTruth(short)
    trim = truth.trim(Condition(4572.0, alpha_rad=np.radians(10.0)))
    t = np.arange(0.0, 10.0, 0.05)
    with pytest.raises(SimulationError, match=r"alpha left the table range -20..30 deg at t = \d"):
        truth.fly_clean({"t": t, "de": np.full_like(t, -np.radians(25.0))}, trim)


def test_tables_refuse_bad_grids():
    tables = example_fighter()
    with pytest.raises(ModelError, match="static table has shape"):
        TableAero(tables.alpha, tables.beta, tables.static[:, :-1], tables.controls, tables.damping)
    with pytest.raises(ModelError, match="alpha grid must increase"):
        TableAero(tables.alpha[::-1], tables.beta, tables.static, tables.controls, tables.damping)
