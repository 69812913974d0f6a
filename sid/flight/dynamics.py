"""Six-degree-of-freedom rigid-body equations over a flat Earth, batched; trim and linearisation.

The state is the recorded one, :data:`sid.model.spec.STATES`: ``V alpha beta`` (m/s, rad) of the
velocity relative to the Earth, ``p q r`` (rad/s), ``phi theta psi`` (rad) and ``h`` (m). Every
function takes arrays with any leading batch shape, so one call of :func:`simulate` steps a whole
batch of trajectories (parameter perturbations, Monte Carlo draws) together.

Integration is fixed-step RK4 at the record's rate with optional sub-steps; controls and the other
time series are interpolated linearly between samples. States not integrated (a model file's
``states`` leaves them out) are read from given time series at every stage, as SIDPAC's nonlinear
output-error does.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from sid.model.aero import AeroModel
from sid.flight.aircraft import G0, Aircraft, isa
from sid.flight.condition import Condition, TrimPoint
from sid.errors import ConfigError, SimulationError
from sid.model.spec import STATES
from sid.model.terms import BASE_VARIABLES, aero_variables

if TYPE_CHECKING:
    import control

IDX = {name: i for i, name in enumerate(STATES)}
N_STATES = len(STATES)

INPUTS: tuple[str, ...] = ("de", "da", "dr", "thrust")
"""Inputs of the equations: surfaces (rad, absolute) and thrust (N along the thrust line)."""

LINEAR_MEASUREMENTS: tuple[str, ...] = ("ax", "ay", "az", "pdot", "qdot", "rdot")
"""Measured quantities besides the states: specific force (m/s^2) and angular accelerations (rad/s^2)."""

MEASUREMENTS: tuple[str, ...] = STATES + LINEAR_MEASUREMENTS

GUSTS = ("gust_u", "gust_v", "gust_w")
"""Optional time series of body-axis wind velocity (m/s); the aerodynamics see the air-relative motion."""

ALPHA_LIMIT = np.radians(89.0)
"""Largest |alpha|, |beta| and |theta| (rad) a trajectory may reach before it counts as departed
(the wind-axis and Euler equations are singular at 90 deg)."""
SPEED_LIMIT = 5.0


@dataclasses.dataclass(frozen=True)
class Derivatives:
    """What the equations give at one set of states: ``xdot`` and the measured quantities.

    Attributes
    ----------
    xdot : state derivatives, shape ``(..., N_STATES)``.
    specific_force : body-axis specific force ``(ax, ay, az)``, m/s^2, each ``(...)``.
    air : air-relative ``(V, alpha, beta)`` (equal to the state's without wind).
    coefficients : the six body-axis coefficients.
    variables : what the aerodynamic model was evaluated at (:func:`sid.model.terms.aero_variables`).
    """

    xdot: np.ndarray
    specific_force: tuple[np.ndarray, np.ndarray, np.ndarray]
    air: tuple[np.ndarray, np.ndarray, np.ndarray]
    coefficients: Mapping[str, np.ndarray]
    variables: Mapping[str, np.ndarray]


def derivatives(
    x: np.ndarray,
    inputs: Mapping[str, np.ndarray],
    aero: AeroModel,
    aircraft: Aircraft,
    rho: np.ndarray | float,
    extra: Mapping[str, np.ndarray] | None = None,
) -> Derivatives:
    """The equations of motion at states ``x`` (shape ``(..., N_STATES)``).

    Parameters
    ----------
    inputs : ``de da dr`` (rad) and ``thrust`` (N), each broadcastable to ``x[..., 0]``.
    aero : the aerodynamic model.
    aircraft : mass, inertia, geometry.
    rho : air density, kg/m^3.
    extra : further variables for the aerodynamic model (``measured_CX`` ...), ``alphadot``
        (rad/s, used for ``alphadot_hat`` when alpha is not integrated) and :data:`GUSTS`.
    """
    extra = {} if extra is None else extra
    V, alpha, beta = x[..., 0], x[..., 1], x[..., 2]
    p, q, r = x[..., 3], x[..., 4], x[..., 5]
    phi, theta = x[..., 6], x[..., 7]
    (sa, ca), (sb, cb) = _sin_cos(alpha), _sin_cos(beta)
    u, v, w = V * ca * cb, V * sb, V * sa * cb
    if any(g in extra for g in GUSTS):
        ua, va, wa = (u - extra.get("gust_u", 0.0), v - extra.get("gust_v", 0.0), w - extra.get("gust_w", 0.0))
        V_air = np.sqrt(ua**2 + va**2 + wa**2)
        alpha_air, beta_air = np.arctan2(wa, ua), np.arcsin(np.clip(va / V_air, -1.0, 1.0))
    else:
        V_air, alpha_air, beta_air = V, alpha, beta
    m = aircraft.mass
    qbar_s = 0.5 * rho * V_air**2 * aircraft.S
    thrust = inputs.get("thrust", 0.0)
    ct, st = np.cos(aircraft.thrust_angle), np.sin(aircraft.thrust_angle)
    (sphi, cphi), (sth, cth) = _sin_cos(phi), _sin_cos(theta)
    gx, gy, gz = -G0 * sth, G0 * cth * sphi, G0 * cth * cphi

    def evaluate(alphadot: np.ndarray | float):
        variables = aero_variables(
            alpha=alpha_air, beta=beta_air, p=p, q=q, r=r, V=V_air,
            de=inputs["de"], da=inputs["da"], dr=inputs["dr"],
            b=aircraft.b, cbar=aircraft.cbar, reference=aero.reference, alphadot=alphadot, rate_speed=aero.rate_speed,
        )
        variables.update({k: val for k, val in extra.items() if k.startswith("measured_")})
        c = aero(variables)
        fx = qbar_s * c["CX"] + thrust * ct
        fy = qbar_s * c["CY"]
        fz = qbar_s * c["CZ"] - thrust * st
        udot = r * v - q * w + fx / m + gx
        vdot = p * w - r * u + fy / m + gy
        wdot = q * u - p * v + fz / m + gz
        return variables, c, (fx, fy, fz), (udot, vdot, wdot)

    if aero.uses_alphadot and "alphadot" in extra:
        variables, c, force, vel_dot = evaluate(extra["alphadot"])
    else:
        variables, c, force, vel_dot = evaluate(0.0)
        if aero.uses_alphadot:
            # alpha-dot enters the forces that determine it; one fixed-point pass is accurate to the
            # square of the (small) alpha-dot derivative's share of the normal force.
            udot, _, wdot = vel_dot
            variables, c, force, vel_dot = evaluate((u * wdot - w * udot) / (u**2 + w**2))
    fx, fy, fz = force
    udot, vdot, wdot = vel_dot

    V_dot = (u * udot + v * vdot + w * wdot) / V
    alpha_dot = (u * wdot - w * udot) / (u**2 + w**2)
    beta_dot = (V * vdot - v * V_dot) / (V**2 * cb)

    roll = qbar_s * aircraft.b * c["Cl"]
    pitch = qbar_s * aircraft.cbar * c["Cm"] + thrust * ct * aircraft.thrust_z
    yaw = qbar_s * aircraft.b * c["Cn"]
    Ixx, Iyy, Izz, Ixz = aircraft.Ixx, aircraft.Iyy, aircraft.Izz, aircraft.Ixz
    gamma = Ixx * Izz - Ixz**2
    # Euler's equations with the Ixz product of inertia, solved for the angular accelerations.
    l_total = roll + Ixz * p * q - (Izz - Iyy) * q * r
    n_total = yaw - (Iyy - Ixx) * p * q - Ixz * q * r
    p_dot = (Izz * l_total + Ixz * n_total) / gamma
    q_dot = (pitch - (Ixx - Izz) * p * r - Ixz * (p**2 - r**2)) / Iyy
    r_dot = (Ixz * l_total + Ixx * n_total) / gamma

    tth = sth / cth
    phi_dot = p + tth * (q * sphi + r * cphi)
    theta_dot = q * cphi - r * sphi
    psi_dot = (q * sphi + r * cphi) / cth
    h_dot = u * sth - v * sphi * cth - w * cphi * cth

    xdot = np.empty(np.shape(V) + (N_STATES,))
    for i, value in enumerate((V_dot, alpha_dot, beta_dot, p_dot, q_dot, r_dot, phi_dot, theta_dot, psi_dot, h_dot)):
        xdot[..., i] = value
    return Derivatives(xdot, (fx / m, fy / m, fz / m), (V_air, alpha_air, beta_air), c, variables)


def _sin_cos(angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``sin`` and ``cos`` of ``angle``, those of the rows (first axis) equal to the first taken from
    it: the rows of a derivative's evaluation (:class:`sid.flight.tangent.Rows`) repeat the nominal
    angles but in one row or none, and numpy's float64 sine costs about 100 times a product, most
    of an evaluation. The values are those of ``np.sin`` and ``np.cos`` exactly."""
    if np.ndim(angle) < 2 or len(angle) < 2:
        return np.sin(angle), np.cos(angle)
    same = np.all(angle == angle[0], axis=tuple(range(1, angle.ndim)))
    if not same[1:].any():
        return np.sin(angle), np.cos(angle)
    sin, cos = np.empty_like(angle), np.empty_like(angle)
    sin[same], cos[same] = np.sin(angle[0]), np.cos(angle[0])
    other = ~same
    sin[other], cos[other] = np.sin(angle[other]), np.cos(angle[other])
    return sin, cos


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """A batch of simulated flights.

    Attributes
    ----------
    t : sample times, s, shape ``(n,)``.
    states : ``(batch, n, N_STATES)`` in the order of :data:`sid.model.spec.STATES`.
    outputs : channel -> ``(batch, n)`` for every channel of :data:`MEASUREMENTS` and the inputs:
        the measured quantities (air data relative to the air when there is wind).
    diverged : ``(batch,)``, True where the trajectory left the flight envelope (its samples from
        then on are NaN).
    """

    t: np.ndarray
    states: np.ndarray
    outputs: Mapping[str, np.ndarray]
    diverged: np.ndarray


def simulate(
    aero: AeroModel,
    aircraft: Aircraft,
    x0: np.ndarray,
    t: np.ndarray,
    inputs: Mapping[str, np.ndarray],
    *,
    rho: np.ndarray | float,
    forced: Mapping[str, np.ndarray] | None = None,
    extra: Mapping[str, np.ndarray] | None = None,
    substeps: int = 1,
) -> Trajectory:
    """Integrate the equations of motion for a batch of trajectories.

    Parameters
    ----------
    aero : the aerodynamic model (a :class:`~sid.model.aero.PolynomialAero` with ``(batch, p)``
        parameters flies one parameter set per trajectory).
    aircraft : mass, inertia and geometry.
    x0 : initial states, ``(batch, N_STATES)`` or ``(N_STATES,)``.
    t : uniform sample times, s.
    inputs : ``de da dr`` (rad, absolute) and ``thrust`` (N), each ``(n,)`` or ``(batch, n)``.
    rho : air density, kg/m^3, a number or ``(n,)``.
    forced : states that are not integrated but read from these time series (``(n,)`` or
        ``(batch, n)``); their derivatives are ignored.
    extra : further time series for :func:`derivatives` (``measured_CX``, ``alphadot``, gusts).
    substeps : RK4 steps per sample interval.
    """
    t = np.asarray(t, dtype=float)
    x = np.array(x0, dtype=float, ndmin=2)
    batch, n = x.shape[0], len(t)
    if x.shape[1] != N_STATES:
        raise SimulationError(f"initial state has {x.shape[1]} components, expected {N_STATES} ({', '.join(STATES)})")
    series = StageSeries(t, inputs, rho=rho, forced=forced, extra=extra, substeps=substeps, batch=batch)
    forced_idx = series.forced_idx
    states = np.empty((batch, n, N_STATES))
    if len(forced_idx):
        x[:, forced_idx] = series.forced_start.T
    states[:, 0] = x
    diverged = ~in_envelope(x)
    h = series.h
    v0s, vms, v1s = (series.stages[d] for d in (0.0, 0.5, 1.0))
    for k in range(n - 1):
        for s in range(k * substeps, (k + 1) * substeps):
            v0, vm, v1 = v0s[..., s], vms[..., s], v1s[..., s]
            k1 = series.rate(aero, aircraft, x, v0)
            k2 = series.rate(aero, aircraft, x + 0.5 * h * k1, vm)
            k3 = series.rate(aero, aircraft, x + 0.5 * h * k2, vm)
            k4 = series.rate(aero, aircraft, x + h * k3, v1)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if len(forced_idx):
                x[:, forced_idx] = series.forced(v1).T
        bad = ~in_envelope(x)
        if bad.any():
            diverged |= bad
            x[bad] = np.nan
        states[:, k + 1] = x
    outputs = measure(states, inputs, aero, aircraft, rho=series.rho, extra=extra)
    return Trajectory(t, states, outputs, diverged)


class StageSeries:
    """The time series a fixed-step RK4 integration reads, at every stage time of every step.

    Inputs, extra series, forced states and the density sit in one ``(n_series, batch, n)`` table,
    so their values at all stage times are a few whole-array operations up front instead of dict
    work inside the time loop; series are linear between samples.

    Attributes
    ----------
    h : the RK4 step, s (the sample interval over ``substeps``).
    n_steps : steps over the record, ``(n - 1) * substeps``.
    stages : stage offset ``d`` (0, 0.5 or 1 of a step) -> ``(n_series, batch, n_steps)`` values at
        ``t_s + d h`` of every step ``s``.
    forced_idx : indices in :data:`sid.model.spec.STATES` of the states read, not integrated.
    forced_start : their values at the first sample, ``(n_forced, batch)``.
    rho : the density per sample, kg/m^3, ``(n,)``.
    """

    def __init__(self, t: np.ndarray, inputs: Mapping[str, np.ndarray], *, rho: np.ndarray | float,
                 forced: Mapping[str, np.ndarray] | None, extra: Mapping[str, np.ndarray] | None,
                 substeps: int, batch: int) -> None:
        n = len(t)
        missing = [name for name in ("de", "da", "dr") if name not in inputs]
        if missing:
            raise SimulationError(f"the simulation needs the input(s) {', '.join(missing)}")
        forced, extra = dict(forced or {}), dict(extra or {})
        self.h = (t[-1] - t[0]) / (n - 1) / substeps
        self.n_steps = (n - 1) * substeps
        self.rho = np.broadcast_to(np.asarray(rho, dtype=float), (n,))
        self._groups = [list(inputs), list(extra), list(forced)]
        table = np.stack([np.broadcast_to(np.asarray(v, dtype=float), (batch, n))
                          for v in (*inputs.values(), *extra.values(), *forced.values(), self.rho)])
        self._cuts = np.cumsum([len(g) for g in self._groups])
        self.forced_idx = np.array([IDX[k] for k in forced], dtype=int)
        self.forced_start = self.forced(table[..., 0])
        step = np.arange(self.n_steps)
        sample, within = step // substeps, step % substeps
        change = np.diff(table, axis=-1)[..., sample]
        self.stages = {d: table[..., sample] + ((within + d) / substeps) * change for d in (0.0, 0.5, 1.0)}
        # a step that ends on a sample reads the sample itself, not the sum with its round-off
        last = within == substeps - 1
        self.stages[1.0][..., last] = table[..., sample[last] + 1]

    def forced(self, values: np.ndarray) -> np.ndarray:
        """The forced states' rows of stage ``values`` (``(n_series, ...)``)."""
        return values[self._cuts[1]: self._cuts[2]]

    def rate(self, aero: AeroModel, aircraft: Aircraft, xs: np.ndarray, values: np.ndarray) -> np.ndarray:
        """``xdot`` at states ``xs`` (``(..., N_STATES)``) and stage ``values`` (``(n_series, ...)``):
        forced states replaced by their series, their derivatives zero."""
        return self.derivatives(aero, aircraft, xs, values).xdot

    @property
    def solves_alphadot(self) -> bool:
        """Whether a model reading ``alphadot_hat`` gets alpha-dot from the forces it enters, not
        from a series (the record's, when alpha is not integrated)."""
        return "alphadot" not in self._groups[1]

    def derivatives(self, aero: AeroModel, aircraft: Aircraft, xs: np.ndarray, values: np.ndarray) -> Derivatives:
        """:func:`derivatives` as :meth:`rate` takes them (``xdot`` of the forced states zero)."""
        cuts = self._cuts
        u = dict(zip(self._groups[0], values[: cuts[0]]))
        e = dict(zip(self._groups[1], values[cuts[0]: cuts[1]]))
        if len(self.forced_idx):
            xs = xs.copy()
            xs[..., self.forced_idx] = np.moveaxis(self.forced(values), 0, -1)
        d = derivatives(xs, u, aero, aircraft, values[-1], e)
        if len(self.forced_idx):
            d.xdot[..., self.forced_idx] = 0.0
        return d


def in_envelope(x: np.ndarray) -> np.ndarray:
    """Per state ``x`` (``(B, N_STATES)``), whether it is finite with ``V`` above
    :data:`SPEED_LIMIT` (m/s) and ``|alpha|``, ``|beta|``, ``|theta|`` below :data:`ALPHA_LIMIT`
    (rad): outside, the wind-axis and Euler equations are singular, so a trajectory there (a
    simulated one, or a filter's estimate) has departed."""
    with np.errstate(invalid="ignore"):
        return (np.isfinite(x).all(axis=1) & (np.abs(x[:, 1]) < ALPHA_LIMIT) & (np.abs(x[:, 2]) < ALPHA_LIMIT)
                & (x[:, 0] > SPEED_LIMIT) & (np.abs(x[:, 7]) < ALPHA_LIMIT))


def measure(
    states: np.ndarray,
    inputs: Mapping[str, np.ndarray],
    aero: AeroModel,
    aircraft: Aircraft,
    *,
    rho: np.ndarray | float,
    extra: Mapping[str, np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """The measurement equations along trajectories ``states`` (``(batch, n, N_STATES)``).

    Returns every channel of :data:`MEASUREMENTS` plus the inputs, each ``(batch, n)``: the states
    (air data relative to the air), ``ax ay az`` as body-axis specific force at the CG (m/s^2) and
    ``pdot qdot rdot`` (rad/s^2).
    """
    return measure_derivatives(states, inputs, aero, aircraft, rho=rho, extra=extra)[0]


def measure_derivatives(
    states: np.ndarray,
    inputs: Mapping[str, np.ndarray],
    aero: AeroModel,
    aircraft: Aircraft,
    *,
    rho: np.ndarray | float,
    extra: Mapping[str, np.ndarray] | None = None,
) -> tuple[dict[str, np.ndarray], Derivatives]:
    """:func:`measure` and the equations' :class:`Derivatives` it read them from."""
    shape = states.shape[:2]
    u = {k: np.broadcast_to(np.asarray(v, dtype=float), shape) for k, v in inputs.items()}
    e = {k: np.broadcast_to(np.asarray(v, dtype=float), shape) for k, v in (extra or {}).items()}
    d = derivatives(states, u, aero, aircraft, np.broadcast_to(rho, shape), e)
    out = {name: states[..., i] for i, name in enumerate(STATES)}
    out["V"], out["alpha"], out["beta"] = d.air
    out["ax"], out["ay"], out["az"] = d.specific_force
    out["pdot"], out["qdot"], out["rdot"] = d.xdot[..., 3], d.xdot[..., 4], d.xdot[..., 5]
    out.update(u)
    return out, d


def level_state(V: float, alpha: float, altitude: float) -> np.ndarray:
    """The state of wings-level flight along the horizon (theta = alpha, no rates)."""
    x = np.zeros(N_STATES)
    x[IDX["V"]], x[IDX["alpha"]], x[IDX["theta"]], x[IDX["h"]] = V, alpha, alpha, altitude
    return x


def trim(aero: AeroModel, aircraft: Aircraft, condition: Condition) -> TrimPoint:
    """Trim for steady wings-level flight at ``condition`` (zero sideslip and bank).

    Unknowns: angle of attack or airspeed (whichever the condition leaves free), elevator, thrust,
    aileron and rudder; equations: zero ``udot``, ``wdot``, ``pdot``, ``qdot``, ``rdot``.
    """
    atm = isa(condition.altitude_m)
    h = condition.altitude_m
    if condition.mach is not None:
        V_fixed = condition.mach * atm.speed_of_sound
    else:
        V_fixed = condition.airspeed_mps

    def unpack(z):
        if condition.alpha_rad is not None:
            return z[0], condition.alpha_rad, z[1:]
        return V_fixed, z[0], z[1:]

    def residual(z):
        V, alpha, (de, thrust, da, dr) = unpack(z)
        x = level_state(V, alpha, h)
        d = derivatives(x[None], {"de": de, "da": da, "dr": dr, "thrust": thrust}, aero, aircraft, atm.density)
        xd = d.xdot[0]
        udot = np.cos(alpha) * xd[0] - V * np.sin(alpha) * xd[1]
        wdot = np.sin(alpha) * xd[0] + V * np.cos(alpha) * xd[1]
        return np.array([udot / G0, wdot / G0, xd[3], xd[4], xd[5]])

    if condition.alpha_rad is not None:
        lift = aero(dict(_zero_variables(condition.alpha_rad), vhat=np.ones(1)))["CZ"][0]
        guess_v = np.sqrt(2.0 * aircraft.mass * G0 / (atm.density * aircraft.S * max(abs(lift), 0.05)))
        z0 = np.array([guess_v, 0.0, 0.05 * aircraft.mass * G0, 0.0, 0.0])
    else:
        z0 = np.array([0.05, 0.0, 0.05 * aircraft.mass * G0, 0.0, 0.0])
    from scipy.optimize import least_squares  # trim only: an estimate integrates, it never trims

    solution = least_squares(residual, z0, x_scale=np.maximum(np.abs(z0), [0.05, 0.05, 1000.0, 0.05, 0.05]), xtol=1e-14, ftol=1e-14, gtol=1e-14)
    V, alpha, (de, thrust, da, dr) = unpack(solution.x)
    worst = float(np.max(np.abs(solution.fun)))
    if worst > 1e-6 or not np.isfinite(worst):
        raise SimulationError(
            f"cannot trim at {condition.describe()}: the best solution leaves accelerations of {worst:.3g} "
            f"(g or rad/s^2) with alpha {np.degrees(alpha):.2f} deg, de {np.degrees(de):.2f} deg, thrust {thrust:.0f} N"
        )
    if thrust < 0.0:
        raise SimulationError(f"cannot trim at {condition.describe()}: level flight there needs negative thrust ({thrust:.0f} N)")
    state = dict(zip(STATES, level_state(V, alpha, h).tolist()))
    return TrimPoint(condition, state, {"de": de, "da": da, "dr": dr, "thrust": thrust}, atm.density, V / atm.speed_of_sound)


def _zero_variables(alpha: float) -> dict[str, np.ndarray]:
    """Every base variable at zero but ``alpha``: a term's variable not listed would be missing."""
    return {name: np.zeros(1) for name in BASE_VARIABLES} | {"alpha": np.full(1, alpha)}


def state_and_output_rates(x: np.ndarray, inputs: Mapping[str, np.ndarray], aero: AeroModel, aircraft: Aircraft,
                           rho: float, states: Sequence[str], outputs: Sequence[str]) -> np.ndarray:
    """``[xdot of states; outputs]`` at ``x`` (``(..., N_STATES)``): ``(..., n_states + n_outputs)``, each
    output an integrated state of ``states`` or one of :data:`LINEAR_MEASUREMENTS` (the two halves of
    a linearisation's ``[A B; C D]`` rows)."""
    d = derivatives(x, inputs, aero, aircraft, rho)
    measured = {"ax": d.specific_force[0], "ay": d.specific_force[1], "az": d.specific_force[2],
                "pdot": d.xdot[..., 3], "qdot": d.xdot[..., 4], "rdot": d.xdot[..., 5]}
    ys = [x[..., IDX[o]] if o in states else measured[o] for o in outputs]
    y = np.stack(ys, axis=-1) if ys else np.zeros(x.shape[:-1] + (0,))
    return np.concatenate([d.xdot[..., [IDX[s] for s in states]], y], axis=-1)


def linear_arrays(
    aero: AeroModel,
    aircraft: Aircraft,
    trim: TrimPoint,
    states: Sequence[str],
    inputs: Sequence[str],
    outputs: Sequence[str],
    step: float,
    batch: tuple[int, ...] = (),
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``A, B, C, D`` by central differences, batched over the aerodynamic model's parameter sets.

    For a model with ``(batch, p)`` parameters give ``batch``: the arrays then carry that leading
    axis, and all ``batch * 2 (n_x + n_u)`` evaluations are one call of :func:`derivatives`.
    """
    idx = [IDX[s] for s in states]
    missing = [y for y in outputs if y not in states and y not in LINEAR_MEASUREMENTS]
    if missing:
        raise ConfigError(
            f"output(s) {', '.join(missing)} are neither integrated states ({', '.join(states)}) nor "
            f"measurements ({', '.join(LINEAR_MEASUREMENTS)}) of the linearised model"
        )
    x_trim = np.array([trim.state[s] for s in STATES])
    nx, nu = len(states), len(inputs)
    cols = nx + nu
    scale = np.array([max(abs(x_trim[i]), 1.0) for i in idx] + [1.0] * nu) * step
    perturb = np.concatenate([np.diag(scale), -np.diag(scale)])  # (2 cols, cols)
    X = np.tile(x_trim, batch + (2 * cols, 1))
    X[..., idx] += perturb[:, :nx]
    U = {k: np.full(batch + (2 * cols,), float(v)) for k, v in trim.controls.items()}
    for j, name in enumerate(inputs):
        U[name] = U[name] + perturb[:, nx + j]
    f = state_and_output_rates(X, U, aero, aircraft, trim.rho, states, outputs)  # (..., 2 cols, nx + ny)
    jac = (f[..., :cols, :] - f[..., cols:, :]) / (2.0 * scale)[:, None]  # (..., cols, nx + ny)
    jac = np.swapaxes(jac, -1, -2)  # (..., nx + ny, cols)
    return jac[..., :nx, :nx], jac[..., :nx, nx:], jac[..., nx:, :nx], jac[..., nx:, nx:]


def linearise(
    aero: AeroModel,
    aircraft: Aircraft,
    trim_point: TrimPoint,
    *,
    states: Sequence[str] = ("V", "alpha", "beta", "p", "q", "r", "phi", "theta"),
    inputs: Sequence[str] = ("de", "da", "dr"),
    step: float = 1e-6,
) -> control.StateSpace:
    """Linearise about ``trim_point`` by central differences: a python-control ``StateSpace``.

    The outputs are the states. States and inputs are deviations from trim in SI units and rad;
    states left out (by default ``psi`` and ``h``) are held at trim. All ``2 (n_x + n_u)``
    perturbed evaluations are one batched call of :func:`derivatives`.
    """
    import control  # python-control (and scipy.signal) only where a state-space system is asked for

    A, B, _, _ = linear_arrays(aero, aircraft, trim_point, states, inputs, (), step)
    nx, nu = len(states), len(inputs)
    return control.ss(A, B, np.eye(nx), np.zeros((nx, nu)), states=list(states), inputs=list(inputs), outputs=list(states))
