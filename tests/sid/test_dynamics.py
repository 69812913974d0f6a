"""The batched 6-DOF equations: trim, kinematic consistency, batching, accuracy, linearisation."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sid.flight import dynamics
from sid.flight.aircraft import G0
from sid.flight.condition import Condition
from sid.model.spec import STATES
from sid.truth.tables import TableTruth


@pytest.fixture(scope="module")
def truth():
    return TableTruth()


@pytest.fixture(scope="module")
def trimmed(truth):
    return truth.trim(Condition(4572.0, alpha_rad=np.radians(8.0)))


def _inputs(t):
    de = np.radians(2.0) * np.sin(2 * np.pi * 0.4 * t) * (t < 5)
    da = np.radians(4.0) * ((t > 1) & (t < 2)) - np.radians(4.0) * ((t > 2) & (t < 3))
    dr = np.radians(3.0) * np.sin(np.pi * (t - 4) / 2) * ((t > 4) & (t < 6))
    return {"t": t, "de": de, "da": da, "dr": dr}


def test_trimmed_aircraft_stays_trimmed(truth, trimmed):
    t = np.arange(0.0, 10.0 + 1e-9, 0.05)
    clean = truth.fly_clean({"t": t}, trimmed)
    for channel, tol in [("V", 1e-6), ("alpha", 1e-8), ("theta", 1e-8), ("q", 1e-8), ("p", 1e-10), ("beta", 1e-10), ("h", 1e-5)]:
        assert np.ptp(clean[channel]) < tol, channel
    assert clean["az"][0] == pytest.approx(-G0 * np.cos(trimmed.state["theta"]), rel=1e-8)
    assert clean["ax"][0] == pytest.approx(G0 * np.sin(trimmed.state["theta"]), rel=1e-8)


def test_trim_keeps_the_condition(truth):
    for cond in [Condition(3000.0, airspeed_mps=160.0), Condition(6000.0, mach=0.6), Condition(1000.0, alpha_rad=0.2)]:
        tr = truth.trim(cond)
        if cond.airspeed_mps:
            assert tr.state["V"] == pytest.approx(160.0)
        if cond.mach:
            assert tr.mach == pytest.approx(0.6)
        if cond.alpha_rad:
            assert tr.state["alpha"] == pytest.approx(0.2)


def test_integrated_rates_give_the_euler_angles_and_altitude(truth, trimmed):
    t = np.arange(0.0, 8.0 + 1e-9, 0.01)
    c = truth.fly_clean(_inputs(t), trimmed)
    interp = {k: (lambda s, k=k: np.interp(s, t, c[k])) for k in ("p", "q", "r", "V", "alpha", "beta")}

    def euler(s, y):
        phi, theta, psi, h = y
        p, q, r = interp["p"](s), interp["q"](s), interp["r"](s)
        V, a, b = interp["V"](s), interp["alpha"](s), interp["beta"](s)
        u, v, w = V * np.cos(a) * np.cos(b), V * np.sin(b), V * np.sin(a) * np.cos(b)
        return [p + np.tan(theta) * (q * np.sin(phi) + r * np.cos(phi)), q * np.cos(phi) - r * np.sin(phi),
                (q * np.sin(phi) + r * np.cos(phi)) / np.cos(theta),
                u * np.sin(theta) - v * np.sin(phi) * np.cos(theta) - w * np.cos(phi) * np.cos(theta)]

    y0 = [c["phi"][0], c["theta"][0], c["psi"][0], c["h"][0]]
    sol = solve_ivp(euler, (t[0], t[-1]), y0, t_eval=t, rtol=1e-9, atol=1e-11, max_step=0.01)
    assert np.ptp(c["phi"]) > 0.05  # the maneuver really rolls
    # Linear interpolation of the rates limits the agreement to O(dt^2).
    np.testing.assert_allclose(sol.y[0], c["phi"], atol=2e-5)
    np.testing.assert_allclose(sol.y[1], c["theta"], atol=2e-5)
    np.testing.assert_allclose(sol.y[2], c["psi"], atol=2e-5)
    np.testing.assert_allclose(sol.y[3], c["h"], atol=5e-3)


def test_specific_force_is_the_velocity_change_less_gravity(truth, trimmed):
    t = np.arange(0.0, 6.0 + 1e-9, 0.005)
    c = truth.fly_clean(_inputs(t), trimmed)
    V, a, b = c["V"], c["alpha"], c["beta"]
    u, v, w = V * np.cos(a) * np.cos(b), V * np.sin(b), V * np.sin(a) * np.cos(b)
    du, dv, dw = (np.gradient(x, t) for x in (u, v, w))
    p, q, r, phi, th = c["p"], c["q"], c["r"], c["phi"], c["theta"]
    ax = du - (r * v - q * w) + G0 * np.sin(th)
    ay = dv - (p * w - r * u) - G0 * np.cos(th) * np.sin(phi)
    az = dw - (q * u - p * v) - G0 * np.cos(th) * np.cos(phi)
    # Central differences straddling the aileron steps (t = 1, 2, 3 s) are not derivatives.
    inner = (t > 0.05) & (t < t[-1] - 0.05) & (np.min(np.abs(t[:, None] - [1.0, 2.0, 3.0]), axis=1) > 0.011)
    for name, reconstructed in (("ax", ax), ("ay", ay), ("az", az)):
        np.testing.assert_allclose(reconstructed[inner], c[name][inner], atol=5e-3, err_msg=name)
    np.testing.assert_allclose(np.gradient(c["q"], t)[inner], c["qdot"][inner], atol=2e-3)


def test_batch_equals_single_runs(truth, trimmed):
    t = np.arange(0.0, 4.0 + 1e-9, 0.02)
    x0 = np.array([trimmed.state[s] for s in STATES])
    rng = np.random.default_rng(0)
    batch_x0 = x0 + np.outer(rng.normal(size=5), [1.0, 0.01, 0.005, 0.01, 0.01, 0.01, 0.02, 0.01, 0.0, 1.0])
    dev = _inputs(t)
    controls = {ch: trimmed.controls[ch] + dev[ch] for ch in ("de", "da", "dr")} | {"thrust": trimmed.controls["thrust"] + 0 * t}
    controls_b = {k: np.tile(v, (5, 1)) * (1.0 + 0.1 * np.arange(5))[:, None] for k, v in controls.items()}
    batch = dynamics.simulate(truth.aero, truth.aircraft, batch_x0, t, controls_b, rho=trimmed.rho, substeps=2)
    for i in range(5):
        single = dynamics.simulate(truth.aero, truth.aircraft, batch_x0[i], t, {k: v[i] for k, v in controls_b.items()},
                                   rho=trimmed.rho, substeps=2)
        np.testing.assert_allclose(batch.states[i], single.states[0], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(batch.outputs["az"][i], single.outputs["az"][0], rtol=1e-12, atol=1e-12)


def test_rk4_agrees_with_a_fine_reference(truth, trimmed):
    t = np.arange(0.0, 6.0 + 1e-9, 0.02)
    dev = _inputs(t)
    controls = {ch: trimmed.controls[ch] + dev[ch] for ch in ("de", "da", "dr")} | {"thrust": trimmed.controls["thrust"] + 0 * t}
    x0 = np.array([trimmed.state[s] for s in STATES])
    ours = dynamics.simulate(truth.aero, truth.aircraft, x0, t, controls, rho=trimmed.rho, substeps=2).states[0]

    def f(s, x):
        u = {k: np.interp(s, t, v) for k, v in controls.items()}
        return dynamics.derivatives(x[None], u, truth.aero, truth.aircraft, trimmed.rho).xdot[0]

    ref = solve_ivp(f, (0.0, t[-1]), x0, t_eval=t, rtol=1e-10, atol=1e-12, max_step=0.005).y.T
    for name in ("p", "q", "r", "beta"):
        i = STATES.index(name)
        rms = np.sqrt(np.mean((ours[:, i] - ref[:, i]) ** 2)) / np.sqrt(np.mean(ref[:, i] ** 2))
        # The kinks of piecewise-linear inputs and tables, not RK4's truncation, limit this.
        assert rms < 2e-3, (name, rms)


def test_linear_model_predicts_small_responses(truth, trimmed):
    sys = dynamics.linearise(truth.aero, truth.aircraft, trimmed)
    assert sys.nstates == 8 and sys.ninputs == 3
    poles = np.linalg.eigvals(sys.A)
    assert np.all(np.isfinite(poles))
    t = np.arange(0.0, 3.0 + 1e-9, 0.01)
    da = np.radians(0.2) * ((t > 0.5) & (t < 1.5))
    import control

    lin = control.forced_response(sys, T=t, U=np.vstack([0 * t, da, 0 * t]))
    nonlinear = truth.fly_clean({"t": t, "da": da}, trimmed)
    p_lin = lin.outputs[list(sys.output_labels).index("p")]
    assert np.max(np.abs(nonlinear["p"])) > 1e-3
    np.testing.assert_allclose(p_lin, nonlinear["p"], atol=0.02 * np.max(np.abs(nonlinear["p"])))


def test_forced_states_follow_their_series(truth, trimmed):
    t = np.arange(0.0, 3.0 + 1e-9, 0.02)
    dev = _inputs(t)
    controls = {ch: trimmed.controls[ch] + dev[ch] for ch in ("de", "da", "dr")} | {"thrust": trimmed.controls["thrust"] + 0 * t}
    x0 = np.array([trimmed.state[s] for s in STATES])
    full = dynamics.simulate(truth.aero, truth.aircraft, x0, t, controls, rho=trimmed.rho, substeps=2)
    forced = {name: full.states[0, :, STATES.index(name)] for name in ("V", "alpha", "q", "theta", "h", "psi")}
    part = dynamics.simulate(truth.aero, truth.aircraft, x0, t, controls, rho=trimmed.rho, substeps=2, forced=forced)
    for name in forced:
        np.testing.assert_array_equal(part.states[0, :, STATES.index(name)], forced[name])
    # Linear interpolation of the forced series between samples is the only difference.
    np.testing.assert_allclose(part.states[0, :, STATES.index("p")], full.states[0, :, STATES.index("p")], atol=2e-4)


def test_a_model_with_reference_rates_damps_by_the_reference_speed():
    from sid.model.aero import PolynomialAero
    from sid.flight.aircraft import Aircraft
    from tests.known_truth import model_spec

    text = """
[model]
states = ["q"]
outputs = ["q"]
reference = {V = 100.0}
rate_speed = "reference"
[coefficients.Cm]
terms = ["qhat"]
"""
    aircraft = Aircraft(name="test", mass=5000.0, Ixx=1e4, Iyy=2e4, Izz=3e4, Ixz=0.0, S=20.0, b=10.0, cbar=2.0)
    x = dynamics.level_state(120.0, 0.0, 1000.0)
    x[STATES.index("q")] = 0.1
    controls = {"de": 0.0, "da": 0.0, "dr": 0.0}
    qdot = {}
    for rates in ("reference", "airspeed"):
        aero = PolynomialAero(model_spec(text.replace('"reference"', f'"{rates}"', 1)), np.array([0.0, -20.0]))
        qdot[rates] = dynamics.derivatives(x[None], controls, aero, aircraft, 1.0).xdot[0, STATES.index("q")]
    pitch = 0.5 * 1.0 * 120.0**2 * 20.0 * 2.0 * -20.0 * 0.1 * 2.0 / 2.0
    assert qdot["reference"] == pytest.approx(pitch / 100.0 / 2e4, rel=1e-12)
    assert qdot["airspeed"] == pytest.approx(pitch / 120.0 / 2e4, rel=1e-12)
