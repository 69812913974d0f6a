"""JSBSim aircraft beyond the F-16: channels, ranges and refusals read from their files; trim, flight,
signs and the sidecar's mass properties at each aircraft's default condition."""
from __future__ import annotations

import json
import math
import os
import xml.etree.ElementTree as ET

import jsbsim
import numpy as np
import pytest

from sid.flight.condition import Condition
from sid.errors import ConfigError
from sid.truth.jsbsim import JSBSimTruth
from sid.truth.jsbsim.airframe import read_airframe
from sid.truth.jsbsim.conditions import DEFAULT_CONDITIONS, default_condition

LB, IN, FT = 0.45359237, 0.0254, 0.3048
SLUG_FT2 = 14.59390294 * FT**2


def test_alpha_range_spans_the_lift_and_drag_tables_of_the_c172() -> None:
    # Its side force due to roll rate is a two-point table over 0..5.4 deg; lift and drag reach past the stall.
    lo, hi = read_airframe("c172p").alpha_range
    assert math.degrees(lo) == pytest.approx(-5.0, abs=0.01)
    assert math.degrees(hi) == pytest.approx(20.0, abs=0.01)


def test_the_f16_range_is_its_tables_range() -> None:
    lo, hi = read_airframe("f16").alpha_range
    assert (math.degrees(lo), math.degrees(hi)) == pytest.approx((-10.0, 45.0), abs=0.05)  # breakpoints in rad


def test_a_mechanical_linkage_is_kept_and_its_surfaces_written() -> None:
    # The C172X's tables read fcs/effective-aileron-pos = (left - right aileron) / 2.
    airframe = read_airframe("c172x")
    assert airframe.linkage == ("fcs/delta-aileron-pos", "fcs/effective-aileron-pos")
    assert "fcs/effective-aileron-pos" not in airframe.held
    written = {w.prop: dict(w.mix) for w in airframe.writes}
    assert written["fcs/left-aileron-pos-rad"] == {"da": 1.0}
    assert written["fcs/right-aileron-pos-rad"] == {"da": -1.0}


def test_an_aircraft_without_a_control_channel_is_refused_with_the_reason() -> None:
    # The Zeppelin NT's tables read elevator and rudder but no aileron.
    with pytest.raises(ConfigError, match=r"'ZLT-NT' cannot be flown as a bare airframe: .* no da surface property"):
        JSBSimTruth("ZLT-NT")


def test_a_glider_is_refused_for_having_no_engine() -> None:
    with pytest.raises(ConfigError, match="no engine"):
        JSBSimTruth("SGS")


def test_default_conditions_come_from_the_table_or_the_wing_loading() -> None:
    assert default_condition("c172p", 1000.0, 16.0).airspeed_mps == DEFAULT_CONDITIONS["c172p"][1]
    fallback = default_condition("nonesuch", 5000.0, 40.0)
    rho = 0.909  # kg/m^3 at 3000 m
    lift_coefficient = 2.0 * 5000.0 * 9.80665 / (rho * 40.0 * fallback.airspeed_mps**2)
    assert fallback.altitude_m == 3000.0 and lift_coefficient == pytest.approx(0.4, rel=3e-3)


def file_mass_properties(aircraft: str) -> dict[str, float]:
    """Mass, inertia about the loaded CG (usual sign of Ixz) and wing geometry from the aircraft's XML alone."""
    folder = os.path.join(jsbsim.get_default_root_dir(), "aircraft", aircraft)
    config = ET.parse(os.path.join(folder, f"{aircraft}.xml")).getroot()

    def mass(el: ET.Element) -> float:
        return float(el.text) * (LB if el.get("unit", "LBS") == "LBS" else 1.0)

    def place(el: ET.Element) -> np.ndarray:
        scale = {"IN": IN, "FT": FT, "M": 1.0}[el.get("unit", "IN")]
        return np.array([float(el.findtext(k)) for k in "xyz"]) * scale

    def metric(tag: str, si: str) -> float:
        el = config.find(f"metrics/{tag}")
        return float(el.text) * (1.0 if el.get("unit") == si else FT ** (2 if si == "M2" else 1))

    balance = config.find("mass_balance")
    items = [(mass(balance.find("emptywt")), place(balance.find("location")))]
    items += [(mass(pm.find("weight")), place(pm.find("location"))) for pm in balance.findall("pointmass")]
    items += [(mass(t.find("contents")), place(t.find("location"))) for t in config.findall("propulsion/tank")]
    total = sum(m for m, _ in items)
    cg = sum(m * r for m, r in items) / total
    d = [(m, r - cg) for m, r in items]

    def own(tag: str) -> float:
        el = balance.find(tag)
        return 0.0 if el is None else float(el.text) * (SLUG_FT2 if el.get("unit", "SLUG*FT2") == "SLUG*FT2" else 1.0)

    return {
        "mass": total,
        "Ixx": own("ixx") + sum(m * (r[1] ** 2 + r[2] ** 2) for m, r in d),
        "Iyy": own("iyy") + sum(m * (r[0] ** 2 + r[2] ** 2) for m, r in d),
        "Izz": own("izz") + sum(m * (r[0] ** 2 + r[1] ** 2) for m, r in d),
        # JSBSim's files give the product of inertia with the opposite sign to the usual one.
        "Ixz": -own("ixz") + sum(m * r[0] * r[2] for m, r in d),
        "S": metric("wingarea", "M2"), "b": metric("wingspan", "M"), "cbar": metric("chord", "M"),
    }


@pytest.mark.slow
@pytest.mark.parametrize("aircraft", ["c172p", "DHC6", "737"])
def test_trims_and_flies_at_its_default_with_the_records_signs(aircraft: str, tmp_path) -> None:
    sim = JSBSimTruth(aircraft)
    default = sim.default_condition
    trim = sim.trim(Condition(default.altitude_m, airspeed_mps=default.airspeed_mps))
    assert trim.state["V"] == pytest.approx(default.airspeed_mps, abs=1e-9)
    assert sim.alpha_range[0] < trim.state["alpha"] < sim.alpha_range[1]
    residuals = sim.trim_residuals(trim)
    assert max(abs(residuals[k]) for k in ("udot", "vdot", "wdot")) < 1e-6  # m/s^2
    assert max(abs(residuals[k]) for k in ("pdot", "qdot", "rdot")) < 1e-7  # rad/s^2
    assert trim.controls["thrust"] > 0.0

    t = np.arange(0.0, 2.0 + 1e-9, 0.02)
    level = sim.fly_clean({"t": t}, trim)
    assert np.max(np.abs(level["alpha"] - trim.state["alpha"])) < 1e-3
    # The body rate 0.2 s after a step, before the short period or Dutch roll turns it round (the
    # DHC-6's Dutch roll reverses its yaw rate within a second).
    k = int(np.searchsorted(t, 1.2 - 1e-9))
    for control, rate, sign in (("de", "q", -1.0), ("da", "p", 1.0), ("dr", "r", -1.0)):
        out = sim.fly_clean({"t": t, control: np.where(t >= 1.0, 0.02, 0.0)}, trim)
        assert sign * (out[rate][k] - level[rate][k]) > 1e-3, control  # rad/s

    record = sim.fly({"t": t}, trim, seed=0)
    record.write(tmp_path / "run.csv")
    sidecar = json.loads((tmp_path / "run.json").read_text())
    for key, value in file_mass_properties(aircraft).items():
        assert sidecar["aircraft"][key] == pytest.approx(value, rel=1e-6, abs=1e-6), key
    assert sidecar["truth_default_condition"]["airspeed_mps"] == default.airspeed_mps


def test_stabilator_flaperons_and_ruddervators_are_driven_by_their_channels() -> None:
    # No aircraft JSBSim ships reads these surfaces, so their mixing is checked on the tables'
    # property set alone: a stabilator pitches, flaperons roll (the right one opposite), a V tail's
    # ruddervators move together with de and differentially with dr.
    from sid.truth.jsbsim.airframe import _surface_writes

    used = {"fcs/stabilator-pos-rad", "fcs/left-flaperon-pos-rad", "fcs/right-flaperon-pos-deg",
            "fcs/left-ruddervator-pos-rad", "fcs/right-ruddervator-pos-rad"}
    limits = {"fcs/stabilator-pos-rad": (-0.4, 0.2), "fcs/left-ruddervator-pos-rad": (-0.3, 0.3),
              "fcs/right-ruddervator-pos-rad": (-0.3, 0.3)}
    writes, channel_limits = _surface_writes("vtail", used, limits)
    mix = {w.prop: dict(w.mix) for w in writes}
    assert mix == {"fcs/stabilator-pos-rad": {"de": 1.0}, "fcs/left-flaperon-pos-rad": {"da": 1.0},
                   "fcs/right-flaperon-pos-deg": {"da": -1.0}, "fcs/left-ruddervator-pos-rad": {"de": 1.0, "dr": 1.0},
                   "fcs/right-ruddervator-pos-rad": {"de": 1.0, "dr": -1.0}}
    assert channel_limits["de"] == (-0.3, 0.2)  # the stabilator's nose-up stop and the ruddervators' travel
    assert channel_limits["dr"] == (-0.3, 0.3)
    right = next(w for w in writes if w.prop == "fcs/right-flaperon-pos-deg")
    assert right.value({"da": 0.1, "de": 0.0, "dr": 0.0}) == pytest.approx(-math.degrees(0.1))
    with pytest.raises(ConfigError, match="no da surface property"):
        _surface_writes("tailless", used - {"fcs/left-flaperon-pos-rad", "fcs/right-flaperon-pos-deg"}, limits)
