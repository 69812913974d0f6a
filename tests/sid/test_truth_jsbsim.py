"""The JSBSim bridge: trim, units, the record's signs, determinism and departures on the F-16."""
from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from sid.flight.aircraft import isa
from sid.flight.condition import Condition
from sid.errors import ConfigError, SimulationError
from sid.truth import make_truth
from sid.truth.jsbsim import JSBSimTruth
from sid.flight.turbulence import Dryden

ALTITUDE = 4572.0  # m, Hall, Gupta and Tyler's 15 000 ft


@pytest.fixture(scope="module")
def f16() -> JSBSimTruth:
    return JSBSimTruth()


@pytest.fixture(scope="module")
def level(f16: JSBSimTruth):
    """Mach 0.6 at 15 000 ft: about 2 deg alpha."""
    return f16.trim(Condition(ALTITUDE, mach=0.6))


def times(duration: float, rate: float = 100.0) -> np.ndarray:
    return np.arange(0.0, duration + 0.5 / rate, 1.0 / rate)


def test_aircraft_data_is_si_and_plausible(f16: JSBSimTruth) -> None:
    ac = f16.aircraft
    assert f16.name == "jsbsim:f16"
    assert 9000.0 < ac.mass < 9700.0  # kg: 20 630 lb with 3000 lb of fuel
    assert 1.0e4 < ac.Ixx < 2.0e4 and 6.0e4 < ac.Iyy < 9.0e4 and 7.0e4 < ac.Izz < 1.0e5  # kg m^2
    assert 500.0 < ac.Ixz < 3000.0  # the usual sign: positive
    assert ac.S == pytest.approx(300.0 * 0.3048**2)
    assert ac.b == pytest.approx(30.0 * 0.3048)
    assert ac.cbar == pytest.approx(11.32 * 0.3048)
    assert abs(ac.thrust_z) < 0.5 and ac.thrust_angle == pytest.approx(0.0, abs=1e-9)


def test_unknown_aircraft_names_close_ones() -> None:
    with pytest.raises(ConfigError, match="f16"):
        JSBSimTruth("f-16")


def test_make_truth_builds_the_jsbsim_f16() -> None:
    sim = make_truth("jsbsim:f16", pitch_hold=True)
    assert isinstance(sim, JSBSimTruth) and sim.pitch_hold and sim.name == "jsbsim:f16"


def test_trim_at_mach_keeps_mach_and_balances(f16: JSBSimTruth, level) -> None:
    assert level.mach == pytest.approx(0.6, abs=1e-9)
    assert level.state["h"] == pytest.approx(ALTITUDE, abs=1e-6)
    assert level.state["V"] == pytest.approx(0.6 * isa(ALTITUDE).speed_of_sound, rel=2e-3)  # m/s
    assert level.rho == pytest.approx(isa(ALTITUDE).density, rel=2e-3)
    assert level.state["theta"] == pytest.approx(level.state["alpha"], abs=1e-9)  # level flight
    for key in ("beta", "p", "q", "r", "phi", "psi"):
        assert abs(level.state[key]) < 1e-9
    assert 0.0 < level.controls["thrust"] < 1.3e5  # N, below full afterburner
    residuals = f16.trim_residuals(level)
    assert max(abs(residuals[k]) for k in ("udot", "vdot", "wdot")) < 1e-6  # m/s^2
    assert max(abs(residuals[k]) for k in ("pdot", "qdot", "rdot")) < 1e-7  # rad/s^2


@pytest.mark.parametrize("alpha_deg", [5.0, 17.5])
def test_trim_at_alpha_keeps_alpha(f16: JSBSimTruth, alpha_deg: float) -> None:
    trim = f16.trim(Condition(ALTITUDE, alpha_rad=math.radians(alpha_deg)))
    assert trim.state["alpha"] == pytest.approx(math.radians(alpha_deg), abs=1e-12)
    assert 50.0 < trim.state["V"] < 250.0
    residuals = f16.trim_residuals(trim)
    assert max(abs(residuals[k]) for k in ("udot", "vdot", "wdot")) < 1e-6
    assert max(abs(residuals[k]) for k in ("pdot", "qdot", "rdot")) < 1e-7


def test_trim_at_airspeed_keeps_airspeed(f16: JSBSimTruth) -> None:
    trim = f16.trim(Condition(3000.0, airspeed_mps=150.0))
    assert trim.state["V"] == pytest.approx(150.0, abs=1e-9)
    assert trim.state["h"] == pytest.approx(3000.0, abs=1e-6)


def test_trimmed_flight_stays_trimmed(f16: JSBSimTruth, level) -> None:
    t = times(5.0)
    out = f16.fly_clean({"t": t}, level)
    assert np.array_equal(out["t"], t)
    assert np.max(np.abs(out["alpha"] - level.state["alpha"])) < 1e-4
    assert np.max(np.abs(out["V"] - level.state["V"])) < 0.05
    for key in ("p", "q", "r"):
        assert np.max(np.abs(out[key])) < 1e-4
    assert np.max(np.abs(out["beta"])) < 1e-9 and np.max(np.abs(out["phi"])) < 1e-9
    # the horizon turns under the straight flight by V t / R (round Earth)
    assert np.max(np.abs(out["theta"] - level.state["theta"])) < 1e-3
    for key in ("de", "da", "dr"):
        assert np.all(out[key] == level.controls[key])
    assert np.allclose(out["thrust"], level.controls["thrust"], rtol=1e-3)


def test_level_flight_units_and_specific_force(f16: JSBSimTruth, level) -> None:
    out = f16.fly_clean({"t": times(1.0)}, level)
    g = math.hypot(out["ax"][0], out["az"][0])  # m/s^2: unaccelerated flight feels gravity only
    assert g == pytest.approx(9.80665, abs=0.02)
    assert out["az"][0] == pytest.approx(-9.81, abs=0.05)
    assert np.allclose(out["ax"], g * np.sin(out["theta"]), atol=2e-3)
    assert np.allclose(out["az"], -g * np.cos(out["theta"]), atol=2e-3)
    assert np.max(np.abs(out["ay"])) < 1e-9
    assert np.allclose(out["rho"], level.rho, rtol=1e-4)
    assert np.allclose(out["h"], ALTITUDE, atol=0.1)


def test_specific_force_agrees_with_the_flight_path(f16: JSBSimTruth, level) -> None:
    t = times(4.0)
    de = 0.01 * (((t >= 0.5) & (t < 1.0)).astype(float) - ((t >= 1.0) & (t < 1.5)))
    da = 0.02 * (((t >= 2.0) & (t < 2.5)).astype(float) - ((t >= 2.5) & (t < 3.0)))
    out = f16.fly_clean({"t": t, "de": de, "da": da}, level)
    g = math.hypot(out["ax"][0], out["az"][0])
    a, b, phi, theta = out["alpha"], out["beta"], out["phi"], out["theta"]
    along_velocity = out["ax"] * np.cos(a) * np.cos(b) + out["ay"] * np.sin(b) + out["az"] * np.sin(a) * np.cos(b)
    sin_gamma = (np.cos(a) * np.cos(b) * np.sin(theta)
                 - (np.sin(b) * np.sin(phi) + np.sin(a) * np.cos(b) * np.cos(phi)) * np.cos(theta))
    vdot = np.gradient(out["V"], t)
    assert np.max(np.abs(out["V"] - level.state["V"])) > 0.1  # the check sees a changing speed
    assert np.sqrt(np.mean((vdot - (along_velocity - g * sin_gamma))[5:-5] ** 2)) < 5e-3  # m/s^2


@pytest.mark.parametrize(
    ("control", "acceleration", "sign"),
    [("de", "qdot", -1.0), ("da", "pdot", 1.0), ("dr", "rdot", -1.0)],
)
def test_control_signs_of_the_record(f16: JSBSimTruth, level, control: str, acceleration: str, sign: float) -> None:
    t = times(1.0)
    step = np.where(t >= 0.5, 0.02, 0.0)  # rad
    out = f16.fly_clean({"t": t, control: step}, level)
    k = int(np.searchsorted(t, 0.5))
    assert out[control][k] == pytest.approx(level.controls[control] + 0.02, abs=1e-12)
    assert out[control][k - 1] == pytest.approx(level.controls[control], abs=1e-12)
    jump = out[acceleration][k] - out[acceleration][k - 1]  # rad/s^2, at the step
    assert sign * jump > 0.01
    assert abs(out[acceleration][k - 1]) < 1e-6


def test_surface_limits_clip_the_flown_deflection(f16: JSBSimTruth, level) -> None:
    out = f16.fly_clean({"t": times(0.05), "da": np.full(6, 1.0)}, level)
    assert np.all(out["da"] == f16.control_limits["da"][1])
    assert f16.control_limits["da"][1] == pytest.approx(0.375)  # the F-16's 21.5 deg


def test_departure_is_a_simulation_error(f16: JSBSimTruth, level) -> None:
    t = times(10.0)
    with pytest.raises(SimulationError, match=r"t = \d+\.\d+ s: alpha"):
        f16.fly_clean({"t": t, "de": np.where(t >= 0.5, 0.1, 0.0)}, level)


def test_pitch_hold_keeps_alpha_in_a_roll_doublet() -> None:
    sim = JSBSimTruth(pitch_hold=True)
    trim = sim.trim(Condition(ALTITUDE, alpha_rad=math.radians(17.5)))
    k_alpha, k_q = sim.pitch_hold_gains(trim)
    assert k_alpha > 0.0 and k_q > 0.0
    t = times(8.0)
    da = 0.05 * (((t >= 1.0) & (t < 2.0)).astype(float) - ((t >= 2.0) & (t < 3.0)))
    out = sim.fly_clean({"t": t, "da": da, "de": np.where((t >= 4.0) & (t < 4.5), 0.02, 0.0)}, trim)
    assert np.max(np.abs(out["alpha"] - trim.state["alpha"])) < math.radians(0.5)
    assert np.max(np.abs(out["phi"])) > math.radians(1.0)  # the doublet rolled the aircraft
    assert np.ptp(out["de"]) > 1e-3  # the recorded elevator is the one the loop flew
    assert abs(out["alpha"][-1] - trim.state["alpha"]) < math.radians(0.05)  # back after the pulse


def test_turbulence_reaches_the_aerodynamics(f16: JSBSimTruth, level) -> None:
    class UpGust:
        """2 m/s of air moving along body z (down) from t = 0.5 s."""

        def body_gusts(self, t: np.ndarray, airspeed_mps: float, rng: np.random.Generator) -> np.ndarray:
            gusts = np.zeros((len(t), 3))
            gusts[t >= 0.5, 2] = 2.0
            return gusts

    t = times(1.0)
    out = f16.fly_clean({"t": t}, level, turbulence=UpGust())
    k = int(np.searchsorted(t, 0.5))
    assert out["alpha"][k] - out["alpha"][k - 1] == pytest.approx(-2.0 / level.state["V"], rel=0.02)
    assert abs(out["q"][k]) < 1e-4  # the inertial motion has hardly responded yet


def test_same_seed_gives_identical_records(level) -> None:
    t = times(3.0)
    inputs = {"t": t, "da": np.where((t >= 1.0) & (t < 1.5), 0.02, 0.0)}
    turbulence = Dryden.from_intensity("light")
    first = JSBSimTruth().fly(inputs, level, turbulence=turbulence, seed=3)
    second = JSBSimTruth().fly(inputs, level, turbulence=turbulence, seed=3)
    assert first.data.keys() == second.data.keys()
    for name in first.data:
        assert np.array_equal(first.data[name], second.data[name]), name
    other = JSBSimTruth().fly(inputs, level, turbulence=turbulence, seed=4)
    assert not np.array_equal(first.data["alpha"], other.data["alpha"])


def test_adams_bashforth_3_matches_a_fine_reference(level) -> None:
    t = times(6.0)
    phase = (t - 1.0) / 2.0
    da = np.where((phase >= 0.0) & (phase <= 1.0), 0.05 * np.sin(2.0 * np.pi * phase), 0.0)  # smooth doublet
    reference = JSBSimTruth(rate_hz=1000.0).fly_clean({"t": t, "da": da}, level)["p"]
    coarse = JSBSimTruth(rate_hz=100.0).fly_clean({"t": t, "da": da}, level)["p"]
    assert np.sqrt(np.mean((coarse - reference) ** 2)) < 1e-3 * np.sqrt(np.mean(reference**2))


def test_inputs_are_validated(f16: JSBSimTruth, level) -> None:
    with pytest.raises(ConfigError, match="uniform"):
        f16.fly_clean({"t": np.array([0.0, 0.01, 0.03])}, level)
    with pytest.raises(ConfigError, match="unknown"):
        f16.fly_clean({"t": times(0.1), "dx": np.zeros(11)}, level)
    with pytest.raises(ConfigError, match="rate_hz"):
        JSBSimTruth(rate_hz=0.0)
    with pytest.raises(ConfigError, match="hold"):
        JSBSimTruth(hold={"fcs/flap-pos-deg": 10.0})


def test_a_pickled_simulator_flies_the_same(f16: JSBSimTruth, level) -> None:
    copy = pickle.loads(pickle.dumps(f16))
    t = times(0.5)
    assert np.array_equal(copy.fly_clean({"t": t}, level)["alpha"], f16.fly_clean({"t": t}, level)["alpha"])


def test_sids_equations_with_jsbsims_coefficients_give_jsbsims_accelerations(f16: JSBSimTruth, level) -> None:
    """The rigid-body equations every estimate integrates, fed JSBSim's own coefficients along a
    flight, reproduce JSBSim's angular accelerations and specific forces, and the sideslip rate of
    the flight (gravity, kinematics and the side force in ``beta``'s equation): where an estimate
    on a JSBSim record is biased, the equations are not the cause (the 7.5 deg ``CY: da`` of
    ``benchmarks/structure.py`` was suspected of it)."""
    from sid.flight import dynamics
    from sid.model.aero import AeroModel
    from sid.model.spec import STATES

    t = times(6.0)
    da = 0.05 * (((t >= 0.5) & (t < 1.5)).astype(float) - ((t >= 1.5) & (t < 2.5)))
    dr = 0.05 * (((t >= 3.0) & (t < 4.0)).astype(float) - ((t >= 4.0) & (t < 5.0)))
    out = f16.fly_clean({"t": t, "da": da, "dr": dr}, level)
    coefficients = f16.aero_coefficients(level, {k: out[k] for k in ("V", "alpha", "beta", "p", "q", "r")},
                                         {k: out[k] for k in ("de", "da", "dr")})

    class JSBSimAlong(AeroModel):
        def __call__(self, variables):
            return coefficients

    x = np.column_stack([out[s] for s in STATES])
    inputs = {k: out[k] for k in ("de", "da", "dr", "thrust")}
    d = dynamics.derivatives(x, inputs, JSBSimAlong(), f16.aircraft, out["rho"])
    assert np.ptp(out["p"]) > 0.2 and np.ptp(out["beta"]) > math.radians(1.0)  # a lateral maneuver
    for k, name in ((3, "pdot"), (4, "qdot"), (5, "rdot")):
        # measured: within 6e-5 of each acceleration's range (a difference not traced, far below
        # any estimate's bound); a wrong sign of Ixz or of an Euler term is of the order of 1e-2
        assert np.allclose(d.xdot[:, k], out[name], rtol=0.0, atol=1e-4 * np.ptp(out[name])), name
    for force, name in zip(d.specific_force, ("ax", "ay", "az")):
        assert np.allclose(force, out[name], rtol=0.0, atol=1e-5), name  # m/s^2 (measured: 3e-7)
    beta_dot = np.gradient(out["beta"], t)
    assert np.sqrt(np.mean((d.xdot[:, 2] - beta_dot)[5:-5] ** 2)) < 2e-3 * np.std(beta_dot)
