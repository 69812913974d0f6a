"""The equations of motion against an independent reference written out by hand.

Truth and model share :func:`sid.flight.dynamics.derivatives`, so a sign error there (the Ixz coupling,
the gravity or the Coriolis terms) would be invisible to every known-truth test. The reference
here is the textbook vector form: ``vdot = F/m + g - w x v`` and ``I wdot = M - w x (I w)`` with
the full inertia matrix, the Euler-angle rates from the rotation matrices, and ``V alpha beta``
rates by differencing their definitions along ``vdot``.
"""
import numpy as np
import pytest

from sid.model.aero import BODY_COEFFICIENTS, AeroModel
from sid.flight.aircraft import G0, Aircraft
from sid.flight.dynamics import derivatives

AIRCRAFT = Aircraft(name="test", mass=9000.0, Ixx=12000.0, Iyy=75000.0, Izz=85000.0, Ixz=3000.0, S=28.0, b=9.5,
                    cbar=3.5, thrust_angle=0.05, thrust_z=-0.4)


class Constant(AeroModel):
    """Given coefficients per batch element, whatever the motion."""

    def __init__(self, coefficients: np.ndarray) -> None:
        self.coefficients = coefficients  # (batch, 6)

    def __call__(self, variables):
        return {c: self.coefficients[:, i] for i, c in enumerate(BODY_COEFFICIENTS)}


def rotation(phi, theta, psi):
    """Body to north-east-down: yaw, then pitch, then roll."""
    def axis(k, angle):
        c, s = np.cos(angle), np.sin(angle)
        i, j = [a for a in range(3) if a != k]
        out = np.eye(3)
        out[i, i], out[i, j], out[j, i], out[j, j] = c, -s, s, c
        return out if k != 1 else out.T  # about y the sine signs swap (right-handed)
    return axis(2, psi) @ axis(1, theta) @ axis(0, phi)


def air_angles(vb):
    u, v, w = vb
    V = np.linalg.norm(vb)
    return np.array([V, np.arctan2(w, u), np.arcsin(v / V)])


def reference(x, coefficients, thrust, rho):
    V, alpha, beta, p, q, r, phi, theta, psi, h = x
    vb = V * np.array([np.cos(alpha) * np.cos(beta), np.sin(beta), np.sin(alpha) * np.cos(beta)])
    omega = np.array([p, q, r])
    a = AIRCRAFT
    qbar_s = 0.5 * rho * V**2 * a.S
    CX, CY, CZ, Cl, Cm, Cn = coefficients
    force_thrust = thrust * np.array([np.cos(a.thrust_angle), 0.0, -np.sin(a.thrust_angle)])
    force = qbar_s * np.array([CX, CY, CZ]) + force_thrust
    moment = qbar_s * np.array([a.b * Cl, a.cbar * Cm, a.b * Cn]) + np.cross([0.0, 0.0, a.thrust_z], force_thrust)
    R = rotation(phi, theta, psi)
    gravity = R.T @ np.array([0.0, 0.0, G0])
    vb_dot = force / a.mass + gravity - np.cross(omega, vb)
    inertia = np.array([[a.Ixx, 0.0, -a.Ixz], [0.0, a.Iyy, 0.0], [-a.Ixz, 0.0, a.Izz]])
    omega_dot = np.linalg.solve(inertia, moment - np.cross(omega, inertia @ omega))
    step = 1e-6
    air_dot = (air_angles(vb + step * vb_dot) - air_angles(vb - step * vb_dot)) / (2 * step)
    # Euler-angle rates: the body rates are the sum of the three rotations' rates, each seen in body axes.
    roll_axis = np.array([1.0, 0.0, 0.0])
    pitch_axis = rotation(phi, 0.0, 0.0).T @ np.array([0.0, 1.0, 0.0])
    yaw_axis = rotation(phi, theta, 0.0).T @ np.array([0.0, 0.0, 1.0])
    euler_dot = np.linalg.solve(np.column_stack([roll_axis, pitch_axis, yaw_axis]), omega)
    h_dot = -(R @ vb)[2]
    return np.concatenate([air_dot, omega_dot, euler_dot, [h_dot]]), force / a.mass


def test_derivatives_match_the_hand_written_equations():
    rng = np.random.default_rng(0)
    n = 40
    x = np.column_stack([
        rng.uniform(60.0, 250.0, n), rng.uniform(-0.3, 0.8, n), rng.uniform(-0.3, 0.3, n),
        rng.uniform(-2.0, 2.0, n), rng.uniform(-1.0, 1.0, n), rng.uniform(-1.0, 1.0, n),
        rng.uniform(-1.2, 1.2, n), rng.uniform(-0.8, 0.8, n), rng.uniform(-3.0, 3.0, n), rng.uniform(0.0, 9000.0, n),
    ])
    coefficients = rng.normal(0.0, 0.2, (n, 6))
    thrust = rng.uniform(0.0, 4e4, n)
    rho = 0.8
    zero = np.zeros(n)
    got = derivatives(x, {"de": zero, "da": zero, "dr": zero, "thrust": thrust}, Constant(coefficients), AIRCRAFT, rho)
    for k in range(n):
        xdot, specific_force = reference(x[k], coefficients[k], thrust[k], rho)
        np.testing.assert_allclose(got.xdot[k], xdot, rtol=1e-6, atol=1e-8, err_msg=f"state {k}")
        np.testing.assert_allclose([f[k] for f in got.specific_force], specific_force, rtol=1e-10, atol=1e-10)


def test_the_product_of_inertia_couples_roll_and_yaw_with_its_sign():
    """A pure rolling moment with Ixz > 0 gives a yaw acceleration of the same sign (Ixz Cl / gamma)."""
    x = np.array([[150.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 3000.0]])
    got = derivatives(x, {"de": 0.0, "da": 0.0, "dr": 0.0, "thrust": 0.0},
                      Constant(np.array([[0.0, 0.0, 0.0, 0.01, 0.0, 0.0]])), AIRCRAFT, 0.8)
    pdot, rdot = got.xdot[0, 3], got.xdot[0, 5]
    assert pdot > 0.0 and rdot > 0.0
    assert rdot / pdot == pytest.approx(AIRCRAFT.Ixz / AIRCRAFT.Izz, rel=1e-12)
